// The element-wise and row kernels of the network (GELU, residual layer norm, softmax) against their formulas.
#include "engine/network/kernels.h"
#include "tests/test-util.h"

#include <cmath>
#include <vector>

using namespace mdmp;

TEST(Kernels, GeluAndLayerNormMatchFormulas) {
    std::vector<float> x;
    for (int i = -800; i <= 800; ++i) x.push_back(float(i) / 100.0f);
    std::vector<float> g = x;
    gelu(g.data(), g.size());
    for (size_t i = 0; i < x.size(); ++i) {
        const double ref = 0.5 * x[i] * (1.0 + std::erf(double(x[i]) / std::sqrt(2.0)));
        EXPECT_NEAR(g[i], ref, 2e-6 * std::max(1.0, std::fabs(ref))) << x[i];
    }
    const int D = 7;
    std::vector<float> a{1, 2, 3, 4, 5, 6, 8}, y(D, 0.5f), w(D, 2.0f), b(D, 1.0f);
    residual_layernorm(a.data(), y.data(), 1, D, w.data(), b.data(), 1e-5f);
    // (x + 0.5) normalised: mean 4.5 → values; biased variance of {1..6, 8} = 4.5714...
    const double mean = (1 + 2 + 3 + 4 + 5 + 6 + 8) / 7.0 + 0.5;
    double var = 0;
    for (double v : {1, 2, 3, 4, 5, 6, 8}) var += (v + 0.5 - mean) * (v + 0.5 - mean);
    var /= 7;
    const double expect0 = (1.5 - mean) / std::sqrt(var + 1e-5) * 2 + 1;
    EXPECT_NEAR(a[0], expect0, 1e-5);
    std::vector<float> s{1, 2, 3, 1000, 1001, 1002};
    softmax_rows(s.data(), 2, 3, 3);
    EXPECT_NEAR(s[0], 1 / (1 + std::exp(1.0) + std::exp(2.0)), 1e-7);
    EXPECT_NEAR(s[5], std::exp(2.0) / (1 + std::exp(1.0) + std::exp(2.0)), 1e-6);
}
