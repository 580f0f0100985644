// MDMP forward pass: x_t (+ prefix, timestep, text) -> x̂0 (and variance channels), reference §1.
// The model is immutable; forward_state holds every buffer, sized once for a maximum batch.
#pragma once
#include "engine/network/gemm-backend.h"
#include "engine/network/model.h"
#include "engine/core/thread-pool.h"

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace mdmp {

struct forward_inputs {
    int batch = 1;
    const float * x = nullptr;          // [B, N, F] noisy motion x_t (normalised)
    const int64_t * t = nullptr;        // [B] timesteps, 0 .. T-1
    const float * motion = nullptr;     // [B, N, F] observed motion (normalised); frames < prefix replace x_t's (only they are read). nullptr: no prefix
    int prefix_frames = 0;
    const float * text_embed = nullptr; // [B, E]; nullptr = all masked. Ignored with text_always_masked
    const float * text_keep = nullptr;  // [B] 1 = use text, 0 = masked; nullptr = all used
};

// Optional copies of intermediate activations (tests and teaching; allocates).
struct forward_trace {
    std::vector<float> input;               // [B, N, D] input process output
    std::vector<std::vector<float>> layers; // per layer [B, N+1, D]
};

// 64-byte aligned storage: vectorised reductions peel by address, so fixed alignment keeps results
// independent of where the heap happened to put a buffer.
template <typename T>
struct aligned64 {
    using value_type = T;
    aligned64() = default;
    template <typename U> aligned64(const aligned64<U> &) {}
    T * allocate(size_t n) {
        void * p = ::operator new(n * sizeof(T), std::align_val_t(64));
        return static_cast<T *>(p);
    }
    void deallocate(T * p, size_t) { ::operator delete(p, std::align_val_t(64)); }
    bool operator==(const aligned64 &) const { return true; }
};
using fvec = std::vector<float, aligned64<float>>;

// Seconds per stage, summed over forwards (benchmarks; forward times stages only when given one).
struct forward_profile {
    enum stage { embed, input, qkv, attention, out_proj, norm, ff1, ff2, output, n_stages };
    double seconds[n_stages] = {};
    int forwards = 0;
    static const char * name(int s);
};

struct forward_state {
    // `gemm` automatic is resolved here (gemm-backend.h).
    forward_state(const mdmp_model & model, int max_batch, thread_pool & pool, gemm_options gemm = default_gemm_options());

    const mdmp_model & model;
    thread_pool & pool;
    int max_batch;
    gemm_options gemm;       // resolved: openblas or onednn, fp32 or bf16
    gemm_options gemm_fp32;  // the same library in fp32, for the small embedding products
    forward_profile * profile = nullptr;

    // bf16 weight matrices (model.bf16), set with bf16 precision only.
    struct layer_bf16 {
        const bf16_weight *qkv = nullptr, *out = nullptr, *ff1 = nullptr, *ff2 = nullptr;
    };
    std::vector<layer_bf16> w16;
    const bf16_weight * input_w16 = nullptr;
    const bf16_weight * output_w16 = nullptr;

    fvec x_in;    // [B, N, F]
    fvec h;       // [B, S, D]
    fvec qkv;     // [B, S, 3D]
    fvec attn;    // [B, S, D]
    fvec tmp;     // [B, S, D]
    fvec ff;      // [B, S, ff]
    fvec scores;  // attention scratch per thread (attention.h), thread k's at k·scores_stride
    size_t scores_stride = 0;
    fvec support; // [B, S, max(D, Fo)]
    fvec tok;     // [B, D]
    fvec tok2;    // [B, D]
    // bf16 precision only: h, qkv, the attention output and ff rounded where they are made (the layer
    // norms, the epilogues of the qkv and ff1 products, attention's stores), so the products and attention
    // that read them convert nothing. false:
    // each product converts its own input (tests compare the two).
    bool round_where_made = true;
    std::vector<bf16_t, aligned64<bf16_t>> h16;   // [B, S, D]
    std::vector<bf16_t, aligned64<bf16_t>> qkv16; // [B, S, 3D], where attention has a kernel reading it
    std::vector<bf16_t, aligned64<bf16_t>> attn16; // [B, S, D], that kernel's output
    std::vector<bf16_t, aligned64<bf16_t>> ff16;  // [B, S, ff]
};

// out: [B, N, Fo]. No allocation unless a trace is requested.
void forward(forward_state & st, const forward_inputs & in, float * out, forward_trace * trace = nullptr);

// FLOPs of one forward per sample (GEMMs only), for benchmarks.
double forward_flops(const model_config & c);

} // namespace mdmp
