// Elementwise and row-wise kernels of the forward pass (vectorised through Eigen arrays).
#pragma once
#include "engine/network/gemm-onednn.h" // bf16_t, to_bf16

#include <cstddef>

namespace mdmp {

// X[r, :] += b for each of `rows` rows of width `cols` with row stride ld.
void add_bias(float * X, int rows, int cols, int ld, const float * b);
// X = LayerNorm(X + Y) row-wise over D (biased variance, affine), as torch's post-norm layer; with X16
// each row is also rounded to bfloat16 there (to_bf16), while it is in L1, for the next bf16 product.
void residual_layernorm(float * X, const float * Y, int rows, int D, const float * w, const float * b, float eps, bf16_t * X16 = nullptr);

enum class epilogue { none, gelu, relu };
// X16[r, :] = bf16(act(X[r, :] + b)) (X16's row stride cols), in chunks that stay in L1: one read of a
// product's output where the bias, the activation and the next bf16 product's conversion made three
// passes, and X is left as it was (nothing reads its f32 values then).
void bias_act_to_bf16(const float * X, int rows, int cols, int ld, const float * b, epilogue act, bf16_t * X16);
// Exact erf GELU: 0.5·x·(1 + erf(x/√2)).
void gelu(float * x, size_t n);
void relu(float * x, size_t n);
// SiLU: x·sigmoid(x).
void silu(float * x, size_t n);
// x = exp(x) in place, vectorised (results depend on x's 64-byte phase: pass aligned rows).
void exp_in_place(float * x, size_t n);
// Row-wise softmax in place.
void softmax_rows(float * X, int rows, int cols, int ld);

} // namespace mdmp
