// A body that needs no file: tapered ellipsoids along the bones (thighs, shins, arms, spine, neck) and
// around the pelvis, chest, head, hands and feet, skinned to the 22 joints with weights that blend two
// joints across each joint, so elbows and knees bend smoothly. A plain mannequin for teaching visuals,
// and the body drawn when the default rigged mesh is not installed.
#pragma once
#include "engine/body/body-rig.h"

namespace mdmp::body {

// The rest pose is an adult of 1.75 m standing in a T-pose, metres, Y up, facing +Z, left at +X
// (the HumanML3D frame); pose_body scales it to the input's bone lengths.
body_rig procedural_body();

} // namespace mdmp::body
