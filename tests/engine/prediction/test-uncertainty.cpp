#include "engine/motion/humanml.h"
#include "engine/prediction/uncertainty.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

TEST(Uncertainty, ModeDivergenceOfTwoRepetitions) {
    const int N = 3, J = 22;
    std::vector<float> p(2 * N * J * 3, 0.0f);
    // std of {a, b} (unbiased) = |a − b| / √2.
    p[0] = 1.0f;                            // rep 0, frame 0, joint 0, x
    p[size_t(N * J * 3) + 0] = 3.0f;        // rep 1
    p[(size_t(1) * J + 5) * 3 + 1] = -0.5f; // rep 0, frame 1, joint 5, y
    mode_divergence md = compute_mode_divergence(p, 2, N);
    EXPECT_NEAR(md.xyz[0], 2.0 / std::sqrt(2.0), 1e-6);
    EXPECT_NEAR(md.mean[0], 2.0 / std::sqrt(2.0) / 3.0, 1e-6);
    EXPECT_NEAR(md.xyz[(size_t(1) * J + 5) * 3 + 1], 0.5 / std::sqrt(2.0), 1e-6);
    EXPECT_EQ(md.xyz[3], 0.0f);
    expect_error([&] { compute_mode_divergence(p, 1, 2 * N); }, {"at least 2 repetitions"});
}

TEST(Uncertainty, JointMapUsesCorrectedIndices) {
    std::vector<float> v(263, 0.0f);
    for (int i : {0, 1, 2, 3}) v[size_t(i)] = 1.0f;
    v[193] = v[194] = v[195] = 10.0f; // root velocity (upstream wrongly read 189..191)
    v[189] = v[190] = v[191] = 1000.0f; // joint 21's 6D rotation components 2..4
    v[4] = 0.5f;                        // joint 1 ric x
    v[67 + 5] = 0.25f;                  // joint 1 rot6d last
    v[196 + 2] = 2.0f;                  // joint 1 velocity z
    v[259] = 99.0f;                     // foot contact: ignored
    auto j = humanml::features_to_joints(v, 1);
    EXPECT_FLOAT_EQ(j[0], 34.0f);
    EXPECT_FLOAT_EQ(j[1], 2.75f);
    EXPECT_FLOAT_EQ(j[21], 3000.0f);
    float total = 0;
    for (float x : j) total += x;
    EXPECT_FLOAT_EQ(total, 34.0f + 2.75f + 3000.0f);
}

TEST(Uncertainty, DenoisingSnapshotsAndPredictedVariance) {
    int snaps = 0;
    for (int t = 49; t >= 0; --t) snaps += denoising_fluctuation::is_snapshot(t);
    EXPECT_EQ(snaps, 10); // t = 19, 17, …, 1
    denoising_fluctuation f(1, 1, 263);
    std::vector<float> a(263, 1.0f), b(263, 3.0f);
    f.add(a);
    f.add(b);
    auto j = f.per_joint(); // unbiased variance of {1, 3} = 2 on every feature
    EXPECT_NEAR(j[0], 7 * 2.0, 1e-5);
    EXPECT_NEAR(j[5], 12 * 2.0, 1e-5);
    std::vector<float> lv(263, std::log(0.5f)), sd(263, 2.0f);
    auto pv = predicted_variance_per_joint(lv, 1, 1, sd);
    EXPECT_NEAR(pv[3], 12 * 0.5 * 4.0, 1e-4); // exp(log σ²)·std², 12 features per joint
}
