// Row-major SGEMM through OpenBLAS. Parallel calls split rows across the engine's pool and call
// OpenBLAS single-threaded on each worker (one pool on the machine, no oversubscription).
#pragma once
#include "engine/core/thread-pool.h"

namespace mdmp {

// Forces OpenBLAS to run in the calling thread and stops the worker threads it started when it was loaded
// (they spin on a core for about 0.1 s first); called once by the engine before any GEMM, and by the CLI
// at start. A later multi-threaded OpenBLAS call starts its workers again.
void blas_use_caller_threads();
const char * blas_core_name();

// C[M,N] = A[M,K] · op(B) + beta·C;  op(B) = B[K,N] or, with trans_b, B[N,K]ᵀ (nn.Linear weights).
void gemm(bool trans_b, int M, int N, int K, const float * A, int lda, const float * B, int ldb, float * C, int ldc, float beta = 0.0f);

// Same, split over the pool's threads by row blocks.
void gemm(thread_pool & pool, bool trans_b, int M, int N, int K, const float * A, int lda, const float * B, int ldb, float * C, int ldc,
          float beta = 0.0f);

} // namespace mdmp
