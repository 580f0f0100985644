#include "engine/evaluation/sparsification.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

using namespace mdmp;

TEST(Sparsification, PerfectAndReversedRanking) {
    std::vector<float> e(10), good(10), bad(10);
    for (int i = 0; i < 10; ++i) e[size_t(i)] = float(i + 1), good[size_t(i)] = 0.1f * float(i), bad[size_t(i)] = -float(i);
    const auto o = sparsify_oracle(e), g = sparsify(e, good), b = sparsify(e, bad);
    ASSERT_EQ(o.removed.size(), 10u);
    EXPECT_DOUBLE_EQ(o.removed[9], 0.9);
    EXPECT_DOUBLE_EQ(o.sum_share[0], 1.0);
    EXPECT_DOUBLE_EQ(o.mean_error[0], 5.5);
    EXPECT_DOUBLE_EQ(o.mean_error[9], 1.0);
    EXPECT_DOUBLE_EQ(area_between(g.removed, g.mean_error, o.mean_error), 0.0); // ranked as the oracle
    // Reversed: the kept k points are the largest errors; mean (11 + i)/2 against the oracle's (11 − i)/2,
    // so the gap is i at x = i/10 and the area ∫_0^0.9 10x dx = 4.05.
    EXPECT_DOUBLE_EQ(b.mean_error[3], 7.0);
    EXPECT_NEAR(area_between(b.removed, b.mean_error, o.mean_error), 4.05, 1e-12);
    // Upstream's normalised sums: gaps (0, 9, 16, 21, 24, 25, 24, 21, 16, 9)/55, trapezoids of width 0.1.
    EXPECT_NEAR(b.sum_share[1], 54.0 / 55, 1e-12);
    EXPECT_NEAR(area_between(b.removed, b.sum_share, o.sum_share), 0.1 * (165 - 4.5) / 55, 1e-12);
}

TEST(Sparsification, TiesKeepTheEarlierPointsAndSizesAreChecked) {
    const std::vector<float> e = {4, 1, 1, 1, 1, 1, 1, 1, 1, 1}, u(10, 0.5f);
    const auto c = sparsify(e, u);
    EXPECT_DOUBLE_EQ(c.mean_error[9], 4.0); // one kept: the first point
    EXPECT_THROW(sparsify(e, std::vector<float>(9)), mdmp::error);
    EXPECT_THROW(sparsify({}, {}), mdmp::error);
    // Fewer points than bins: the curve stops where nothing would be kept.
    const std::vector<float> three = {1, 2, 3};
    EXPECT_EQ(sparsify(three, three).removed.size(), 7u); // k = ⌊3·(10 − i)/10⌋ ≥ 1 for i ≤ 6
}
