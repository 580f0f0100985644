#include "engine/evaluation/item-metrics.h"

#include "engine/core/error.h"
#include "engine/evaluation/coverage.h"
#include "engine/evaluation/horizon-metrics.h"
#include "engine/evaluation/npss.h"
#include "engine/evaluation/sparsification.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/prediction.h"

#include <cmath>
#include <limits>

namespace mdmp {

namespace {

constexpr int J = skeleton::n_joints;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

void add_horizons(item_record & rec, const std::string & name, const per_horizon & v) {
    for (int k = 0; k < n_horizons; ++k) rec.set(name + "." + horizon_name(k), v[size_t(k)]);
}

// NPSS of R predictions [R, N, 22, 3] over each range, summed over the repetitions (each one a sequence).
void add_npss(item_record & rec, const std::string & cond, std::span<const float> pred, int R, int N, std::span<const float> gt, int G, int P, float fps) {
    const int avail = std::min(G, N);
    for (size_t k = 0; k < std::size(npss_ranges); ++k) {
        const int a = P + int(std::lround(npss_range_s[k][0] * fps)), b = P + int(std::lround(npss_range_s[k][1] * fps));
        const std::string base = cond + ".npss." + npss_ranges[k];
        if (b > avail) {
            rec.set(base + ".wemd", nan);
            rec.set(base + ".power", nan);
            continue;
        }
        npss_sum s;
        const std::span<const float> g = gt.subspan(size_t(a) * J * 3, size_t(b - a) * J * 3);
        for (int r = 0; r < R; ++r) s.add(npss(g, pred.subspan((size_t(r) * N + size_t(a)) * J * 3, size_t(b - a) * J * 3), b - a, J * 3));
        rec.set(base + ".wemd", s.weighted_emd);
        rec.set(base + ".power", s.power);
    }
}

void add_curve(item_record & rec, const std::string & index, const sparsification_curve * c) {
    for (int i = 0; i < 10; ++i) {
        const bool has = c && size_t(i) < c->removed.size();
        rec.set("sparsification." + index + ".sum." + std::to_string(i), has ? c->sum_share[size_t(i)] : nan);
        rec.set("sparsification." + index + ".mean." + std::to_string(i), has ? c->mean_error[size_t(i)] : nan);
    }
}

void add_sparsification(item_record & rec, const prediction_results & r) {
    const int R = r.reps, N = r.frames, P = r.prefix_frames, end = std::min(r.gt_frames, N);
    std::vector<float> err, md, dn, pv;
    for (int rep = 0; rep < R; ++rep)
        for (int f = P; f < end; ++f)
            for (int j = 0; j < J; ++j) {
                const float * p = r.pred_xyz.data() + ((size_t(rep) * N + size_t(f)) * J + size_t(j)) * 3;
                const float * g = r.gt_xyz.data() + (size_t(f) * J + size_t(j)) * 3;
                const double x = double(p[0]) - g[0], y = double(p[1]) - g[1], z = double(p[2]) - g[2];
                err.push_back(float(1000.0 * std::sqrt(x * x + y * y + z * z)));
                const size_t fj = size_t(f) * J + size_t(j), rfj = size_t(rep) * N * J + fj;
                if (!r.unc_md.empty()) md.push_back(r.unc_md[fj]);
                if (!r.unc_denoising.empty()) dn.push_back(r.unc_denoising[rfj]);
                if (!r.unc_predicted_variance.empty()) pv.push_back(r.unc_predicted_variance[rfj]);
            }
    if (err.empty()) {
        for (const char * idx : uncertainty_indices) add_curve(rec, idx, nullptr);
        return;
    }
    const std::vector<float> * u[] = {&md, &dn, &pv};
    for (int i = 0; i < 3; ++i) {
        if (u[i]->size() != err.size()) {
            add_curve(rec, uncertainty_indices[i], nullptr);
            continue;
        }
        const sparsification_curve c = sparsify(err, *u[i]);
        add_curve(rec, uncertainty_indices[i], &c);
    }
    const sparsification_curve o = sparsify_oracle(err);
    add_curve(rec, "oracle", &o);
}

void add_zone_scores(item_record & rec, const prediction_results & r) {
    const int R = r.reps, N = r.frames, end = std::min(r.gt_frames, N);
    std::vector<float> center(size_t(N) * J * 3, 0.0f);
    for (int rep = 0; rep < R; ++rep)
        for (size_t i = 0; i < center.size(); ++i) center[i] += r.pred_xyz[size_t(rep) * center.size() + i] / float(R);
    for (int k = 0; k < n_horizons; ++k) {
        const int f = horizon_frame(k, r.prefix_frames, r.fps);
        const bool has = f < end && !r.unc_md.empty();
        const std::vector<float> s = has ? zone_scores_at(center, r.unc_md, r.gt_xyz, f) : std::vector<float>{};
        for (int j = 0; j < J; ++j) rec.set("zone_score." + horizon_name(k) + "." + std::to_string(j), has ? double(s[size_t(j)]) : nan);
    }
}

} // namespace

std::string horizon_name(int k) { return format("%.1fs", double(horizon_s(k))); }

void add_prediction_metrics(item_record & rec, const std::string & cond, const prediction_results & r, bool full) {
    const item_horizon_errors e = horizon_errors(r.pred_xyz, r.reps, r.frames, r.gt_xyz, r.gt_frames, r.prefix_frames, r.fps);
    add_horizons(rec, cond + ".mpjpe", e.mean);
    add_horizons(rec, cond + ".best", e.best);
    add_horizons(rec, cond + ".mean_pose", e.mean_pose);
    add_horizons(rec, cond + ".root_relative", e.root_relative);
    add_npss(rec, cond, r.pred_xyz, r.reps, r.frames, r.gt_xyz, r.gt_frames, r.prefix_frames, r.fps);
    if (!full) return;
    add_sparsification(rec, r);
    add_zone_scores(rec, r);
}

void add_baseline_metrics(item_record & rec, std::span<const float> gt, int G, int P, int N, float fps) {
    for (int v = 0; v < 2; ++v) {
        const std::string cond = v == 0 ? "zero_velocity" : "constant_velocity";
        const std::vector<float> b = v == 0 ? zero_velocity_baseline(gt, G, P, N) : constant_velocity_baseline(gt, G, P, N);
        const item_horizon_errors e = horizon_errors(b, 1, N, gt, G, P, fps);
        add_horizons(rec, cond + ".mpjpe", e.mean);
        add_horizons(rec, cond + ".root_relative", e.root_relative);
        add_npss(rec, cond, b, 1, N, gt, G, P, fps);
    }
}

std::vector<std::string> eval_conditions(const mdmp_model & m, const eval_options & o) {
    std::vector<std::string> c{"text"};
    if (o.ablation && m.config.text_cond && !m.config.text_always_masked) c.push_back("motion");
    return c;
}

item_record evaluate_item(const mdmp_model & m, thread_pool & pool, const glove_encoder * enc, const eval_item & it, size_t index, const eval_options & o,
                          const std::function<void(int, int)> & on_step) {
    const model_config & c = m.config;
    const int P = c.prefix_frames, N = c.n_frames;
    if (it.frames < P + 1) fail("%s: %d frames, fewer than the %d-frame prefix + 1", it.id.c_str(), it.frames, P);
    item_record rec;
    rec.index = index;
    rec.id = it.id;
    rec.text = it.text;
    rec.set("frames", it.frames);
    const std::vector<std::string> conds = eval_conditions(m, o);
    const int total = int(conds.size()) * c.diffusion_steps;
    int done = 0;
    std::vector<float> gt;
    for (const std::string & cond : conds) {
        prediction_request req;
        req.motion = it.features;
        req.motion_frames = it.frames;
        req.text = it.text;
        req.reps = o.reps;
        req.seed = o.seed + index;
        req.observed_prefix = o.observed_prefix;
        req.prefix_fade_frames = o.prefix_fade_frames;
        req.input_name = it.id;
        req.guidance = o.guidance;
        if (cond == "text") {
            if (enc && c.text_cond && !c.text_always_masked && !it.text.empty()) {
                std::vector<std::string> known;
                std::vector<float> e = enc->encode(it.text, &known);
                if (!known.empty() && int(e.size()) == c.text_embed_dim) req.text_embed = std::move(e);
            }
        } else {
            req.guidance = 1.0f;
        }
        prediction_callbacks cb;
        cb.on_step = [&](const prediction_progress &) {
            if (on_step) on_step(++done, total);
            return true;
        };
        const prediction_results r = run_prediction(m, pool, req, cb);
        if (cond == conds.front()) {
            gt = r.gt_xyz;
            add_baseline_metrics(rec, gt, r.gt_frames, P, N, r.fps);
        }
        add_prediction_metrics(rec, cond, r, cond == conds.front());
    }
    return rec;
}

} // namespace mdmp
