// mdmp: command-line front end. Subcommands are plain functions in a table, as in ninja's tools.
#include "engine/prediction/builtin-assets.h"
#include "app/cli-option.h"
#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "engine/network/gemm.h"
#include "engine/motion/bvh-export.h"
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "engine/motion/retarget.h"
#include "engine/network/model.h"
#include "engine/formats/npy.h"
#include "engine/prediction/prediction.h"
#include "engine/prediction/results.h"
#include "engine/diffusion/sampler.h"
#include "engine/prediction/text-encoder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

using namespace mdmp;

#ifdef MDMP_HAVE_RENDER
int cmd_render(int argc, char ** argv); // app/render-command.cpp: `mdmp render`
#endif

namespace {

constexpr const char * version = "0.1.0";

constexpr const char * info_usage = "usage: mdmp info MODEL.safetensors | builtin | RESULTS.npz | MOTION.{bvh,npy}\n";
constexpr const char * predict_usage =
    "usage: mdmp predict INPUT.{bvh,npy} [--model M.safetensors|builtin] [--out results.npz] [--text T] [--text-embed E.npy]\n"
    "         [--reps 10] [--guidance G] [--seed 10] [--noise N.npy] [--prefix P] [--keep-steps] [--no-denoising] [--threads N] [--quiet]\n"
    "         [--reconstructed-prefix]\n"
    "         BVH/positions input: [--start S] [--duration S] [--map MAP.json] [--uniform-skeleton]\n"
    "  INPUT         HumanML3D features [T, 263] or 22-joint positions [T, 22, 3] (.npy, 20 fps), or a BVH file\n"
    "  --model       model file; without it the built-in model (assets/models/mdmp-cmu22-small.md)\n"
    "  --text        text prompt, encoded with the model's text encoder (guidance when the model has one)\n"
    "  --reps        number of predicted futures (their spread is the mode-divergence uncertainty)\n"
    "  --start/--duration  seconds of the input to use\n"
    "  --reconstructed-prefix  keep the model's own first P frames (upstream) instead of the observed ones\n";
constexpr const char * sample_usage =
    "usage: mdmp sample --motion FEATURES.npy --out OUT.npy [--model M.safetensors|builtin] [--reps R] [--seed S] [--noise NOISE.npy]\n"
    "         [--guidance G] [--prefix P] [--text-embed E.npy] [--threads N] [--keep-steps STEPS.npy] [--quiet]\n";
constexpr const char * convert_usage =
    "usage: mdmp convert IN.{bvh,npy,npz} OUT.{npy,bvh} [--to positions|features|bvh] [--fps 20] [--map MAP.json] [--start S] [--duration S]\n"
    "         [--rep R | --gt] [--uniform-skeleton]\n";

[[noreturn]] void fail_usage(const char * usage) {
    std::string u = usage;
    fail("%s", u.substr(0, u.find('\n')).c_str());
}

struct args {
    std::vector<std::string> pos;
    std::vector<std::pair<std::string, std::string>> opts; // --key value (value "" for flags)
    bool has(const std::string & k) const {
        for (auto & [a, b] : opts)
            if (a == k) return true;
        return false;
    }
    std::string get(const std::string & k, const std::string & def = "") const {
        for (auto & [a, b] : opts)
            if (a == k) return b;
        return def;
    }
};

// `flags` take no value, `valued` take one; anything else is refused, so a typo is never ignored.
args parse(int argc, char ** argv, int first, const std::vector<std::string> & flags, const std::vector<std::string> & valued) {
    args a;
    const char * cmd = argv[1];
    for (int i = first; i < argc; ++i) {
        std::string s = argv[i];
        if (s.rfind("--", 0) == 0) {
            std::string key, val;
            split_option(argc, argv, i, flags, key, val);
            const bool known = std::find(flags.begin(), flags.end(), key) != flags.end() || std::find(valued.begin(), valued.end(), key) != valued.end();
            if (!known) fail("unknown option --%s (see 'mdmp %s --help')", key.c_str(), cmd);
            a.opts.emplace_back(key, val);
        } else {
            a.pos.push_back(s);
        }
    }
    return a;
}

long parse_int(const args & a, const std::string & k, long def) {
    if (!a.has(k)) return def;
    const std::string v = a.get(k);
    char * end = nullptr;
    const long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end) fail("option --%s: '%s' is not an integer", k.c_str(), v.c_str());
    return x;
}

