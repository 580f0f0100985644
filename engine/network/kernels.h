// Elementwise and row-wise kernels of the forward pass (vectorised through Eigen arrays).
#pragma once
#include <cstddef>

namespace mdmp {

// X[r, :] += b for each of `rows` rows of width `cols` with row stride ld.
void add_bias(float * X, int rows, int cols, int ld, const float * b);
// X = LayerNorm(X + Y) row-wise over D (biased variance, affine), as torch's post-norm layer.
void residual_layernorm(float * X, const float * Y, int rows, int D, const float * w, const float * b, float eps);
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
