// Turns a results file into scenes: one per frame (videos, PNG sequences, stills) or one strip of
// keyframes. Pure CPU and deterministic; no GL.
//
//   clip c = prepare_clip(mdmp::read_results("r.npz"), "r.npz", opts);   // validates, frames the camera
//   scene s = frame_scene(c, opts, 60);
#pragma once
#include "engine/evaluation/calibration.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/results.h"
#include "render/body-scene.h"
#include "render/scene.h"

#include <memory>
#include <string>
#include <vector>

namespace mdmp::render {

// One frame of the 22-joint skeleton (engine/motion/skeleton.h), world space.
using pose_22 = std::array<vec3, skeleton::n_joints>;
// Colours of the kinematic chains, in skeleton::chains order (right leg, left leg, spine, right arm, left arm).
using chain_palette = std::array<rgba, skeleton::chains.size()>;

// A drawable 22-joint skeleton: skeleton::parents, each joint (and the bone from its parent) in the colour of
// the chain it ends (the pelvis in the spine's), contact shadows under the pelvis, ankles and feet.
skeleton_draw skeleton_22(const pose_22 & joints, const chain_palette & colors, float joint_radius_m = 0.035f,
                          float bone_radius_m = 0.022f, bool detailed = true);

enum class camera_mode { front, side, top, three_quarter, follow, orbit };
enum class zone_stat { mode_divergence, denoising, predicted_variance, none };

camera_mode parse_camera_mode(const std::string & s); // throws listing the known names
zone_stat parse_zone_stat(const std::string & s);
const char * name_of(camera_mode m);
const char * name_of(zone_stat z);

struct scene_options {
    int width = 1280, height = 720;        // pixels (for the camera's aspect ratio and text sizes)
    camera_mode camera = camera_mode::three_quarter;
    zone_stat zones = zone_stat::mode_divergence;
    float zone_scale = 2.0f;               // k in radius = k·σ (sqrt(u) for denoising/predicted_variance)
    // Mode-divergence zones scaled per horizon and joint group to a coverage (mdmp eval --calibrate)
    // instead of zone_scale; the legend then gives the calibration's label.
    std::shared_ptr<const zone_calibration> calibration{};
    std::vector<int> zone_joints;          // empty: skeleton::default_zone_joints
    int rep = -1;                          // highlighted repetition; -1: the mean over repetitions
    bool show_reps = true;                 // all repetitions, faint
    bool show_gt = true;
    bool show_highlight = true;            // the highlighted skeleton (mean or --rep), its trail and zones
    bool trails = true;                    // root trajectories on the floor
    bool highlight_outside = true;         // zone turns red when the GT joint lies outside it
    int ghosts = 0;                        // earlier frames drawn paler (stop-motion look)
    int ghost_step = 5;                    // frames between ghosts
    bool text = true;                      // overlays (title, time, phase tag, legend, MPJPE)
    body_options body;                     // skeletons, body meshes or both (render/body-scene.h)
};

// The results, checked, with per-frame derived data and the camera framing of the whole clip.
struct clip {
    std::string where;                     // file name for messages
    prediction_results r;
    int frames = 0;                        // frames drawn (pred_frames)
    float floor_y = 0;                     // min joint height over everything
    std::vector<float> mean_xyz;           // [N, 22, 3] mean over repetitions
    vec3 bound_center{};                   // bounding sphere of every joint (and zone) of the clip
    float bound_radius = 1;
    float max_pose_radius = 1;             // largest distance of a joint from its frame's root (xz) over the clip
    std::vector<float> zone_radii;         // [N, 22] calibrated zone radii, metres (empty: k·σ)
};

// Throws mdmp::error naming `where` and the field: zero-length clip, NaN joints, missing arrays for the
// chosen zones statistic, a --rep out of range.
clip prepare_clip(prediction_results r, const std::string & where, const scene_options & opt);

scene frame_scene(const clip & c, const scene_options & opt, int frame);
// N keyframes, evenly spaced, in one image; later poses drawn stronger (the paper's figures).
scene strip_scene(const clip & c, const scene_options & opt, int n_keyframes);

// The phase tag in the top-right corner: "observed | predicted" with the current phase's word bold on its
// colour (grey while observed, orange from the prefix frame on) and the other word dimmed.
inline constexpr const char * phase_tag_text = "observed | predicted";
text_overlay phase_tag(bool observed, float size_px);

// The framing parts of the cameras, for callers that place their own (scripted keyframes): the view
// direction of a preset (towards the camera), the distance at which a sphere of radius r fills the
// narrower field of view with a margin, and the smoothed root the follow camera aims at.
vec3 preset_direction(camera_mode m);
float fit_distance(float r, float fov_y_deg, float aspect);
vec3 follow_target(const clip & c, const scene_options & opt, int frame);

// The highlighted skeleton (mean or chosen repetition) at a frame.
pose_22 highlighted_joints(const clip & c, const scene_options & opt, int frame);
// Zone radius of joint j at a frame, metres (0 when zones are off).
float zone_radius(const clip & c, const scene_options & opt, int frame, int joint);
// MPJPE of the highlighted skeleton against GT at a frame, millimetres; < 0 when GT does not cover it.
float mpjpe_mm_at(const clip & c, const scene_options & opt, int frame);

} // namespace mdmp::render
