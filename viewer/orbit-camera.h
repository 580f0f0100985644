// The viewer's orbit camera (polyscope's turntable) over viewer_state::camera: yaw about +Y, pitch, distance
// to a target. Presets and auto-framing use render/build-scene.cpp's directions and distance rule, so the
// viewer's default view and its presets equal `mdmp render --camera X` for the same clip and aspect.
//
//   camera_state & c = state.camera;
//   update_camera(c, clip, float(w) / float(h), root_xyz, dt_s);      // each frame: framing, reframe, follow
//   if (dragging_left) orbit(c, dx_px, dy_px);  if (dragging_right) pan(c, dx_px, dy_px, h);
//   zoom(c, wheel_y);  if (key == '1') set_preset(c, camera_preset::front, clip, aspect);
//   follow_root(c, root_xyz, dt_s);                                      // each frame when c.follow_root
//   render::camera_desc desc = to_camera_desc(c);
//   int j = pick_joint(desc, aspect, joints, mx_ndc, my_ndc, 12.0f, h); // hovered joint or -1
#pragma once
#include "render/build-scene.h"
#include "viewer/viewer-state.h"

#include <vector>

namespace mdmp::viewer {

inline constexpr float max_pitch_deg = 89.5f;            // short of the poles (top preset is 88.85 deg)
inline constexpr float min_distance_m = 0.3f, max_distance_m = 200.0f;
inline constexpr float orbit_deg_per_px = 0.3f;

// Unit vector from the target towards the eye.
render::vec3 view_direction(const camera_state & c);
// Eye, target, an up orthogonal to the view (never degenerate), fov, near/far from the distance and
// camera_state::scene_radius_m (as build-scene's rule).
render::camera_desc to_camera_desc(const camera_state & c);

// Drag in pixels: right turns the view left about the target (yaw -= dx), up tilts down; pitch clamped.
void orbit(camera_state & c, float dx_px, float dy_px);
// Moves the target in the view plane so the point under the cursor follows it (scaled by distance and fov).
void pan(camera_state & c, float dx_px, float dy_px, int viewport_height_px);
// Wheel notches: each one multiplies the distance by 0.9 (in) or 1/0.9 (out); clamped.
void zoom(camera_state & c, float wheel_notches);

// build-scene's preset direction (front, side, top, three-quarter) as yaw/pitch.
void direction_to_angles(render::vec3 dir, float & yaw_deg, float & pitch_deg);
render::vec3 preset_direction(camera_preset p);
// Looks along the preset at the clip's bounding sphere at build-scene's fitting distance (sets framed).
void set_preset(camera_state & c, camera_preset p, const render::clip & clip, float aspect);
// The default view (three-quarter, as `mdmp render`): set_preset(three_quarter) once; marks framed.
void frame_clip(camera_state & c, const render::clip & clip, float aspect);
// Distance at which a sphere of radius r fills the narrower field of view with build-scene's 6 % margin.
float fit_distance(float radius_m, float fov_y_deg, float aspect);

// Follow-root smoothing: the target's x, z approach the root's with a 0.12-per-20-fps-frame rate
// (build-scene's follow camera), framerate independent; y is kept.
void follow_root(camera_state & c, render::vec3 root, double dt_s);

// Once per UI frame: frames the clip when !framed, applies `preset` when reframe, follows the root when
// follow_root (root: the highlighted skeleton's pelvis at the shown frame).
void update_camera(camera_state & c, const render::clip & clip, float aspect, render::vec3 root, double dt_s);

// The joint nearest the cursor within radius_px (pixels of a viewport viewport_height_px high), or -1.
// Cursor in NDC (x right, y up, -1..1). Joints behind the camera are skipped; ties go to the nearer one.
int pick_joint(const render::camera_desc & cam, float aspect, const std::vector<render::vec3> & joints, float mouse_x_ndc,
               float mouse_y_ndc, float radius_px, int viewport_height_px);

} // namespace mdmp::viewer
