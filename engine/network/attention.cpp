#include "engine/network/attention.h"

#include "engine/core/error.h"
#include "engine/network/kernels.h"
#include "engine/network/simd-tail.h"

#include <algorithm>
#include <cstdint>
#include <limits>

#if defined(__AVX512F__)
#include <Eigen/Core> // pexp on __m512: the same exp the unfused softmax uses
#include <immintrin.h>
#define MDMP_ATTN_F32 1
#if defined(__AVX512BF16__) && defined(__AVX512BW__)
#define MDMP_ATTN_BF16 1
#endif
#endif

namespace mdmp {

namespace {

constexpr int MR = 6; // query rows per block: 6 × 4 accumulators + 4 column vectors fit the 32 registers

size_t round_up(size_t n, size_t m) { return (n + m - 1) / m * m; }

} // namespace

size_t attention_scratch_floats(int S, int hd) {
    const size_t s = size_t(S), h = size_t(hd), sp = round_up(s, 32);
    const size_t unfused = round_up(s * s, 16);
    const size_t fused = 2 * h * sp + 2 * MR * sp + h + 128;
    return std::max(unfused, fused);
}

void attention_head_unfused(const gemm_options & o, int S, int hd, const float * q, const float * k, const float * v, int ld, float scale,
                            float * out, int ldo, float * scratch) {
    gemm_run(o, true, S, S, hd, q, nullptr, ld, k, nullptr, ld, scratch, S);
    for (size_t i = 0; i < size_t(S) * S; ++i) scratch[i] *= scale;
    softmax_rows(scratch, S, S, S);
    gemm_run(o, false, S, hd, S, scratch, nullptr, S, v, nullptr, ld, out, ldo);
}

#if defined(MDMP_ATTN_F32)

namespace {

constexpr int NV = 4; // 16-float column vectors per block

// In-register transpose of a 16 × 16 block of 32-bit values: r[i] = row i in, column i out.
inline void transpose16(__m512 r[16]) {
    __m512 t[16];
    for (int i = 0; i < 8; ++i) {
        t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
        t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
    }
    const auto lo = [](__m512 a, __m512 b) { return _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(a), _mm512_castps_pd(b))); };
    const auto hi = [](__m512 a, __m512 b) { return _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(a), _mm512_castps_pd(b))); };
    for (int i = 0; i < 4; ++i) {
        r[4 * i] = lo(t[4 * i], t[4 * i + 2]);
        r[4 * i + 1] = hi(t[4 * i], t[4 * i + 2]);
        r[4 * i + 2] = lo(t[4 * i + 1], t[4 * i + 3]);
        r[4 * i + 3] = hi(t[4 * i + 1], t[4 * i + 3]);
    }
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 4; ++j) {
            t[8 * i + j] = _mm512_shuffle_f32x4(r[8 * i + j], r[8 * i + 4 + j], 0x88);
            t[8 * i + 4 + j] = _mm512_shuffle_f32x4(r[8 * i + j], r[8 * i + 4 + j], 0xdd);
        }
    for (int j = 0; j < 8; ++j) {
        r[j] = _mm512_shuffle_f32x4(t[j], t[8 + j], 0x88);
        r[8 + j] = _mm512_shuffle_f32x4(t[j], t[8 + j], 0xdd);
    }
}

// dst[c, j] = row(j)[c] for j < rows, c < 16·cvec: rows in 16 × 16 blocks; a last partial block of
// rows is transposed with zero rows (dst has room for them: its width is rounded up to 16).
template <typename Row>
void transpose_rows(int rows, int cvec, Row row, float * dst, int64_t ldd) {
    __m512 r[16];
    for (int j0 = 0; j0 < rows; j0 += 16)
        for (int c0 = 0; c0 < 16 * cvec; c0 += 16) {
            for (int i = 0; i < 16; ++i) r[i] = j0 + i < rows ? row(j0 + i, c0) : _mm512_setzero_ps();
            transpose16(r);
            for (int i = 0; i < 16; ++i) _mm512_storeu_ps(dst + int64_t(c0 + i) * ldd + j0, r[i]);
        }
}

