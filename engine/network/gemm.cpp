#include "engine/network/gemm.h"

#include <cblas.h>
#include <mutex>

// OpenBLAS's pthread server; absent from its OpenMP and serial builds, hence weak.
extern "C" int blas_thread_shutdown_(void) __attribute__((weak));

namespace mdmp {

void blas_use_caller_threads() {
    static std::once_flag once;
    std::call_once(once, [] {
        openblas_set_num_threads(1);
        if (blas_thread_shutdown_) blas_thread_shutdown_();
    });
}

const char * blas_core_name() { return openblas_get_corename(); }

void gemm(bool trans_b, int M, int N, int K, const float * A, int lda, const float * B, int ldb, float * C, int ldc, float beta) {
    if (M <= 0 || N <= 0) return;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, trans_b ? CblasTrans : CblasNoTrans, M, N, K, 1.0f, A, lda, B, ldb, beta, C, ldc);
}

void gemm(thread_pool & pool, bool trans_b, int M, int N, int K, const float * A, int lda, const float * B, int ldb, float * C, int ldc,
          float beta) {
    // Small products are not worth a fork; row blocks of >= 32 keep the kernel's panels full.
    const double flops = 2.0 * M * N * K;
    if (pool.size() == 1 || flops < 4e6 || M < 64) {
        gemm(trans_b, M, N, K, A, lda, B, ldb, C, ldc, beta);
        return;
    }
    const int T = pool.size();
    pool.run(T, [&](int task, int) {
        // Row split rounded to multiples of 16.
        const int b = int((int64_t(M) * task / T) & ~15LL);
        const int e = task + 1 == T ? M : int((int64_t(M) * (task + 1) / T) & ~15LL);
        if (e > b) gemm(trans_b, e - b, N, K, A + int64_t(b) * lda, lda, B, ldb, C + int64_t(b) * ldc, ldc, beta);
    });
}

} // namespace mdmp
