#include "engine/evaluation/calibration.h"
#include "engine/evaluation/coverage.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <random>

using namespace mdmp;
using namespace mdmp::test;

TEST(Calibration, ConformalQuantile) {
    std::vector<float> s = {10, 9, 8, 7, 6, 5, 4, 3, 2, 1};
    EXPECT_EQ(conformal_quantile(s, 0.9), 10); // ⌈11 · 0.9⌉ = 10th smallest
    EXPECT_EQ(conformal_quantile(s, 0.5), 6);  // ⌈5.5⌉ = 6th
    EXPECT_EQ(conformal_quantile(s, 0.95), 10); // past n: the largest
    EXPECT_THROW(conformal_quantile({}, 0.9), mdmp::error);
    EXPECT_THROW(conformal_quantile(s, 1.0), mdmp::error);
}

// The zones' σ is too small by a factor that grows with the horizon (as a model's spread can be):
// uncalibrated k = 2 covers less and less; the calibrated scale reaches the target on fresh data.
TEST(Calibration, ReachesItsTargetOnSyntheticData) {
    std::mt19937 rng(11);
    std::normal_distribution<float> n(0, 1);
    const std::vector<float> hs = {0.5f, 1.0f, 2.0f};
    auto draw = [&](int per_joint) {
        std::vector<std::vector<std::vector<float>>> s(hs.size(), std::vector<std::vector<float>>(22));
        for (size_t h = 0; h < hs.size(); ++h)
            for (int j = 0; j < 22; ++j)
                for (int i = 0; i < per_joint; ++i) {
                    const float true_sigma = 1.0f + float(h) + (j >= 20 ? 1.0f : 0.0f), zone_sigma = 1.0f;
                    const float g[3] = {true_sigma * n(rng), true_sigma * n(rng), true_sigma * n(rng)}, c[3] = {0, 0, 0};
                    s[h][size_t(j)].push_back(zone_score(g, c, zone_sigma));
                }
        return s;
    };
    const auto cal = draw(300), test = draw(2000);
    const zone_calibration z = fit_zone_calibration(cal, hs, 0.9);
    ASSERT_EQ(z.scale.size(), 4u);
    for (size_t h = 0; h < hs.size(); ++h) {
        size_t in = 0, all = 0, in2 = 0;
        for (int j = 0; j < 22; ++j)
            for (float v : test[h][size_t(j)]) {
                in += double(v) <= z.scale_at(hs[h], j);
                in2 += v <= 2.0f;
                ++all;
            }
        EXPECT_NEAR(double(in) / double(all), 0.9, 0.015) << "horizon " << hs[h];
        EXPECT_LT(double(in2) / double(all), 0.75) << "horizon " << hs[h]; // before calibration
    }
    // The scale grows with the horizon and is interpolated between horizons.
    EXPECT_GT(z.scale[0][2], z.scale[0][0]);
    EXPECT_NEAR(z.scale_at(0.75, 0), 0.5 * (z.scale[0][0] + z.scale[0][1]), 1e-9);
    EXPECT_EQ(z.scale_at(0.1, 0), z.scale[0][0]);
    EXPECT_EQ(z.scale_at(9.0, 0), z.scale[0][2]);
}

TEST(Calibration, FileRoundTripAndErrors) {
    temp_dir d;
    zone_calibration z;
    z.target = 0.9;
    z.calibrated_on = "cmu22:val";
    z.items = 12;
    z.model = "tiny";
    z.horizons_s = {0.5f, 1.0f};
    z.groups = default_joint_groups();
    for (size_t g = 0; g < z.groups.size(); ++g) z.scale.push_back({1.5 + double(g), 2.5 + double(g)});
    write_bytes(d.file("c.json"), encode_zone_calibration(z));
    const zone_calibration r = read_zone_calibration(d.file("c.json"));
    EXPECT_EQ(r.calibrated_on, "cmu22:val");
    EXPECT_EQ(r.label(), "90 % zone (calibrated on cmu22:val)");
    EXPECT_DOUBLE_EQ(r.scale_at(1.0, 20), 2.5 + 2); // the wrists are arms
    EXPECT_DOUBLE_EQ(r.scale_at(0.5, 0), 1.5);
    const std::vector<float> sigma(3 * 22, 0.1f);
    const auto radii = calibrated_radii(r, sigma, 3, 1, 2.0f); // frame 2 is 0.5 s after a 1-frame prefix
    EXPECT_NEAR(radii[2 * 22 + 0], 0.15, 1e-6);
    zone_calibration bad = z;
    bad.groups[0].joints = {1}; // the pelvis in no group, the left hip in two
    write_bytes(d.file("bad.json"), encode_zone_calibration(bad));
    expect_error([&] { read_zone_calibration(d.file("bad.json")); }, {"bad.json", "groups", "joint"});
    write_bytes(d.file("x.json"), "{\"format\": \"other\"}");
    expect_error([&] { read_zone_calibration(d.file("x.json")); }, {"x.json", "format"});
}
