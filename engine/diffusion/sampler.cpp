#include "engine/diffusion/sampler.h"

#include "engine/core/error.h"
#include "engine/network/kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace mdmp {

sampler::sampler(const mdmp_model & model, thread_pool & pool, int max_reps, gemm_options gemm)
    : model_(model), pool_(pool), max_reps_(max_reps), sched_(make_schedule(model.config.noise_schedule, model.config.diffusion_steps)),
      fwd_(model, (model.config.text_cond && !model.config.text_always_masked ? 2 : 1) * max_reps, pool, gemm) {
    const model_config & c = model.config;
    const size_t B = size_t(fwd_.max_batch), NF = size_t(c.n_frames) * c.n_feats;
    motion_b_.resize(size_t(max_reps) * NF);
    text_b_.resize(B * size_t(std::max(c.text_embed_dim, 1)));
    keep_b_.resize(B);
    out_.resize(B * size_t(c.n_frames) * c.out_feats());
    tb_.resize(B);
    sd_stride_ = (size_t(c.n_feats) + 15) / 16 * 16;
    sd_.resize(sd_stride_ * size_t(pool.size()));
}

int sampler::passes(float guidance, bool has_text) const { return model_.config.guidance_active(guidance) && has_text ? 2 : 1; }

std::string guidance_note(const model_config & c, float guidance, bool has_text) {
    if (guidance == 1.0f) return {};
    if (!c.text_cond) return "guidance has no effect: the model has no text conditioning; one forward per step";
    if (c.text_always_masked)
        return "guidance has no effect: this model masks the text at every step (upstream MDMP behaviour); one forward per step";
    if (!has_text) return "guidance has no effect without a text; one forward per step";
    return {};
}

void sampler::step(int t, int R, const float * x_t, const float * motion, bool motion_per_rep, int prefix, const float * text_embed, float guidance,
                   const float * noise, float * x0, float * logvar, float * next) {
    const model_config & c = model_.config;
    const int N = c.n_frames, F = c.n_feats, Fo = c.out_feats();
    const size_t NF = size_t(N) * F;
    const int P = passes(guidance, text_embed != nullptr);
    const int B = P * R;
    if (R < 1 || R > max_reps_) fail("sampler: %d repetitions outside [1, %d]", R, max_reps_);
    if (t < 0 || t >= sched_.steps) fail("sampler: timestep %d outside [0, %d)", t, sched_.steps);

    // Both passes see the same x_t and motion (forward_inputs::distinct): the network reads them once.
    for (int r = 0; r < R; ++r) // only the prefix frames of the observed motion reach the network (forward.h)
        if (motion)
            std::memcpy(motion_b_.data() + size_t(r) * NF, motion + (motion_per_rep ? size_t(r) * NF : 0), size_t(std::clamp(prefix, 0, N)) * F * sizeof(float));
    for (int p = 0; p < P; ++p) {
        for (int r = 0; r < R; ++r) {
            keep_b_[size_t(p * R + r)] = p == 0 && text_embed ? 1.0f : 0.0f;
            if (c.text_cond) {
                float * row = text_b_.data() + size_t(p * R + r) * c.text_embed_dim;
                if (text_embed) std::memcpy(row, text_embed, size_t(c.text_embed_dim) * sizeof(float));
                else std::fill(row, row + c.text_embed_dim, 0.0f);
            }
        }
    }
    std::fill(tb_.begin(), tb_.begin() + B, int64_t(t));
    forward_inputs in;
    in.batch = B;
    in.x = x_t;
    in.distinct = R;
    in.t = tb_.data();
    in.motion = motion ? motion_b_.data() : nullptr;
    in.prefix_frames = motion ? prefix : 0;
    in.text_embed = c.text_cond ? text_b_.data() : nullptr;
    in.text_keep = keep_b_.data();
    forward(fwd_, in, out_.data());

    // Guidance on all output channels, before the variance mapping (per row, in the loop below).
    const size_t RNFo = size_t(R) * N * Fo;
    const float s = guidance;

    const float c1 = sched_.coef1[size_t(t)], c2 = sched_.coef2[size_t(t)];
    const float min_log = sched_.min_log[size_t(t)], max_log = sched_.max_log[size_t(t)], fixed = sched_.fixed_large_log[size_t(t)];
    const float nonzero = t != 0 ? 1.0f : 0.0f;
    const bool lv = c.learned_variance;
    pool_.parallel_for(int64_t(R) * N, 64, [&](int64_t r0, int64_t r1, int thread) {
        float * sd = sd_.data() + size_t(thread) * sd_stride_;
        for (int64_t row = r0; row < r1; ++row) {
            float * o = out_.data() + row * Fo;
            if (P == 2) {
                const float * unc = o + RNFo;
                for (int j = 0; j < Fo; ++j) o[j] = unc[j] + s * (o[j] - unc[j]);
            }
            const size_t base = size_t(row) * F;
            for (int j = 0; j < F; ++j) {
                float lvar = fixed;
                if (lv) {
                    const float frac = std::clamp((o[F + j] + 1.0f) / 2.0f, 1e-5f, 1.0f);
                    lvar = frac * max_log + (1.0f - frac) * min_log;
                }
                x0[base + size_t(j)] = o[j];
                logvar[base + size_t(j)] = lvar;
                sd[j] = 0.5f * lvar;
            }
            exp_in_place(sd, size_t(F));
            for (int j = 0; j < F; ++j) {
                const size_t i = base + size_t(j);
                next[i] = c1 * o[j] + c2 * x_t[i] + nonzero * sd[j] * noise[i];
            }
        }
    });
}

