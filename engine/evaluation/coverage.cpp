#include "engine/evaluation/coverage.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace mdmp {

float zone_score(const float * g, const float * c, float sigma) {
    const double x = double(g[0]) - c[0], y = double(g[1]) - c[1], z = double(g[2]) - c[2];
    const double d = std::sqrt(x * x + y * y + z * z);
    if (sigma > 0) return float(d / sigma);
    return d > 0 ? std::numeric_limits<float>::infinity() : 0.0f;
}

std::vector<float> zone_scores_at(std::span<const float> center, std::span<const float> sigma, std::span<const float> gt, int f) {
    const int J = skeleton::n_joints;
    if (f < 0 || size_t(f + 1) * J * 3 > center.size() || size_t(f + 1) * J > sigma.size() || size_t(f + 1) * J * 3 > gt.size())
        fail("zone scores: frame %d outside the prediction (%zu frames), its sigma or the ground truth (%zu frames)", f, center.size() / (J * 3),
             gt.size() / (J * 3));
    std::vector<float> s(J);
    for (int j = 0; j < J; ++j) {
        const size_t i = size_t(f) * J + size_t(j);
        s[size_t(j)] = zone_score(gt.data() + 3 * i, center.data() + 3 * i, sigma[i]);
    }
    return s;
}

double coverage(std::span<const float> scores, double k) {
    if (scores.empty()) return 0;
    size_t n = 0;
    for (float s : scores) n += double(s) <= k;
    return double(n) / double(scores.size());
}

double gaussian_zone_coverage(double k) {
    if (!(k > 0)) return 0;
    return std::erf(k / std::numbers::sqrt2) - std::sqrt(2.0 / std::numbers::pi) * k * std::exp(-0.5 * k * k);
}

} // namespace mdmp