double parse_float(const args & a, const std::string & k, double def) {
    if (!a.has(k)) return def;
    const std::string v = a.get(k);
    char * end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end || !std::isfinite(x)) fail("option --%s: '%s' is not a finite number", k.c_str(), v.c_str());
    return x;
}

int info_results(const std::string & path) {
    prediction_results r = read_results(path);
    std::printf("results      %s\n", path.c_str());
    std::printf("model        %s%s%s\n", r.model_name.empty() ? "?" : r.model_name.c_str(), r.model_file.empty() ? "" : "  ", r.model_file.c_str());
    std::printf("predictions  %d repetition%s x %d frames at %g fps (%.1f s), observed prefix %d frames\n", r.reps, r.reps == 1 ? "" : "s", r.frames,
                double(r.fps), r.frames / double(r.fps), r.prefix_frames);
    std::printf("text         \"%s\"; guidance %g; noise %s%s\n", r.text.c_str(), double(r.guidance), r.noise_kind.c_str(),
                r.seed >= 0 ? (" (seed " + std::to_string(r.seed) + ")").c_str() : "");
    std::printf("ground truth %s\n", r.gt_frames ? (std::to_string(r.gt_frames) + " frames").c_str() : "none");
    if (!r.prefix_source.empty()) std::printf("prefix       frames 0..%d %s\n", r.prefix_frames - 1, r.prefix_source == "observed" ? "are the observed motion" : "are the model's reconstruction");
    std::string unc;
    if (!r.unc_md.empty()) unc += " mode_divergence";
    if (!r.unc_denoising.empty()) unc += " denoising";
    if (!r.unc_predicted_variance.empty()) unc += " predicted_variance";
    std::printf("uncertainty %s\n", unc.empty() ? " none" : unc.c_str());
    if (!r.mpjpe_mm.empty()) {
        std::printf("MPJPE (mm)  ");
        for (size_t i = 0; i < r.mpjpe_mm.size(); ++i) std::printf(" %.1fs: %.1f", double(r.mpjpe_horizons_s[i]), double(r.mpjpe_mm[i]));
        std::printf("\n");
    }
    if (r.steps) std::printf("steps        x0 of all %d denoising steps kept\n", r.steps);
    return 0;
}

int cmd_info(int argc, char ** argv) {
    args a = parse(argc, argv, 2, {}, {});
    if (a.pos.size() != 1) fail_usage(info_usage);
    const std::string ext = std::filesystem::path(a.pos[0]).extension().string();
    if (ext == ".npz") return info_results(a.pos[0]);
    if (ext == ".bvh") {
        bvh_motion m = read_bvh(a.pos[0]);
        int real = 0;
        for (const auto & j : m.joints) real += !j.end_site;
        std::printf("motion       %s: BVH, %d joints (+%d end sites), %d channels\n", a.pos[0].c_str(), real, int(m.joints.size()) - real, m.channels);
        std::printf("frames       %d at %.4g fps (%.2f s)\n", m.frames, m.fps(), m.frames / m.fps());
        if (!m.warning.empty()) std::printf("note         %s\n", m.warning.c_str());
        try {
            const joint_map map = pick_joint_map(m, a.pos[0]);
            retargeted r = retarget_bvh(m, map, 20.0, a.pos[0]);
            float lo = 1e9f, hi = -1e9f;
            for (int j = 0; j < 22; ++j) lo = std::min(lo, r.positions[size_t(j) * 3 + 1]), hi = std::max(hi, r.positions[size_t(j) * 3 + 1]);
            std::printf("joint map    %s (x %.6g to metres); first frame %.2f m from feet to head joint\n", map.name.c_str(), r.scale_to_m, double(hi - lo));
        } catch (const mdmp::error & e) {
            std::printf("joint map    none built in fits (give --map to mdmp convert)\n");
        }
        return 0;
    }
    if (ext == ".npy") {
        npy_array n = read_npy(a.pos[0]);
        std::string kind = "array";
        if (n.shape.size() == 3 && n.shape[1] == 22 && n.shape[2] == 3) kind = "22-joint positions";
        else if (n.shape.size() == 2 && n.shape[1] == 263) kind = "HumanML3D features";
        std::printf("motion       %s: %s %s (%s), %.2f s at 20 fps\n", a.pos[0].c_str(), kind.c_str(), shape_str(n.shape).c_str(), n.descr.c_str(),
                    n.shape.empty() ? 0.0 : n.shape[0] / 20.0);
        return 0;
    }
    mdmp_model m = load_model_or_builtin(a.pos[0]);
    const model_config & c = m.config;
    std::printf("model        %s%s%s\n", a.pos[0].c_str(), c.name.empty() ? "" : "  ", c.name.c_str());
    std::printf("parameters   %zu (%.1f MB float32)\n", m.n_params, m.n_params * 4.0 / 1e6);
    std::printf("motion       %s, %d features x %d frames at %g fps, prefix %d frames (%.2f s)\n", c.representation.c_str(), c.n_feats, c.n_frames,
                double(c.fps), c.prefix_frames, c.prefix_frames / double(c.fps));
    std::printf("network      %s GCN, latent %d, %d layers x %d heads, ff %d, %s\n", c.use_gcn ? "with" : "without", c.latent_dim, c.num_layers,
                c.num_heads, c.ff_size, c.activation == activation_kind::gelu ? "gelu" : "relu");
    std::printf("diffusion    %d steps, %s schedule, %s variance\n", c.diffusion_steps, c.noise_schedule == noise_schedule_kind::cosine ? "cosine" : "linear",
                c.learned_variance ? "learned (LEARNED_RANGE)" : "fixed (FIXED_LARGE)");
    if (c.text_cond)
        std::printf("text         %s, %d-d embedding%s; guidance %g\n", c.text_encoder.c_str(), c.text_embed_dim,
                    c.text_always_masked ? ", always masked (upstream behaviour: the text has no effect)" : "", double(c.guidance));
    else
        std::printf("text         none\n");
    if (!c.source.empty()) std::printf("source       %s\n", c.source.c_str());
    std::printf("cost         %.2f GFLOP per sample per forward\n", forward_flops(c) / 1e9);
    return 0;
}

