// A posed body track written as files other tools open: glTF 2.0 binary (.glb: the bind-pose mesh skinned
// to 22 joint nodes, with one animation of their translations, rotations and scales; Blender imports it)
// and OBJ sequences (one posed mesh per frame). Written under temporary names renamed when complete.
#pragma once
#include "engine/body/body-rig.h"

#include <span>
#include <string>

namespace mdmp::body {

// xyz: [frames, 22, 3] metres. Throws mdmp::error naming the file.
void write_gltf_track(const std::string & path, const body_rig & rig, std::span<const float> xyz, int frames, double fps,
                      const std::string & name = "body");
// `pattern` holds one printf integer field (OUT_%04d.obj, frame numbers from 0) or names a folder
// (DIR/frame_0000.obj ...). Returns the number of files written.
int write_obj_sequence(const std::string & pattern, const body_rig & rig, std::span<const float> xyz, int frames);

} // namespace mdmp::body
