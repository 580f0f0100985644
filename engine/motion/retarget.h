// BVH skeletons onto the 22 HumanML3D/SMPL joints: JSON joint maps, unit detection, 20 fps resampling.
#pragma once
#include "engine/core/frame-rate.h"
#include "engine/motion/bvh.h"
#include "engine/motion/skeleton.h"

#include <array>
#include <string>
#include <vector>

namespace mdmp {

struct joint_source {
    std::string a, b; // position = lerp(a, b, t); b empty: just a
    double t = 0;
};

struct joint_map {
    std::string name, description;
    double scale_to_m = 0; // 0: detect from the skeleton's height
    std::array<joint_source, skeleton::n_joints> joints;
};

joint_map parse_joint_map(const std::string & json_text, const std::string & where);
joint_map load_joint_map(const std::string & path);
// Maps shipped in the binary (assets/maps/*.json).
std::vector<joint_map> builtin_joint_maps();
// The first built-in map whose source joints all exist in the file; throws listing what is missing.
joint_map pick_joint_map(const bvh_motion & m, const std::string & where);

struct retargeted {
    int frames = 0;
    double fps = default_fps;
    double scale_to_m = 1;        // applied to the file's units
    std::string map_name;
    std::vector<float> positions; // [frames, 22, 3] metres, Y up
};

// Forward kinematics, joint map, metres, then linear resampling of positions to `fps` (0 = keep).
retargeted retarget_bvh(const bvh_motion & m, const joint_map & map, double fps, const std::string & where);

} // namespace mdmp
