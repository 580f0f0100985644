// `mdmp info FILE`: what a model (or the built-in one), a results file or a motion file holds.
#include "app/commands.h"
#include "engine/core/frame-rate.h"
#include "engine/formats/npy.h"
#include "engine/motion/bvh.h"
#include "engine/motion/humanml.h"
#include "engine/motion/skeleton.h"
#include "engine/network/forward.h"
#include "engine/network/model.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/pipeline.h"
#include "engine/prediction/results.h"

#include <cstdio>
#include <filesystem>
#include <string>

namespace mdmp {

namespace {

constexpr double bytes_per_param = 4, mega = 1e6, giga = 1e9;

int info_results(const std::string & path) {
    prediction_results r = read_results(path);
    std::printf("results      %s\n", path.c_str());
    std::printf("model        %s%s%s\n", r.model_name.empty() ? "?" : r.model_name.c_str(), r.model_file.empty() ? "" : "  ", r.model_file.c_str());
    std::printf("predictions  %d repetition%s x %d frames at %g fps (%.1f s), observed prefix %d frames\n", r.reps, r.reps == 1 ? "" : "s", r.frames,
                double(r.fps), r.frames / double(r.fps), r.prefix_frames);
    std::printf("text         \"%s\"; guidance %g; noise %s%s\n", r.text.c_str(), double(r.guidance), r.noise_kind.c_str(),
                r.seed >= 0 ? (" (seed " + std::to_string(r.seed) + ")").c_str() : "");
    std::printf("ground truth %s\n", r.gt_frames ? (std::to_string(r.gt_frames) + " frames").c_str() : "none");
    if (!r.prefix_source.empty())
        std::printf("prefix       frames 0..%d %s\n", r.prefix_frames - 1, r.prefix_source == "observed" ? "are the observed motion" : "are the model's reconstruction");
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

int info_bvh(const std::string & path) {
    bvh_motion m = read_bvh(path);
    int real = 0;
    for (const auto & j : m.joints) real += !j.end_site;
    std::printf("motion       %s: BVH, %d joints (+%d end sites), %d channels\n", path.c_str(), real, int(m.joints.size()) - real, m.channels);
    std::printf("frames       %d at %.4g fps (%.2f s)\n", m.frames, m.fps(), m.frames / m.fps());
    if (!m.warning.empty()) std::printf("note         %s\n", m.warning.c_str());
    if (const auto fit = fit_builtin_joint_map(m, path))
        std::printf("joint map    %s (x %.6g to metres); first frame %.2f m from feet to head joint\n", fit->map_name.c_str(), fit->scale_to_m, fit->first_frame_height_m);
    else
        std::printf("joint map    none built in fits (give --map to mdmp convert)\n");
    return 0;
}

int info_npy(const std::string & path) {
    npy_array n = read_npy(path);
    std::string kind = "array";
    if (n.shape.size() == 3 && n.shape[1] == skeleton::n_joints && n.shape[2] == 3) kind = "22-joint positions";
    else if (n.shape.size() == 2 && n.shape[1] == humanml::n_feats) kind = "HumanML3D features";
    std::printf("motion       %s: %s %s (%s), %.2f s at %g fps\n", path.c_str(), kind.c_str(), shape_str(n.shape).c_str(), n.descr.c_str(),
                n.shape.empty() ? 0.0 : n.shape[0] / default_fps, default_fps);
    return 0;
}

int info_model(const std::string & path) {
    mdmp_model m = load_model_or_builtin(path);
    const model_config & c = m.config;
    std::printf("model        %s%s%s\n", path.c_str(), c.name.empty() ? "" : "  ", c.name.c_str());
    std::printf("parameters   %zu (%.1f MB float32)\n", m.n_params, m.n_params * bytes_per_param / mega);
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
    std::printf("cost         %.2f GFLOP per sample per forward\n", forward_flops(c) / giga);
    return 0;
}

} // namespace

const option_table & info_options() {
    static const option_table t{.command = "info", .args = "MODEL.safetensors|builtin|RESULTS.npz|MOTION.{bvh,npy}", .min_args = 1, .max_args = 1,
                                .summary = "describes a model (or the built-in one), a results file or a motion file"};
    return t;
}

int cmd_info(int argc, char ** argv) {
    const option_values v = parse_options(info_options(), argc, argv, 2);
    const std::string & path = v.args[0];
    const std::string ext = std::filesystem::path(path).extension().string();
    if (ext == ".npz") return info_results(path);
    if (ext == ".bvh") return info_bvh(path);
    if (ext == ".npy") return info_npy(path);
    return info_model(path);
}

} // namespace mdmp
