// Row-major GEMMs through oneDNN's matmul (fp32, and bf16 inputs with f32 accumulation and output).
// Debian's oneDNN 2.6 threads through OpenMP; every call here runs in the calling thread only (its
// OpenMP thread count is set to 1 on first use), and the engine's pool splits the work, as for
// OpenBLAS (gemm.h), so no OpenMP team ever competes with the pool for the cores.
// Without oneDNN at build time onednn_available() is false and the calls throw.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mdmp {

using bf16_t = uint16_t; // bfloat16 bits

bool onednn_available();

// C[M,N] = A[M,K] · op(B) + beta·C, op(B) = B[K,N] or, with trans_b, B[N,K]ᵀ; in the calling thread.
void onednn_sgemm(bool trans_b, int M, int N, int K, const float * A, int lda, const float * B, int ldb, float * C, int ldc, float beta = 0.0f);

// A weight matrix for bf16 products, converted once at load: B of C = A·op(B) (op(B) = B[K, N], or with
// trans_b B[N, K]ᵀ), rounded as to_bf16 and laid out as oneDNN's bf16 kernel reads B (blocks with pairs
// along K interleaved), so that no product reorders it; that layout depends on K, N and the CPU only.
// Without oneDNN in the build: plain, dense rows.
struct bf16_weight {
    bool trans_b = false;
    int K = 0, N = 0;
    bool packed = false;
    std::vector<bf16_t> data;
};
bf16_weight make_bf16_weight(bool trans_b, int K, int N, const float * B, int ldb);

// The same product with A and B rounded to bfloat16; f32 accumulation and output. A is given in f32 or
// already rounded (Ah: the same layout and lda, as to_bf16 rounds); B in f32 (ldb) or as a weight made
// for this trans_b, K and N (Bw), which is then read instead.
void onednn_gemm_bf16(bool trans_b, int M, int N, int K, const float * A, const bf16_t * Ah, int lda, const float * B, const bf16_weight * Bw,
                      int ldb, float * C, int ldc, float beta = 0.0f);

// Round to nearest even; NaN stays a (quiet) NaN, subnormals become signed zero (as AVX512-BF16's
// vcvtneps2bf16 rounds, which runs it where the CPU has it).
void to_bf16(const float * x, bf16_t * y, size_t n);
bf16_t round_to_bf16(float x); // the same rounding of one value, without the instruction
float bf16_to_float(bf16_t h);

// The implementation oneDNN picks for a 512³ product ("brg:avx512_core", ...), for benchmark records.
std::string onednn_kernel_name(bool bf16);
std::string onednn_version();

} // namespace mdmp