int cmd_sample(int argc, char ** argv) {
    args a = parse(argc, argv, 2, {"quiet"}, {"model", "motion", "out", "reps", "seed", "noise", "guidance", "prefix", "text-embed", "threads", "keep-steps"});
    const std::string model_path = a.get("model"), motion_path = a.get("motion"), out_path = a.get("out");
    if (motion_path.empty() || out_path.empty()) fail_usage(sample_usage);
    mdmp_model m = load_model_or_builtin(model_path);
    const model_config & c = m.config;
    const int N = c.n_frames, F = c.n_feats;
    const int reps = int(parse_int(a, "reps", 1));
    if (reps < 1 || reps > 1000) fail("option --reps: %d outside [1, 1000]", reps);
    const int prefix = int(parse_int(a, "prefix", c.prefix_frames));
    const int threads = int(parse_int(a, "threads", 0));

    npy_array mo = read_npy(motion_path);
    if (mo.shape.size() != 2 || mo.shape[1] != F)
        fail("%s: motion has shape %s, expected [frames, %d] feature vectors", motion_path.c_str(), shape_str(mo.shape).c_str(), F);
    const int T_in = int(mo.shape[0]);
    if (T_in < prefix) fail("%s: %d frames is shorter than the %d-frame prefix", motion_path.c_str(), T_in, prefix);
    // Normalise; frames past the input stay zero in normalised space (upstream padding).
    std::vector<float> motion(size_t(N) * F, 0.0f);
    for (int f = 0; f < std::min(T_in, N); ++f)
        for (int j = 0; j < F; ++j) {
            const float v = mo.data[size_t(f) * F + j];
            if (!std::isfinite(v)) fail("%s: NaN or Inf at frame %d, feature %d", motion_path.c_str(), f, j);
            motion[size_t(f) * F + j] = (v - m.mean[size_t(j)]) / m.std[size_t(j)];
        }
    std::vector<float> text;
    if (a.has("text-embed")) {
        npy_array te = read_npy(a.get("text-embed"));
        if (te.numel() != c.text_embed_dim) fail("%s: text embedding has %lld values, the model takes %d", a.get("text-embed").c_str(), (long long) te.numel(), c.text_embed_dim);
        text = te.data;
    }
    noise_source noise = a.has("noise") ? noise_source::from_npy(a.get("noise"), c.diffusion_steps, reps, N, F)
                                        : noise_source::seeded_with(uint64_t(parse_int(a, "seed", 10)));
    const float guidance = float(parse_float(a, "guidance", c.guidance));

    thread_pool pool(threads);
    sampler smp(m, pool, reps);
    const std::string note = smp.guidance_note(guidance, !text.empty());
    const bool quiet = a.has("quiet") || !isatty(2);
    if (!note.empty()) std::fprintf(stderr, "note: %s\n", note.c_str());
    sample_request req;
    req.reps = reps;
    req.motion = motion.data();
    req.prefix_frames = prefix;
    req.text_embed = text.empty() ? nullptr : text.data();
    req.guidance = guidance;
    req.noise = &noise;
    req.record_steps = a.has("keep-steps");
    const auto t0 = std::chrono::steady_clock::now();
    req.on_step = [&](const step_info & s) {
        if (!quiet) {
            const int w = 30, done = (s.step + 1) * w / s.steps;
            std::fprintf(stderr, "\rsampling [%.*s%*s] step %d/%d, %d repetition%s", done, "##############################", w - done, "", s.step + 1,
                         s.steps, s.reps, s.reps == 1 ? "" : "s");
            if (s.step + 1 == s.steps) std::fputc('\n', stderr);
        }
        return true;
    };
    sample_result r = smp.run(req);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // De-normalise into feature space.
    for (size_t i = 0; i < r.sample.size(); ++i) r.sample[i] = r.sample[i] * m.std[i % F] + m.mean[i % F];
    for (size_t i = 0; i < r.rec_x0.size(); ++i) r.rec_x0[i] = r.rec_x0[i] * m.std[i % F] + m.mean[i % F];
    write_file_atomically(out_path, encode_npy("<f4", {reps, N, F}, r.sample.data(), r.sample.size() * sizeof(float)));
    if (req.record_steps)
        write_file_atomically(a.get("keep-steps"), encode_npy("<f4", {c.diffusion_steps, reps, N, F}, r.rec_x0.data(), r.rec_x0.size() * sizeof(float)));
    std::fprintf(stderr, "sampled %d repetition%s x %d steps (%d forward%s per step) in %.2f s with %d threads -> %s\n", reps, reps == 1 ? "" : "s",
                 c.diffusion_steps, r.forwards_per_step, r.forwards_per_step == 1 ? "" : "s", secs, pool.size(), out_path.c_str());
    return 0;
}

