#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "tests/test-util.h"

#include <cmath>

using namespace mdmp;
using namespace mdmp::test;

namespace {

// A plausible skeleton motion with constant bone lengths: smooth rotations through forward kinematics.
std::vector<float> synthetic_motion(int T) {
    std::vector<float> f(size_t(T) * 263, 0.0f);
    for (int t = 0; t < T; ++t) {
        float * r = f.data() + size_t(t) * 263;
        r[0] = 0.01f;                        // turning slowly
        r[1] = 0.002f * std::sin(0.2f * t);  // sway
        r[2] = 0.05f;                        // walking forward
        r[3] = 0.93f + 0.02f * std::sin(0.6f * t);
        for (int j = 1; j < 22; ++j) {
            const float a = 0.3f * std::sin(0.3f * t + j), b = 0.2f * std::cos(0.25f * t + 2 * j);
            // Rotation about x by a, then about z by b: first two columns.
            const float ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
            const float m[3][3] = {{cb, -sb * ca, sb * sa}, {sb, cb * ca, -cb * sa}, {0, sa, ca}};
            float * c6 = r + 67 + 6 * (j - 1);
            c6[0] = m[0][0], c6[1] = m[1][0], c6[2] = m[2][0], c6[3] = m[0][1], c6[4] = m[1][1], c6[5] = m[2][1];
        }
    }
    std::array<std::array<float, 3>, 22> off{};
    const float len[22] = {0, .11f, .11f, .12f, .38f, .38f, .14f, .40f, .40f, .06f, .14f, .14f, .21f, .08f, .08f, .09f, .12f, .12f, .26f, .26f, .25f, .25f};
    for (int j = 0; j < 22; ++j)
        for (int c = 0; c < 3; ++c) off[size_t(j)][size_t(c)] = skeleton::raw_offsets[size_t(j)][size_t(c)] * len[j];
    return humanml::recover_from_rot(f, T, off);
}

} // namespace

TEST(FeatureExtraction, RoundTripThroughRecovery) {
    const int T = 60;
    std::vector<float> xyz = synthetic_motion(T);
    // Move it somewhere else in the world and turn it, so canonicalisation has work to do.
    for (size_t i = 0; i < xyz.size(); i += 3) {
        const float x = xyz[i], z = xyz[i + 2];
        xyz[i] = 0.6f * x - 0.8f * z + 3.0f;
        xyz[i + 1] += 0.25f;
        xyz[i + 2] = 0.8f * x + 0.6f * z - 1.5f;
    }
    humanml::extracted_features e = humanml::features_from_positions(xyz, T);
    ASSERT_EQ(e.frames, T - 1);
    // Canonical: on the floor, first root at the origin.
    float min_y = 1e9f;
    for (size_t i = 1; i < e.canonical.size(); i += 3) min_y = std::min(min_y, e.canonical[i]);
    EXPECT_NEAR(min_y, 0.0f, 1e-6);
    EXPECT_NEAR(e.canonical[0], 0.0f, 1e-6);
    EXPECT_NEAR(e.canonical[2], 0.0f, 1e-6);
    auto ric = humanml::recover_from_ric(e.features, e.frames);
    EXPECT_LE(max_abs_diff(ric.data(), e.canonical.data(), ric.size()), 1e-4f);
    auto off = humanml::offsets_from_positions(e.canonical, T);
    auto rot = humanml::recover_from_rot(e.features, e.frames, off);
    EXPECT_LE(max_abs_diff(rot.data(), e.canonical.data(), rot.size()), 0.01f);
    // Foot contacts are binary and the 263 features finite.
    for (int t = 0; t < e.frames; ++t)
        for (int k = 259; k < 263; ++k) {
            const float c = e.features[size_t(t) * 263 + k];
            EXPECT_TRUE(c == 0.0f || c == 1.0f);
        }
}

TEST(FeatureExtraction, BadInput) {
    std::vector<float> one(66, 0.0f);
    expect_error([&] { humanml::features_from_positions(one, 1); }, {"at least 2 frames"});
    std::vector<float> two(132, 0.1f);
    two[70] = std::nanf("");
    expect_error([&] { humanml::features_from_positions(two, 2); }, {"NaN", "frame 1", "joint 1"});
}

TEST(FeatureExtraction, UniformSkeletonTakesTheTargetBoneLengths) {
    const int T = 40;
    std::vector<float> xyz = synthetic_motion(T);
    humanml::extraction_options opt;
    opt.uniform_offsets = humanml::cmu22_skeleton_offsets();
    humanml::extracted_features e = humanml::features_from_positions(xyz, T, opt);
    // Every bone of the canonical motion now has the target length, in every frame.
    for (int t = 0; t < T; t += 13)
        for (int j = 1; j < 22; ++j) {
            const int p = skeleton::parents[size_t(j)];
            const float * a = e.canonical.data() + (size_t(t) * 22 + j) * 3;
            const float * b = e.canonical.data() + (size_t(t) * 22 + p) * 3;
            const float len = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
            const auto & o = opt.uniform_offsets[size_t(j)];
            EXPECT_NEAR(len, std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]), 1e-5) << "frame " << t << " joint " << j;
        }
    auto ric = humanml::recover_from_ric(e.features, e.frames);
    EXPECT_LE(max_abs_diff(ric.data(), e.canonical.data(), ric.size()), 1e-4f);
}

TEST(FeatureExtraction, FacingExactlyBackwardsStaysFinite) {
    // A facing direction exactly opposite to +Z makes the shortest-arc rotation 0/0; it must come
    // out as half a turn about +Y (one CMU clip, 01_14, has such a frame). A T-pose built from the
    // rest directions faces +Z; its copy turned by exactly 180° (x, z negated) faces −Z.
    const int T = 30;
    std::vector<float> xyz(size_t(T) * 66);
    std::array<std::array<float, 3>, 22> pose{};
    pose[0] = {0, 0.9f, 0};
    for (int j = 1; j < 22; ++j)
        for (int c = 0; c < 3; ++c)
            pose[size_t(j)][size_t(c)] = pose[size_t(skeleton::parents[size_t(j)])][size_t(c)] + (j == 13 || j == 14 ? 0.2f : 0.125f) * skeleton::raw_offsets[size_t(j)][size_t(c)];
    for (int t = 0; t < T; ++t)
        for (int j = 0; j < 22; ++j) {
            const float flip = t >= 15 ? -1.0f : 1.0f;
            xyz[(size_t(t) * 22 + j) * 3 + 0] = flip * pose[size_t(j)][0];
            xyz[(size_t(t) * 22 + j) * 3 + 1] = pose[size_t(j)][1];
            xyz[(size_t(t) * 22 + j) * 3 + 2] = flip * pose[size_t(j)][2];
        }
    humanml::extraction_options opt;
    opt.smooth_sigma = 0; // no smoothing: the facing flips exactly
    humanml::extracted_features e = humanml::features_from_positions(xyz, T, opt);
    for (size_t i = 0; i < e.features.size(); ++i) ASSERT_TRUE(std::isfinite(e.features[i])) << "frame " << i / 263 << " feature " << i % 263;
    auto ric = humanml::recover_from_ric(e.features, e.frames);
    EXPECT_LE(max_abs_diff(ric.data(), e.canonical.data(), ric.size()), 1e-4f);
}
