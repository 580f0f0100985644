#include "script/script-inputs.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "engine/core/sha256.h"
#include "engine/core/thread-pool.h"
#include "engine/evaluation/calibration.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/pipeline.h"
#include "engine/prediction/prediction.h"
#include "script/json-reader.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

namespace mdmp::script {

namespace fs = std::filesystem;

namespace {

constexpr const char * cache_version = "mdmp-prediction-cache 1";

std::string input_pointer(const input_spec & in) { return "/inputs/" + pointer_token(in.name); }

std::string read_bytes(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// What the checks learn of an input: enough to check the panels and directives that use it.
struct input_facts {
    int reps = 0;
    bool motion = false;       // a motion file (no predictions, no uncertainty)
    bool steps = false;        // x̂0 per step available (or can be kept)
    bool md = false, denoising = false, variance = false;
};

std::string model_path(const script & s, const predict_spec & p) {
    return p.model.empty() || p.model == builtin_model_name ? std::string(builtin_model_name) : resolve_path(s, p.model);
}

input_request make_input_request(const script & s, const predict_spec & p) {
    input_request in;
    in.motion_path = resolve_path(s, p.input);
    in.motion.start_s = p.start_s;
    in.motion.duration_s = p.duration_s;
    in.motion.map_path = p.map.empty() ? "" : resolve_path(s, p.map);
    in.uniform_skeleton = p.uniform_skeleton;
    in.text = p.text;
    return in;
}

// How a motion input is read: its trim and joint map (resolved against the script's folder).
motion_load_options motion_options(const script & s, const input_spec & in) {
    motion_load_options o;
    o.start_s = in.start_s, o.duration_s = in.duration_s;
    o.map_path = in.map.empty() ? "" : resolve_path(s, in.map);
    return o;
}

prediction_request make_request(const predict_spec & p) {
    prediction_request r;
    r.reps = p.reps;
    r.seed = p.seed;
    r.guidance = p.guidance;
    r.keep_steps = p.keep_steps;
    return r;
}

} // namespace

std::string default_cache_dir() {
    if (const char * c = std::getenv("MDMP_CACHE"); c && *c) return c;
    if (const char * x = std::getenv("XDG_CACHE_HOME"); x && *x) return (fs::path(x) / "mdmp" / "predictions").string();
    if (const char * h = std::getenv("HOME"); h && *h) return (fs::path(h) / ".cache" / "mdmp" / "predictions").string();
    return "";
}

std::string resolve_path(const script & s, const std::string & path) {
    if (path.empty() || fs::path(path).is_absolute() || s.folder.empty()) return path;
    return (fs::path(s.folder) / path).string();
}

std::string prediction_key(const script & s, const predict_spec & p) {
    const std::string model = model_path(s, p);
    std::string model_hash;
    if (model == builtin_model_name) {
        const std::span<const uint8_t> b = builtin_model_bytes();
        model_hash = sha256_hex(std::string(reinterpret_cast<const char *>(b.data()), b.size()));
    } else {
        model_hash = sha256_hex(read_bytes(model));
    }
    std::string k = std::string(cache_version) + "\nmodel " + model_hash + "\ninput " + sha256_hex(read_bytes(resolve_path(s, p.input)));
    k += mdmp::format("\nstart %s\nduration %s\nmap %s\nuniform %d\ntext %s\nguidance %.9g\nreps %d\nseed %llu\nsteps %d",
                      p.start_s ? mdmp::format("%.9g", *p.start_s).c_str() : "-", p.duration_s ? mdmp::format("%.9g", *p.duration_s).c_str() : "-",
                      p.map.empty() ? "-" : sha256_hex(read_bytes(resolve_path(s, p.map))).c_str(), int(p.uniform_skeleton), p.text.c_str(),
                      double(p.guidance), p.reps, (unsigned long long)p.seed, int(p.keep_steps));
    return sha256_hex(k);
}

void check_inputs(script & s) {
    issues errs;
    std::vector<input_facts> facts(s.inputs.size());
    std::map<std::string, std::shared_ptr<mdmp_model>> models;
    for (size_t i = 0; i < s.inputs.size(); ++i) {
        const input_spec & in = s.inputs[i];
        const std::string p = input_pointer(in);
        input_facts & f = facts[i];
        try {
            switch (in.what) {
            case input_spec::kind::results: {
                const prediction_results r = read_results(resolve_path(s, in.path));
                f.reps = r.reps;
                f.steps = !r.steps_x0_xyz.empty();
                f.md = !r.unc_md.empty(), f.denoising = !r.unc_denoising.empty(), f.variance = !r.unc_predicted_variance.empty();
                break;
            }
            case input_spec::kind::motion: {
                load_motion(resolve_path(s, in.path), motion_options(s, in));
                f.reps = 1, f.motion = true;
                break;
            }
            case input_spec::kind::predict: {
                const std::string mp = model_path(s, in.predict);
                auto & m = models[mp];
                if (!m) m = std::make_shared<mdmp_model>(load_model_or_builtin(mp));
                prepare_input(*m, make_input_request(s, in.predict), make_request(in.predict));
                f.reps = in.predict.reps;
                f.steps = true;
                f.md = f.denoising = true;
                f.variance = m->config.learned_variance && m->config.representation == "hml_vec";
                break;
            }
            }
        } catch (const mdmp::error & e) {
            errs.add(p, e.what());
            f.reps = -1; // unknown: checks that need it are skipped
        }
    }
    auto facts_of = [&](const std::string & name) -> input_facts * {
        for (size_t i = 0; i < s.inputs.size(); ++i)
            if (s.inputs[i].name == name) return facts[i].reps < 0 ? nullptr : &facts[i];
        return nullptr;
    };
    for (size_t i = 0; i < s.panels.size(); ++i) {
        panel_spec & pn = s.panels[i];
        const std::string p = "/panels/" + std::to_string(i);
        if (!pn.calibration.empty()) {
            try {
                pn.calibration_label = read_zone_calibration(resolve_path(s, pn.calibration)).label();
            } catch (const mdmp::error & e) {
                errs.add(p + "/zones/calibration", e.what());
            }
        }
        const input_facts * f = facts_of(pn.input);
        if (!f) continue;
        if (pn.tracks.highlight >= f->reps)
            errs.add(p + "/tracks", mdmp::format("repetition %d, but input '%s' has %d (0..%d)", pn.tracks.highlight, pn.input.c_str(), f->reps, f->reps - 1));
        if (f->motion) {
            if (pn.zones_given && pn.zones != render::zone_stat::none) errs.add(p + "/zones", "input '" + pn.input + "' is a motion file: it has no uncertainty to draw");
            pn.zones = render::zone_stat::none;
            continue;
        }
        const bool have = pn.zones == render::zone_stat::none || (pn.zones == render::zone_stat::mode_divergence && f->md) ||
                          (pn.zones == render::zone_stat::denoising && f->denoising) || (pn.zones == render::zone_stat::predicted_variance && f->variance);
        if (!have) errs.add(p + "/zones/stat", mdmp::format("input '%s' has no %s uncertainty", pn.input.c_str(), render::name_of(pn.zones)));
    }
    for (const directive & d : s.timeline) {
        if (d.what != directive::kind::denoise || d.panel >= int(s.panels.size())) continue;
        const std::string & name = s.panels[size_t(d.panel)].input;
        const input_facts * f = facts_of(name);
        if (!f) continue;
        if (!f->steps) errs.add(d.pointer + "/panel", mdmp::format("panel %d's input '%s' has no denoising steps (a results file needs steps_x0_xyz: mdmp predict --keep-steps)", d.panel, name.c_str()));
        else if (d.rep >= f->reps) errs.add(d.pointer + "/rep", mdmp::format("repetition %d, but input '%s' has %d (0..%d)", d.rep, name.c_str(), f->reps, f->reps - 1));
        for (input_spec & in : s.inputs)
            if (in.name == name && in.what == input_spec::kind::predict) in.predict.keep_steps = true;
    }
    if (!errs.empty()) {
        std::string msg;
        for (size_t i = 0; i < errs.lines.size(); ++i) msg += (i ? "\n" : "") + s.file + ": " + errs.lines[i];
        throw mdmp::error(msg);
    }
}

std::vector<prediction_results> resolve_inputs(const script & s, const input_options & opt) {
    std::vector<prediction_results> out;
    std::map<std::string, std::shared_ptr<mdmp_model>> models;
    std::unique_ptr<thread_pool> pool;
    for (const input_spec & in : s.inputs) {
        const std::string p = input_pointer(in);
        try {
            if (in.what == input_spec::kind::results) {
                out.push_back(read_results(resolve_path(s, in.path)));
                continue;
            }
            if (in.what == input_spec::kind::motion) {
                const loaded_motion m = load_motion(resolve_path(s, in.path), motion_options(s, in));
                prediction_results r;
                r.reps = 1, r.frames = r.pred_frames = r.gt_frames = m.frames;
                r.prefix_frames = 0;
                r.fps = float(m.fps);
                r.input = m.path;
                r.pred_xyz = m.xyz;
                r.gt_xyz = m.xyz;
                out.push_back(std::move(r));
                continue;
            }
            const predict_spec & ps = in.predict;
            const std::string key = prediction_key(s, ps);
            const std::string cached = opt.cache_dir.empty() ? "" : (fs::path(opt.cache_dir) / (key + ".npz")).string();
            if (!cached.empty() && fs::exists(cached)) {
                try {
                    out.push_back(read_results(cached));
                    if (opt.on_progress) opt.on_progress(in.name, 1, 1, true);
                    continue;
                } catch (const mdmp::error & e) {
                    if (opt.on_note) opt.on_note(cached + ": unreadable cache entry, predicting again (" + e.what() + ")");
                }
            }
            const std::string mp = model_path(s, ps);
            auto & m = models[mp];
            if (!m) m = std::make_shared<mdmp_model>(load_model_or_builtin(mp));
            const prepared_input pi = prepare_input(*m, make_input_request(s, ps), make_request(ps));
            if (opt.on_note)
                for (const std::string & n : pi.notes) opt.on_note(in.name + ": " + n);
            if (!pool) pool = std::make_unique<thread_pool>(opt.threads);
            prediction_callbacks cb;
            cb.on_step = [&](const prediction_progress & st) {
                if (opt.on_progress) opt.on_progress(in.name, st.step + 1, st.steps, false);
                return true;
            };
            prediction_results r = run_prediction(*m, *pool, pi.request, cb);
            if (!cached.empty()) {
                std::error_code ec;
                fs::create_directories(opt.cache_dir, ec);
                try {
                    write_results(cached, r);
                } catch (const mdmp::error & e) {
                    if (opt.on_note) opt.on_note(std::string("the prediction cache is not written: ") + e.what());
                }
            }
            out.push_back(std::move(r));
        } catch (const mdmp::error & e) {
            throw mdmp::error(s.file + ": " + p + ": " + e.what());
        }
    }
    return out;
}

} // namespace mdmp::script