// Fails early (before minutes of sampling) when the output cannot be written.
void check_writable(const std::string & path) {
    const std::string probe = path + ".tmp-" + std::to_string(::getpid());
    FILE * f = std::fopen(probe.c_str(), "wb");
    if (!f) fail("%s: cannot write here: %s", path.c_str(), std::strerror(errno));
    std::fclose(f);
    std::remove(probe.c_str());
}

// A motion as 22-joint positions, whatever file it came from.
struct motion_positions {
    int frames = 0;
    double fps = 20;
    std::vector<float> xyz; // [frames, 22, 3]
    std::string note;
};
motion_positions load_positions(const std::string & path, const args & a);

struct progress_bar {
    bool enabled;
    void show(int done, int total, int reps) const {
        if (!enabled) return;
        const int w = 30, n = done * w / total;
        std::fprintf(stderr, "\rsampling [%.*s%*s] step %d/%d, %d repetition%s ", n, "##############################", w - n, "", done, total, reps,
                     reps == 1 ? "" : "s");
        if (done == total) std::fputc('\n', stderr);
    }
};

int cmd_predict(int argc, char ** argv) {
    args a = parse(argc, argv, 2, {"quiet", "keep-steps", "no-denoising", "uniform-skeleton", "reconstructed-prefix"},
                   {"model", "input", "out", "text", "text-embed", "reps", "guidance", "seed", "noise", "prefix", "threads", "start", "duration", "map", "fps"});
    std::string input = a.get("input");
    if (input.empty() && a.pos.size() == 1) input = a.pos[0];
    const std::string model_path = a.get("model"), out_path = a.get("out", "results.npz");
    if (input.empty() || a.pos.size() > 1) fail_usage(predict_usage);
    mdmp_model m = load_model_or_builtin(model_path);
    const model_config & c = m.config;
    const int F = c.n_feats;

    const std::string ext = std::filesystem::path(input).extension().string();
    prediction_request req;
    npy_array mo;
    if (ext == ".npy") mo = read_npy(input);
    else if (ext != ".bvh") fail("%s: unknown input type '%s' (.npy features [T, %d] or positions [T, 22, 3], or .bvh)", input.c_str(), ext.c_str(), F);
    if (ext == ".npy" && mo.shape.size() == 2 && mo.shape[1] == F) {
        req.motion = mo.data;
        req.motion_frames = int(mo.shape[0]);
    } else if (ext == ".bvh" || (mo.shape.size() == 3 && mo.shape[1] == 22 && mo.shape[2] == 3)) {
        motion_positions mp = load_positions(input, a);
        if (!mp.note.empty()) std::fprintf(stderr, "note: %s\n", mp.note.c_str());
        if (std::fabs(mp.fps - c.fps) > 1e-3) fail("%s: motion is at %g fps, the model expects %g", input.c_str(), mp.fps, double(c.fps));
        if (c.representation == "hml_vec") {
            // Positions -> HumanML3D features (floor, origin, facing +Z; one frame fewer).
            humanml::extraction_options xo;
            if (a.has("uniform-skeleton")) xo.uniform_offsets = humanml::cmu22_skeleton_offsets();
            humanml::extracted_features e = humanml::features_from_positions(mp.xyz, mp.frames, xo);
            req.motion = std::move(e.features);
            req.motion_frames = e.frames;
            std::fprintf(stderr, "note: %s: %d frames of joint positions -> %d frames of HumanML3D features\n", input.c_str(), mp.frames, e.frames);
        } else {
            req.motion = std::move(mp.xyz);
            req.motion_frames = mp.frames;
        }
    } else {
        fail("%s: motion has shape %s, expected [T, %d] features or [T, 22, 3] positions", input.c_str(), shape_str(mo.shape).c_str(), F);
    }
    req.input_name = input;
    req.prefix_frames = int(parse_int(a, "prefix", c.prefix_frames));
    req.reps = int(parse_int(a, "reps", 10));
    if (req.reps < 1 || req.reps > 1000) fail("option --reps: %d outside [1, 1000]", req.reps);
    req.guidance = float(parse_float(a, "guidance", c.guidance));
    req.seed = uint64_t(parse_int(a, "seed", 10));
    req.noise_file = a.get("noise");
    req.keep_steps = a.has("keep-steps");
    req.denoising_fluctuation = !a.has("no-denoising");
    req.observed_prefix = !a.has("reconstructed-prefix");
    req.text = a.get("text");
    if (a.has("text-embed")) {
        npy_array te = read_npy(a.get("text-embed"));
        if (te.numel() != c.text_embed_dim)
            fail("%s: text embedding has %lld values, the model takes %d", a.get("text-embed").c_str(), (long long) te.numel(), c.text_embed_dim);
        req.text_embed = te.data;
    }
    check_prediction_request(m, req);
    if (!req.text.empty() && req.text_embed.empty() && c.text_cond && !c.text_always_masked && c.text_encoder == glove_encoder_name) {
        const glove_encoder enc = load_text_encoder();
        if (enc.dim != c.text_embed_dim) fail("%s: the GloVe vocabulary has %d dimensions, the model takes %d", model_path.c_str(), enc.dim, c.text_embed_dim);
        std::vector<std::string> known;
        std::vector<float> e = enc.encode(req.text, &known);
        if (known.empty()) {
            std::fprintf(stderr, "note: no word of \"%s\" is in the vocabulary; predicting without text\n", req.text.c_str());
        } else {
            std::string w;
            for (const auto & k : known) w += (w.empty() ? "" : " ") + k;
            std::fprintf(stderr, "note: text encoded from: %s\n", w.c_str());
            req.text_embed = std::move(e);
        }
    } else if (!req.text.empty() && req.text_embed.empty()) {
        if (!c.text_cond) std::fprintf(stderr, "note: the model has no text conditioning; the text is only stored with the results\n");
        else if (c.text_always_masked) std::fprintf(stderr, "note: this model ignores text (upstream MDMP masks it at every step); the text is stored with the results\n");
        else std::fprintf(stderr, "note: no '%s' text encoder in this build; predicting without text (give --text-embed)\n", c.text_encoder.c_str());
    }
    check_writable(out_path);

    const std::string note = guidance_note(c, req.guidance, !req.text_embed.empty());
    if (!note.empty()) std::fprintf(stderr, "note: %s\n", note.c_str());

    thread_pool pool(int(parse_int(a, "threads", 0)));
    const progress_bar bar{!a.has("quiet") && isatty(2)};
    prediction_callbacks cb;
    cb.on_step = [&](const prediction_progress & p) {
        bar.show(p.step + 1, p.steps, p.reps);
        return true;
    };
    const auto t0 = std::chrono::steady_clock::now();
    prediction_results r = run_prediction(m, pool, req, cb);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_results(out_path, r);

    std::printf("predicted %d repetition%s of %d frames (%.1f s, prediction from frame %d) in %.1f s -> %s\n", r.reps, r.reps == 1 ? "" : "s",
                r.frames, r.frames / double(r.fps), r.prefix_frames, secs, out_path.c_str());
    if (!r.mpjpe_mm.empty()) {
        std::printf("\nMPJPE against the input's continuation (mean over %d repetitions, 22 joints)\n  horizon", r.reps);
        for (float h : r.mpjpe_horizons_s) std::printf(" %6.1fs", double(h));
        std::printf("\n  mm     ");
        for (float e : r.mpjpe_mm) std::printf(" %7.1f", double(e));
        std::printf("\n");
    } else if (r.gt_frames <= r.prefix_frames) {
        std::printf("no ground truth after the prefix: no MPJPE\n");
    }
    return 0;
}


