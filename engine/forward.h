// MDMP forward pass: x_t (+ prefix, timestep, text) -> x̂0 (and variance channels), reference §1.
// The model is immutable; forward_state holds every buffer, sized once for a maximum batch.
#pragma once
#include "engine/model.h"
#include "engine/thread-pool.h"

#include <cstdint>
#include <vector>

namespace mdmp {

struct forward_inputs {
    int batch = 1;
    const float * x = nullptr;          // [B, N, F] noisy motion x_t (normalised)
    const int64_t * t = nullptr;        // [B] timesteps, 0 .. T-1
    const float * motion = nullptr;     // [B, N, F] observed motion (normalised); frames < prefix replace x_t's. nullptr: no prefix
    int prefix_frames = 0;
    const float * text_embed = nullptr; // [B, E]; nullptr = all masked. Ignored with text_always_masked
    const float * text_keep = nullptr;  // [B] 1 = use text, 0 = masked; nullptr = all used
};

// Optional copies of intermediate activations (tests and teaching; allocates).
struct forward_trace {
    std::vector<float> input;               // [B, N, D] input process output
    std::vector<std::vector<float>> layers; // per layer [B, N+1, D]
};

struct forward_state {
    forward_state(const mdmp_model & model, int max_batch, thread_pool & pool);

    const mdmp_model & model;
    thread_pool & pool;
    int max_batch;

    std::vector<float> x_in;    // [B, N, F]
    std::vector<float> h;       // [B, S, D]
    std::vector<float> qkv;     // [B, S, 3D]
    std::vector<float> attn;    // [B, S, D]
    std::vector<float> tmp;     // [B, S, D]
    std::vector<float> ff;      // [B, S, ff]
    std::vector<float> scores;  // [threads, S, S], rows of thread k at k·scores_stride
    size_t scores_stride = 0;
    std::vector<float> support; // [B, S, max(D, Fo)]
    std::vector<float> tok;     // [B, D]
    std::vector<float> tok2;    // [B, D]
};

// out: [B, N, Fo]. No allocation unless a trace is requested.
void forward(forward_state & st, const forward_inputs & in, float * out, forward_trace * trace = nullptr);

// FLOPs of one forward per sample (GEMMs only), for benchmarks.
double forward_flops(const model_config & c);

} // namespace mdmp
