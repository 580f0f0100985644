#include "engine/prediction/results.h"

#include "engine/core/error.h"
#include "engine/formats/npz.h"
#include "engine/formats/safetensors.h"
#include "engine/motion/skeleton.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace mdmp {

static constexpr const char * version_string = "mdmp 0.1.0";

std::string prediction_results::meta_json() const {
    nlohmann::json unc = nlohmann::json::array();
    if (!unc_md.empty()) unc.push_back("mode_divergence");
    if (!unc_denoising.empty()) unc.push_back("denoising");
    if (!unc_predicted_variance.empty()) unc.push_back("predicted_variance");
    nlohmann::json j = {
        {"format", "mdmp-results"}, {"format_version", results_format_version}, {"created_by", version_string},
        {"model", model_name}, {"model_file", model_file}, {"config_hash", config_hash}, {"representation", representation},
        {"reps", reps}, {"frames", frames}, {"prefix_frames", prefix_frames}, {"fps", fps}, {"text", text}, {"seed", seed},
        {"guidance", guidance}, {"noise", noise_kind}, {"input", input}, {"uncertainty", unc}, {"prefix", prefix_source},
    };
    if (prefix_source == "observed") j["prefix_fade_frames"] = prefix_fade_frames;
    return j.dump();
}

void write_results(const std::string & path, const prediction_results & r) {
    const int64_t R = r.reps, N = r.frames, J = skeleton::n_joints;
    npz_writer w;
    w.add_string("meta", r.meta_json());
    w.add_f32("pred_xyz", {R, N, J, 3}, r.pred_xyz);
    if (!r.pred_features.empty()) w.add_f32("pred_features", {R, N, r.feats}, r.pred_features);
    w.add_i64("pred_frames", r.pred_frames ? r.pred_frames : r.frames);
    if (r.gt_frames > 0) {
        w.add_f32("gt_xyz", {r.gt_frames, J, 3}, r.gt_xyz);
        if (!r.gt_features.empty()) w.add_f32("gt_features", {r.gt_frames, r.feats}, r.gt_features);
    }
    w.add_i64("prefix_frames", r.prefix_frames);
    w.add_f32_scalar("fps", r.fps);
    w.add_string("text", r.text);
    w.add_i64("seed", r.seed);
    w.add_f32_scalar("guidance", r.guidance);
    if (!r.unc_md.empty()) {
        w.add_f32("unc_mode_divergence_xyz", {N, J, 3}, r.unc_md_xyz);
        w.add_f32("unc_mode_divergence", {N, J}, r.unc_md);
    }
    if (!r.unc_denoising.empty()) w.add_f32("unc_denoising", {R, N, J}, r.unc_denoising);
    if (!r.unc_predicted_variance.empty()) w.add_f32("unc_predicted_variance", {R, N, J}, r.unc_predicted_variance);
    if (!r.mpjpe_mm.empty()) {
        w.add_f32("mpjpe_horizons_s", {int64_t(r.mpjpe_horizons_s.size())}, r.mpjpe_horizons_s);
        w.add_f32("mpjpe_mm", {int64_t(r.mpjpe_mm.size())}, r.mpjpe_mm);
    }
    if (!r.steps_x0_xyz.empty()) w.add_f32("steps_x0_xyz", {r.steps, R, N, J, 3}, r.steps_x0_xyz);
    w.write(path);
}

prediction_results read_results(const std::string & path) { return read_results(npz_file(path)); }

