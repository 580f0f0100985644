// Box–Muller normals from uniform pairs, bit for bit what the scalar expression gives with the C library:
//     r = sqrt(-2 log u1), th = 2π u2, out = float(r cos th), float(r sin th)
// With AVX-512 eight pairs run at once through log and sincos polynomials (fdlibm's, good to a few ulp of
// double). The result is rounded to float only where it could not round differently from the library's
// double: a value within 2^-40 (relative) of a float rounding boundary, and zero, go through the scalar
// expression instead (about 5 in 100,000 pairs). So the stream does not depend on the build or the CPU.
#pragma once
#include <cstdint>

namespace mdmp {

// The scalar expression (the reference): writes out[0] = r cos th and, if n > 1, out[1] = r sin th.
void box_muller_scalar(double u1, double u2, float * out, int n);

// out[2i] = r_i cos th_i, out[2i+1] = r_i sin th_i for the pairs (u1[i], u2[i]), n values in all
// (odd n: the last pair's sine is not written). u1 in (0, 1], u2 in [0, 1).
void box_muller(const double * u1, const double * u2, float * out, int64_t n);

// How many pairs of the last box_muller calls on this thread took the scalar path (tests, benchmarks).
int64_t box_muller_fallbacks();

} // namespace mdmp
