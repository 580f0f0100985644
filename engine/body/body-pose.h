// Posing a body from 22 joint positions by analytic inverse kinematics, no optimisation: each joint's
// world rotation swings the rig's rest bone onto the observed bone, turned first by its parent's, so the
// twist comes down from the pelvis (fitted to the hips and spine) and the chest (fitted to the neck and
// collars): engine/motion/joint-rotations.h's fit_world_rotations over the rig's rest pose. The body is
// scaled to the input (the ratio of the summed bone lengths) and each bone with one child is stretched
// along itself to the observed length, so both ends of every bone land on the input joints.
//
//   body_pose p = pose_body(rig, xyz);              // xyz: [22, 3] metres
//   std::vector<vec3f> v = skin_vertices(rig, p);   // linear blend skinning on the CPU (the GPU's reference)
#pragma once
#include "engine/body/body-rig.h"

#include <span>

namespace mdmp::body {

using mat34 = std::array<float, 12>; // row-major [A | t]: x' = A x + t

struct body_pose {
    std::array<mat34, skeleton::n_joints> skin{}; // rig bind space -> world, per joint
    float scale = 1;                              // the input's size over the rig's
    std::array<std::array<float, 9>, skeleton::n_joints> rotation{}; // world rotation from the rest pose, row-major
    std::array<float, skeleton::n_joints> stretch{};                  // along the bone (1: none)
};

// The frame of joint j in the rest pose, row-major: its y axis along the bone to its only child (the
// stretch axis), identity for the branching joints and the leaves. skin = T(P) R B diag(s, s k, s) B^T T(-rest),
// so a joint is a translation, a rotation R B and a per-axis scale (the glTF export's TRS).
std::array<float, 9> bone_frame(const body_rig & rig, int j);

// Throws mdmp::error when xyz is not [22, 3] finite values.
body_pose pose_body(const body_rig & rig, std::span<const float> xyz);
vec3f transform(const mat34 & m, const vec3f & p);
std::vector<vec3f> skin_vertices(const body_rig & rig, const body_pose & p);

} // namespace mdmp::body
