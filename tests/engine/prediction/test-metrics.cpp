// MPJPE by horizon (engine/prediction/metrics.h): horizons only where ground truth exists, golden values
// for known offsets.
#include "engine/prediction/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace mdmp;

TEST(Metrics, MpjpeByHorizonCountsOnlyExistingFrames) {
    const int R = 2, N = 196, G = 150, J = 22, P = 50;
    std::vector<float> pred(size_t(R) * N * J * 3, 0.0f), gt(size_t(G) * J * 3, 0.0f);
    for (size_t i = 0; i < pred.size(); i += 3) pred[i] = 0.1f; // 0.1 m off in x everywhere
    horizon_errors e = mpjpe_by_horizon(pred, R, N, gt, G, P, 20.0f);
    // Frames 60, 70, …, 140 exist in G = 150 → horizons 0.5 … 4.5 s.
    ASSERT_EQ(e.mpjpe_mm.size(), 9u);
    EXPECT_FLOAT_EQ(e.horizons_s.front(), 0.5f);
    EXPECT_FLOAT_EQ(e.horizons_s.back(), 4.5f);
    for (float m : e.mpjpe_mm) EXPECT_NEAR(m, 100.0f, 1e-3);
}

TEST(Metrics, MpjpeIsTheMeanEuclideanErrorOverRepetitionsAndJoints) {
    // Repetition 0 is off by (3, 4, 0) cm (5 cm), repetition 1 by 0 at joints < 11 and 12 cm in z elsewhere.
    const int R = 2, N = 80, G = 80, J = 22, P = 10;
    const float fps = 20;
    std::vector<float> pred(size_t(R) * N * J * 3, 0.0f), gt(size_t(G) * J * 3, 0.0f);
    for (int f = 0; f < G; ++f)
        for (int j = 0; j < J; ++j) {
            float * g = &gt[(size_t(f) * J + size_t(j)) * 3];
            g[0] = 0.01f * float(f), g[1] = 0.9f, g[2] = -0.02f * float(j); // any ground truth: errors are relative
            float * p0 = &pred[((size_t(0) * N + size_t(f)) * J + size_t(j)) * 3];
            float * p1 = &pred[((size_t(1) * N + size_t(f)) * J + size_t(j)) * 3];
            p0[0] = g[0] + 0.03f, p0[1] = g[1] + 0.04f, p0[2] = g[2];
            p1[0] = g[0], p1[1] = g[1], p1[2] = g[2] + (j < 11 ? 0.0f : 0.12f);
        }
    const horizon_errors e = mpjpe_by_horizon(pred, R, N, gt, G, P, fps);
    // Frames P + 10k < 80: horizons 0.5 .. 3.0 s (frame 70 is the last).
    ASSERT_EQ(e.horizons_s.size(), 6u);
    for (size_t k = 0; k < e.horizons_s.size(); ++k) EXPECT_FLOAT_EQ(e.horizons_s[k], 0.5f * float(k + 1));
    const double expect = 1000.0 * (22 * 0.05 + 11 * 0.12) / (2 * 22); // 55 mm
    for (float m : e.mpjpe_mm) EXPECT_NEAR(m, expect, 1e-2);
    // Shorter predictions than ground truth limit the horizons as well; a prefix at the end gives none.
    EXPECT_EQ(mpjpe_by_horizon(pred, R, N, gt, 41, P, fps).horizons_s.size(), 3u);
    EXPECT_TRUE(mpjpe_by_horizon(pred, R, N, gt, G, 75, fps).horizons_s.empty());
    // At another frame rate the horizon frames move: 0.5 s at 30 fps is frame P + 15.
    const horizon_errors e30 = mpjpe_by_horizon(pred, R, N, gt, G, P, 30.0f);
    ASSERT_EQ(e30.horizons_s.size(), 4u); // frames 25, 40, 55, 70
    EXPECT_NEAR(e30.mpjpe_mm[0], expect, 1e-2);
}
