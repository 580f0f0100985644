// MDMP forward pass: x_t (+ prefix, timestep, text) -> x̂0 (and variance channels), reference §1.
// The model is immutable; forward_state holds every buffer, sized once for a maximum batch.
#pragma once
#include "engine/network/gemm-backend.h"
#include "engine/network/model.h"
#include "engine/core/thread-pool.h"

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>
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
    // 0: x and motion hold B samples. D > 0 (D divides B): they hold D samples, and sample b uses sample
    // b mod D's (classifier-free guidance: both passes see the same motion), so the input process runs on D.
    int distinct = 0;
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

// The same storage, but resize() leaves new elements uninitialised: the forward's buffers are written
// before they are read, and the pages of those a forward never uses (f32 copies the bf16 path skips)
// are never faulted in. Zeroing 100 MB of new pages costs about 0.2 s on a 2-core VM.
template <typename T>
struct scratch64 : aligned64<T> {
    template <typename U> struct rebind { using other = scratch64<U>; };
    scratch64() = default;
    template <typename U> scratch64(const scratch64<U> &) {}
    template <typename U> void construct(U * p) noexcept { ::new (static_cast<void *>(p)) U; }
    template <typename U, typename... A> void construct(U * p, A &&... a) { ::new (static_cast<void *>(p)) U(std::forward<A>(a)...); }
};
template <typename T> using scratch_vec = std::vector<T, scratch64<T>>;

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

    scratch_vec<float> x_in;    // [B, N, F]
    scratch_vec<float> h;       // [B, S, D]
    scratch_vec<float> qkv;     // [B, S, 3D]
    scratch_vec<float> attn;    // [B, S, D]
    scratch_vec<float> tmp;     // [B, S, D]
    scratch_vec<float> ff;      // [B, S, ff]
    scratch_vec<float> scores;  // attention scratch per thread (attention.h), thread k's at k·scores_stride
    size_t scores_stride = 0;
    scratch_vec<float> support; // [B, S, max(D, Fo)]
    scratch_vec<float> tok;     // [B, D]
    scratch_vec<float> tok2;    // [B, D]
    // bf16 precision only: h, qkv, the attention output and ff rounded where they are made (the layer
    // norms, the epilogues of the qkv and ff1 products, attention's stores), so the products and attention
    // that read them convert nothing. false:
    // each product converts its own input (tests compare the two).
    bool round_where_made = true;
    scratch_vec<bf16_t> h16;   // [B, S, D]
    scratch_vec<bf16_t> qkv16; // [B, S, 3D], where attention has a kernel reading it
    scratch_vec<bf16_t> attn16; // [B, S, D], that kernel's output
    scratch_vec<bf16_t> ff16;  // [B, S, ff]
    // bf16 only: per thread, the f32 block of a product whose result is only wanted in bf16 (qkv, ff1).
    static constexpr size_t stage_bytes = 384 << 10;
    scratch_vec<float> stage;
    size_t stage_stride = 0;
};

// out: [B, N, Fo]. No allocation unless a trace is requested.
void forward(forward_state & st, const forward_inputs & in, float * out, forward_trace * trace = nullptr);

// FLOPs of one forward per sample (GEMMs only), for benchmarks.
double forward_flops(const model_config & c);

} // namespace mdmp