motion_positions load_positions(const std::string & path, const args & a) {
    const std::string ext = std::filesystem::path(path).extension().string();
    motion_positions mp;
    if (ext == ".bvh") {
        bvh_motion m = read_bvh(path);
        if (!m.warning.empty()) std::fprintf(stderr, "note: %s\n", m.warning.c_str());
        const joint_map map = a.has("map") ? load_joint_map(a.get("map")) : pick_joint_map(m, path);
        retargeted r = retarget_bvh(m, map, parse_float(a, "fps", 20.0), path);
        mp.frames = r.frames;
        mp.fps = r.fps;
        mp.xyz = std::move(r.positions);
        mp.note = format("%s: %d joints at %.4g fps -> 22 joints at %g fps with map '%s' (x %.6g to metres)", path.c_str(), int(m.joints.size()), m.fps(), r.fps,
                         r.map_name.c_str(), r.scale_to_m);
    } else if (ext == ".npy") {
        npy_array n = read_npy(path);
        if (n.shape.size() == 3 && n.shape[1] == 22 && n.shape[2] == 3) {
            mp.frames = int(n.shape[0]);
            mp.xyz = std::move(n.data);
        } else if (n.shape.size() == 2 && n.shape[1] == humanml::n_feats) {
            mp.frames = int(n.shape[0]);
            mp.xyz = humanml::recover_from_ric(n.data, mp.frames);
        } else {
            fail("%s: shape %s is neither [T, 22, 3] positions nor [T, 263] features", path.c_str(), shape_str(n.shape).c_str());
        }
        mp.fps = parse_float(a, "fps", 20.0);
    } else if (ext == ".npz") {
        prediction_results r = read_results(path);
        mp.fps = r.fps;
        if (a.has("gt")) {
            if (!r.gt_frames) fail("%s: the results hold no ground truth", path.c_str());
            mp.frames = r.gt_frames;
            mp.xyz = r.gt_xyz;
        } else {
            const int rep = int(parse_int(a, "rep", 0));
            if (rep < 0 || rep >= r.reps) fail("option --rep: %d outside [0, %d)", rep, r.reps);
            mp.frames = r.pred_frames;
            mp.xyz.assign(r.pred_xyz.begin() + size_t(rep) * r.frames * 66, r.pred_xyz.begin() + (size_t(rep) * r.frames + r.pred_frames) * 66);
        }
    } else {
        fail("%s: unknown motion type '%s' (.bvh, .npy positions or features, .npz results)", path.c_str(), ext.c_str());
    }
    for (size_t i = 0; i < mp.xyz.size(); ++i)
        if (!std::isfinite(mp.xyz[i])) fail("%s: NaN or Inf at frame %zu, joint %zu", path.c_str(), i / 66, (i / 3) % 22);
    // Optional trimming, in seconds.
    const double start = parse_float(a, "start", 0.0), dur = parse_float(a, "duration", 0.0);
    if (start < 0 || dur < 0) fail("options --start and --duration must be >= 0");
    const int f0 = int(std::lround(start * mp.fps));
    if (f0 >= mp.frames) fail("%s: --start %g s is past the end (%.2f s)", path.c_str(), start, mp.frames / mp.fps);
    const int f1 = dur > 0 ? std::min(mp.frames, f0 + int(std::lround(dur * mp.fps))) : mp.frames;
    if (f0 > 0 || f1 < mp.frames) {
        mp.xyz = std::vector<float>(mp.xyz.begin() + size_t(f0) * 66, mp.xyz.begin() + size_t(f1) * 66);
        mp.frames = f1 - f0;
    }
    return mp;
}

