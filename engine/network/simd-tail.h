// The AVX-512 mask of a row's last step: its first min(n, 16) lanes (none for n <= 0), so that a loop
// over a row of any length ends with one masked step instead of a scalar tail.
#pragma once
#if defined(__AVX512F__)
#include <immintrin.h>

#include <cstdint>

namespace mdmp {

inline __mmask16 tail_mask16(int64_t n) { return n >= 16 ? __mmask16(0xFFFF) : n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1); }

} // namespace mdmp
#endif
