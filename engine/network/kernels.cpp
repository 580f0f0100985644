#include "engine/network/kernels.h"

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include <cmath>

namespace mdmp {

using arr = Eigen::Map<Eigen::ArrayXf>;
using carr = Eigen::Map<const Eigen::ArrayXf>;

void add_bias(float * X, int rows, int cols, int ld, const float * b) {
    carr bb(b, cols);
    for (int r = 0; r < rows; ++r) arr(X + size_t(r) * ld, cols) += bb;
}

void residual_layernorm(float * X, const float * Y, int rows, int D, const float * w, const float * b, float eps) {
    carr ww(w, D), bb(b, D);
    for (int r = 0; r < rows; ++r) {
        arr x(X + size_t(r) * D, D);
        x += carr(Y + size_t(r) * D, D);
        const float mean = x.sum() / float(D);
        x -= mean;
        const float var = x.square().sum() / float(D);
        const float inv = 1.0f / std::sqrt(var + eps);
        x = x * inv * ww + bb;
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
