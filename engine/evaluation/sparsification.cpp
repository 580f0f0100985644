#include "engine/evaluation/sparsification.h"

#include "engine/core/error.h"

#include <algorithm>
#include <numeric>

namespace mdmp {

sparsification_curve sparsify(std::span<const float> e, std::span<const float> u, int bins) {
    const size_t n = e.size();
    if (n == 0 || u.size() != n) fail("sparsification: %zu errors and %zu uncertainties (need the same number, at least one)", n, u.size());
    if (bins < 1) fail("sparsification: %d bins", bins);
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return u[a] < u[b]; });
    // Prefix sums of the errors in order of increasing uncertainty: the kept points are a prefix.
    std::vector<double> prefix(n + 1, 0.0);
    for (size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + e[order[i]];
    const double total = prefix[n];
    sparsification_curve c;
    for (int i = 0; i < bins; ++i) {
        const size_t k = size_t(bins - i) * n / size_t(bins); // exact, where upstream's double product can round down
        if (k == 0) break;
        c.removed.push_back(double(i) / bins);
        c.sum_share.push_back(total > 0 ? prefix[k] / total : 0.0);
        c.mean_error.push_back(prefix[k] / double(k));
    }
    return c;
}

double area_between(std::span<const double> x, std::span<const double> c, std::span<const double> o) {
    if (c.size() != x.size() || o.size() != x.size()) fail("area between curves: %zu, %zu and %zu points", x.size(), c.size(), o.size());
    double a = 0;
    for (size_t i = 1; i < x.size(); ++i) a += 0.5 * (x[i] - x[i - 1]) * ((c[i] - o[i]) + (c[i - 1] - o[i - 1]));
    return a;
}

} // namespace mdmp
