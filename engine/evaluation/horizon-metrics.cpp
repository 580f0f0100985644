#include "engine/evaluation/horizon-metrics.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mdmp {

namespace {

constexpr int J = skeleton::n_joints;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

double dist(const float * a, const float * b) {
    const double x = double(a[0]) - b[0], y = double(a[1]) - b[1], z = double(a[2]) - b[2];
    return std::sqrt(x * x + y * y + z * z);
}

} // namespace

int horizon_frame(int k, int prefix, float fps) { return prefix + int(std::lround(double(horizon_s(k)) * fps)); }

item_horizon_errors horizon_errors(std::span<const float> pred, int R, int N, std::span<const float> gt, int G, int P, float fps) {
    if (R < 1 || pred.size() != size_t(R) * N * J * 3) fail("horizon errors: expected [%d, %d, 22, 3] predictions, got %zu values", R, N, pred.size());
    if (gt.size() != size_t(G) * J * 3) fail("horizon errors: expected [%d, 22, 3] ground truth, got %zu values", G, gt.size());
    item_horizon_errors out;
    out.mean.fill(nan);
    out.best.fill(nan);
    out.mean_pose.fill(nan);
    out.root_relative.fill(nan);
    for (int k = 0; k < n_horizons; ++k) {
        const int f = horizon_frame(k, P, fps);
        if (f >= G || f >= N) continue;
        const float * g = gt.data() + size_t(f) * J * 3;
        double sum = 0, best = std::numeric_limits<double>::infinity(), rel = 0;
        std::array<double, J * 3> mean{};
        for (int r = 0; r < R; ++r) {
            const float * p = pred.data() + (size_t(r) * N + f) * J * 3;
            double e = 0;
            for (int j = 0; j < J; ++j) {
                e += dist(p + 3 * j, g + 3 * j);
                float pr[3], gr[3];
                for (int c = 0; c < 3; ++c) {
                    pr[c] = p[3 * j + c] - p[c];
                    gr[c] = g[3 * j + c] - g[c];
                    mean[size_t(3 * j + c)] += p[3 * j + c];
                }
                rel += dist(pr, gr);
            }
            sum += e;
            best = std::min(best, e);
        }
        double mp = 0;
        for (int j = 0; j < J; ++j) {
            const float m[3] = {float(mean[size_t(3 * j)] / R), float(mean[size_t(3 * j + 1)] / R), float(mean[size_t(3 * j + 2)] / R)};
            mp += dist(m, g + 3 * j);
        }
        out.mean[size_t(k)] = 1000.0 * sum / (double(R) * J);
        out.best[size_t(k)] = 1000.0 * best / J;
        out.mean_pose[size_t(k)] = 1000.0 * mp / J;
        out.root_relative[size_t(k)] = 1000.0 * rel / (double(R) * J);
    }
    return out;
}

static std::vector<float> baseline(std::span<const float> gt, int G, int P, int N, bool velocity) {
    if (P < 2 || G < P || gt.size() != size_t(G) * J * 3) fail("baseline: needs [G >= %d, 22, 3] ground truth with a prefix of at least 2 frames", P);
    std::vector<float> out(size_t(N) * J * 3);
    std::copy(gt.begin(), gt.begin() + ptrdiff_t(size_t(std::min(P, N)) * J * 3), out.begin());
    const float * last = gt.data() + size_t(P - 1) * J * 3;
    const float * prev = last - J * 3;
    for (int f = P; f < N; ++f)
        for (int i = 0; i < J * 3; ++i) out[size_t(f) * J * 3 + size_t(i)] = last[i] + (velocity ? float(f - P + 1) * (last[i] - prev[i]) : 0.0f);
    return out;
}

std::vector<float> zero_velocity_baseline(std::span<const float> gt, int G, int P, int N) { return baseline(gt, G, P, N, false); }
std::vector<float> constant_velocity_baseline(std::span<const float> gt, int G, int P, int N) { return baseline(gt, G, P, N, true); }

masked_mean masked_horizon_mean(std::span<const per_horizon> items) {
    masked_mean m;
    for (int k = 0; k < n_horizons; ++k) {
        double s = 0;
        int n = 0;
        for (const per_horizon & it : items)
            if (std::isfinite(it[size_t(k)])) s += it[size_t(k)], ++n;
        m.value[size_t(k)] = n ? s / n : nan;
        m.count[size_t(k)] = n;
    }
    return m;
}

per_horizon upstream_batch_mean(std::span<const per_horizon> items, std::span<const int> lengths, int P, float fps) {
    if (items.size() != lengths.size()) fail("upstream batch mean: %zu items but %zu lengths", items.size(), lengths.size());
    per_horizon out;
    out.fill(nan);
    for (int k = 0; k < n_horizons; ++k) {
        const int f = horizon_frame(k, P, fps);
        bool any = false;
        for (int len : lengths) any = any || len > f + 10;
        if (!any || items.empty()) continue;
        double s = 0;
        for (const per_horizon & it : items)
            if (std::isfinite(it[size_t(k)])) s += it[size_t(k)];
        out[size_t(k)] = s / double(items.size());
    }
    return out;
}

} // namespace mdmp
