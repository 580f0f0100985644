// The element-wise and row kernels of the network (GELU, residual layer norm, softmax) against their formulas.
#include "engine/network/forward.h" // fvec: Eigen's reductions peel by address, so compare at equal alignment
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

// The bf16 copies the layer norm and the ff1 epilogue write are the rounding of the f32 results
// (to_bf16), row by row with the given strides, and the f32 results are those of the unfused kernels.
TEST(Kernels, Bf16CopiesAreTheRoundedResults) {
    const int rows = 5, D = 40, ld = 48;
    std::vector<float> x(size_t(rows) * ld), y(size_t(rows) * D), w(D), b(D);
    for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.37f * float(i)) * 3.0f;
    for (size_t i = 0; i < y.size(); ++i) y[i] = std::cos(0.11f * float(i));
    for (int j = 0; j < D; ++j) w[size_t(j)] = 1.0f + 0.01f * float(j), b[size_t(j)] = 0.1f * float(j % 7) - 0.3f;

    fvec ln(x.begin(), x.begin() + size_t(rows) * D), ln_ref = ln;
    std::vector<bf16_t> ln16(size_t(rows) * D), expect16(ln16.size());
    residual_layernorm(ln.data(), y.data(), rows, D, w.data(), b.data(), 1e-5f, ln16.data());
    residual_layernorm(ln_ref.data(), y.data(), rows, D, w.data(), b.data(), 1e-5f);
    EXPECT_EQ(ln, ln_ref);
    to_bf16(ln_ref.data(), expect16.data(), expect16.size());
    EXPECT_EQ(ln16, expect16);

    for (epilogue act : {epilogue::none, epilogue::gelu, epilogue::relu}) {
        std::vector<bf16_t> c16(size_t(rows) * D), want(c16.size());
        bias_act_to_bf16(x.data(), rows, D, ld, b.data(), act, c16.data());
        for (int r = 0; r < rows; ++r) {
            fvec row(x.begin() + r * ld, x.begin() + r * ld + D);
            add_bias(row.data(), 1, D, D, b.data());
            if (act == epilogue::gelu) gelu(row.data(), size_t(D));
            if (act == epilogue::relu) relu(row.data(), size_t(D));
            to_bf16(row.data(), want.data() + size_t(r) * D, size_t(D));
            if (r == 0) {
                EXPECT_NE(bf16_to_float(c16[3]), row[3]) << "not rounded";
            }
        }
        EXPECT_EQ(c16, want) << int(act);
    }
}
