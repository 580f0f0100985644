// The scenes of one output frame of a script: each panel's (its clip at the cue's frame, interpolated in
// slow motion, or a denoising step; its camera; its title, phase tag and MPJPE), the title bar's and the
// caption bar's (caption, legend, frame and time). Plain CPU work on render/build-scene.h; no GL.
//
//   panel_clip p = make_panel_clip(spec, results, "/panels/1");
//   scene s = panel_scene(p, spec, cue, camera, 640, 900);
#pragma once
#include "engine/prediction/results.h"
#include "render/build-scene.h"
#include "script/frame-cues.h"
#include "script/script.h"

#include <memory>
#include <string>

namespace mdmp::script {

// A panel's clip, with its scene options, and the clip of the denoising step last drawn.
struct panel_clip {
    int index = 0;                                // the panel's place in script::panels
    render::clip clip;
    render::scene_options opt;
    int step = -1, step_rep = -1;                 // the step clip below
    std::shared_ptr<const render::clip> step_clip{};
};

// The scene options of a panel (its tracks, zones, trails; no overlays: panel_scene adds its own).
render::scene_options panel_options(const panel_spec & p, int width, int height);
// Throws mdmp::error naming `where` (the panel's JSON pointer) when the results do not fit the panel.
// `calibration`: the panel's calibrated zones (null: k·σ).
panel_clip make_panel_clip(const panel_spec & p, int index, const prediction_results & r, const std::string & where, int width, int height,
                           std::shared_ptr<const zone_calibration> calibration = nullptr);

render::scene panel_scene(panel_clip & pc, const panel_spec & p, const frame_cue & cue, const render::camera_desc & camera);

// Linear blend of two scenes of the same structure (same skeletons and spheres); else `a`.
render::scene blend_scenes(const render::scene & a, const render::scene & b, float u);

render::scene title_bar_scene(const script & s);
// The legend names what the panels draw; frame and time are the cue's clip frame of `frames`.
render::scene caption_bar_scene(const script & s, const frame_cue & cue, int frames, float fps);

} // namespace mdmp::script
