// `mdmp predict` (futures with uncertainty -> results.npz) and `mdmp sample` (the raw sampler in
// feature space). Input preparation is engine/prediction/pipeline.h; this file parses and prints.
#include "app/commands.h"
#include "app/progress.h"
#include "engine/core/atomic-file.h"
#include "engine/core/thread-pool.h"
#include "engine/diffusion/noise.h"
#include "engine/diffusion/sampler.h"
#include "engine/evaluation/calibration.h"
#include "engine/formats/npy.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/pipeline.h"
#include "engine/prediction/prediction.h"
#include "engine/prediction/results.h"

#include <chrono>
#include <cmath>
#include <optional>
#include <cstdio>
#include <string>
#include <vector>

namespace mdmp {

namespace {

std::string steps_text(int step, int steps, int reps) { return format("step %d/%d, %d repetition%s", step, steps, reps, reps == 1 ? "" : "s"); }

double seconds_since(std::chrono::steady_clock::time_point t0) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }

// The calibrated zones of this prediction: radius = scale(horizon, joint group) · σ̄, mean over the
// default zone joints, at the calibration's horizons.
void print_calibrated_zones(const zone_calibration & c, const prediction_results & r) {
    if (!c.config_hash.empty() && c.config_hash != r.config_hash)
        std::fprintf(stderr, "note: the calibration was fitted for model %s (another config); its coverage need not hold here\n", c.model.c_str());
    const std::vector<float> radii = calibrated_radii(c, r.unc_md, r.frames, r.prefix_frames, r.fps);
    std::printf("\n%s: radius (mm, mean over head, wrists, feet, pelvis)\n  horizon", c.label().c_str());
    std::string mm = "\n  mm     ";
    for (float h : c.horizons_s) {
        const int f = r.prefix_frames + int(std::lround(double(h) * r.fps));
        if (f >= r.frames) break;
        double s = 0;
        for (int j : skeleton::default_zone_joints) s += radii[size_t(f) * skeleton::n_joints + size_t(j)];
        std::printf(" %6.1fs", double(h));
        mm += format(" %7.0f", 1000 * s / double(skeleton::default_zone_joints.size()));
    }
    std::printf("%s\n", mm.c_str());
}

} // namespace

option_spec prefix_fade_option(const char * help) {
    static const std::string default_text = std::to_string(default_prefix_fade_frames);
    return {.name = "prefix-fade", .type = option_type::integer, .default_text = default_text.c_str(), .min = 0, .max = 1000, .value_name = "F",
            .help = help};
}

int prefix_fade_value(const option_values & v) {
    if (v.given("prefix-fade") && v.flag("reconstructed-prefix"))
        fail_usage("--prefix-fade joins the observed prefix; --reconstructed-prefix keeps the model's own");
    return int(v.integer("prefix-fade"));
}

