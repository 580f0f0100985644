// Joint rotations fitted to 22-joint positions, relative to a rest skeleton: the fit behind the BVH
// export (engine/motion/bvh-export.h), and what skinning needs (a rest pose plus a rotation per joint).
//
//   joint_rotations r = rotations_from_positions(xyz, frames);   // xyz: [frames, 22, 3] metres, Y up
//   // forward kinematics: P[c] = P[j] + R_world[j] · offsets[c] for each child c of joint j
//   const joint_quat & q = r.world[size_t(f) * skeleton::n_joints + j];
//
// Each joint's rotation turns the rest offsets of its children onto the observed bones: exactly for a
// joint with one child (the smallest such rotation), best in the least-squares sense for the branching
// joints (pelvis, spine3: Kabsch over their children). A leaf keeps its parent's rotation (local identity).
#pragma once
#include "engine/motion/skeleton.h"

#include <array>
#include <span>
#include <vector>

namespace mdmp {

using joint_quat = std::array<double, 4>;  // w, x, y, z; unit, w >= 0
using joint_mat3 = std::array<double, 9>;  // rotation matrix, row-major

struct joint_rotations {
    int frames = 0;
    // Rest pose: each joint's offset from its parent (metres; [0] is zero): mean bone lengths along the
    // T-pose directions (skeleton::raw_offsets), except the children of the branching joints, which keep
    // the first frame's layout turned to face +Z.
    std::array<std::array<float, 3>, skeleton::n_joints> offsets{};
    std::vector<joint_quat> local;         // [frames * 22]: in the parent's frame (the root's: in the world)
    std::vector<joint_quat> world;         // [frames * 22]: world[j] = world[parent] · local[j]
    std::vector<joint_mat3> world_matrix;  // [frames * 22]: the fitted world rotations as matrices (exact)
};

// Throws mdmp::error when xyz does not hold [frames, 22, 3] values or frames < 1.
joint_rotations rotations_from_positions(std::span<const float> xyz, int frames);

// The world rotations of one frame ([22, 3] positions) that turn the given rest offsets onto its bones, by
// the rule above: the fit behind rotations_from_positions, for a rest pose of the caller's (a body rig's).
std::array<joint_mat3, skeleton::n_joints> fit_world_rotations(const std::array<std::array<float, 3>, skeleton::n_joints> & offsets,
                                                               std::span<const float> xyz);

// Hamilton product and rotation of a vector, for forward kinematics over the rest offsets.
joint_quat quat_multiply(const joint_quat & a, const joint_quat & b);
std::array<double, 3> quat_rotate(const joint_quat & q, const std::array<double, 3> & v);

} // namespace mdmp
