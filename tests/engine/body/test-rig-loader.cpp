// engine/body/rig-loader.h: BCN_Epileptic.X through its bone map (the bones, the joints they follow,
// the weights), and the one-line errors: a file without a skin, a map naming a bone the file lacks.
#include "engine/body/rig-loader.h"
#include "engine/core/error.h"

#include "tests/test-util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>

namespace mdmp::body {
namespace {

std::string error_of(const std::function<void()> & f) {
    try {
        f();
    } catch (const mdmp::error & e) {
        return e.what();
    }
    return "";
}

bool have_default() { return have_rig_loader() && std::filesystem::exists(default_body_model); }

TEST(RigLoader, LoadsTheDefaultBodyWithItsBoneMap) {
    if (!have_default()) GTEST_SKIP() << default_body_model << " is not installed (Debian package assimp-testmodels) or the build lacks assimp";
    const body_rig r = load_body_rig(default_body_model);
    EXPECT_EQ(r.name, "BCN_Epileptic");
    EXPECT_EQ(r.indices.size(), 3u * 5126u);
    EXPECT_EQ(r.bone_names.size(), 54u);
    EXPECT_NEAR(r.height(), 1.82f, 0.02f);
    auto follows = [&](const std::string & bone) {
        const auto it = std::find(r.bone_names.begin(), r.bone_names.end(), bone);
        return it == r.bone_names.end() ? -2 : r.bone_joint[size_t(it - r.bone_names.begin())];
    };
    EXPECT_EQ(follows("B_Hip_Left"), skeleton::l_hip);
    EXPECT_EQ(follows("B_Finger2_Left"), skeleton::l_wrist);
    EXPECT_EQ(follows("B_Jaw"), skeleton::head);
    EXPECT_EQ(follows("B_Spine4"), skeleton::neck);
    EXPECT_EQ(follows("B_Root_Neck_H"), skeleton::neck);
    EXPECT_EQ(follows("B_Root_Pelvis_L"), skeleton::pelvis);
    // The rig's left is +X, its front +Z: the left hip at +X, the toes in front of the ankles.
    EXPECT_GT(r.rest_joints[skeleton::l_hip][0], 0.05f);
    EXPECT_GT(r.rest_joints[skeleton::l_foot][2], r.rest_joints[skeleton::l_ankle][2] + 0.1f);
    check_rig(r);
}

TEST(RigLoader, AMeshWithoutASkinIsAOneLineError) {
    if (!have_rig_loader()) GTEST_SKIP() << "the build lacks assimp (libassimp-dev)";
    const mdmp::test::temp_dir dir;
    const std::string path = dir.file("cube.obj");
    mdmp::test::write_bytes(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n");
    const std::string e = error_of([&] { load_body_rig(path); });
    EXPECT_NE(e.find(path + ": skin:"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(RigLoader, AMapNamingAMissingBoneNamesTheFileAndTheField) {
    if (!have_default()) GTEST_SKIP() << default_body_model << " is not installed (Debian package assimp-testmodels) or the build lacks assimp";
    bone_map m = builtin_bone_map("bcn-epileptic");
    m.bones[skeleton::l_knee] = "B_Knee_Nowhere";
    const std::string e = error_of([&] { load_body_rig(default_body_model, m); });
    EXPECT_NE(e.find(std::string(default_body_model) + ": bones.left_knee: bone 'B_Knee_Nowhere'"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(RigLoader, TheDefaultFallsBackOnlyWhenItIsMissing) {
    std::string note;
    EXPECT_EQ(open_body_rig("procedural", "", note).name, "procedural");
    EXPECT_TRUE(note.empty());
    const body_rig d = open_body_rig("", "", note);
    if (have_default()) {
        EXPECT_EQ(d.name, "BCN_Epileptic");
        EXPECT_TRUE(note.empty()) << note;
    } else {
        EXPECT_EQ(d.name, "procedural");
        EXPECT_NE(note.find("procedural"), std::string::npos) << note;
    }
    // A file the user names is never replaced.
    EXPECT_THROW(open_body_rig("/nonexistent/body.glb", "", note), mdmp::error);
}

} // namespace
} // namespace mdmp::body