// A product's 16 results, stored as f32, or rounded to bf16 (as to_bf16) for the next bf16 product.
inline void store16(float * p, __m512 v) { _mm512_storeu_ps(p, v); }
#if defined(MDMP_ATTN_BF16)
inline void store16(bf16_t * p, __m512 v) { _mm256_storeu_si256(reinterpret_cast<__m256i *>(p), __m256i(_mm512_cvtneps_pbh(v))); }
#endif

// One step of a register-blocked product, acc += a · b: fp32 FMA on a broadcast float, or vdpbf16ps on
// a broadcast pair of bf16 values against 16 column pairs.
struct f32_op {
    using elem = float;
    using bvec = __m512;
    static bvec load(const float * p) { return _mm512_loadu_ps(p); }
    static __m512 step(__m512 acc, const float * a, bvec b) { return _mm512_fmadd_ps(_mm512_set1_ps(*a), b, acc); }
};

// C[R, 16·V] = row_scale · (A[R, K] · B[K, 16·V]): A read by broadcast (row stride lda), B by rows
// (stride ldb); row_scale per row, or none.
template <typename Op, int R, int V, typename Out>
inline void outer(int K, const typename Op::elem * A, int lda, const typename Op::elem * B, int ldb, Out * C, int ldc, const float * row_scale) {
    __m512 acc[R][V];
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r)
#pragma GCC unroll 4
        for (int c = 0; c < V; ++c) acc[r][c] = _mm512_setzero_ps();
    for (int kk = 0; kk < K; ++kk) {
        typename Op::bvec b[V];
#pragma GCC unroll 4
        for (int c = 0; c < V; ++c) b[c] = Op::load(B + int64_t(kk) * ldb + 16 * c);
#pragma GCC unroll 8
        for (int r = 0; r < R; ++r)
#pragma GCC unroll 4
            for (int c = 0; c < V; ++c) acc[r][c] = Op::step(acc[r][c], A + int64_t(r) * lda + kk, b[c]);
    }
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
        const __m512 f = _mm512_set1_ps(row_scale ? row_scale[r] : 1.0f);
#pragma GCC unroll 4
        for (int c = 0; c < V; ++c) store16(C + int64_t(r) * ldc + 16 * c, _mm512_mul_ps(acc[r][c], f));
    }
}

template <typename Op, int R, typename Out>
void outer_rows(int K, const typename Op::elem * A, int lda, const typename Op::elem * B, int ldb, Out * C, int ldc, int nvec, const float * rs) {
    int c = 0;
    for (; c + NV <= nvec; c += NV) outer<Op, R, NV, Out>(K, A, lda, B + 16 * c, ldb, C + 16 * c, ldc, rs);
    switch (nvec - c) {
    case 3: outer<Op, R, 3, Out>(K, A, lda, B + 16 * c, ldb, C + 16 * c, ldc, rs); break;
    case 2: outer<Op, R, 2, Out>(K, A, lda, B + 16 * c, ldb, C + 16 * c, ldc, rs); break;
    case 1: outer<Op, R, 1, Out>(K, A, lda, B + 16 * c, ldb, C + 16 * c, ldc, rs); break;
    default: break;
    }
}

// The product for `rows` ≤ MR rows and nvec column vectors.
template <typename Op, typename Out>
void outer_block(int rows, int K, const typename Op::elem * A, int lda, const typename Op::elem * B, int ldb, Out * C, int ldc, int nvec,
                 const float * rs = nullptr) {
    switch (rows) {
    case 6: outer_rows<Op, 6, Out>(K, A, lda, B, ldb, C, ldc, nvec, rs); break;
    case 5: outer_rows<Op, 5, Out>(K, A, lda, B, ldb, C, ldc, nvec, rs); break;
    case 4: outer_rows<Op, 4, Out>(K, A, lda, B, ldb, C, ldc, nvec, rs); break;
    case 3: outer_rows<Op, 3, Out>(K, A, lda, B, ldb, C, ldc, nvec, rs); break;
    case 2: outer_rows<Op, 2, Out>(K, A, lda, B, ldb, C, ldc, nvec, rs); break;
    case 1: outer_rows<Op, 1, Out>(K, A, lda, B, ldb, C, ldc, nvec, rs); break;
    default: break;
    }
}

