// The HumanML3D representation (engine/motion/humanml.h, humanml-features.h) against the numpy
// reference (tools/reference/make_humanml_fixtures.py): positions from features and back.
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "tests/test-util.h"

#include <cmath>

using namespace mdmp;
using namespace mdmp::test;

TEST(HumanML, RecoverFromRicMatchesReference) {
    safetensors_file g(fixture("humanml.golden.safetensors"));
    auto f = g.f32("features");
    const int T = int(g.get("features").shape[0]);
    auto xyz = humanml::recover_from_ric(f, T);
    auto ref = g.f32("ric_xyz");
    EXPECT_LE(max_abs_diff(xyz.data(), ref.data(), ref.size()), 1e-5f);
    // The round trip of the reference's feature extraction: the canonicalised input comes back.
    auto canon = g.f32("canonical");
    EXPECT_LE(max_abs_diff(xyz.data(), canon.data(), canon.size()), 1e-4f);
    auto rf = g.f32("random_features");
    const auto & s = g.get("random_features").shape;
    auto rref = g.f32("random_ric_xyz");
    for (int64_t b = 0; b < s[0]; ++b) {
        auto x = humanml::recover_from_ric({rf.data() + b * s[1] * 263, size_t(s[1] * 263)}, int(s[1]));
        EXPECT_LE(max_abs_diff(x.data(), rref.data() + b * s[1] * 66, x.size()), 1e-5f) << "clip " << b;
    }
    // Frame 0 starts at the origin facing +Z; root height is feature 3.
    EXPECT_EQ(xyz[0], 0.0f);
    EXPECT_EQ(xyz[2], 0.0f);
    EXPECT_EQ(xyz[1], f[3]);
}

TEST(HumanML, RecoverFromRotMatchesReference) {
    safetensors_file g(fixture("humanml.golden.safetensors"));
    auto f = g.f32("features");
    const int T = int(g.get("features").shape[0]);
    auto off = g.f32("rot_offsets", {22, 3});
    std::array<std::array<float, 3>, 22> o{};
    for (int j = 0; j < 22; ++j)
        for (int c = 0; c < 3; ++c) o[size_t(j)][size_t(c)] = off[size_t(j * 3 + c)];
    auto xyz = humanml::recover_from_rot(f, T, o);
    auto ref = g.f32("rot_xyz");
    EXPECT_LE(max_abs_diff(xyz.data(), ref.data(), ref.size()), 1e-4f);
    auto canon = g.f32("canonical");
    EXPECT_LE(max_abs_diff(xyz.data(), canon.data(), canon.size()), 0.01f); // within 1 cm
}

TEST(HumanML, FeatureExtractionMatchesReference) {
    safetensors_file g(fixture("humanml.golden.safetensors"));
    auto p = g.f32("positions");
    const int T = int(g.get("positions").shape[0]);
    humanml::extracted_features e = humanml::features_from_positions(p, T);
    auto ref = g.f32("features");
    ASSERT_EQ(e.features.size(), ref.size());
    EXPECT_LE(max_abs_diff(e.features.data(), ref.data(), ref.size()), 1e-4f);
    auto canon = g.f32("canonical");
    EXPECT_LE(max_abs_diff(e.canonical.data(), canon.data(), canon.size()), 1e-5f);
    humanml::extraction_options fixed;
    fixed.upstream_facing = false;
    auto ef = humanml::features_from_positions(p, T, fixed);
    auto ref_fixed = g.f32("features_ik_fixed");
    EXPECT_LE(max_abs_diff(ef.features.data(), ref_fixed.data(), ref_fixed.size()), 1e-4f);
}
