#include "engine/evaluation/npss.h"

#include "engine/core/error.h"

#include <cmath>
#include <numbers>
#include <vector>

namespace mdmp {

namespace {

// |DFT|² of one strided sequence (L is at most a few hundred frames: the direct O(L²) sum is enough).
void power_spectrum(const float * x, int L, int stride, std::vector<double> & p) {
    p.assign(size_t(L), 0.0);
    for (int k = 0; k < L; ++k) {
        double re = 0, im = 0;
        for (int t = 0; t < L; ++t) {
            const double a = -2.0 * std::numbers::pi * double(k) * t / L;
            re += x[size_t(t) * stride] * std::cos(a);
            im += x[size_t(t) * stride] * std::sin(a);
        }
        p[size_t(k)] = re * re + im * im;
    }
}

} // namespace

npss_sum npss(std::span<const float> gt, std::span<const float> pred, int L, int D) {
    if (L < 1 || D < 1 || gt.size() != size_t(L) * D || pred.size() != gt.size())
        fail("NPSS: expected [%d, %d] ground truth and prediction, got %zu and %zu values", L, D, gt.size(), pred.size());
    npss_sum s;
    std::vector<double> pg, pp;
    for (int d = 0; d < D; ++d) {
        power_spectrum(gt.data() + d, L, D, pg);
        power_spectrum(pred.data() + d, L, D, pp);
        double tg = 0, tp = 0;
        for (int k = 0; k < L; ++k) tg += pg[size_t(k)], tp += pp[size_t(k)];
        if (!(tg > 0)) continue; // a dimension that is 0 throughout has no weight
        double cg = 0, cp = 0, emd = 0;
        for (int k = 0; k < L; ++k) {
            cg += pg[size_t(k)] / tg;
            cp += tp > 0 ? pp[size_t(k)] / tp : 0.0;
            emd += std::fabs(cp - cg);
        }
        s.weighted_emd += tg * emd;
        s.power += tg;
    }
    return s;
}

} // namespace mdmp