sample_result sampler::run(const sample_request & req) {
    const model_config & c = model_.config;
    const int R = req.reps, T = sched_.steps, N = c.n_frames, F = c.n_feats;
    const size_t NF = size_t(N) * F, RNF = size_t(R) * NF;
    if (!req.noise) fail("sampler: no noise source");
    if (R < 1 || R > max_reps_) fail("sampler: %d repetitions outside [1, %d]", R, max_reps_);
    const int prefix = req.prefix_frames < 0 ? c.prefix_frames : req.prefix_frames;
    if (prefix > 0 && !req.motion) fail("sampler: %d prefix frames requested but no observed motion given", prefix);
    if (prefix >= N) fail("sampler: prefix of %d frames leaves nothing to predict in %d frames", prefix, N);
    const float guidance = req.guidance < 0 ? c.guidance : req.guidance;
    if (!std::isfinite(guidance)) fail("sampler: guidance scale is not finite");
    if (req.motion) {
        const size_t n = req.motion_per_rep ? RNF : NF;
        for (size_t i = 0; i < n; ++i)
            if (!std::isfinite(req.motion[i])) fail("sampler: observed motion contains NaN or Inf at frame %zu, feature %zu", (i % NF) / F, i % F);
    }
    if (req.text_embed)
        for (int i = 0; i < c.text_embed_dim; ++i)
            if (!std::isfinite(req.text_embed[i])) fail("sampler: text embedding contains NaN or Inf at element %d", i);

    sample_result res;
    res.reps = R;
    res.steps = T;
    res.guidance = guidance;
    res.forwards_per_step = passes(guidance, req.text_embed != nullptr);
    std::vector<float> x(RNF), next(RNF), x0(RNF), logvar(RNF), noise(RNF);
    req.noise->fill_reps(pool_, 0, R, x.data(), int64_t(NF));
    if (req.record_steps) {
        res.rec_xt.resize(size_t(T) * RNF);
        res.rec_x0.resize(size_t(T) * RNF);
        res.rec_logvar.resize(size_t(T) * RNF);
    }
    for (int k = 0; k < T; ++k) {
        const int t = T - 1 - k;
        req.noise->fill_reps(pool_, k + 1, R, noise.data(), int64_t(NF));
        step(t, R, x.data(), req.motion, req.motion_per_rep, prefix, req.text_embed, guidance, noise.data(), x0.data(), logvar.data(), next.data());
        if (req.record_steps) {
            std::memcpy(res.rec_xt.data() + size_t(k) * RNF, x.data(), RNF * sizeof(float));
            std::memcpy(res.rec_x0.data() + size_t(k) * RNF, x0.data(), RNF * sizeof(float));
            std::memcpy(res.rec_logvar.data() + size_t(k) * RNF, logvar.data(), RNF * sizeof(float));
        }
        if (req.on_step) {
            step_info info{k, T, t, R, x.data(), x0.data(), logvar.data(), next.data()};
            if (!req.on_step(info)) throw sample_cancelled();
        }
        x.swap(next);
    }
    res.sample = std::move(x);
    res.logvar = std::move(logvar);
    return res;
}

} // namespace mdmp
