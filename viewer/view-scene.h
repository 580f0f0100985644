// The 3D view of the viewer as a render::scene: build-scene's frame_scene at the timeline's frame with the
// layers of viewer_state::layers, then the viewer's own orbit camera (so the view never jumps when the
// clip changes). Also the clips of the denoising slider and of a live prediction's x̂0 snapshots.
//
//   render::scene_options o = scene_options_of(state, w, h);
//   render::clip c = render::prepare_clip(results_to_show(state), state.results_path, o);  // when results change
//   render::scene s = view_scene(state, c, w, h);
//   r.draw(s, {.framebuffer = 0, .width = w, .height = h});
#pragma once
#include "engine/prediction/results.h"
#include "render/build-scene.h"
#include "viewer/viewer-state.h"

#include <vector>

namespace mdmp::viewer {

// scene_options from the layers (reps mean/one/all, zones, scale, joints, trails, ghosts, text, gt), size.
// zones fall back to none when the results lack the chosen statistic's array (so a file opens anyway).
render::scene_options scene_options_of(const viewer_state & s, int width, int height);

// frame_scene at the timeline frame (clamped) with the viewer's camera and floor layer.
// `body`: the layers' body_rig as uploaded to the renderer that draws the scene (none: skeletons only).
render::scene view_scene(const viewer_state & s, const render::clip & c, int width, int height, render::body_mesh_handle body = {});

// The results with pred_xyz replaced by step k's x̂0 (steps_x0_xyz[k], k clamped to 0..steps-1);
// the results themselves when they hold no steps.
prediction_results clip_at_denoise_step(const prediction_results & r, int k);

// Results for a live snapshot: `base` (the input's GT, prefix, text, fps; its unc_* dropped when their
// shape does not fit) with pred_xyz = x0_xyz [reps, frames, 22, 3]. Throws mdmp::error on a size mismatch.
prediction_results results_from_snapshot(const prediction_results & base, const std::vector<float> & x0_xyz, int reps, int frames);

// What the view shows now: the denoise step when denoise.active, else the results. Precondition: results set.
prediction_results results_to_show(const viewer_state & s);

} // namespace mdmp::viewer
