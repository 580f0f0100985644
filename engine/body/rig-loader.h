// Rigged meshes read with assimp (any format it imports that carries a skin: glTF, FBX, X, DAE, ...),
// turned into a body_rig by a bone map; and the choice of the body a render draws.
#pragma once
#include "engine/body/body-rig.h"
#include "engine/body/bone-map.h"

#include <string>

namespace mdmp::body {

// Debian's assimp-testmodels: a skinned adult male, 3613 vertices, 54 bones (BSD-3).
inline constexpr const char * default_body_model = "/usr/share/assimp/models/X/BCN_Epileptic.X";

// False when the build has no assimp (libassimp-dev): only the procedural body is there then.
bool have_rig_loader();

// Throws mdmp::error with one line naming the file and the field: unreadable, no skin ("FILE: skin: ..."),
// a bone the map names that the file lacks ("FILE: bones.left_hip: ...").
body_rig load_body_rig(const std::string & path, const bone_map & map);
// The same with the first built-in map whose bones the file has all (the error lists what each lacks).
body_rig load_body_rig(const std::string & path);

// What `--body-model` names: "procedural", a file, or "" for the default (BCN_Epileptic.X, or the
// procedural body with `note` saying why when the file or assimp is missing). bone_map_path "" picks a
// built-in map. Errors of a file the caller named are thrown, never replaced by the procedural body.
body_rig open_body_rig(const std::string & model, const std::string & bone_map_path, std::string & note);

} // namespace mdmp::body
