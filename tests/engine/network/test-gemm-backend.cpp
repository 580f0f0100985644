#include "engine/network/gemm-backend.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <random>

using namespace mdmp;
using namespace mdmp::test;

TEST(GemmBackend, ParsesNamesAndRefusesWhatThisBuildCannotRun) {
    const gemm_options o = parse_gemm_options("openblas", "fp32");
    EXPECT_EQ(o.backend, gemm_backend::openblas);
    EXPECT_EQ(o.precision, gemm_precision::fp32);
    EXPECT_EQ(parse_gemm_options("auto", "fp32").backend, gemm_backend::automatic);
    EXPECT_THROW(parse_gemm_options("mkl", "fp32"), error);
    EXPECT_THROW(parse_gemm_options("auto", "fp16"), error);
    EXPECT_THROW(parse_gemm_options("openblas", "bf16"), error);
    if (onednn_available()) {
        EXPECT_EQ(parse_gemm_options("onednn", "bf16").precision, gemm_precision::bf16);
    } else {
        try {
            parse_gemm_options("onednn", "fp32");
            ADD_FAILURE() << "onednn accepted without oneDNN";
        } catch (const error & e) {
            EXPECT_NE(std::string(e.what()).find("no oneDNN"), std::string::npos) << e.what();
        }
    }
    EXPECT_STREQ(gemm_backend_name(gemm_backend::automatic), "auto");
    EXPECT_STREQ(gemm_precision_name(gemm_precision::bf16), "bf16");
}

TEST(GemmBackend, AutoResolvesToARealBackend) {
    const gemm_options r = resolve_gemm_options({gemm_backend::automatic, gemm_precision::fp32});
    EXPECT_NE(r.backend, gemm_backend::automatic);
    if (!onednn_available()) {
        EXPECT_EQ(r.backend, gemm_backend::openblas);
    } else {
        EXPECT_EQ(r.backend, onednn_kernel_name(false).find("avx512") != std::string::npos ? gemm_backend::onednn : gemm_backend::openblas);
        EXPECT_EQ(resolve_gemm_options({gemm_backend::automatic, gemm_precision::bf16}).backend, gemm_backend::onednn);
    }
    const gemm_options named{gemm_backend::openblas, gemm_precision::fp32};
    EXPECT_EQ(resolve_gemm_options(named).backend, gemm_backend::openblas);
}

// Split over the pool, every backend gives the product within fp32 rounding of a double reference.
TEST(GemmBackend, PooledProductsMatchNaive) {
    thread_pool pool(2);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1, 1);
    const int M = 394, N = 160, K = 96;
    std::vector<float> A(size_t(M) * K), B(size_t(N) * K);
    for (auto & x : A) x = u(rng);
    for (auto & x : B) x = u(rng);
    std::vector<gemm_options> all{{gemm_backend::openblas, gemm_precision::fp32}};
    if (onednn_available()) all.push_back({gemm_backend::onednn, gemm_precision::fp32});
    for (const gemm_options & o : all) {
        std::vector<float> C(size_t(M) * N);
        gemm_run(o, pool, true, M, N, K, A.data(), nullptr, K, B.data(), nullptr, K, C.data(), N);
        double err = 0;
        for (int i = 0; i < M; ++i)
            for (int j = 0; j < N; ++j) {
                double s = 0;
                for (int k = 0; k < K; ++k) s += double(A[size_t(i) * K + k]) * B[size_t(j) * K + k];
                err = std::max(err, std::fabs(s - C[size_t(i) * N + j]));
            }
        EXPECT_LT(err, 2e-5) << gemm_backend_name(o.backend);
    }
}
