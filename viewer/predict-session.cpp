#include "viewer/predict-session.h"

#include "engine/core/error.h"
#include "engine/formats/npy.h"
#include "engine/motion/skeleton.h"
#include "engine/network/model.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/pipeline.h"
#include "viewer/view-scene.h"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <unistd.h>

namespace mdmp::viewer {

namespace {

constexpr size_t pose_values = skeleton::n_joints * 3;

// A positions .npy of the loaded ground truth from `first`, so the pipeline takes it like any input file;
// removed when the scope ends.
struct temp_positions {
    std::string path;
    temp_positions(const prediction_results & r, int first) {
        static std::atomic<int> counter{0};
        path = (std::filesystem::temp_directory_path() / format("mdmp-view-%d-%d.npy", int(getpid()), counter++)).string();
        const int n = r.gt_frames - first;
        write_npy(path, {n, int64_t(skeleton::n_joints), 3}, r.gt_xyz.data() + size_t(first) * pose_values);
    }
    ~temp_positions() {
        std::error_code ec;
        std::filesystem::remove(path, ec);
    }
};

prediction_request base_request(const predict_state & p) {
    prediction_request req;
    req.reps = p.reps;
    req.seed = p.seed;
    req.guidance = p.guidance;
    req.gemm = {gemm_backend::automatic, p.precision};
    req.keep_steps = true; // the denoising slider of the result
    return req;
}

// What the final results will hold besides the predictions: shape, prefix, text and the ground truth.
prediction_results snapshot_base(const mdmp_model & m, const prediction_request & req) {
    const model_config & c = m.config;
    prediction_results b;
    b.reps = req.reps;
    b.frames = c.n_frames;
    b.feats = c.n_feats;
    b.prefix_frames = req.prefix_frames < 0 ? c.prefix_frames : req.prefix_frames;
    b.fps = c.fps;
    b.text = req.text;
    b.input = req.input_name;
    b.gt_frames = std::min(req.motion_frames, c.n_frames);
    b.gt_xyz = features_to_xyz(c, req.motion.data(), 1, b.gt_frames);
    return b;
}

// One line of an exception's text (the UI shows it in the status line).
std::string one_line(const std::string & s) { return s.substr(0, s.find('\n')); }

} // namespace

prepared_prediction prepare_prediction(const predict_state & p, const prediction_results * loaded) {
    if (p.reps < 1) fail("predict: reps %d must be at least 1", p.reps);
    prepared_prediction out;
    auto model = std::make_shared<mdmp_model>(load_model_or_builtin(p.model_path));
    input_request in;
    in.text = p.text;
    prepared_input prep;
    if (!p.input_path.empty()) {
        in.motion_path = p.input_path;
        // BVH and positions are read at the model's rate, so the prefix start in frames is start_s there.
        if (p.prefix_start > 0) in.motion.start_s = double(p.prefix_start) / double(model->config.fps);
        prep = prepare_input(*model, in, base_request(p));
    } else {
        if (!loaded || loaded->gt_frames <= 0) fail("predict: nothing to predict from (open a motion file, or results with ground truth)");
        if (p.prefix_start < 0 || p.prefix_start >= loaded->gt_frames)
            fail("predict: prefix_start %d is outside the ground truth (0..%d)", p.prefix_start, loaded->gt_frames - 1);
        temp_positions tmp(*loaded, p.prefix_start);
        in.motion_path = tmp.path;
        if (loaded->fps != float(default_fps)) in.motion.fps = double(loaded->fps);
        prep = prepare_input(*model, in, base_request(p));
        prep.request.input_name = format("%s (ground truth from frame %d)", loaded->input.empty() ? "the open results" : loaded->input.c_str(), p.prefix_start);
    }
    out.model = std::move(model);
    out.request = std::move(prep.request);
    out.notes = std::move(prep.notes);
    return out;
}

struct predict_session::shared {
    std::mutex mu;
    std::atomic<bool> cancel{false}, preparing{true};
    std::shared_ptr<prediction_job> job;   // set once submitted
    prediction_results base;               // for results_from_snapshot
    predict_outcome outcome;               // notes, or the preparation's error
    bool prep_failed = false, taken = false;
    int last_step = -1;                    // of the last snapshot handed out
    std::vector<float> scratch;
};

predict_session::predict_session(int compute_threads) : engine_(compute_threads) {}

predict_session::~predict_session() {
    cancel();
    join_prep();
}

void predict_session::join_prep() {
    if (prep_.joinable()) prep_.join();
}

void predict_session::start(const predict_state & p, const prediction_results * loaded) {
    cancel();
    join_prep();
    // Only the ground truth of the loaded results is needed; copying it keeps the worker off the UI's data.
    std::optional<prediction_results> gt;
    if (loaded) {
        gt.emplace();
        gt->gt_frames = loaded->gt_frames, gt->gt_xyz = loaded->gt_xyz, gt->fps = loaded->fps, gt->input = loaded->input;
    }
    auto sh = std::make_shared<shared>();
    sh_ = sh;
    prep_ = std::thread([this, sh, p, gt = std::move(gt)] {
        try {
            prepared_prediction pp = prepare_prediction(p, gt ? &*gt : nullptr);
            prediction_results base = snapshot_base(*pp.model, pp.request);
            std::lock_guard<std::mutex> lock(sh->mu);
            sh->base = std::move(base);
            sh->outcome.notes = std::move(pp.notes);
            if (!sh->cancel) sh->job = engine_.submit(pp.model, std::move(pp.request), true);
        } catch (const std::exception & e) {
            std::lock_guard<std::mutex> lock(sh->mu);
            sh->prep_failed = true;
            sh->outcome.error = one_line(e.what());
        }
        sh->preparing = false;
    });
}

bool predict_session::running() const {
    if (!sh_) return false;
    if (sh_->preparing) return true;
    std::lock_guard<std::mutex> lock(sh_->mu);
    return sh_->job && !sh_->job->finished();
}

predict_poll predict_session::poll() {
    predict_poll out;
    if (!sh_) return out;
    out.running = running();
    std::lock_guard<std::mutex> lock(sh_->mu);
    if (!sh_->job) return out;
    out.step = sh_->job->step();
    out.steps = sh_->job->steps();
    int step = -1;
    if (sh_->job->snapshot(step, sh_->scratch) && step != sh_->last_step) {
        sh_->last_step = step;
        out.live = results_from_snapshot(sh_->base, sh_->scratch, sh_->base.reps, sh_->base.frames);
        out.live_step = step;
    }
    return out;
}

void predict_session::cancel() {
    if (!sh_) return;
    sh_->cancel = true;
    std::lock_guard<std::mutex> lock(sh_->mu);
    if (sh_->job) sh_->job->cancel();
}

std::optional<predict_outcome> predict_session::finished() {
    if (!sh_ || running()) return std::nullopt;
    std::lock_guard<std::mutex> lock(sh_->mu);
    if (sh_->taken) return std::nullopt;
    sh_->taken = true;
    predict_outcome o = std::move(sh_->outcome);
    if (sh_->prep_failed) return o;
    if (!sh_->job) { // cancelled before it was submitted
        o.cancelled = true;
        return o;
    }
    try {
        o.results = sh_->job->wait(); // finished: does not block
    } catch (const sample_cancelled &) {
        o.cancelled = true;
    } catch (const std::exception & e) {
        o.error = one_line(e.what());
    }
    return o;
}

} // namespace mdmp::viewer
