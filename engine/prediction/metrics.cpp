#include "engine/prediction/metrics.h"

#include "engine/motion/skeleton.h"

#include <cmath>

namespace mdmp {

horizon_errors mpjpe_by_horizon(std::span<const float> pred, int R, int N, std::span<const float> gt, int G, int P, float fps) {
    const int J = skeleton::n_joints;
    horizon_errors out;
    for (int k = 1; k <= 11; ++k) {
        const double h = 0.5 * k;
        const int f = P + int(std::lround(h * fps));
        if (f >= G || f >= N) break;
        double e = 0;
        for (int r = 0; r < R; ++r)
            for (int j = 0; j < J; ++j) {
                const float * p = pred.data() + ((size_t(r) * N + f) * J + j) * 3;
                const float * g = gt.data() + (size_t(f) * J + j) * 3;
                e += std::sqrt(double(p[0] - g[0]) * (p[0] - g[0]) + double(p[1] - g[1]) * (p[1] - g[1]) + double(p[2] - g[2]) * (p[2] - g[2]));
            }
        out.horizons_s.push_back(float(h));
        out.mpjpe_mm.push_back(float(1000.0 * e / (double(R) * J)));
    }
    return out;
}

} // namespace mdmp
