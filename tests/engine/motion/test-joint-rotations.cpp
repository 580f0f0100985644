// Joint rotations fitted to positions (engine/motion/joint-rotations.h): identities at rest, a known
// rotation recovered, and forward kinematics over the rest offsets reproducing real motion's bones.
#include "engine/motion/bvh.h"
#include "engine/motion/joint-rotations.h"
#include "engine/motion/retarget.h"
#include "tests/test-util.h"

#include <cmath>
#include <filesystem>
#include <numbers>

using namespace mdmp;
using namespace mdmp::test;

namespace {

constexpr int J = skeleton::n_joints;
using vec = std::array<double, 3>;

double norm(const vec & v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
double angle(const vec & a, const vec & b) {
    const vec c{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    return std::atan2(norm(c), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}
double quat_distance(const joint_quat & a, const joint_quat & b) { // 0 when equal up to sign
    const double d = std::fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    return 2 * std::acos(std::min(1.0, d));
}

// The T-pose of skeleton::raw_offsets with bones of different lengths, pelvis at (0.1, 0.9, -0.2).
std::vector<float> t_pose() {
    std::vector<float> p(J * 3);
    p[0] = 0.1f, p[1] = 0.9f, p[2] = -0.2f;
    for (int j = 1; j < J; ++j) {
        const int par = skeleton::parents[size_t(j)];
        const float len = 0.08f + 0.015f * float(j);
        for (int c = 0; c < 3; ++c) p[size_t(j) * 3 + size_t(c)] = p[size_t(par) * 3 + size_t(c)] + len * skeleton::raw_offsets[size_t(j)][size_t(c)];
    }
    return p;
}

// Every joint turned by q about the pelvis.
std::vector<float> rotated(const std::vector<float> & p, const joint_quat & q) {
    std::vector<float> out(p.size());
    for (int j = 0; j < J; ++j) {
        const vec d{p[size_t(j) * 3] - p[0], p[size_t(j) * 3 + 1] - p[1], p[size_t(j) * 3 + 2] - p[2]};
        const vec r = quat_rotate(q, d);
        for (int c = 0; c < 3; ++c) out[size_t(j) * 3 + size_t(c)] = float(p[size_t(c)] + r[size_t(c)]);
    }
    return out;
}

} // namespace

TEST(JointRotations, RestPoseGivesIdentities) {
    const std::vector<float> p = t_pose();
    const joint_rotations r = rotations_from_positions(p, 1);
    ASSERT_EQ(r.local.size(), size_t(J));
    for (int j = 0; j < J; ++j) {
        EXPECT_LT(quat_distance(r.local[size_t(j)], {1, 0, 0, 0}), 1e-6) << skeleton::names[size_t(j)];
        EXPECT_LT(quat_distance(r.world[size_t(j)], {1, 0, 0, 0}), 1e-6) << skeleton::names[size_t(j)];
        if (j == 0) continue;
        const int par = skeleton::parents[size_t(j)];
        for (int c = 0; c < 3; ++c) // the rest offsets are the pose's own bones
            EXPECT_NEAR(r.offsets[size_t(j)][size_t(c)], p[size_t(j) * 3 + size_t(c)] - p[size_t(par) * 3 + size_t(c)], 1e-6);
    }
}

TEST(JointRotations, RecoversAKnownRotation) {
    // Frame 0 at rest, frame 1 the whole body turned 40° about an oblique axis: every world rotation is
    // that turn, the root's local rotation too, every other local rotation the identity.
    const double half = 40.0 / 180.0 * std::numbers::pi / 2, s = std::sin(half) / std::sqrt(3.0);
    const joint_quat q{std::cos(half), s, -s, s};
    std::vector<float> p = t_pose();
    const std::vector<float> turned = rotated(p, q);
    p.insert(p.end(), turned.begin(), turned.end());
    const joint_rotations r = rotations_from_positions(p, 2);
    for (int j = 0; j < J; ++j) {
        EXPECT_LT(quat_distance(r.world[size_t(J + j)], q), 1e-5) << skeleton::names[size_t(j)];
        EXPECT_LT(quat_distance(r.local[size_t(J + j)], j == 0 ? q : joint_quat{1, 0, 0, 0}), 1e-5) << skeleton::names[size_t(j)];
        EXPECT_GE(r.world[size_t(J + j)][0], 0.0) << "canonical sign";
    }
}

TEST(JointRotations, ForwardKinematicsReproducesRealMotion) {
    const std::string path = "/usr/share/assimp/models/BVH/01_01.bvh";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "Debian's assimp-testmodels is not installed (scripts/install-deps.sh)";
    const bvh_motion m = read_bvh(path);
    const retargeted rt = retarget_bvh(m, pick_joint_map(m, "01_01.bvh"), 20.0, "01_01.bvh");
    const joint_rotations r = rotations_from_positions(rt.positions, rt.frames);
    ASSERT_EQ(r.world.size(), size_t(rt.frames) * J);
    double worst_single = 0, worst_branch = 0, worst_unit = 0, worst_chain = 0;
    for (int f = 0; f < rt.frames; ++f) {
        const float * P = rt.positions.data() + size_t(f) * J * 3;
        for (int j = 0; j < J; ++j) {
            const joint_quat & w = r.world[size_t(f) * J + size_t(j)];
            const joint_quat & l = r.local[size_t(f) * J + size_t(j)];
            for (const joint_quat * q : {&w, &l})
                worst_unit = std::max(worst_unit, std::fabs(std::sqrt((*q)[0] * (*q)[0] + (*q)[1] * (*q)[1] + (*q)[2] * (*q)[2] + (*q)[3] * (*q)[3]) - 1));
            const int par = skeleton::parents[size_t(j)];
            const joint_quat chained = par < 0 ? l : quat_multiply(r.world[size_t(f) * J + size_t(par)], l);
            worst_chain = std::max(worst_chain, quat_distance(chained, w));
            if (par < 0) continue;
            // The bone par -> j: the parent's world rotation applied to j's rest offset.
            const joint_quat & wp = r.world[size_t(f) * J + size_t(par)];
            const vec bone = quat_rotate(wp, {r.offsets[size_t(j)][0], r.offsets[size_t(j)][1], r.offsets[size_t(j)][2]});
            const vec obs{double(P[j * 3]) - P[par * 3], double(P[j * 3 + 1]) - P[par * 3 + 1], double(P[j * 3 + 2]) - P[par * 3 + 2]};
            const bool branch = skeleton::parents[size_t(j)] == skeleton::pelvis || skeleton::parents[size_t(j)] == skeleton::spine3;
            double & worst = branch ? worst_branch : worst_single;
            worst = std::max(worst, angle(bone, obs));
        }
    }
    std::printf("[ fit      ] %d frames: bone direction error %.2e rad (one-child joints), %.3f rad (pelvis, spine3 children, least squares)\n",
                rt.frames, worst_single, worst_branch);
    EXPECT_LT(worst_unit, 1e-9) << "unit quaternions";
    EXPECT_LT(worst_chain, 1e-6) << "world = world[parent] * local";
    EXPECT_LT(worst_single, 1e-4) << "one-child joints reproduce their bone exactly";
    EXPECT_LT(worst_branch, 0.5) << "branching joints: a best fit of a rigid layout";
}

TEST(JointRotations, RejectsTheWrongShape) {
    const std::vector<float> p(J * 3 - 1);
    expect_error([&] { rotations_from_positions(p, 1); }, {"joint rotations", "[frames, 22, 3]", "65 values"});
    expect_error([&] { rotations_from_positions({}, 0); }, {"joint rotations", "0 frames"});
}
