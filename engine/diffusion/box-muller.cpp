#include "engine/diffusion/box-muller.h"

#include <cmath>
#include <numbers>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace mdmp {

namespace {
thread_local int64_t fallbacks = 0;
}

void box_muller_scalar(double u1, double u2, float * out, int n) {
    const double r = std::sqrt(-2.0 * std::log(u1)), th = 2.0 * std::numbers::pi * u2;
    out[0] = float(r * std::cos(th));
    if (n > 1) out[1] = float(r * std::sin(th));
}

int64_t box_muller_fallbacks() { return fallbacks; }

#if defined(__AVX512F__)

namespace {

inline __m512d splat(double v) { return _mm512_set1_pd(v); }
inline __m512d fma(__m512d a, __m512d b, __m512d c) { return _mm512_fmadd_pd(a, b, c); }

// log(x) for x in [2^-53, 1]: fdlibm's e_log.c (x = 2^k (1 + f), f in [√2/2 - 1, √2 - 1], log(1 + f) from
// s = f / (2 + f) and a degree-14 polynomial in s), without its special cases, which these x never reach.
__m512d log8(__m512d x) {
    __m512d m = _mm512_getmant_pd(x, _MM_MANT_NORM_1_2, _MM_MANT_SIGN_zero); // [1, 2)
    __m512d k = _mm512_getexp_pd(x);
    const __mmask8 big = _mm512_cmp_pd_mask(m, splat(std::numbers::sqrt2), _CMP_GT_OQ);
    m = _mm512_mask_mul_pd(m, big, m, splat(0.5));
    k = _mm512_mask_add_pd(k, big, k, splat(1.0));
    const __m512d f = _mm512_sub_pd(m, splat(1.0)); // exact
    const __m512d s = _mm512_div_pd(f, _mm512_add_pd(f, splat(2.0)));
    const __m512d z = _mm512_mul_pd(s, s), w = _mm512_mul_pd(z, z);
    const __m512d t1 = _mm512_mul_pd(w, fma(w, fma(w, splat(1.531383769920937332e-01), splat(2.222219843214978396e-01)), splat(3.999999999940941908e-01)));
    const __m512d t2 = _mm512_mul_pd(
        z, fma(w, fma(w, fma(w, splat(1.479819860511658591e-01), splat(1.818357216161805012e-01)), splat(2.857142874366239149e-01)), splat(6.666666666666735130e-01)));
    const __m512d R = _mm512_add_pd(t2, t1);
    const __m512d hfsq = _mm512_mul_pd(splat(0.5), _mm512_mul_pd(f, f));
    // k ln2_hi - ((hfsq - (s (hfsq + R) + k ln2_lo)) - f)
    const __m512d inner = fma(k, splat(1.90821492927058770002e-10), _mm512_mul_pd(s, _mm512_add_pd(hfsq, R)));
    return fma(k, splat(6.93147180369123816490e-01), _mm512_sub_pd(f, _mm512_sub_pd(hfsq, inner)));
}

// sin and cos of th in [0, 2π): th - k π/2 with π/2 in three parts (fdlibm's pio2_1, pio2_2, pio2_3; k ≤ 4),
// then fdlibm's __kernel_sin and __kernel_cos on |y| ≤ π/4 and the quadrant.
void sincos8(__m512d th, __m512d & sn, __m512d & cs) {
    const __m512d k = _mm512_roundscale_pd(_mm512_mul_pd(th, splat(2.0 / std::numbers::pi)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    __m512d y = _mm512_fnmadd_pd(k, splat(1.57079632673412561417e+00), th);
    y = _mm512_fnmadd_pd(k, splat(6.07710050630396597660e-11), y);
    y = _mm512_fnmadd_pd(k, splat(2.02226624871116645580e-21), y);
    const __m512d z = _mm512_mul_pd(y, y);
    const __m512d ps = fma(z, fma(z, fma(z, fma(z, splat(1.58969099521155010221e-10), splat(-2.50507602534068634195e-08)), splat(2.75573137070700676789e-06)),
                                 splat(-1.98412698298579493134e-04)),
                           splat(8.33333333332248946124e-03));
    const __m512d s = fma(_mm512_mul_pd(z, y), fma(z, ps, splat(-1.66666666666666324348e-01)), y);
    const __m512d pc = fma(z, fma(z, fma(z, fma(z, fma(z, splat(-1.13596475577881948265e-11), splat(2.08757232129817482790e-09)), splat(-2.75573143513906633035e-07)),
                                         splat(2.48015872894767294178e-05)),
                                 splat(-1.38888888888741095749e-03)),
                           splat(4.16666666666666019037e-02));
    const __m512d c = fma(_mm512_mul_pd(z, z), pc, fma(splat(-0.5), z, splat(1.0)));
    const __mmask8 q1 = _mm512_cmp_pd_mask(k, splat(1.0), _CMP_EQ_OQ), q2 = _mm512_cmp_pd_mask(k, splat(2.0), _CMP_EQ_OQ),
                   q3 = _mm512_cmp_pd_mask(k, splat(3.0), _CMP_EQ_OQ);
    const __mmask8 swap = q1 | q3;
    sn = _mm512_mask_blend_pd(swap, s, c);
    cs = _mm512_mask_blend_pd(swap, c, s);
    const __m512i sign = _mm512_set1_epi64(int64_t(0x8000000000000000ull));
    sn = _mm512_castsi512_pd(_mm512_mask_xor_epi64(_mm512_castpd_si512(sn), q2 | q3, _mm512_castpd_si512(sn), sign));
    cs = _mm512_castsi512_pd(_mm512_mask_xor_epi64(_mm512_castpd_si512(cs), q1 | q2, _mm512_castpd_si512(cs), sign));
}

// Eight (cos, sin) values as floats interleaved: c0 s0 c1 s1 ...
inline __m512 interleave(__m512d c, __m512d s) {
    const __m512i idx = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
    return _mm512_permutex2var_ps(_mm512_castps256_ps512(_mm512_cvtpd_ps(c)), idx, _mm512_castps256_ps512(_mm512_cvtpd_ps(s)));
}

// Lanes (bits 2i, 2i + 1 for pair i) whose float could differ from the library expression's.
constexpr double tol = 0x1.0p-40;
inline __mmask16 unsure(__m512d pc, __m512d ps, __m512 f) {
    const __m512 hi = interleave(_mm512_mul_pd(pc, splat(1.0 + tol)), _mm512_mul_pd(ps, splat(1.0 + tol)));
    const __m512 lo = interleave(_mm512_mul_pd(pc, splat(1.0 - tol)), _mm512_mul_pd(ps, splat(1.0 - tol)));
    const __m512i fi = _mm512_castps_si512(f);
    return _mm512_cmpneq_epi32_mask(fi, _mm512_castps_si512(hi)) | _mm512_cmpneq_epi32_mask(fi, _mm512_castps_si512(lo)) |
           _mm512_cmp_ps_mask(f, _mm512_setzero_ps(), _CMP_EQ_OQ);
}

} // namespace

void box_muller(const double * u1, const double * u2, float * out, int64_t n) {
    const int64_t pairs = n / 2;
    int64_t i = 0;
    for (; i + 8 <= pairs; i += 8) {
        const __m512d r = _mm512_sqrt_pd(_mm512_mul_pd(splat(-2.0), log8(_mm512_loadu_pd(u1 + i))));
        __m512d sn, cs;
        sincos8(_mm512_mul_pd(splat(2.0 * std::numbers::pi), _mm512_loadu_pd(u2 + i)), sn, cs);
        const __m512d pc = _mm512_mul_pd(r, cs), ps = _mm512_mul_pd(r, sn);
        const __m512 f = interleave(pc, ps);
        _mm512_storeu_ps(out + 2 * i, f);
        for (__mmask16 m = unsure(pc, ps, f); m;) {
            const int p = __builtin_ctz(m) / 2;
            box_muller_scalar(u1[i + p], u2[i + p], out + 2 * (i + p), 2);
            m &= __mmask16(~(3u << (2 * p)));
            ++fallbacks;
        }
    }
    for (; 2 * i < n; ++i) box_muller_scalar(u1[i], u2[i], out + 2 * i, int(n - 2 * i));
}

#else

void box_muller(const double * u1, const double * u2, float * out, int64_t n) {
    for (int64_t i = 0; 2 * i < n; ++i) box_muller_scalar(u1[i], u2[i], out + 2 * i, int(n - 2 * i));
}

#endif

} // namespace mdmp
