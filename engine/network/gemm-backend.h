// Which GEMM library and precision the network runs on: OpenBLAS fp32 (gemm.h, always built) or
// oneDNN fp32/bf16 (gemm-onednn.h, when built with it). `automatic` is resolved per forward state by
// a fixed rule (no timing), so the same inputs give the same results on a machine.
#pragma once
#include "engine/core/thread-pool.h"
#include "engine/network/gemm-onednn.h"

#include <string>

namespace mdmp {

enum class gemm_backend { automatic, openblas, onednn };
enum class gemm_precision { fp32, bf16 };

struct gemm_options {
    gemm_backend backend = gemm_backend::openblas;
    gemm_precision precision = gemm_precision::fp32;
};

const char * gemm_backend_name(gemm_backend b);     // "auto", "openblas", "onednn"
const char * gemm_precision_name(gemm_precision p); // "fp32", "bf16"
// From the CLI/JSON spellings; throws (one line, naming `where`) on an unknown name or a choice this
// build cannot run (oneDNN absent; bf16 on OpenBLAS, which has no bf16 GEMM).
gemm_options parse_gemm_options(const std::string & backend, const std::string & precision, const char * where = "--gemm");
void check_gemm_options(const gemm_options & o, const char * where = "--gemm");

// What forward states get when the caller names nothing: OpenBLAS fp32, unless set otherwise
// (tests run their parity suites on each backend through this).
gemm_options default_gemm_options();
void set_default_gemm_options(const gemm_options & o);

// Resolves `automatic`: oneDNN when it runs AVX-512 kernels here (the faster library there at every
// shape the network uses, bench/run.sh), else OpenBLAS; bf16: oneDNN, the only bf16 backend.
gemm_options resolve_gemm_options(gemm_options o);

// One product in the calling thread on the chosen (resolved) backend. Ah: A already in bf16 (an
// activation rounded where it was made), Bw: B as a bf16 weight (converted at load); nullptr: none.
// With bf16 precision they are read instead of A or B; fp32 reads A and B.
void gemm_run(const gemm_options & o, bool trans_b, int M, int N, int K, const float * A, const bf16_t * Ah, int lda, const float * B,
              const bf16_weight * Bw, int ldb, float * C, int ldc, float beta = 0.0f);

// The same split by rows over the pool (as gemm(pool, ...) in gemm.h).
void gemm_run(const gemm_options & o, thread_pool & pool, bool trans_b, int M, int N, int K, const float * A, const bf16_t * Ah, int lda, const float * B,
              const bf16_weight * Bw, int ldb, float * C, int ldc, float beta = 0.0f);

} // namespace mdmp
