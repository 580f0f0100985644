#include "engine/network/gemm-onednn.h"
#include "tests/test-util.h"

#include <random>

using namespace mdmp;
using namespace mdmp::test;

namespace {

// Naive double-precision reference of C = A·op(B) + beta·C0 on strided operands.
std::vector<double> naive(bool tb, int M, int N, int K, const std::vector<float> & A, int lda, const std::vector<float> & B, int ldb,
                          const std::vector<float> & C0, int ldc, float beta) {
    std::vector<double> C(size_t(M) * N);
    for (int i = 0; i < M; ++i)
        for (int j = 0; j < N; ++j) {
            double s = beta * double(C0[size_t(i) * ldc + j]);
            for (int k = 0; k < K; ++k) s += double(A[size_t(i) * lda + k]) * (tb ? B[size_t(j) * ldb + k] : B[size_t(k) * ldb + j]);
            C[size_t(i) * N + j] = s;
        }
    return C;
}

std::vector<float> rounded(const std::vector<float> & x) {
    std::vector<bf16_t> h(x.size());
    to_bf16(x.data(), h.data(), x.size());
    std::vector<float> y(x.size());
    for (size_t i = 0; i < x.size(); ++i) y[i] = bf16_to_float(h[i]);
    return y;
}

} // namespace

TEST(GemmOnednn, Bf16RoundsToNearestEven) {
    const float x[] = {1.0f, 1.0f + 1.0f / 256, 1.0f + 3.0f / 256, -2.5f, 1.0f + 1.0f / 128 + 1.0f / 1024};
    bf16_t h[5];
    to_bf16(x, h, 5);
    EXPECT_EQ(h[0], 0x3f80);
    EXPECT_EQ(h[1], 0x3f80); // halfway: to the even mantissa
    EXPECT_EQ(h[2], 0x3f82); // halfway: up to the even one
    EXPECT_EQ(h[3], 0xc020);
    EXPECT_EQ(h[4], 0x3f81); // below halfway
    EXPECT_EQ(bf16_to_float(0x3f81), 1.0f + 1.0f / 128);
}

TEST(GemmOnednn, MatchesNaiveOnStridedOperands) {
    if (!onednn_available()) GTEST_SKIP() << "built without oneDNN";
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    for (auto [M, N, K, tb, beta] : {std::tuple{197, 96, 64, true, 0.0f}, std::tuple{33, 263, 130, false, 1.0f}, std::tuple{5, 7, 3, true, 0.5f},
                                     std::tuple{128, 64, 197, false, 0.0f}}) {
        const int lda = K + 3, ldb = (tb ? K : N) + 5, ldc = N + 2;
        std::vector<float> A(size_t(M) * lda), B(size_t(tb ? N : K) * ldb), C(size_t(M) * ldc);
        for (auto & x : A) x = u(rng);
        for (auto & x : B) x = u(rng);
        for (auto & x : C) x = u(rng);
        const std::vector<float> C0 = C;
        onednn_sgemm(tb, M, N, K, A.data(), lda, B.data(), ldb, C.data(), ldc, beta);
        const auto ref = naive(tb, M, N, K, A, lda, B, ldb, C0, ldc, beta);
        double err = 0;
        for (int i = 0; i < M; ++i)
            for (int j = 0; j < N; ++j) err = std::max(err, std::fabs(ref[size_t(i) * N + j] - C[size_t(i) * ldc + j]));
        EXPECT_LT(err, 2e-5) << M << "x" << N << "x" << K;
        EXPECT_EQ(C[size_t(ldc) - 1], C0[size_t(ldc) - 1]) << "wrote into the row padding";

        // bf16: the exact product of the rounded inputs (f32 accumulation), B from f32 or pre-converted.
        const auto refh = naive(tb, M, N, K, rounded(A), lda, rounded(B), ldb, C0, ldc, beta);
        std::vector<bf16_t> Bh(B.size());
        to_bf16(B.data(), Bh.data(), B.size());
        for (bool pre : {false, true}) {
            std::vector<float> Ch = C0;
            onednn_gemm_bf16(tb, M, N, K, A.data(), lda, B.data(), pre ? Bh.data() : nullptr, ldb, Ch.data(), ldc, beta);
            double eh = 0, e32 = 0;
            for (int i = 0; i < M; ++i)
                for (int j = 0; j < N; ++j) {
                    eh = std::max(eh, std::fabs(refh[size_t(i) * N + j] - Ch[size_t(i) * ldc + j]));
                    e32 = std::max(e32, std::fabs(ref[size_t(i) * N + j] - Ch[size_t(i) * ldc + j]));
                }
            EXPECT_LT(eh, 2e-5) << "bf16 " << M << "x" << N << "x" << K << (pre ? " pre-converted" : "");
            if (K > 3) {
                EXPECT_GT(e32, 1e-4) << "bf16 result equals fp32: inputs were not rounded";
            }
        }
    }
}