const option_table & predict_options() {
    using t = option_type;
    static const option_table tb{
        .command = "predict",
        .args = "INPUT.{bvh,npy}",
        .min_args = 0,
        .max_args = 1,
        .summary = "predicts futures of an observed motion with their uncertainty -> a results file (docs/results-format.md)",
        .options = {
            {.name = "input", .type = t::string, .value_name = "INPUT", .help = "the observed motion (instead of the argument)"},
            {.name = "model", .type = t::string, .value_name = "M.safetensors|builtin",
             .help = "model file", .default_help = "the built-in model, assets/models/mdmp-cmu22-small.md"},
            {.name = "out", .type = t::string, .default_text = "results.npz", .value_name = "FILE.npz", .help = "the results file"},
            {.name = "text", .type = t::string, .value_name = "T", .help = "text prompt, encoded with the model's text encoder (guidance when the model has one)"},
            {.name = "text-embed", .type = t::string, .value_name = "E.npy", .help = "a ready text embedding [E] for models whose encoder is not built in"},
            {.name = "reps", .type = t::integer, .default_text = "10", .min = 1, .max = max_reps, .value_name = "R",
             .help = "predicted futures (their spread is the mode-divergence uncertainty)"},
            {.name = "guidance", .type = t::number, .min = 0, .value_name = "G", .help = "classifier-free guidance scale", .default_help = "the model's"},
            {.name = "seed", .type = t::integer, .default_text = "10", .min = 0, .value_name = "S", .help = "noise seed"},
            {.name = "noise", .type = t::string, .value_name = "N.npy", .help = "injected noise instead of the seed (docs/sampling.md)"},
            {.name = "prefix", .type = t::integer, .min = 1, .value_name = "P", .help = "observed frames", .default_help = "the model's"},
            {.name = "keep-steps", .help = "also store x0 of every denoising step (steps_x0_xyz)"},
            {.name = "no-denoising", .help = "skip the denoising-fluctuation index"},
            {.name = "reconstructed-prefix", .help = "keep the model's own first P frames (upstream) instead of the observed ones"},
            prefix_fade_option("frames over which each future is shifted to continue the observed prefix (0: as sampled; docs/sampling.md)"),
            {.name = "threads", .type = t::integer, .default_text = "0", .min = 0, .value_name = "N", .help = "compute threads (0: all cores)"},
            {.name = "gemm", .type = t::choice, .default_text = "auto", .choices = "auto|onednn|openblas",
             .help = "GEMM library of the network; auto: oneDNN where it has AVX-512 kernels, else OpenBLAS"},
            {.name = "precision", .type = t::choice, .default_text = "fp32", .choices = "fp32|bf16",
             .help = "GEMM inputs in fp32, or rounded to bf16 (f32 accumulation; oneDNN only)"},
            {.name = "quiet", .help = "no progress bar"},
            {.name = "start", .type = t::number, .min = 0, .value_name = "S", .help = "BVH, positions: start at S seconds"},
            {.name = "duration", .type = t::number, .min = 0, .min_exclusive = true, .value_name = "S", .help = "BVH, positions: keep S seconds"},
            {.name = "map", .type = t::string, .value_name = "MAP.json", .help = "BVH: the joint map", .default_help = "the first built-in map that fits"},
            {.name = "fps", .type = t::number, .min = 0, .min_exclusive = true, .value_name = "F", .help = "positions .npy: their frame rate (BVH: resample to)",
             .default_help = "20"},
            {.name = "uniform-skeleton", .help = "BVH, positions: features with the CMU 22-joint offsets (one skeleton for every input)"},
            {.name = "calibration", .type = t::string, .value_name = "FILE.json", .help = "print the calibrated zones' radii (mdmp eval --calibrate, docs/evaluation.md)"},
        },
        .footer = "INPUT: HumanML3D features [T, 263] or 22-joint positions [T, 22, 3] (.npy, 20 fps), or a BVH file.\n"
                  "Options that do not apply to INPUT's kind (--start for a feature file, --map for an .npy) are refused.\n",
    };
    return tb;
}

