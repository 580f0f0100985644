// One prediction end to end: observed motion (+ text) -> R sampled futures in features and positions,
// their uncertainty indices and, when the input continues past the prefix, MPJPE by horizon.
#pragma once
#include "engine/network/model.h"
#include "engine/prediction/prefix-join.h"
#include "engine/prediction/results.h"
#include "engine/diffusion/sampler.h"

#include <functional>
#include <string>
#include <vector>

namespace mdmp {

struct prediction_request {
    std::vector<float> motion;      // [G, F] observed motion in the model's features, not normalised
    int motion_frames = 0;          // G
    int prefix_frames = -1;         // -1: the model's
    std::string text;               // stored with the results
    std::vector<float> text_embed;  // [E] or empty (no text conditioning)
    int reps = 10;
    float guidance = -1.0f;         // < 0: the model's default
    uint64_t seed = 10;
    std::string noise_file;         // injected noise [T+1, R, N, F] instead of the seed
    bool keep_steps = false;        // x̂0 of every step as positions
    bool denoising_fluctuation = true;
    // Replace frames < P of every prediction by the observed input after sampling, so each future starts
    // from the observed pose and place. Off: the model's reconstruction of those frames, as upstream
    // (whose root drift over the prefix then moves the whole future). On by default, as in `mdmp predict`.
    bool observed_prefix = true;
    // With the observed prefix: the frames over which the future's pose is shifted to continue the last
    // observed frame (engine/prediction/prefix-join.h); 0 leaves the future exactly as sampled.
    int prefix_fade_frames = default_prefix_fade_frames;
    std::string input_name;         // stored with the results
    // The network's GEMM library and precision (`mdmp predict --gemm/--precision`); the engine's default
    // unless set. automatic: oneDNN where it has AVX-512 kernels, else OpenBLAS.
    gemm_options gemm = default_gemm_options();
};

// Progress as the sampler runs; x0_xyz is the current x̂0 of every repetition as positions [R, N, 22, 3]
// (computed only when want_x0 is set). Return false to cancel.
struct prediction_progress {
    int step = 0, steps = 0, reps = 0;
    const std::vector<float> * x0_xyz = nullptr;
};
struct prediction_callbacks {
    std::function<bool(const prediction_progress &)> on_step;
    bool want_x0 = false;
    forward_profile * profile = nullptr; // per-stage forward times are added here (benchmarks)
};

// Positions [clips, frames, 22, 3] from model features [clips, frames, F]; each clip is recovered on its
// own (hml_vec: recover_from_ric, every clip starting at the origin; xyz: the features themselves).
std::vector<float> features_to_xyz(const model_config & c, const float * features, int clips, int frames);

// Checks sizes, prefix length and values of a request; throws naming the input. run_prediction calls it too.
void check_prediction_request(const mdmp_model & model, const prediction_request & req);

prediction_results run_prediction(const mdmp_model & model, thread_pool & pool, const prediction_request & req, const prediction_callbacks & cb = {});

} // namespace mdmp
