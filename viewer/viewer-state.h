// The viewer's one state struct (Dear ImGui style: panels read and write it every frame; no other UI
// state exists). Plain data only: the window, GL and the engine thread live elsewhere
// (viewer/viewer.h, viewer/predict-session.h), so scripts and tests drive the same struct.
#pragma once
#include "engine/network/gemm-backend.h"
#include "engine/prediction/results.h"
#include "render/build-scene.h"
#include "render/scene.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mdmp::viewer {

// Frame-exact playback at the clip's rate (viewer/timeline.h advances it).
struct timeline_state {
    int frame = 0;             // the frame shown
    int frames = 0;            // of the clip (0: nothing loaded)
    int prefix = 0;            // first predicted frame (the observed | predicted boundary)
    float fps = 20;            // the clip's rate; real time at speed 1
    bool playing = true;
    float speed = 1;           // 0.1..4
    bool loop = true;
    int loop_begin = 0, loop_end = -1; // inclusive range played when loop is on; -1: the last frame
    double carry_s = 0;        // time not yet turned into frames (keeps playback exact at any speed)
};

enum class reps_shown { mean, one, all };

struct layer_state {
    bool gt = true;
    reps_shown reps = reps_shown::mean;   // the highlighted skeleton: the mean or repetition `rep`
    int rep = 0;
    bool faint_reps = true;               // every repetition drawn faint behind the highlighted one
    render::zone_stat zones = render::zone_stat::mode_divergence;
    float zone_scale = 2;                 // k in radius = k·σ
    std::shared_ptr<const zone_calibration> calibration; // mode-divergence zones calibrated instead (null: k·σ)
    std::vector<int> zone_joints;         // empty: the default set
    bool trails = true;
    int ghosts = 0;
    bool floor = true;
    bool text = true;                     // overlays in the 3D view
    render::body_mode body = render::body_mode::skeleton; // tracks as skeletons, body meshes or both
    float body_alpha = -1;                // -1: auto (render/body-scene.h)
    bool body_all_reps = false;           // a faint body for every repetition
    std::shared_ptr<const body::body_rig> body_rig; // loaded when a body is first shown (the default body)
};

enum class camera_preset { front, side, top, three_quarter };

// An orbit camera (polyscope's turntable): yaw about +Y, pitch, distance to the target.
struct camera_state {
    float yaw_deg = 35, pitch_deg = 18, distance_m = 6;
    render::vec3 target{0, 1, 0};
    float fov_y_deg = 40;
    bool follow_root = false;             // the target follows the (smoothed) root of the highlighted skeleton
    bool framed = false;                  // auto-framed once for the loaded clip (no jump on later updates)
    float scene_radius_m = 1;             // the clip's bounding radius, for near/far (set by framing)
    camera_preset preset = camera_preset::three_quarter; // the last preset applied (or asked for by reframe)
    bool reframe = false;                 // apply `preset` at the next update_camera (scripts, keys without a clip)
};

struct predict_state {
    std::string model_path;               // "": the built-in model
    std::string input_path;               // the motion the prediction starts from
    int prefix_start = 0;                 // first frame of the observed 2.5 s, on the input's timeline
    std::string text;
    float guidance = -1;                  // < 0: the model's
    int reps = 10;
    uint64_t seed = 10;
    gemm_precision precision = gemm_precision::fp32; // bf16: faster matrix products, opt-in (docs/benchmarks.md)
    bool running = false;
    int step = 0, steps = 0;              // progress of the running prediction
    bool live_x0 = true;                  // show each step's x̂0 while it is computed
    std::string error;                    // the last failure, one line ("": none)
};

// The recorded x̂0 of every step (results with steps): a slider from t = T-1 down to 0.
struct denoise_state {
    bool active = false;                  // the view shows step `step` instead of the final sample
    int step = 0;                         // index into steps_x0_xyz (0 = the first step, t = T-1)
    bool playing = false;
};

struct inspect_state {
    int joint = -1;                       // selected joint (-1: none)
    int hovered = -1;
};

struct viewer_state {
    std::string results_path;             // what was opened ("" : a prediction made in this session)
    std::optional<prediction_results> results;
    std::optional<prediction_results> live; // the running prediction's latest x̂0 (shown instead of results while set)
    timeline_state timeline;
    layer_state layers;
    camera_state camera;
    predict_state predict;
    denoise_state denoise;
    inspect_state inspect;
    bool show_ui = true;                  // panels drawn (off: the window shows exactly the 3D view)
    bool show_help = false;               // the keyboard-shortcut overlay
    std::string status;                   // one line at the bottom (last action, errors)
    std::vector<std::string> recent_files;
};

} // namespace mdmp::viewer
