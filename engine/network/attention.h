// Scaled dot-product attention of one (sample, head): out = softmax(scale · Q·Kᵀ) · V.
//
// On AVX-512 the three steps are fused. Kᵀ (and, in bf16, V) is packed once per head; then each block
// of 6 query rows gets its scores, softmax and V product while the block stays in L1, the V product
// divided by the softmax sum as it is stored. The products are register-blocked outer products
// (6 rows × up to 64 columns). bf16 rounds Q, K, V and the unnormalised probabilities to bfloat16 and
// accumulates in f32 (vdpbf16ps), as the bf16 GEMM backend rounds its inputs. Elsewhere (no AVX-512,
// head sizes not a multiple of 16, or 32 in bf16): two library GEMMs on the chosen backend and a row
// softmax.
#pragma once
#include "engine/network/gemm-backend.h"

#include <cstddef>

namespace mdmp {

// Floats of per-thread scratch attention_head needs (the caller keeps it 64-byte aligned, at the same
// phase for every thread, so a task's result does not depend on which thread ran it).
size_t attention_scratch_floats(int S, int hd);

// Whether the fused kernel runs for this precision and head size in this build.
bool attention_fused(gemm_precision p, int hd);

// q, k, v: rows of S × hd with row stride ld (the qkv buffer); out: S × hd with row stride ldo; scale > 0.
void attention_head(const gemm_options & o, int S, int hd, const float * q, const float * k, const float * v, int ld, float scale, float * out,
                    int ldo, float * scratch);

// The same with q, k, v already rounded to bfloat16 (as to_bf16 rounds; row stride ld), where the qkv
// product's epilogue wrote them so: the same result as attention_head in bf16 on the f32 rows. Only where
// attention_fused(bf16, hd) holds; elsewhere it throws.
void attention_head_bf16(int S, int hd, const bf16_t * q, const bf16_t * k, const bf16_t * v, int ld, float scale, float * out, int ldo,
                         float * scratch);
// And with the output rounded to bf16 as it is stored (the out projection's input).
void attention_head_bf16(int S, int hd, const bf16_t * q, const bf16_t * k, const bf16_t * v, int ld, float scale, bf16_t * out, int ldo,
                         float * scratch);

// The unfused path (two GEMMs on `o`'s backend and a row softmax), for tests and benchmarks.
void attention_head_unfused(const gemm_options & o, int S, int hd, const float * q, const float * k, const float * v, int ld, float scale,
                            float * out, int ldo, float * scratch);

} // namespace mdmp