int cmd_predict(int argc, char ** argv) {
    const option_values v = parse_options(predict_options(), argc, argv, 2);
    if (v.given("input") == !v.args.empty()) fail_usage("give the input once: INPUT or --input INPUT (see 'mdmp predict --help')");
    const std::string input = v.args.empty() ? v.text("input") : v.args[0];
    const std::string out_path = v.text("out");
    const mdmp_model m = load_model_or_builtin(v.text("model"));

    input_request in;
    in.motion_path = input;
    in.motion.start_s = v.given_number("start");
    in.motion.duration_s = v.given_number("duration");
    in.motion.map_path = v.text("map");
    in.motion.fps = v.given_number("fps");
    in.uniform_skeleton = v.flag("uniform-skeleton");
    in.text = v.text("text");
    in.text_embed_path = v.text("text-embed");
    prediction_request req;
    req.reps = int(v.integer("reps"));
    req.seed = uint64_t(v.integer("seed"));
    if (v.given("guidance")) req.guidance = float(v.number("guidance"));
    if (v.given("prefix")) req.prefix_frames = int(v.integer("prefix"));
    req.noise_file = v.text("noise");
    req.keep_steps = v.flag("keep-steps");
    req.denoising_fluctuation = !v.flag("no-denoising");
    req.observed_prefix = !v.flag("reconstructed-prefix");
    req.prefix_fade_frames = prefix_fade_value(v);
    req.gemm = parse_gemm_options(v.text("gemm"), v.text("precision"));
    const prepared_input p = prepare_input(m, in, req);
    std::optional<zone_calibration> cal;
    if (!v.text("calibration").empty()) cal = read_zone_calibration(v.text("calibration"));
    check_writable(out_path);
    for (const auto & n : p.notes) std::fprintf(stderr, "note: %s\n", n.c_str());

    thread_pool pool(int(v.integer("threads")));
    const progress_bar bar("sampling", v.flag("quiet"));
    prediction_callbacks cb;
    cb.on_step = [&](const prediction_progress & s) {
        bar.show(s.step + 1, s.steps, steps_text(s.step + 1, s.steps, s.reps));
        return true;
    };
    const auto t0 = std::chrono::steady_clock::now();
    const prediction_results r = run_prediction(m, pool, p.request, cb);
    const double secs = seconds_since(t0);
    write_results(out_path, r);

    std::printf("predicted %d repetition%s of %d frames (%.1f s, prediction from frame %d) in %.1f s -> %s\n", r.reps, r.reps == 1 ? "" : "s",
                r.frames, r.frames / double(r.fps), r.prefix_frames, secs, out_path.c_str());
    if (!r.mpjpe_mm.empty()) {
        std::printf("\nMPJPE against the input's continuation (mean over %d repetitions, %d joints)\n  horizon", r.reps, skeleton::n_joints);
        for (float h : r.mpjpe_horizons_s) std::printf(" %6.1fs", double(h));
        std::printf("\n  mm     ");
        for (float e : r.mpjpe_mm) std::printf(" %7.1f", double(e));
        std::printf("\n");
    } else if (r.gt_frames <= r.prefix_frames) {
        std::printf("no ground truth after the prefix: no MPJPE\n");
    }
    if (cal && !r.unc_md.empty()) print_calibrated_zones(*cal, r);
    return 0;
}

const option_table & sample_options() {
    using t = option_type;
    static const option_table tb{
        .command = "sample",
        .summary = "runs the raw diffusion sampler on a feature-vector motion; writes the de-normalised samples [R, N, F]",
        .options = {
            {.name = "motion", .type = t::string, .value_name = "FEATURES.npy", .help = "the observed motion [T, F] in the model's features (required)"},
            {.name = "out", .type = t::string, .value_name = "OUT.npy", .help = "the samples [R, N, F] (required)"},
            {.name = "model", .type = t::string, .value_name = "M.safetensors|builtin", .help = "model file", .default_help = "the built-in model"},
            {.name = "reps", .type = t::integer, .default_text = "1", .min = 1, .max = max_reps, .value_name = "R", .help = "samples"},
            {.name = "seed", .type = t::integer, .default_text = "10", .min = 0, .value_name = "S", .help = "noise seed"},
            {.name = "noise", .type = t::string, .value_name = "NOISE.npy", .help = "injected noise instead of the seed (docs/sampling.md)"},
            {.name = "guidance", .type = t::number, .min = 0, .value_name = "G", .help = "classifier-free guidance scale", .default_help = "the model's"},
            {.name = "prefix", .type = t::integer, .min = 1, .value_name = "P", .help = "observed frames", .default_help = "the model's"},
            {.name = "text-embed", .type = t::string, .value_name = "E.npy", .help = "text embedding [E]"},
            {.name = "threads", .type = t::integer, .default_text = "0", .min = 0, .value_name = "N", .help = "compute threads (0: all cores)"},
            {.name = "gemm", .type = t::choice, .default_text = "auto", .choices = "auto|onednn|openblas",
             .help = "GEMM library of the network; auto: oneDNN where it has AVX-512 kernels, else OpenBLAS"},
            {.name = "precision", .type = t::choice, .default_text = "fp32", .choices = "fp32|bf16",
             .help = "GEMM inputs in fp32, or rounded to bf16 (f32 accumulation; oneDNN only)"},
            {.name = "keep-steps", .type = t::string, .value_name = "STEPS.npy", .help = "x0 of every step [T, R, N, F]"},
            {.name = "quiet", .help = "no progress bar"},
        },
    };
    return tb;
}

