#include "engine/network/forward.h"

#include "engine/core/error.h"
#include "engine/network/attention.h"
#include "engine/network/gemm.h"
#include "engine/network/kernels.h"
#include "engine/network/tensor-names.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

namespace mdmp {

const char * forward_profile::name(int s) {
    static const char * names[n_stages] = {"embed (time, text)", "input process", "qkv projection", "attention", "out projection", "residual + layernorm",
                                           "feed-forward 1 + act", "feed-forward 2", "output process"};
    return s >= 0 && s < n_stages ? names[s] : "?";
}

forward_state::forward_state(const mdmp_model & m, int max_b, thread_pool & p, gemm_options g) : model(m), pool(p), max_batch(max_b) {
    blas_use_caller_threads();
    const model_config & c = m.config;
    const size_t B = size_t(max_b), N = size_t(c.n_frames), S = size_t(c.seq_len()), D = size_t(c.latent_dim);
    check_gemm_options(g, "forward");
    gemm = resolve_gemm_options(g);
    gemm_fp32 = {gemm.backend, gemm_precision::fp32};
    if (gemm.precision == gemm_precision::bf16) {
        bf16_weights & w = *m.bf16;
        // The GCN's weights are [in, out] (products without trans_b), Linear's [out, in].
        const int F = c.n_feats, Fo = c.out_feats(), FF = c.ff_size, Dm = c.latent_dim;
        input_w16 = w.get(names::input_weight, m.input_w, !c.use_gcn, F, Dm);
        output_w16 = w.get(names::output_weight, m.output_w, !c.use_gcn, Dm, Fo);
        for (int l = 0; l < c.num_layers; ++l) {
            const mdmp_layer & L = m.layers[size_t(l)];
            w16.push_back({w.get(names::layer(l, names::layer_qkv_w), L.qkv_w, true, Dm, 3 * Dm), w.get(names::layer(l, names::layer_out_w), L.out_w, true, Dm, Dm),
                           w.get(names::layer(l, names::layer_ff1_w), L.ff1_w, true, Dm, FF), w.get(names::layer(l, names::layer_ff2_w), L.ff2_w, true, FF, Dm)});
        }
    }
    x_in.resize(B * N * size_t(c.n_feats));
    h.resize(B * S * D);
    qkv.resize(B * S * 3 * D);
    attn.resize(B * S * D);
    tmp.resize(B * S * D);
    ff.resize(B * S * size_t(c.ff_size));
    // Per-thread attention scratch starts at the same 64-byte phase, so a task's result (Eigen's
    // reductions peel by alignment) does not depend on which thread ran it.
    scores_stride = (attention_scratch_floats(int(S), c.head_dim()) + 15) / 16 * 16;
    scores.resize(size_t(p.size()) * scores_stride + 16);
    support.resize(B * S * std::max<size_t>(D, size_t(c.out_feats())));
    tok.resize(B * D);
    tok2.resize(B * D);
    if (gemm.precision == gemm_precision::bf16) {
        h16.resize(B * S * D);
        if (attention_fused(gemm_precision::bf16, c.head_dim())) {
            qkv16.resize(B * S * 3 * D);
            attn16.resize(B * S * D);
        }
        ff16.resize(B * S * size_t(c.ff_size));
        stage_stride = stage_bytes / sizeof(float);
        stage.resize(size_t(p.size()) * stage_stride);
    }
}

namespace {

// Stage timer: adds the time since the last mark to the current stage when profiling.
struct stage_clock {
    forward_profile * p;
    std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
    void mark(int stage) {
        if (!p) return;
        const auto now = std::chrono::steady_clock::now();
        p->seconds[stage] += std::chrono::duration<double>(now - t).count();
        t = now;
    }
};

// C[M, N] = A[M, K] · W[N, K]ᵀ + bias, then the activation, split by rows over the pool. A16: A already
// rounded to bf16 (bf16 precision), or nullptr; C16: C is also wanted rounded to bf16 (bf16 precision).
void linear(const gemm_options & o, thread_pool & pool, const float * A, const bf16_t * A16, int M, int K, const float * W, const bf16_weight * W16, int N,
            const float * bias, float * C, epilogue ep = epilogue::none, bf16_t * C16 = nullptr, float * stage = nullptr, size_t stage_stride = 0) {
    const int T = (pool.size() > 1 && M >= 64) ? pool.size() : 1;
    pool.run(T, [&](int task, int thread) {
        const int b = int((int64_t(M) * task / T) & ~15LL);
        const int e = task + 1 == T ? M : int((int64_t(M) * (task + 1) / T) & ~15LL);
        if (e <= b) return;
        // Only the bf16 result is wanted: the f32 product goes through the thread's L2-sized stage, a block of
        // rows at a time, instead of through [M, N] of memory that is written once and read once.
        const int rows = stage ? int(stage_stride / size_t(N)) & ~15 : 0;
        if (C16 && rows > 0) {
            float * sc = stage + size_t(thread) * stage_stride;
            for (int r = b; r < e; r += rows) {
                const int n = std::min(rows, e - r);
                gemm_run(o, true, n, N, K, A + int64_t(r) * K, A16 ? A16 + int64_t(r) * K : nullptr, K, W, W16, K, sc, N);
                bias_act_to_bf16(sc, n, N, N, bias, ep, C16 + int64_t(r) * N);
            }
            return;
        }
        float * c = C + int64_t(b) * N;
        gemm_run(o, true, e - b, N, K, A + int64_t(b) * K, A16 ? A16 + int64_t(b) * K : nullptr, K, W, W16, K, c, N);
        if (C16) return bias_act_to_bf16(c, e - b, N, N, bias, ep, C16 + int64_t(b) * N);
        add_bias(c, e - b, N, N, bias);
        if (ep == epilogue::gelu) gelu(c, size_t(e - b) * N);
        else if (ep == epilogue::relu) relu(c, size_t(e - b) * N);
    });
}

// For each sample b: C_b[rows, N] = att[rows, rows] · S_b[rows, N] + bias (GCN frame mixing).
// Tasks are (sample, row block) pairs so one sample still uses every thread.
void mix_frames(const gemm_options & o, thread_pool & pool, int B, int rows, int N, const float * att, const float * S, int64_t s_stride, int lds, float * C, int64_t c_stride,
                int ldc, const float * bias) {
    const int T = pool.size();
    const int blocks = std::max(1, (T + B - 1) / B);
    pool.run(B * blocks, [&](int task, int) {
        const int b = task / blocks, k = task % blocks;
        const int r0 = rows * k / blocks, r1 = rows * (k + 1) / blocks;
        if (r1 <= r0) return;
        float * c = C + b * c_stride + int64_t(r0) * ldc;
        gemm_run(o, false, r1 - r0, N, rows, att + int64_t(r0) * rows, nullptr, rows, S + b * s_stride, nullptr, lds, c, ldc);
        add_bias(c, r1 - r0, N, ldc, bias);
    });
}

} // namespace

void forward(forward_state & st, const forward_inputs & in, float * out, forward_trace * trace) {
    const mdmp_model & m = st.model;
    const model_config & c = m.config;
    thread_pool & pool = st.pool;
    const int B = in.batch, N = c.n_frames, F = c.n_feats, D = c.latent_dim, S = c.seq_len(), H = c.num_heads, hd = c.head_dim();
    const int Fo = c.out_feats(), FF = c.ff_size;
    if (B < 1 || B > st.max_batch) fail("forward: batch %d outside [1, %d] of this state", B, st.max_batch);
    const int Bx = in.distinct > 0 ? in.distinct : B; // samples with their own x and motion
    if (Bx > B || B % Bx != 0) fail("forward: %d distinct inputs do not divide the batch of %d", Bx, B);
    const float * pe = m.pe.data(); // row r = pe[r, 0, :]
    const gemm_options & g = st.gemm, & g32 = st.gemm_fp32;
    const bool bf16 = g.precision == gemm_precision::bf16;
    stage_clock clk{st.profile};
    if (st.profile) st.profile->forwards++;

    // 1. Prefix injection into the model input (every step; the output's prefix is not pasted).
    const size_t motion_len = size_t(N) * F;
    for (int b = 0; b < Bx; ++b) {
        float * dst = st.x_in.data() + b * motion_len;
        std::memcpy(dst, in.x + b * motion_len, motion_len * sizeof(float));
        if (in.motion && in.prefix_frames > 0)
            std::memcpy(dst, in.motion + b * motion_len, size_t(std::min(in.prefix_frames, N)) * F * sizeof(float));
    }

    // 2. Timestep token: Linear-SiLU-Linear(pe[t]) + embed_text(text or zeros) + pe[0].
    for (int b = 0; b < B; ++b) {
        const int64_t t = in.t[b];
        if (t < 0 || t >= m.pe_rows) fail("forward: timestep %lld outside the positional table", (long long) t);
        std::memcpy(st.tok2.data() + size_t(b) * D, pe + t * D, size_t(D) * sizeof(float));
    }
    gemm_run(g32, true, B, D, D, st.tok2.data(), nullptr, D, m.time_w0.data(), nullptr, D, st.tok.data(), D);
    add_bias(st.tok.data(), B, D, D, m.time_b0.data());
    silu(st.tok.data(), size_t(B) * D);
    gemm_run(g32, true, B, D, D, st.tok.data(), nullptr, D, m.time_w2.data(), nullptr, D, st.tok2.data(), D);
    add_bias(st.tok2.data(), B, D, D, m.time_b2.data());
    if (c.text_cond) {
        add_bias(st.tok2.data(), B, D, D, m.text_b.data());
        if (!c.text_always_masked && in.text_embed) {
            const int E = c.text_embed_dim;
            for (int b = 0; b < B; ++b) {
                if (in.text_keep && in.text_keep[b] == 0.0f) continue; // masked: embed_text(0) = bias
                gemm_run(g32, true, 1, D, E, in.text_embed + size_t(b) * E, nullptr, E, m.text_w.data(), nullptr, E, st.tok2.data() + size_t(b) * D, D, 1.0f);
            }
        }
    }
    for (int b = 0; b < B; ++b) {
        float * row = st.h.data() + size_t(b) * S * D;
        for (int j = 0; j < D; ++j) row[j] = st.tok2[size_t(b) * D + j] + pe[j];
    }

    clk.mark(forward_profile::embed);

    // 3. Input process into rows 1..N of each distinct sample, + pe[1..N], copied to the samples that repeat it.
    if (c.use_gcn) {
        gemm_run(g, pool, false, Bx * N, D, F, st.x_in.data(), nullptr, F, m.input_w.data(), st.input_w16, D, st.support.data(), D);
        mix_frames(g, pool, Bx, N, D, m.input_att.data(), st.support.data(), int64_t(N) * D, D, st.h.data() + D, int64_t(S) * D, D, m.input_b.data());
    } else {
        for (int b = 0; b < Bx; ++b)
            linear(g, pool, st.x_in.data() + size_t(b) * motion_len, nullptr, N, F, m.input_w.data(), st.input_w16, D, m.input_b.data(),
                   st.h.data() + (size_t(b) * S + 1) * D);
    }
    if (trace) {
        trace->input.assign(size_t(B) * N * D, 0.0f);
        for (int b = 0; b < B; ++b)
            std::memcpy(trace->input.data() + size_t(b) * N * D, st.h.data() + (size_t(b % Bx) * S + 1) * D, size_t(N) * D * sizeof(float));
        trace->layers.clear();
    }
    pool.parallel_for(int64_t(Bx) * N, 64, [&](int64_t r0, int64_t r1, int) {
        for (int64_t r = r0; r < r1; ++r) {
            const int64_t b = r / N, f = r % N;
            float * row = st.h.data() + (b * S + 1 + f) * D;
            const float * p = pe + (1 + f) * D;
            for (int j = 0; j < D; ++j) row[j] += p[j];
        }
    });
    for (int b = Bx; b < B; ++b)
        std::memcpy(st.h.data() + (size_t(b) * S + 1) * D, st.h.data() + (size_t(b % Bx) * S + 1) * D, size_t(N) * D * sizeof(float));
    const int M = B * S;
    bf16_t * h16 = bf16 && st.round_where_made ? st.h16.data() : nullptr;
    bf16_t * ff16 = bf16 && st.round_where_made ? st.ff16.data() : nullptr;
    bf16_t * qkv16 = h16 && !st.qkv16.empty() ? st.qkv16.data() : nullptr;
    bf16_t * attn16 = qkv16 ? st.attn16.data() : nullptr;
    if (h16) // the first qkv product's input; the layer norms write the later ones
        pool.parallel_for(M, 64, [&](int64_t r0, int64_t r1, int) { to_bf16(st.h.data() + r0 * D, h16 + r0 * D, size_t(r1 - r0) * D); });
    clk.mark(forward_profile::input);

    // 4. Post-norm transformer encoder layers.
    const float scale = 1.0f / std::sqrt(float(hd));
    for (int l = 0; l < c.num_layers; ++l) {
        const mdmp_layer & L = m.layers[size_t(l)];
        const forward_state::layer_bf16 w16 = bf16 ? st.w16[size_t(l)] : forward_state::layer_bf16{};
        linear(g, pool, st.h.data(), h16, M, D, L.qkv_w.data(), w16.qkv, 3 * D, L.qkv_b.data(), st.qkv.data(), epilogue::none, qkv16, st.stage.data(), st.stage_stride);
        clk.mark(forward_profile::qkv);
        pool.run(B * H, [&](int task, int thread) {
            const int b = task / H, hh = task % H;
            const size_t at = size_t(b) * S * 3 * D + size_t(hh) * hd;
            const size_t ot = size_t(b) * S * D + size_t(hh) * hd;
            float * o = st.attn.data() + ot;
            float * scratch = st.scores.data() + size_t(thread) * st.scores_stride;
            if (qkv16) return attention_head_bf16(S, hd, qkv16 + at, qkv16 + at + D, qkv16 + at + 2 * D, 3 * D, scale, attn16 + ot, D, scratch);
            const float * q = st.qkv.data() + at;
            attention_head(g, S, hd, q, q + D, q + 2 * D, 3 * D, scale, o, D, scratch);
        });
        clk.mark(forward_profile::attention);
        linear(g, pool, st.attn.data(), attn16, M, D, L.out_w.data(), w16.out, D, L.out_b.data(), st.tmp.data());
        clk.mark(forward_profile::out_proj);
        pool.parallel_for(M, 32, [&](int64_t r0, int64_t r1, int) {
            residual_layernorm(st.h.data() + r0 * D, st.tmp.data() + r0 * D, int(r1 - r0), D, L.ln1_w.data(), L.ln1_b.data(), c.layer_norm_eps,
                               h16 ? h16 + r0 * D : nullptr);
        });
        clk.mark(forward_profile::norm);
        linear(g, pool, st.h.data(), h16, M, D, L.ff1_w.data(), w16.ff1, FF, L.ff1_b.data(), st.ff.data(),
               c.activation == activation_kind::gelu ? epilogue::gelu : epilogue::relu, ff16, st.stage.data(), st.stage_stride);
        clk.mark(forward_profile::ff1);
        linear(g, pool, st.ff.data(), ff16, M, FF, L.ff2_w.data(), w16.ff2, D, L.ff2_b.data(), st.tmp.data());
        clk.mark(forward_profile::ff2);
        pool.parallel_for(M, 32, [&](int64_t r0, int64_t r1, int) {
            residual_layernorm(st.h.data() + r0 * D, st.tmp.data() + r0 * D, int(r1 - r0), D, L.ln2_w.data(), L.ln2_b.data(), c.layer_norm_eps,
                               h16 ? h16 + r0 * D : nullptr);
        });
        clk.mark(forward_profile::norm);
        if (trace) trace->layers.emplace_back(st.h.begin(), st.h.begin() + size_t(M) * D);
    }

    // 5. Output process on rows 1..N (the timestep token is dropped).
    if (c.use_gcn) {
        gemm_run(g, pool, false, M, Fo, D, st.h.data(), h16, D, m.output_w.data(), st.output_w16, Fo, st.support.data(), Fo);
        mix_frames(g, pool, B, N, Fo, m.output_att.data(), st.support.data() + Fo, int64_t(S) * Fo, Fo, out, int64_t(N) * Fo, Fo, m.output_b.data());
    } else {
        for (int b = 0; b < B; ++b)
            linear(g, pool, st.h.data() + (size_t(b) * S + 1) * D, h16 ? h16 + (size_t(b) * S + 1) * D : nullptr, N, D, m.output_w.data(), st.output_w16, Fo,
                   m.output_b.data(), out + size_t(b) * N * Fo);
    }
    clk.mark(forward_profile::output);
}

double forward_flops(const model_config & c) {
    const double N = c.n_frames, S = c.seq_len(), D = c.latent_dim, F = c.n_feats, Fo = c.out_feats(), FF = c.ff_size;
    double f = 0;
    f += 2 * N * F * D + (c.use_gcn ? 2 * N * N * D : 0);
    f += 2 * 2 * D * D;
    f += c.num_layers * (2 * S * D * 3 * D + 2 * S * S * D * 2 + 2 * S * D * D + 2 * 2 * S * D * FF);
    f += 2 * N * D * Fo + (c.use_gcn ? 2 * N * N * Fo : 0);
    return f;
}

} // namespace mdmp
