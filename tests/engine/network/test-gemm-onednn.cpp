#include "engine/network/gemm-onednn.h"
#include "tests/test-util.h"

#include <cstring>
#include <random>
#include <vector>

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
    // The instruction's rules where it runs, the same bits where it does not; odd lengths take the tail.
    uint32_t special[] = {0x000116c2u, 0x800116c2u, 0x00800000u, 0x7fc00000u, 0x7f800001u, 0xff812345u, 0x7f7fffffu};
    const bf16_t want[] = {0x0000, 0x8000, 0x0080, 0x7fc0, 0x7fc0, 0xffc1, 0x7f80};
    std::vector<float> xs(37);
    for (size_t i = 0; i < xs.size(); ++i) std::memcpy(&xs[i], &special[i % 7], 4);
    std::vector<bf16_t> hs(xs.size() + 1, 0x1234);
    to_bf16(xs.data(), hs.data(), xs.size());
    for (size_t i = 0; i < xs.size(); ++i) EXPECT_EQ(hs[i], want[i % 7]) << i;
    EXPECT_EQ(hs[xs.size()], 0x1234) << "wrote past the end";
    // The one-value rounding (the tail, and CPUs without the instruction) agrees bit for bit.
    std::mt19937 rng(3);
    for (int i = 0; i < 100000; ++i) {
        uint32_t u = uint32_t(rng());
        if (i % 4 == 0) u &= 0x807fffffu; // subnormals and zeros
        float f;
        std::memcpy(&f, &u, 4);
        bf16_t h;
        to_bf16(&f, &h, 1);
        ASSERT_EQ(h, round_to_bf16(f)) << std::hex << u;
    }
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

        // bf16: the exact product of the rounded inputs (f32 accumulation), each operand from f32 or
        // pre-converted (A keeping its row stride lda, B packed as a weight from its strided rows).
        const auto refh = naive(tb, M, N, K, rounded(A), lda, rounded(B), ldb, C0, ldc, beta);
        std::vector<bf16_t> Ah(A.size());
        to_bf16(A.data(), Ah.data(), A.size());
        const bf16_weight Bw = make_bf16_weight(tb, K, N, B.data(), ldb);
        EXPECT_TRUE(Bw.packed);
        for (int pre = 0; pre < 4; ++pre) {
            std::vector<float> Ch = C0;
            onednn_gemm_bf16(tb, M, N, K, pre & 2 ? nullptr : A.data(), pre & 2 ? Ah.data() : nullptr, lda, B.data(), pre & 1 ? &Bw : nullptr, ldb,
                             Ch.data(), ldc, beta);
            double eh = 0, e32 = 0;
            for (int i = 0; i < M; ++i)
                for (int j = 0; j < N; ++j) {
                    eh = std::max(eh, std::fabs(refh[size_t(i) * N + j] - Ch[size_t(i) * ldc + j]));
                    e32 = std::max(e32, std::fabs(ref[size_t(i) * N + j] - Ch[size_t(i) * ldc + j]));
                }
            EXPECT_LT(eh, 2e-5) << "bf16 " << M << "x" << N << "x" << K << (pre & 2 ? " A pre-converted" : "") << (pre & 1 ? " B pre-converted" : "");
            if (K > 3) {
                EXPECT_GT(e32, 1e-4) << "bf16 result equals fp32: inputs were not rounded";
            }
        }
        // A weight used with another shape is refused, not misread.
        std::vector<float> Cx = C0;
        expect_error([&] { onednn_gemm_bf16(!tb, M, N, K, A.data(), nullptr, lda, B.data(), &Bw, ldb, Cx.data(), ldc, beta); }, {"bf16 weight made for"});
    }
}