// Softmax of a score row in two passes: the max of x[0, S), then e = exp(scale · (x − max)) (the exp of
// the unfused path, Eigen's), 0 in padded columns; the caller scales the V product by 1/Σe.
float row_max(const float * x, int S) {
    __m512 mx = _mm512_set1_ps(-std::numeric_limits<float>::infinity());
    for (int j = 0; j < S; j += 16) mx = _mm512_mask_max_ps(mx, tail_mask16(S - j), mx, _mm512_loadu_ps(x + j));
    return _mm512_reduce_max_ps(mx);
}

inline __m512 unnormalised_probs(const float * x, int j, int S, __m512 m, __m512 scale) {
    return _mm512_maskz_mov_ps(tail_mask16(S - j), Eigen::internal::pexp(_mm512_mul_ps(_mm512_sub_ps(_mm512_loadu_ps(x + j), m), scale)));
}

// In place over x[0, Sp); returns 1/Σe.
float softmax_row(float * x, int S, int Sp, float scale) {
    const __m512 m = _mm512_set1_ps(row_max(x, S)), s = _mm512_set1_ps(scale);
    __m512 sum = _mm512_setzero_ps();
    for (int j = 0; j < Sp; j += 16) {
        const __m512 e = unnormalised_probs(x, j, S, m, s);
        _mm512_storeu_ps(x + j, e);
        sum = _mm512_add_ps(sum, e);
    }
    return 1.0f / _mm512_reduce_add_ps(sum);
}

void fused_f32(int S, int hd, const float * q, const float * k, const float * v, int ld, float scale, float * out, int ldo, float * scratch) {
    const int Sp = int(round_up(size_t(S), 16));
    float * kt = scratch;                     // Kᵀ [hd, Sp]; softmax_row masks columns S..
    float * sc = kt + size_t(hd) * Sp;        // scores of one row block [MR, Sp]
    transpose_rows(S, hd / 16, [&](int j, int d) { return _mm512_loadu_ps(k + int64_t(j) * ld + d); }, kt, Sp);
    float inv_sum[MR];
    for (int i0 = 0; i0 < S; i0 += MR) {
        const int rows = std::min(MR, S - i0);
        outer_block<f32_op>(rows, hd, q + int64_t(i0) * ld, ld, kt, Sp, sc, Sp, Sp / 16);
        for (int r = 0; r < rows; ++r) inv_sum[r] = softmax_row(sc + int64_t(r) * Sp, S, Sp, scale);
        outer_block<f32_op>(rows, S, sc, Sp, v, ld, out + int64_t(i0) * ldo, ldo, hd / 16, inv_sum);
    }
}

#if defined(MDMP_ATTN_BF16)

using u32 = uint32_t; // two bfloat16 values: the pair vdpbf16ps multiplies and adds

struct bf16_op {
    using elem = u32;
    using bvec = __m512bh;
    static bvec load(const u32 * p) { return __m512bh(_mm512_loadu_si512(p)); }
    static __m512 step(__m512 acc, const u32 * a, bvec b) { return _mm512_dpbf16_ps(acc, __m512bh(_mm512_set1_epi32(int(*a))), b); }
};

// 32 floats -> 32 bfloat16 in order (round to nearest even).
inline __m512i bf16x32(__m512 lo, __m512 hi) { return __m512i(_mm512_cvtne2ps_pbh(hi, lo)); }
inline __m512i bf16x32(const float * x) { return bf16x32(_mm512_loadu_ps(x), _mm512_loadu_ps(x + 16)); }

