// Bone maps: which bone of a rigged mesh (glTF, FBX, X, DAE, ... with a skin) sits at each of the 22
// joints. JSON, like the joint maps of BVH files (docs/motion-formats.md):
//
//   {"name": "mixamo", "description": "...", "bones": {"pelvis": "mixamorig:Hips", "left_hip": ..., ...}}
//
// Every one of the 22 joint names needs a bone. The maps in assets/bodies/ are compiled in.
#pragma once
#include "engine/motion/skeleton.h"

#include <array>
#include <string>
#include <vector>

namespace mdmp::body {

struct bone_map {
    std::string name, description, where; // where: the file (or "built-in NAME") for messages
    std::array<std::string, skeleton::n_joints> bones;
};

// Throws mdmp::error "WHERE: bones: ..." naming the field.
bone_map parse_bone_map(const std::string & json_text, const std::string & where);
bone_map load_bone_map(const std::string & path);
std::vector<bone_map> builtin_bone_maps();
// The built-in map named `name` ("bcn-epileptic", "mixamo"); throws listing the known names.
bone_map builtin_bone_map(const std::string & name);

} // namespace mdmp::body
