#include "engine/network/gemm.h"
#include "engine/core/thread-pool.h"
#include "tests/test-util.h"

#include <atomic>
#include <random>

using namespace mdmp;
using namespace mdmp::test;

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
