#include "engine/network/gemm.h"
#include "engine/network/kernels.h"
#include "engine/core/thread-pool.h"
#include "test-util.h"

#include <atomic>
#include <random>

using namespace mdmp;
using namespace mdmp::test;

TEST(ThreadPool, RunsEveryTaskOnce) {
    thread_pool pool(2);
    for (int rep = 0; rep < 200; ++rep) {
        std::vector<std::atomic<int>> hits(37);
        pool.run(37, [&](int task, int thread) {
            EXPECT_LT(thread, 2);
            hits[size_t(task)]++;
        });
        for (auto & h : hits) ASSERT_EQ(h.load(), 1);
    }
    int64_t total = 0;
    std::atomic<int64_t> sum{0};
    pool.parallel_for(1000, 10, [&](int64_t b, int64_t e, int) {
        int64_t s = 0;
        for (int64_t i = b; i < e; ++i) s += i;
        sum += s;
    });
    for (int i = 0; i < 1000; ++i) total += i;
    EXPECT_EQ(sum.load(), total);
}

TEST(Gemm, ParallelMatchesNaiveDouble) {
    blas_use_caller_threads();
    thread_pool pool(2);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    for (auto [M, N, K, tb] : {std::tuple{394, 96, 64, true}, std::tuple{197, 33, 130, false}, std::tuple{5, 7, 3, true}, std::tuple{512, 263, 48, false}}) {
        std::vector<float> A(size_t(M) * K), B(size_t(N) * K), C(size_t(M) * N);
        for (auto & x : A) x = u(rng);
        for (auto & x : B) x = u(rng);
        gemm(pool, tb, M, N, K, A.data(), K, B.data(), tb ? K : N, C.data(), N);
        float err = 0;
        for (int i = 0; i < M; ++i)
            for (int j = 0; j < N; ++j) {
                double s = 0;
                for (int k = 0; k < K; ++k) s += double(A[size_t(i) * K + k]) * (tb ? B[size_t(j) * K + k] : B[size_t(k) * N + j]);
                err = std::max(err, float(std::fabs(s - C[size_t(i) * N + j])));
            }
        EXPECT_LT(err, 2e-5f) << M << "x" << N << "x" << K;
    }
}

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
