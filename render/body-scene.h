// Bodies in scenes: how a render draws each track (skeleton, body mesh or both), the rig it poses, and the
// posed body_draw of a 22-joint pose (engine/body: analytic IK, 22 skinning matrices). No GL: the rig is
// uploaded once by the caller (renderer::upload_body_mesh(body_mesh_of(rig))) and its handle kept here.
#pragma once
#include "engine/body/body-rig.h"
#include "engine/motion/skeleton.h"
#include "render/scene.h"

#include <memory>
#include <string>

namespace mdmp::render {

enum class body_mode { skeleton, mesh, both };

body_mode parse_body_mode(const std::string & s); // throws listing the known names
const char * name_of(body_mode m);

struct body_options {
    body_mode mode = body_mode::skeleton;
    float alpha = -1;          // the bodies' opacity; -1: auto (1 for mesh, 0.45 for both, so the skeleton shows)
    bool all_reps = false;     // a body for every repetition (faint), else for the highlighted one only
    std::shared_ptr<const body::body_rig> rig; // null: skeletons only whatever the mode
    body_mesh_handle mesh;     // the rig as uploaded to the renderer that draws the scenes

    bool draws_bodies() const { return mode != body_mode::skeleton && rig && mesh.id != 0; }
    bool draws_skeletons() const { return !draws_bodies() || mode == body_mode::both; }
    float opacity() const { return alpha >= 0 ? alpha : mode == body_mode::both ? 0.45f : 1.0f; }
};

// Materials: ground truth, prediction, observed prefix, faint repetitions (alpha is the caller's).
inline constexpr rgba body_gt_color = {0.32f, 0.52f, 0.80f, 1};
inline constexpr rgba body_pred_color = {0.93f, 0.55f, 0.24f, 1};
inline constexpr rgba body_observed_color = {0.60f, 0.62f, 0.67f, 1};
inline constexpr rgba body_rep_color = {0.97f, 0.74f, 0.50f, 1};

body_mesh_data body_mesh_of(const body::body_rig & rig);
// The rig posed at 22 joints (world space, metres), in `color`.
body_draw posed_body(const body::body_rig & rig, body_mesh_handle mesh, const std::array<vec3, skeleton::n_joints> & joints, rgba color);

} // namespace mdmp::render