// exp(y) for y ≤ 0 (finite) to 6e-6 relative: 2^n · 2^f with y·log2(e) = n + f, |f| ≤ 1/2, 2^f by its
// degree-5 Taylor polynomial, 2^n by vscalefps (0 below the smallest float). Half the work of Eigen's
// pexp, and the probabilities it feeds are rounded to bf16 (4e-3) anyway.
inline __m512 exp_nonpositive(__m512 y) {
    const __m512 t = _mm512_mul_ps(y, _mm512_set1_ps(1.44269504f));
    const __m512 n = _mm512_roundscale_ps(t, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    const __m512 f = _mm512_sub_ps(t, n);
    __m512 p = _mm512_set1_ps(1.3333558e-3f);
    p = _mm512_fmadd_ps(p, f, _mm512_set1_ps(9.6181291e-3f));
    p = _mm512_fmadd_ps(p, f, _mm512_set1_ps(5.5504109e-2f));
    p = _mm512_fmadd_ps(p, f, _mm512_set1_ps(2.4022651e-1f));
    p = _mm512_fmadd_ps(p, f, _mm512_set1_ps(6.9314718e-1f));
    p = _mm512_fmadd_ps(p, f, _mm512_set1_ps(1.0f));
    return _mm512_scalef_ps(p, n);
}

inline __m512 unnormalised_probs_bf16(const float * x, int j, int S, __m512 m, __m512 scale) {
    return _mm512_maskz_mov_ps(tail_mask16(S - j), exp_nonpositive(_mm512_mul_ps(_mm512_sub_ps(_mm512_loadu_ps(x + j), m), scale)));
}

// The softmax of score row x as bf16 pairs p[0, Sp/2); returns 1/Σe (Sp a multiple of 32).
float softmax_row_bf16(const float * x, int S, int Sp, float scale, u32 * p) {
    const __m512 m = _mm512_set1_ps(row_max(x, S)), s = _mm512_set1_ps(scale);
    __m512 sum = _mm512_setzero_ps();
    for (int j = 0; j < Sp; j += 32) {
        const __m512 e0 = unnormalised_probs_bf16(x, j, S, m, s), e1 = unnormalised_probs_bf16(x, j + 16, S, m, s);
        _mm512_storeu_si512(p + j / 2, bf16x32(e0, e1));
        sum = _mm512_add_ps(sum, _mm512_add_ps(e0, e1));
    }
    return 1.0f / _mm512_reduce_add_ps(sum);
}

// Where a head's inputs come from: f32 rows rounded here, or rows already in bf16 (read as they are).
struct f32_rows {
    const float * q, * k, * v;
    int ld;
    __m512i q32(int i, int d) const { return bf16x32(q + int64_t(i) * ld + d); }             // 32 values of Q row i from d
    __m512i k32(int j, int d) const { return bf16x32(k + int64_t(j) * ld + d); }
    __m256i v16(int j, int d) const { return __m256i(_mm512_cvtneps_pbh(_mm512_loadu_ps(v + int64_t(j) * ld + d))); } // 16 values
};
struct bf16_rows {
    const bf16_t * q, * k, * v;
    int ld;
    __m512i q32(int i, int d) const { return _mm512_loadu_si512(q + int64_t(i) * ld + d); }
    __m512i k32(int j, int d) const { return _mm512_loadu_si512(k + int64_t(j) * ld + d); }
    __m256i v16(int j, int d) const { return _mm256_loadu_si256(reinterpret_cast<const __m256i *>(v + int64_t(j) * ld + d)); }
};

template <typename Rows, typename Out>
void fused_bf16(int S, int hd, const Rows & in, float scale, Out * out, int ldo, float * scratch) {
    const int Sp = int(round_up(size_t(S), 32)), hp = hd / 2, Kp = (S + 1) / 2;
    u32 * q16 = reinterpret_cast<u32 *>(scratch);          // Q [S, hd/2 pairs]
    u32 * kt16 = q16 + round_up(size_t(S) * hp, 16);       // Kᵀ [hd/2 pairs, Sp]; columns S.. masked
    u32 * v2 = kt16 + size_t(hp) * Sp;                     // V [Sp/2, hd]: rows 2j and 2j+1 paired per column; row S zero
    u32 * p16 = v2 + size_t(Sp / 2) * hd;                  // probabilities of one row block [MR, Sp/2 pairs]
    float * sc = reinterpret_cast<float *>(p16 + size_t(MR) * (Sp / 2)); // scores [MR, Sp]

    for (int i = 0; i < S; ++i)
        for (int d = 0; d < hd; d += 32) _mm512_storeu_si512(q16 + int64_t(i) * hp + d / 2, in.q32(i, d));
    // Pairs of bf16 as 32-bit values: pair p of K row j goes to Kᵀ[p, j].
    transpose_rows(S, hp / 16, [&](int j, int p) { return _mm512_castsi512_ps(in.k32(j, 2 * p)); }, reinterpret_cast<float *>(kt16), Sp);
    // Interleave the bf16 values of two V rows: element 2c from the first, 2c + 1 from the second.
    alignas(64) short idx_s[32];
    for (int c = 0; c < 16; ++c) idx_s[2 * c] = short(c), idx_s[2 * c + 1] = short(32 + c);
    const __m512i idx = _mm512_load_si512(idx_s);
    for (int jp = 0; jp < Kp; ++jp) {
        const int r0 = 2 * jp, r1 = 2 * jp + 1;
        for (int d = 0; d < hd; d += 16) {
            const __m256i a0 = in.v16(r0, d);
            const __m256i a1 = r1 < S ? in.v16(r1, d) : _mm256_setzero_si256();
            _mm512_storeu_si512(v2 + int64_t(jp) * hd + d, _mm512_permutex2var_epi16(_mm512_castsi256_si512(a0), idx, _mm512_castsi256_si512(a1)));
        }
    }
    float inv_sum[MR];
    for (int i0 = 0; i0 < S; i0 += MR) {
        const int rows = std::min(MR, S - i0);
        outer_block<bf16_op>(rows, hp, q16 + int64_t(i0) * hp, hp, kt16, Sp, sc, Sp, Sp / 16);
        for (int r = 0; r < rows; ++r) inv_sum[r] = softmax_row_bf16(sc + int64_t(r) * Sp, S, Sp, scale, p16 + int64_t(r) * (Sp / 2));
        outer_block<bf16_op>(rows, Kp, p16, Sp / 2, v2, hd, out + int64_t(i0) * ldo, ldo, hd / 16, inv_sum);
    }
}

#endif // MDMP_ATTN_BF16

} // namespace

