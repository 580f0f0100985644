#include "engine/prediction/prediction.h"

#include "engine/core/error.h"
#include "engine/motion/humanml.h"
#include "engine/prediction/metrics.h"
#include "engine/prediction/prefix-join.h"
#include "engine/core/sha256.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/uncertainty.h"

#include <cmath>
#include <cstring>

namespace mdmp {

static_assert(hml_vec_feats == humanml::n_feats, "the model config and the feature transforms agree on HumanML3D");

std::vector<float> features_to_xyz(const model_config & c, const float * f, int clips, int frames) {
    const int J = skeleton::n_joints;
    if (c.representation == "hml_vec") {
        if (c.n_feats != humanml::n_feats) fail("positions from features: only 22-joint HumanML3D (263 features) is supported, the model has %d", c.n_feats);
        std::vector<float> out;
        out.reserve(size_t(clips) * frames * J * 3);
        for (int k = 0; k < clips; ++k) {
            const auto xyz = humanml::recover_from_ric({f + size_t(k) * frames * c.n_feats, size_t(frames) * c.n_feats}, frames);
            out.insert(out.end(), xyz.begin(), xyz.end());
        }
        return out;
    }
    if (c.n_feats != J * 3) fail("positions from features: representation xyz needs %d features (22 joints x 3), the model has %d", J * 3, c.n_feats);
    return std::vector<float>(f, f + size_t(clips) * frames * c.n_feats);
}

void check_prediction_request(const mdmp_model & model, const prediction_request & req) {
    const model_config & c = model.config;
    const int N = c.n_frames, F = c.n_feats, R = req.reps, G = req.motion_frames;
    const int P = req.prefix_frames < 0 ? c.prefix_frames : req.prefix_frames;
    const std::string & where = req.input_name.empty() ? std::string("input motion") : req.input_name;
    if (R < 1) fail("reps must be at least 1, got %d", R);
    if (P < 1 || P >= N) fail("prefix of %d frames outside [1, %d) for this model", P, N);
    if (req.prefix_fade_frames < 0) fail("prefix fade of %d frames is negative", req.prefix_fade_frames);
    if (G < 1 || req.motion.size() != size_t(G) * F) fail("%s: expected [frames, %d] features, got %zu values", where.c_str(), F, req.motion.size());
    if (G < P) fail("%s: %d frames is shorter than the %d-frame prefix (%.2f s at %g fps)", where.c_str(), G, P, P / double(c.fps), double(c.fps));
    for (size_t i = 0; i < req.motion.size(); ++i)
        if (!std::isfinite(req.motion[i])) fail("%s: NaN or Inf at frame %zu, feature %zu", where.c_str(), i / size_t(F), i % size_t(F));
    if (!req.text_embed.empty() && int(req.text_embed.size()) != c.text_embed_dim)
        fail("text embedding has %zu values, the model takes %d", req.text_embed.size(), c.text_embed_dim);

}

prediction_results run_prediction(const mdmp_model & model, thread_pool & pool, const prediction_request & req, const prediction_callbacks & cb) {
    const model_config & c = model.config;
    const int N = c.n_frames, F = c.n_feats, R = req.reps, G = req.motion_frames, J = skeleton::n_joints;
    const int P = req.prefix_frames < 0 ? c.prefix_frames : req.prefix_frames;
    check_prediction_request(model, req);

    // Normalise; frames past the input stay zero in normalised space (upstream padding).
    const int G_used = std::min(G, N);
    std::vector<float> motion(size_t(N) * F, 0.0f);
    std::memcpy(motion.data(), req.motion.data(), size_t(G_used) * F * sizeof(float));
    humanml::normalize({motion.data(), size_t(G_used) * F}, model.mean, model.std);

    noise_source noise = req.noise_file.empty() ? noise_source::seeded_with(req.seed) : noise_source::from_npy(req.noise_file, c.diffusion_steps, R, N, F);
    sampler smp(model, pool, R, req.gemm);
    smp.set_profile(cb.profile);
    denoising_fluctuation fluct(R, N, F);
    const bool want_fluct = req.denoising_fluctuation && c.representation == "hml_vec";
    std::vector<float> x0_feat, x0_xyz;
    sample_request sr;
    sr.reps = R;
    sr.motion = motion.data();
    sr.prefix_frames = P;
    sr.text_embed = req.text_embed.empty() ? nullptr : req.text_embed.data();
    sr.guidance = req.guidance;
    sr.noise = &noise;
    sr.record_steps = req.keep_steps;
    sr.on_step = [&](const step_info & s) {
        if (want_fluct && denoising_fluctuation::is_snapshot(s.t)) fluct.add({s.sample, size_t(R) * N * F});
        if (!cb.on_step) return true;
        prediction_progress p{s.step, s.steps, R, nullptr};
        if (cb.want_x0) {
            x0_feat.assign(s.x0, s.x0 + size_t(R) * N * F);
            humanml::denormalize(x0_feat, model.mean, model.std);
            x0_xyz = features_to_xyz(c, x0_feat.data(), R, N);
            p.x0_xyz = &x0_xyz;
        }
        return cb.on_step(p);
    };
    sample_result s = smp.run(sr);

    prediction_results r;
    r.reps = R;
    r.frames = N;
    r.feats = F;
    r.pred_frames = N;
    r.prefix_frames = P;
    r.fps = c.fps;
    r.text = req.text;
    r.seed = req.noise_file.empty() ? int64_t(req.seed) : -1;
    r.guidance = s.guidance;
    r.model_name = c.name;
    r.model_file = model.path;
    r.config_hash = sha256_hex(model.config_text);
    r.representation = c.representation;
    r.noise_kind = req.noise_file.empty() ? "seeded" : "file";
    r.input = req.input_name;

    r.pred_features = std::move(s.sample);
    humanml::denormalize(r.pred_features, model.mean, model.std);
    r.prefix_source = req.observed_prefix ? "observed" : "reconstructed";
    if (req.observed_prefix) {
        join_observed_prefix(r.pred_features, R, N, F, req.motion, pose_channels_join(c.representation.c_str(), F, P, req.prefix_fade_frames));
        r.prefix_fade_frames = req.prefix_fade_frames;
    }
    r.pred_xyz = features_to_xyz(c, r.pred_features.data(), R, N);
    r.gt_frames = G_used;
    r.gt_features.assign(req.motion.begin(), req.motion.begin() + size_t(G_used) * F);
    r.gt_xyz = features_to_xyz(c, r.gt_features.data(), 1, G_used);

    if (R >= 2) {
        mode_divergence md = compute_mode_divergence(r.pred_xyz, R, N);
        r.unc_md_xyz = std::move(md.xyz);
        r.unc_md = std::move(md.mean);
    }
    if (want_fluct && fluct.count() >= 2) r.unc_denoising = fluct.per_joint();
    if (c.learned_variance && c.representation == "hml_vec") r.unc_predicted_variance = predicted_variance_per_joint(s.logvar, R, N, model.std);
    if (G_used > P) {
        horizon_errors he = mpjpe_by_horizon(r.pred_xyz, R, N, r.gt_xyz, G_used, P, c.fps);
        r.mpjpe_horizons_s = std::move(he.horizons_s);
        r.mpjpe_mm = std::move(he.mpjpe_mm);
    }
    if (req.keep_steps) {
        const int T = s.steps;
        r.steps = T;
        r.steps_x0_xyz.reserve(size_t(T) * R * N * J * 3);
        std::vector<float> f(size_t(R) * N * F);
        for (int k = 0; k < T; ++k) {
            std::memcpy(f.data(), s.rec_x0.data() + size_t(k) * f.size(), f.size() * sizeof(float));
            humanml::denormalize(f, model.mean, model.std);
            std::vector<float> xyz = features_to_xyz(c, f.data(), R, N);
            r.steps_x0_xyz.insert(r.steps_x0_xyz.end(), xyz.begin(), xyz.end());
        }
    }
    return r;
}

} // namespace mdmp