int cmd_sample(int argc, char ** argv) {
    const option_values v = parse_options(sample_options(), argc, argv, 2);
    const std::string motion_path = v.text("motion"), out_path = v.text("out");
    if (motion_path.empty()) fail_usage("--motion FEATURES.npy is required (see 'mdmp sample --help')");
    if (out_path.empty()) fail_usage("--out OUT.npy is required (see 'mdmp sample --help')");
    const gemm_options gemm = parse_gemm_options(v.text("gemm"), v.text("precision"));
    const mdmp_model m = load_model_or_builtin(v.text("model"));
    const model_config & c = m.config;
    const int N = c.n_frames, F = c.n_feats;
    const int reps = int(v.integer("reps"));
    const int prefix = v.given("prefix") ? int(v.integer("prefix")) : c.prefix_frames;

    const std::vector<float> motion = load_normalised_features(m, motion_path, prefix);
    const std::vector<float> text = v.text("text-embed").empty() ? std::vector<float>{} : read_text_embedding(m, v.text("text-embed"));
    noise_source noise = !v.text("noise").empty() ? noise_source::from_npy(v.text("noise"), c.diffusion_steps, reps, N, F)
                                                  : noise_source::seeded_with(uint64_t(v.integer("seed")));
    const float guidance = v.given("guidance") ? float(v.number("guidance")) : c.guidance;
    check_writable(out_path);
    if (!v.text("keep-steps").empty()) check_writable(v.text("keep-steps"));

    thread_pool pool(int(v.integer("threads")));
    sampler smp(m, pool, reps, gemm);
    const std::string note = smp.guidance_note(guidance, !text.empty());
    if (!note.empty()) std::fprintf(stderr, "note: %s\n", note.c_str());
    sample_request req;
    req.reps = reps;
    req.motion = motion.data();
    req.prefix_frames = prefix;
    req.text_embed = text.empty() ? nullptr : text.data();
    req.guidance = guidance;
    req.noise = &noise;
    req.record_steps = !v.text("keep-steps").empty();
    const progress_bar bar("sampling", v.flag("quiet"));
    req.on_step = [&](const step_info & s) {
        bar.show(s.step + 1, s.steps, steps_text(s.step + 1, s.steps, s.reps));
        return true;
    };
    const auto t0 = std::chrono::steady_clock::now();
    sample_result r = smp.run(req);
    const double secs = seconds_since(t0);
    denormalise_features(m, r.sample);
    denormalise_features(m, r.rec_x0);
    write_file_atomically(out_path, encode_npy("<f4", {reps, N, F}, r.sample.data(), r.sample.size() * sizeof(float)));
    if (req.record_steps)
        write_file_atomically(v.text("keep-steps"), encode_npy("<f4", {c.diffusion_steps, reps, N, F}, r.rec_x0.data(), r.rec_x0.size() * sizeof(float)));
    std::fprintf(stderr, "sampled %d repetition%s x %d steps (%d forward%s per step) in %.2f s with %d threads (%s %s) -> %s\n", reps,
                 reps == 1 ? "" : "s", c.diffusion_steps, r.forwards_per_step, r.forwards_per_step == 1 ? "" : "s", secs, pool.size(),
                 gemm_backend_name(smp.gemm().backend), gemm_precision_name(smp.gemm().precision), out_path.c_str());
    return 0;
}

} // namespace mdmp
