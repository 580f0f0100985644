// A render script as plain data: the inputs (results files, motion files, predictions to run first), the
// panels and their layout, the cameras, one shared timeline of directives, the overlays and the outputs.
// script/script-json.h reads one from JSON with every check, naming the JSON pointer of a bad field;
// docs/script-format.md describes the format and docs/script.schema.json is its JSON Schema.
#pragma once
#include "render/build-scene.h"
#include "render/canvas.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mdmp::script {

// A prediction the script runs (on the engine) before it renders; cached by its parameters.
struct predict_spec {
    std::string model{};                  // a model file, or "" / "builtin"
    std::string input{};                  // the observed motion (.bvh, .npy, .npz), resolved against the script's folder
    std::optional<double> start_s{}, duration_s{}; // where the observed motion starts in the file, and how much of it
    std::string map{};                    // BVH joint map ("": the built-in map that fits)
    bool uniform_skeleton = false;
    std::string text{};                   // "" with the text masked (motion only)
    float guidance = -1;                // < 0: the model's default
    int reps = 10;
    uint64_t seed = 10;
    bool keep_steps = false;            // set when a denoise directive needs this input's x̂0 per step
};

struct input_spec {
    enum class kind { results, motion, predict };
    std::string name{};                   // its key in /inputs
    kind what = kind::results;
    std::string path{};                   // results or motion file (resolved)
    std::optional<double> start_s{}, duration_s{}; // motion files: trim
    std::string map{};                    // motion files: BVH joint map
    predict_spec predict;
};

// What a panel draws of its input. The observed part is drawn from the ground truth while it lasts.
struct track_set {
    bool gt = false;                    // the ground truth after the prefix
    bool reps = false;                  // every repetition, faint
    int highlight = -2;                 // -2: none, -1: the mean of the repetitions, k: repetition k
};

struct camera_keyframe {
    double t = 0;                       // seconds of the output video
    std::optional<float> azimuth_deg{}, elevation_deg{}; // around +Y from +Z (front); above the floor
    std::optional<float> distance_m{};    // from the target; unset: the distance that frames the clip
    std::optional<render::vec3> target{}; // unset: the clip's centre (or the followed root)
};

struct camera_spec {
    render::camera_mode preset = render::camera_mode::three_quarter;
    float fov_deg = 40;
    std::vector<camera_keyframe> keyframes{}; // sorted by t; empty: the preset alone
    bool smooth = true;                 // smoothstep between keyframes; false: linear
};

struct panel_spec {
    std::string input{};                  // a key of /inputs
    std::string title{};                  // "" : none
    track_set tracks;
    render::zone_stat zones = render::zone_stat::mode_divergence;
    bool zones_given = false;           // "zones" was in the panel (a motion input then is an error)
    float zone_scale = 2;
    std::vector<int> zone_joints{};       // empty: the default joints
    std::string calibration{};            // calibrated zones (mdmp eval --calibrate), resolved against the script's folder
    std::string calibration_label{};      // its legend ("90 % zone (calibrated on cmu22:val)"), set when the file is read
    bool mpjpe = true, phase = true, trails = true, outside = true;
    int ghosts = 0, ghost_step = 5;
    // Bodies (render/body-scene.h): "body": "mesh" or {"mode", "model", "bone-map", "alpha", "reps"}.
    render::body_mode body = render::body_mode::skeleton;
    std::string body_model{}, bone_map{}; // resolved against the script's folder ("procedural": no file)
    float body_alpha = -1;                // -1: auto
    bool body_all_reps = false;
    int camera = 0;                     // index into script::cameras (linked panels share one)
};

struct directive {
    enum class kind { play, hold, denoise };
    kind what = kind::play;
    int from = 0, to = -1;              // play: clip frames, inclusive (-1: the last frame)
    double speed = 1;                   // play: clip frames per output frame
    int frames = 0;                     // hold: output frames (or, when 0, `seconds` of the video)
    double seconds = 0;
    int panel = 0;                      // denoise: the panel whose input is denoised
    int frame = -1;                     // denoise: the clip frame shown (-1: the current one)
    int rep = 0;                        // denoise: the repetition followed
    int frames_per_step = 1;            // denoise: output frames per sampler step
    std::string caption{};                // shown while the directive runs ("": the overlay captions)
    std::string pointer{};                // "/timeline/3" (inside a repeat: the repeated directive's)
};

struct caption_spec {
    double from_s = 0, to_s = 0;        // seconds of the output video
    std::string text{};
};

struct output_spec {
    enum class kind { video, png, strip, contact_sheet };
    kind what = kind::video;
    std::string path{};                   // the file, or the folder of a PNG sequence (resolved against --out-dir)
    std::string pattern = "frame_%05d.png"; // png: one printf integer conversion
    float fps = 0;                      // video: 0 is the script's fps
    int panel = 0;                      // strip: which panel's clip
    int keyframes = 8;                  // strip
    int width = 0, height = 0;          // strip, contact sheet: 0 is the script's size (sheet: its width)
    int count = 12, columns = 4;        // contact sheet: frames and columns
};

struct script {
    std::string file{};                   // for messages
    std::string folder{};                 // inputs are relative to it
    int width = 1920, height = 1080;
    float fps = 20;
    int msaa = -1;                      // -1: auto
    int fxaa = -1;                      // post-process antialiasing: 1 on, 0 off, -1 auto (with the auto MSAA)
    std::vector<input_spec> inputs{};
    std::vector<panel_spec> panels{};
    std::vector<render::pixel_rect> rects{}; // each panel's rectangle on the image
    std::vector<camera_spec> cameras{};
    std::vector<directive> timeline{};    // empty: play every frame once
    std::string title{};
    std::vector<caption_spec> captions{};
    bool frame_time = true, legend = true;
    int title_bar = 0, caption_bar = 0; // pixels above and below the panels
    std::vector<output_spec> outputs{};
    std::string pointer_prefix{};         // "" or "/batch item 3" for messages of batch items
};

// One item of a batch: the template script with the item's input substituted.
struct batch_item {
    std::string name{};                   // the input's file name without its extension
    std::string input{};                  // the input path
    std::string error{};                  // the item's script failed its checks (the item fails alone)
    script s;
};

} // namespace mdmp::script
