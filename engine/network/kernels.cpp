#include "engine/network/kernels.h"

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cmath>

#include "engine/network/simd-tail.h"

namespace mdmp {

using arr = Eigen::Map<Eigen::ArrayXf>;
using carr = Eigen::Map<const Eigen::ArrayXf>;

void add_bias(float * X, int rows, int cols, int ld, const float * b) {
    carr bb(b, cols);
    for (int r = 0; r < rows; ++r) arr(X + size_t(r) * ld, cols) += bb;
}

#if defined(__AVX512F__)

namespace {

// One row in three passes over registers (Eigen's expression takes six): x + y and its sum, the
// squared deviations, then the affine normalisation, stored as f32 and, where asked, as bf16.
void residual_layernorm_row(float * x, const float * y, int D, const float * w, const float * b, float eps, bf16_t * x16) {
    __m512 s = _mm512_setzero_ps();
    for (int j = 0; j < D; j += 16) {
        const __mmask16 m = tail_mask16(D - j);
        const __m512 v = _mm512_add_ps(_mm512_maskz_loadu_ps(m, x + j), _mm512_maskz_loadu_ps(m, y + j));
        _mm512_mask_storeu_ps(x + j, m, v);
        s = _mm512_add_ps(s, v);
    }
    const __m512 mean = _mm512_set1_ps(_mm512_reduce_add_ps(s) / float(D));
    __m512 q = _mm512_setzero_ps();
    for (int j = 0; j < D; j += 16) {
        const __mmask16 m = tail_mask16(D - j);
        const __m512 d = _mm512_maskz_sub_ps(m, _mm512_maskz_loadu_ps(m, x + j), mean);
        q = _mm512_fmadd_ps(d, d, q);
    }
    const __m512 inv = _mm512_set1_ps(1.0f / std::sqrt(_mm512_reduce_add_ps(q) / float(D) + eps));
    for (int j = 0; j < D; j += 16) {
        const __mmask16 m = tail_mask16(D - j);
        const __m512 d = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, x + j), mean);
        const __m512 o = _mm512_fmadd_ps(_mm512_mul_ps(d, inv), _mm512_maskz_loadu_ps(m, w + j), _mm512_maskz_loadu_ps(m, b + j));
        _mm512_mask_storeu_ps(x + j, m, o);
#if defined(__AVX512BF16__) && defined(__AVX512BW__)
        if (x16) _mm256_mask_storeu_epi16(x16 + j, m, __m256i(_mm512_cvtneps_pbh(o)));
#endif
    }
#if !(defined(__AVX512BF16__) && defined(__AVX512BW__))
    if (x16) to_bf16(x, x16, size_t(D));
#endif
}

} // namespace

void residual_layernorm(float * X, const float * Y, int rows, int D, const float * w, const float * b, float eps, bf16_t * X16) {
    for (int r = 0; r < rows; ++r)
        residual_layernorm_row(X + size_t(r) * D, Y + size_t(r) * D, D, w, b, eps, X16 ? X16 + size_t(r) * D : nullptr);
}

#else

void residual_layernorm(float * X, const float * Y, int rows, int D, const float * w, const float * b, float eps, bf16_t * X16) {
    carr ww(w, D), bb(b, D);
    for (int r = 0; r < rows; ++r) {
        arr x(X + size_t(r) * D, D);
        x += carr(Y + size_t(r) * D, D);
        const float mean = x.sum() / float(D);
        x -= mean;
        const float var = x.square().sum() / float(D);
        const float inv = 1.0f / std::sqrt(var + eps);
        x = x * inv * ww + bb;
        if (X16) to_bf16(x.data(), X16 + size_t(r) * D, size_t(D));
    }
}

#endif

void bias_act_to_bf16(const float * X, int rows, int cols, int ld, const float * b, epilogue act, bf16_t * X16) {
#if defined(__AVX512BF16__) && defined(__AVX512BW__)
    if (act != epilogue::gelu) { // in registers: the add (and max) round as Eigen's, the conversion as to_bf16
        for (int r = 0; r < rows; ++r)
            for (int j = 0; j < cols; j += 16) {
                const __mmask16 m = tail_mask16(cols - j);
                __m512 v = _mm512_add_ps(_mm512_maskz_loadu_ps(m, X + size_t(r) * ld + j), _mm512_maskz_loadu_ps(m, b + j));
                if (act == epilogue::relu) v = _mm512_max_ps(v, _mm512_setzero_ps());
                _mm256_mask_storeu_epi16(X16 + size_t(r) * cols + j, m, __m256i(_mm512_cvtneps_pbh(v)));
            }
        return;
    }
#endif
    constexpr int chunk = 256;
    alignas(64) float buf[chunk]; // aligned: the vectorised GELU's result does not depend on X's address
    for (int r = 0; r < rows; ++r)
        for (int j = 0; j < cols; j += chunk) {
            const int n = std::min(chunk, cols - j);
            arr(buf, n) = carr(X + size_t(r) * ld + j, n) + carr(b + j, n);
            if (act == epilogue::gelu) gelu(buf, size_t(n));
            else if (act == epilogue::relu) relu(buf, size_t(n));
            to_bf16(buf, X16 + size_t(r) * cols + j, size_t(n));
        }
}

void gelu(float * x, size_t n) {
    arr a(x, Eigen::Index(n));
    a = 0.5f * a * (1.0f + (a * float(M_SQRT1_2)).erf());
}

void relu(float * x, size_t n) {
    arr a(x, Eigen::Index(n));
    a = a.max(0.0f);
}

void silu(float * x, size_t n) {
    arr a(x, Eigen::Index(n));
    a = a / (1.0f + (-a).exp());
}

void exp_in_place(float * x, size_t n) {
    arr a(x, Eigen::Index(n));
    a = a.exp();
}

void softmax_rows(float * X, int rows, int cols, int ld) {
    for (int r = 0; r < rows; ++r) {
        arr x(X + size_t(r) * ld, cols);
        x = (x - x.maxCoeff()).exp();
        x *= 1.0f / x.sum();
    }
}

} // namespace mdmp
