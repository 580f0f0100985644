// 22-joint positions -> a BVH of the SMPL skeleton (rest pose from the mean bone lengths, rotations
// fitted per frame), for Blender and other mocap tools.
#pragma once
#include "engine/motion/bvh.h"

#include <span>

namespace mdmp {

// positions: [frames, 22, 3] metres, Y up. Joints named as in engine/skeleton.h; rotation channels
// Zrotation Yrotation Xrotation (R = Rz·Ry·Rx), root also Xposition Yposition Zposition.
bvh_motion bvh_from_positions(std::span<const float> positions, int frames, double fps);

} // namespace mdmp
