// A skinned body that the 22 joints can pose: a triangle mesh in its bind pose, skinned (up to four
// weights per vertex) to the 22 joints of engine/motion/skeleton.h, and the rest position of each joint.
// Made from a rigged file with a bone map (engine/body/rig-loader.h) or from nothing (procedural-body.h).
//
//   body_rig rig = load_body_rig("/usr/share/assimp/models/X/BCN_Epileptic.X", default_bone_map());
//   body_pose p = pose_body(rig, joints);   // engine/body/body-pose.h: 22 skin matrices
//
// Every bone of the file follows one joint: the joint its map names, else the joint of its nearest mapped
// ancestor (fingers follow the wrist, the face the head), else the pelvis; so the vertices carry joint
// indices and a pose is 22 matrices whatever the rig's bone count.
#pragma once
#include "engine/motion/skeleton.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mdmp::body {

using vec3f = std::array<float, 3>;

struct body_rig {
    std::string name;         // "BCN_Epileptic" or "procedural"
    std::string source;       // the file, or "procedural"
    // Bind pose, in the rig's units and axes (the pose fit below makes units and facing irrelevant).
    std::array<vec3f, skeleton::n_joints> rest_joints{};
    std::vector<vec3f> positions, normals;
    std::vector<std::array<uint8_t, 4>> joints; // per vertex: joint indices (0..21)
    std::vector<std::array<float, 4>> weights;  // per vertex: summing to 1
    std::vector<uint32_t> indices;              // three per triangle, counter-clockwise seen from outside
    // The file's bones and the joint each follows (empty for the procedural body): for messages and exports.
    std::vector<std::string> bone_names;
    std::vector<int> bone_joint;
    float height() const; // extent along the rest pose's up (pelvis -> head direction)
};

// Throws mdmp::error naming the rig when a size or an index is off, a weight is negative or NaN.
void check_rig(const body_rig & rig);

} // namespace mdmp::body
