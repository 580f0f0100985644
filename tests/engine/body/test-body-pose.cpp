// engine/body/body-pose.h: the rest pose reproduces the bind pose, a rigid motion of the joints moves the
// body rigidly, and on the real CMU and boxing clips of assimp-testmodels every posed bone starts and
// ends on the input joints within 1 cm (both bodies).
#include "engine/body/body-pose.h"
#include "engine/body/procedural-body.h"
#include "engine/body/rig-loader.h"
#include "engine/core/error.h"
#include "engine/motion/bvh.h"
#include "engine/motion/retarget.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace mdmp::body {
namespace {

constexpr int J = skeleton::n_joints;
const char * const bvh_clips[] = {"/usr/share/assimp/models/BVH/01_01.bvh", "/usr/share/assimp/models/BVH/01_03.bvh",
                                  "/usr/share/assimp/models/BVH/Boxing_Toes.bvh"};

std::vector<body_rig> rigs() {
    std::vector<body_rig> r{procedural_body()};
    if (have_rig_loader() && std::filesystem::exists(default_body_model)) r.push_back(load_body_rig(default_body_model, builtin_bone_map("bcn-epileptic")));
    return r;
}

std::vector<float> rest_xyz(const body_rig & rig) {
    std::vector<float> x;
    for (const vec3f & p : rig.rest_joints) x.insert(x.end(), p.begin(), p.end());
    return x;
}

float dist(const vec3f & a, const vec3f & b) { return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2])); }

TEST(BodyPose, RestPoseReproducesTheBindPose) {
    for (const body_rig & rig : rigs()) {
        const body_pose p = pose_body(rig, rest_xyz(rig));
        EXPECT_NEAR(p.scale, 1.0f, 1e-6f) << rig.name;
        for (int j = 0; j < J; ++j)
            for (int k = 0; k < 12; ++k) EXPECT_NEAR(p.skin[size_t(j)][size_t(k)], k % 5 == 0 ? 1.0f : 0.0f, 1e-5f) << rig.name << " joint " << j;
        const std::vector<vec3f> v = skin_vertices(rig, p);
        float worst = 0;
        for (size_t i = 0; i < v.size(); ++i) worst = std::max(worst, dist(v[i], rig.positions[i]));
        EXPECT_LT(worst, 1e-5f) << rig.name;
    }
}

TEST(BodyPose, RigidMotionOfTheJointsMovesTheBodyRigidly) {
    // Turned 70 degrees about Y, scaled 1.1, moved: every vertex goes where the same similarity takes it.
    const float c = std::cos(1.2217f), s = std::sin(1.2217f), k = 1.1f;
    auto move = [&](const vec3f & p) { return vec3f{k * (c * p[0] + s * p[2]) + 0.4f, k * p[1] - 0.2f, k * (-s * p[0] + c * p[2]) + 2.0f}; };
    for (const body_rig & rig : rigs()) {
        std::vector<float> x;
        for (const vec3f & p : rig.rest_joints) {
            const vec3f q = move(p);
            x.insert(x.end(), q.begin(), q.end());
        }
        const body_pose p = pose_body(rig, x);
        EXPECT_NEAR(p.scale, k, 1e-5f);
        const std::vector<vec3f> v = skin_vertices(rig, p);
        float worst = 0;
        for (size_t i = 0; i < v.size(); ++i) worst = std::max(worst, dist(v[i], move(rig.positions[i])));
        EXPECT_LT(worst, 1e-4f) << rig.name;
    }
}

TEST(BodyPose, BonesLandOnTheJointsOfRealClips) {
    size_t clips = 0;
    const auto all = rigs();
    for (const char * path : bvh_clips) {
        if (!std::filesystem::exists(path)) continue;
        ++clips;
        const bvh_motion m = read_bvh(path);
        const retargeted r = retarget_bvh(m, pick_joint_map(m, path), 20, path);
        for (const body_rig & rig : all) {
            float worst_origin = 0, worst_end = 0;
            for (int f = 0; f < r.frames; f += 3) {
                const std::span<const float> xyz(r.positions.data() + size_t(f) * J * 3, size_t(J) * 3);
                auto P = [&](int j) { return vec3f{xyz[size_t(j) * 3], xyz[size_t(j) * 3 + 1], xyz[size_t(j) * 3 + 2]}; };
                const body_pose p = pose_body(rig, xyz);
                std::array<int, J> children{};
                for (int j = 1; j < J; ++j) ++children[size_t(skeleton::parents[size_t(j)])];
                for (int j = 0; j < J; ++j) {
                    worst_origin = std::max(worst_origin, dist(transform(p.skin[size_t(j)], rig.rest_joints[size_t(j)]), P(j)));
                    const int par = skeleton::parents[size_t(j)];
                    // The far end of every bone whose joint has one child.
                    if (par >= 0 && children[size_t(par)] == 1)
                        worst_end = std::max(worst_end, dist(transform(p.skin[size_t(par)], rig.rest_joints[size_t(j)]), P(j)));
                }
            }
            EXPECT_LT(worst_origin, 0.01f) << rig.name << " on " << path;
            EXPECT_LT(worst_end, 0.01f) << rig.name << " on " << path;
        }
    }
    if (clips == 0) GTEST_SKIP() << "the BVH clips of Debian's assimp-testmodels are not installed (/usr/share/assimp/models/BVH)";
}

TEST(BodyPose, BadInputIsAnError) {
    const body_rig rig = procedural_body();
    std::vector<float> x = rest_xyz(rig);
    x.pop_back();
    EXPECT_THROW(pose_body(rig, x), mdmp::error);
    x = rest_xyz(rig);
    x[5] = std::nanf("");
    EXPECT_THROW(pose_body(rig, x), mdmp::error);
}

} // namespace
} // namespace mdmp::body
