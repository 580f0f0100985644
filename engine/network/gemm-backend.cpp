#include "engine/network/gemm-backend.h"

#include "engine/core/error.h"
#include "engine/network/gemm.h"

#include <mutex>
#include <string>

namespace mdmp {

namespace {

std::mutex default_mu;
gemm_options default_opts;

} // namespace

const char * gemm_backend_name(gemm_backend b) {
    switch (b) {
    case gemm_backend::automatic: return "auto";
    case gemm_backend::openblas: return "openblas";
    case gemm_backend::onednn: return "onednn";
    }
    return "?";
}

const char * gemm_precision_name(gemm_precision p) { return p == gemm_precision::bf16 ? "bf16" : "fp32"; }

void check_gemm_options(const gemm_options & o, const char * where) {
    if (o.backend == gemm_backend::onednn && !onednn_available())
        fail("%s onednn: this build has no oneDNN (install libdnnl-dev and rebuild)", where);
    if (o.precision == gemm_precision::bf16) {
        if (o.backend == gemm_backend::openblas) fail("%s openblas: OpenBLAS has no bf16 GEMM here; use --gemm onednn or auto", where);
        if (!onednn_available()) fail("--precision bf16: needs oneDNN, which this build lacks (install libdnnl-dev and rebuild)");
    }
}

gemm_options parse_gemm_options(const std::string & backend, const std::string & precision, const char * where) {
    gemm_options o;
    if (backend == "auto") o.backend = gemm_backend::automatic;
    else if (backend == "openblas") o.backend = gemm_backend::openblas;
    else if (backend == "onednn") o.backend = gemm_backend::onednn;
    else fail("%s: unknown GEMM backend '%s' (auto, onednn, openblas)", where, backend.c_str());
    if (precision == "fp32") o.precision = gemm_precision::fp32;
    else if (precision == "bf16") o.precision = gemm_precision::bf16;
    else fail("--precision: unknown precision '%s' (fp32, bf16)", precision.c_str());
    check_gemm_options(o, where);
    return o;
}

gemm_options default_gemm_options() {
    std::lock_guard lock(default_mu);
    return default_opts;
}

void set_default_gemm_options(const gemm_options & o) {
    check_gemm_options(o, "default GEMM backend");
    std::lock_guard lock(default_mu);
    default_opts = o;
}

void gemm_run(const gemm_options & o, bool trans_b, int M, int N, int K, const float * A, const bf16_t * Ah, int lda, const float * B,
              const bf16_weight * Bh, int ldb, float * C, int ldc, float beta) {
    if (o.precision == gemm_precision::bf16) onednn_gemm_bf16(trans_b, M, N, K, A, Ah, lda, B, Bh, ldb, C, ldc, beta);
    else if (o.backend == gemm_backend::onednn) onednn_sgemm(trans_b, M, N, K, A, lda, B, ldb, C, ldc, beta);
    else gemm(trans_b, M, N, K, A, lda, B, ldb, C, ldc, beta);
}

void gemm_run(const gemm_options & o, thread_pool & pool, bool trans_b, int M, int N, int K, const float * A, const bf16_t * Ah, int lda, const float * B,
              const bf16_weight * Bh, int ldb, float * C, int ldc, float beta) {
    const double flops = 2.0 * M * N * K;
    if (pool.size() == 1 || flops < 4e6 || M < 64) {
        gemm_run(o, trans_b, M, N, K, A, Ah, lda, B, Bh, ldb, C, ldc, beta);
        return;
    }
    const int T = pool.size();
    pool.run(T, [&](int task, int) {
        // Row blocks rounded to multiples of 16 keep the kernels' panels full.
        const int b = int((int64_t(M) * task / T) & ~15LL);
        const int e = task + 1 == T ? M : int((int64_t(M) * (task + 1) / T) & ~15LL);
        if (e > b) gemm_run(o, trans_b, e - b, N, K, A + int64_t(b) * lda, Ah ? Ah + int64_t(b) * lda : nullptr, lda, B, Bh, ldb, C + int64_t(b) * ldc, ldc, beta);
    });
}

gemm_options resolve_gemm_options(gemm_options o) {
    if (o.backend != gemm_backend::automatic) return o;
    if (!onednn_available()) return {gemm_backend::openblas, o.precision};
    if (o.precision == gemm_precision::bf16) return {gemm_backend::onednn, o.precision};
    // oneDNN's AVX-512 brgemm kernels match or beat Debian's OpenBLAS at every shape of the network
    // (docs/benchmarks.md); on CPUs without them OpenBLAS stays. A rule, not a timing, so that the same
    // seed gives the same file on every run.
    static const bool avx512 = onednn_kernel_name(false).find("avx512") != std::string::npos;
    return {avx512 ? gemm_backend::onednn : gemm_backend::openblas, o.precision};
}

} // namespace mdmp
