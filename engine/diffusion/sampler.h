// Ancestral DDPM sampler of MDMP (reference §2.3–§2.7): x0-prediction, FIXED_LARGE or LEARNED_RANGE
// variance, the observed prefix injected into the model input at every step, classifier-free guidance,
// all repetitions (and both guidance passes) batched into one forward per step.
#pragma once
#include "engine/network/forward.h"
#include "engine/diffusion/noise.h"
#include "engine/diffusion/schedule.h"

#include <functional>
#include <string>
#include <vector>

namespace mdmp {

struct step_info {
    int step = 0;               // 0 .. T-1
    int steps = 0;              // T
    int t = 0;                  // diffusion timestep, T-1-step
    int reps = 0;
    const float * x_t = nullptr;    // [R, N, F] input of this step
    const float * x0 = nullptr;     // [R, N, F] (guided) x̂0
    const float * logvar = nullptr; // [R, N, F] log-variance used
    const float * sample = nullptr; // [R, N, F] x_{t-1}
};

struct sample_request {
    int reps = 1;
    const float * motion = nullptr; // observed motion, normalised: [N, F] shared, or [R, N, F] with motion_per_rep
    bool motion_per_rep = false;
    int prefix_frames = -1;         // -1: the model's
    const float * text_embed = nullptr; // [E]; nullptr: no text (masked)
    float guidance = -1.0f;         // < 0: the model's default
    const noise_source * noise = nullptr; // required
    bool record_steps = false;      // keep x_t, x̂0 and log-variance of every step in the result
    // Called after every step; return false to cancel (run() then throws sample_cancelled).
    std::function<bool(const step_info &)> on_step;
};

struct sample_result {
    int reps = 0, steps = 0;
    std::vector<float> sample;  // [R, N, F] final x̂ (normalised)
    std::vector<float> logvar;  // [R, N, F] log-variance of the last step (t = 0)
    std::vector<float> rec_xt, rec_x0, rec_logvar; // [T, R, N, F] when recorded
    int forwards_per_step = 1;  // 2 when guidance needs a conditional and an unconditional pass
    float guidance = 1.0f;
};

struct sample_cancelled : std::runtime_error {
    sample_cancelled() : std::runtime_error("sampling cancelled") {}
};

// A one-line note when guidance cannot change the result (upstream text masking, no text, no text conditioning).
std::string guidance_note(const model_config & c, float guidance, bool has_text);

class sampler {
public:
    // gemm: the network's GEMM backend and precision (automatic: resolved by gemm-backend.h's rule).
    sampler(const mdmp_model & model, thread_pool & pool, int max_reps, gemm_options gemm = default_gemm_options());

    const gemm_options & gemm() const { return fwd_.gemm; }
    // Per-stage forward times are added to p while it is set (benchmarks).
    void set_profile(forward_profile * p) { fwd_.profile = p; }

    const diffusion_schedule & schedule() const { return sched_; }
    // Forward passes per step for this guidance scale and whether a text is given.
    int passes(float guidance, bool has_text) const;
    std::string guidance_note(float guidance, bool has_text) const { return mdmp::guidance_note(model_.config, guidance, has_text); }

    sample_result run(const sample_request & req);

    // One denoising step, exposed for teacher-forced tests: x_t -> x0, logvar, x_{t-1} for all reps.
    void step(int t, int reps, const float * x_t, const float * motion, bool motion_per_rep, int prefix, const float * text_embed, float guidance,
              const float * noise, float * x0, float * logvar, float * next);

private:
    const mdmp_model & model_;
    thread_pool & pool_;
    int max_reps_;
    diffusion_schedule sched_;
    forward_state fwd_;
    scratch_vec<float> motion_b_, out_; // observed motion per repetition (only its prefix is written) and the batch output
    std::vector<float> text_b_, keep_b_;
    std::vector<int64_t> tb_;
    fvec sd_;                 // per thread: one row of standard deviations (64-byte aligned rows)
    size_t sd_stride_ = 0;
};

} // namespace mdmp
