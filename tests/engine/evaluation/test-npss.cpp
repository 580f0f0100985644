#include "engine/evaluation/npss.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <cmath>
#include <numbers>

using namespace mdmp;

TEST(Npss, IdenticalMotionsScoreZero) {
    std::vector<float> a(30 * 4);
    for (size_t i = 0; i < a.size(); ++i) a[i] = std::sin(0.3f * float(i)) + 0.1f * float(i % 4);
    EXPECT_NEAR(npss(a, a, 30, 4).value(), 0.0, 1e-12);
    std::vector<float> twice(a);
    for (float & v : twice) v *= 2; // the spectra are normalised: amplitude alone does not count
    EXPECT_NEAR(npss(a, twice, 30, 4).value(), 0.0, 1e-9);
}

TEST(Npss, OneFrequencyBinApart) {
    // 8 frames, dimension 0: cos at bin 1 (gt) against bin 2 (prediction). Normalised power: ½ at bins 1
    // and 7 against ½ at 2 and 6; the CDFs differ by ½ at k = 1 and k = 6: EMD = 1. Dimension 1 is zero
    // in the ground truth and has no weight.
    const int L = 8;
    std::vector<float> gt(L * 2, 0.0f), pred(L * 2, 0.0f);
    for (int t = 0; t < L; ++t) {
        gt[size_t(t) * 2] = std::cos(2 * std::numbers::pi_v<float> * t / L);
        pred[size_t(t) * 2] = std::cos(4 * std::numbers::pi_v<float> * t / L);
        pred[size_t(t) * 2 + 1] = 1.0f;
    }
    const npss_sum s = npss(gt, pred, L, 2);
    EXPECT_NEAR(s.value(), 1.0, 1e-6);
    EXPECT_NEAR(s.power, 2 * 16.0, 1e-4); // |X_1|² = |X_7|² = (L/2)²
    // Sums combine as the paper's power-weighted average over sequences.
    npss_sum t = s;
    t.add(npss(gt, gt, L, 2));
    EXPECT_NEAR(t.value(), 0.5, 1e-6);
    EXPECT_THROW(npss(gt, pred, L, 3), mdmp::error);
}
