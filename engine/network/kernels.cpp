#include "engine/network/kernels.h"

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cmath>

#if defined(__AVX512BF16__) && defined(__AVX512BW__)
#include <immintrin.h>
#endif

namespace mdmp {

using arr = Eigen::Map<Eigen::ArrayXf>;
using carr = Eigen::Map<const Eigen::ArrayXf>;

void add_bias(float * X, int rows, int cols, int ld, const float * b) {
    carr bb(b, cols);
    for (int r = 0; r < rows; ++r) arr(X + size_t(r) * ld, cols) += bb;
}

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

void bias_act_to_bf16(const float * X, int rows, int cols, int ld, const float * b, epilogue act, bf16_t * X16) {
#if defined(__AVX512BF16__) && defined(__AVX512BW__)
    if (act != epilogue::gelu) { // in registers: the add (and max) round as Eigen's, the conversion as to_bf16
        for (int r = 0; r < rows; ++r)
            for (int j = 0; j < cols; j += 16) {
                const __mmask16 m = cols - j >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << (cols - j)) - 1);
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