#endif // MDMP_ATTN_F32

bool attention_fused(gemm_precision p, int hd) {
#if defined(MDMP_ATTN_BF16)
    if (p == gemm_precision::bf16) return hd > 0 && hd % 32 == 0;
#endif
#if defined(MDMP_ATTN_F32)
    if (p == gemm_precision::fp32) return hd > 0 && hd % 16 == 0;
#endif
    (void) p;
    (void) hd;
    return false;
}

void attention_head(const gemm_options & o, int S, int hd, const float * q, const float * k, const float * v, int ld, float scale, float * out,
                    int ldo, float * scratch) {
    if (!attention_fused(o.precision, hd)) return attention_head_unfused(o, S, hd, q, k, v, ld, scale, out, ldo, scratch);
#if defined(MDMP_ATTN_BF16)
    if (o.precision == gemm_precision::bf16) return fused_bf16(S, hd, f32_rows{q, k, v, ld}, scale, out, ldo, scratch);
#endif
#if defined(MDMP_ATTN_F32)
    fused_f32(S, hd, q, k, v, ld, scale, out, ldo, scratch);
#endif
}

namespace {

template <typename Out>
void head_from_bf16_rows(int S, int hd, const bf16_t * q, const bf16_t * k, const bf16_t * v, int ld, float scale, Out * out, int ldo, float * scratch) {
#if defined(MDMP_ATTN_BF16)
    if (attention_fused(gemm_precision::bf16, hd)) return fused_bf16(S, hd, bf16_rows{q, k, v, ld}, scale, out, ldo, scratch);
#endif
    (void) S, (void) q, (void) k, (void) v, (void) ld, (void) scale, (void) out, (void) ldo, (void) scratch;
    fail("attention: no fused bf16 kernel for head size %d in this build", hd);
}

} // namespace

void attention_head_bf16(int S, int hd, const bf16_t * q, const bf16_t * k, const bf16_t * v, int ld, float scale, float * out, int ldo,
                         float * scratch) {
    head_from_bf16_rows(S, hd, q, k, v, ld, scale, out, ldo, scratch);
}

void attention_head_bf16(int S, int hd, const bf16_t * q, const bf16_t * k, const bf16_t * v, int ld, float scale, bf16_t * out, int ldo,
                         float * scratch) {
    head_from_bf16_rows(S, hd, q, k, v, ld, scale, out, ldo, scratch);
}

} // namespace mdmp