prediction_results read_results(const npz_file & z) {
    const std::string & path = z.path();
    prediction_results r;
    nlohmann::json meta;
    try {
        meta = nlohmann::json::parse(z.string("meta"));
    } catch (const nlohmann::json::exception & e) {
        fail("%s: array 'meta' is not valid JSON: %s", path.c_str(), e.what());
    }
    if (meta.value("format", "") != "mdmp-results") fail("%s: not an MDMP results file (meta.format is not 'mdmp-results')", path.c_str());
    if (meta.value("format_version", 0) > results_format_version)
        fail("%s: results format_version %d is newer than this build reads (%d)", path.c_str(), meta.value("format_version", 0), results_format_version);
    const npy_raw & p = z.raw("pred_xyz");
    if (p.shape.size() != 4 || p.shape[2] != skeleton::n_joints || p.shape[3] != 3)
        fail("%s: array 'pred_xyz' has shape %s, expected [R, N, 22, 3]", path.c_str(), shape_str(p.shape).c_str());
    r.reps = int(p.shape[0]);
    r.frames = int(p.shape[1]);
    const int64_t R = r.reps, N = r.frames, J = skeleton::n_joints;
    if (R < 1 || N < 1) fail("%s: array 'pred_xyz' is empty", path.c_str());
    r.pred_xyz = z.f32("pred_xyz");
    for (size_t i = 0; i < r.pred_xyz.size(); ++i)
        if (!std::isfinite(r.pred_xyz[i]))
            fail("%s: array 'pred_xyz' has NaN or Inf (repetition %zu, frame %zu, joint %zu)", path.c_str(), i / (N * J * 3), (i / (J * 3)) % N, (i / 3) % J);
    const int64_t pred_frames = z.i64("pred_frames"), prefix_frames = z.i64("prefix_frames");
    if (pred_frames < 1 || pred_frames > r.frames) fail("%s: pred_frames %lld outside [1, %d]", path.c_str(), (long long) pred_frames, r.frames);
    r.pred_frames = int(pred_frames);
    r.prefix_frames = int(std::clamp<int64_t>(prefix_frames, -1, r.frames + 1));
    if (r.prefix_frames < 0 || r.prefix_frames > r.frames) fail("%s: prefix_frames %d outside [0, %d]", path.c_str(), r.prefix_frames, r.frames);
    r.fps = z.scalar("fps");
    if (!(r.fps > 0) || !std::isfinite(r.fps)) fail("%s: fps must be a finite number > 0", path.c_str());
    r.text = z.string("text");
    r.seed = z.i64("seed");
    r.guidance = z.scalar("guidance");
    if (z.has("pred_features")) {
        const npy_raw & f = z.raw("pred_features");
        if (f.shape.size() != 3 || f.shape[0] != R || f.shape[1] != N) fail("%s: array 'pred_features' does not match pred_xyz", path.c_str());
        r.feats = int(f.shape[2]);
        r.pred_features = z.f32("pred_features");
    }
    if (z.has("gt_xyz")) {
        const npy_raw & g = z.raw("gt_xyz");
        if (g.shape.size() != 3 || g.shape[1] != J || g.shape[2] != 3) fail("%s: array 'gt_xyz' has shape %s, expected [G, 22, 3]", path.c_str(), shape_str(g.shape).c_str());
        r.gt_frames = int(g.shape[0]);
        r.gt_xyz = z.f32("gt_xyz");
        for (size_t i = 0; i < r.gt_xyz.size(); ++i)
            if (!std::isfinite(r.gt_xyz[i])) fail("%s: array 'gt_xyz' has NaN or Inf (frame %zu, joint %zu)", path.c_str(), i / (J * 3), (i / 3) % J);
        if (z.has("gt_features")) r.gt_features = z.f32("gt_features", {r.gt_frames, r.feats});
    }
    if (z.has("unc_mode_divergence")) {
        r.unc_md_xyz = z.f32("unc_mode_divergence_xyz", {N, J, 3});
        r.unc_md = z.f32("unc_mode_divergence", {N, J});
    }
    if (z.has("unc_denoising")) r.unc_denoising = z.f32("unc_denoising", {R, N, J});
    if (z.has("unc_predicted_variance")) r.unc_predicted_variance = z.f32("unc_predicted_variance", {R, N, J});
    if (z.has("mpjpe_mm")) {
        r.mpjpe_mm = z.f32("mpjpe_mm");
        r.mpjpe_horizons_s = z.f32("mpjpe_horizons_s", {int64_t(r.mpjpe_mm.size())});
    }
    if (z.has("steps_x0_xyz")) {
        const npy_raw & s = z.raw("steps_x0_xyz");
        if (s.shape.size() != 5) fail("%s: array 'steps_x0_xyz' should be [T, R, N, 22, 3]", path.c_str());
        r.steps = int(s.shape[0]);
        r.steps_x0_xyz = z.f32("steps_x0_xyz", {r.steps, R, N, J, 3});
    }
    r.model_name = meta.value("model", "");
    r.model_file = meta.value("model_file", "");
    r.config_hash = meta.value("config_hash", "");
    r.representation = meta.value("representation", "");
    r.noise_kind = meta.value("noise", "");
    r.input = meta.value("input", "");
    r.prefix_source = meta.value("prefix", "");
    r.prefix_fade_frames = meta.value("prefix_fade_frames", 0);
    return r;
}

} // namespace mdmp
