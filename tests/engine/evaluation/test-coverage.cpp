#include "engine/evaluation/coverage.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <cmath>
#include <random>

using namespace mdmp;

TEST(Coverage, GaussianFormula) {
    // The χ distribution with 3 degrees of freedom: P(‖e‖ ≤ kσ).
    EXPECT_NEAR(gaussian_zone_coverage(1), 0.198748, 1e-6);
    EXPECT_NEAR(gaussian_zone_coverage(2), 0.738536, 1e-6);
    EXPECT_NEAR(gaussian_zone_coverage(3), 0.970709, 1e-6);
    EXPECT_EQ(gaussian_zone_coverage(0), 0);
}

TEST(Coverage, ConstructedGaussianMatchesItsFormula) {
    std::mt19937 rng(3);
    const float sigma = 0.05f;
    std::normal_distribution<float> n(0, sigma);
    std::vector<float> scores;
    for (int i = 0; i < 200000; ++i) {
        const float c[3] = {1, 2, 3}, g[3] = {1 + n(rng), 2 + n(rng), 3 + n(rng)};
        scores.push_back(zone_score(g, c, sigma));
    }
    for (double k : {0.5, 1.0, 2.0, 3.0}) EXPECT_NEAR(coverage(scores, k), gaussian_zone_coverage(k), 0.004) << k;
}

TEST(Coverage, ScoresOfAFrame) {
    const int N = 2;
    std::vector<float> center(N * 22 * 3, 0.0f), gt(N * 22 * 3, 0.0f), sigma(N * 22, 0.1f);
    gt[(22 + 3) * 3 + 1] = 0.25f; // frame 1, joint 3: 2.5 σ away
    sigma[22 + 4] = 0;            // frame 1, joint 4: no spread, on the centre
    sigma[22 + 5] = 0;
    gt[(22 + 5) * 3] = 0.01f;     // joint 5: no spread, off the centre
    const auto s = zone_scores_at(center, sigma, gt, 1);
    EXPECT_FLOAT_EQ(s[3], 2.5f);
    EXPECT_EQ(s[4], 0.0f);
    EXPECT_TRUE(std::isinf(s[5]));
    EXPECT_DOUBLE_EQ(coverage(s, 2.0), 20.0 / 22);
    EXPECT_DOUBLE_EQ(coverage(s, 2.5), 21.0 / 22);
    EXPECT_THROW(zone_scores_at(center, sigma, gt, 2), mdmp::error);
}