int cmd_convert(int argc, char ** argv) {
    args a = parse(argc, argv, 2, {"gt", "uniform-skeleton"}, {"to", "fps", "map", "start", "duration", "rep"});
    if (a.pos.size() != 2) fail_usage(convert_usage);
    const std::string in = a.pos[0], out = a.pos[1];
    const std::string oext = std::filesystem::path(out).extension().string();
    const std::string to = a.get("to", oext == ".bvh" ? "bvh" : "positions");
    if (to != "positions" && to != "features" && to != "bvh") fail("option --to: '%s' is not positions, features or bvh", to.c_str());
    if ((to == "bvh") != (oext == ".bvh") || (to != "bvh" && oext != ".npy"))
        fail("%s: output type '%s' does not match --to %s (BVH goes to .bvh, positions and features to .npy)", out.c_str(), oext.c_str(), to.c_str());
    motion_positions mp = load_positions(in, a);
    if (!mp.note.empty()) std::fprintf(stderr, "%s\n", mp.note.c_str());
    check_writable(out);
    if (to == "positions") {
        write_npy(out, {mp.frames, 22, 3}, mp.xyz.data());
        std::printf("%s: %d frames of 22-joint positions at %g fps (metres, Y up)\n", out.c_str(), mp.frames, mp.fps);
    } else if (to == "features") {
        humanml::extraction_options xo;
        if (a.has("uniform-skeleton")) xo.uniform_offsets = humanml::cmu22_skeleton_offsets();
        humanml::extracted_features e = humanml::features_from_positions(mp.xyz, mp.frames, xo);
        write_npy(out, {e.frames, humanml::n_feats}, e.features.data());
        std::printf("%s: %d frames of HumanML3D features (263) at %g fps\n", out.c_str(), e.frames, mp.fps);
    } else {
        write_bvh(out, bvh_from_positions(mp.xyz, mp.frames, mp.fps));
        std::printf("%s: %d frames of the 22-joint SMPL skeleton at %g fps (metres, Y up)\n", out.c_str(), mp.frames, mp.fps);
    }
    return 0;
}

int cmd_help(int, char **);

struct command {
    const char * name;
    const char * help;
    int (*run)(int, char **);
    const char * usage; // printed by `mdmp NAME --help`; null when the command prints its own
};

const command commands[] = {
    {"info", "describe a model (or the built-in one), results or motion file", cmd_info, info_usage},
    {"convert", "convert motion between BVH, joint positions and HumanML3D features", cmd_convert, convert_usage},
#ifdef MDMP_HAVE_RENDER
    {"render", "render a results file to PNG frames, an MP4, a still or a strip (headless)", ::cmd_render, nullptr},
#endif
    {"predict", "predict futures with uncertainty from an observed motion -> results.npz", cmd_predict, predict_usage},
    {"sample", "run the raw diffusion sampler on a feature-vector motion (.npy)", cmd_sample, sample_usage},
    {"help", "list the commands", cmd_help, nullptr},
};

int cmd_help(int, char **) {
    std::printf("usage: mdmp COMMAND [options]\n\ncommands:\n");
    for (const auto & c : commands) std::printf("  %-8s %s\n", c.name, c.help);
    std::printf("\nmdmp %s, docs in docs/\n", version);
    return 0;
}

} // namespace

int main(int argc, char ** argv) {
    if (argc < 2) {
        cmd_help(argc, argv);
        return 2;
    }
    const std::string name = argv[1];
    if (name == "--version" || name == "version") {
        std::printf("mdmp %s (OpenBLAS core %s)\n", version, blas_core_name());
        return 0;
    }
    if (name == "--help" || name == "-h") return cmd_help(argc, argv);
    for (const auto & c : commands) {
        if (name != c.name) continue;
        for (int i = 2; c.usage && i < argc; ++i)
            if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
                std::printf("%s", c.usage);
                return 0;
            }
        try {
            return c.run(argc, argv);
        } catch (const std::exception & e) {
            std::fprintf(stderr, "mdmp %s: error: %s\n", c.name, e.what());
            return 1;
        }
    }
    std::fprintf(stderr, "mdmp: unknown command '%s' (try 'mdmp help')\n", name.c_str());
    return 2;
}
