// `mdmp view`: the desktop viewer. A GLFW window drawn by the same renderer as the headless mode, Dear
// ImGui panels over the one viewer_state, predictions on the engine thread (live x̂0), scripted runs for
// tests. Without a display (or with headless) it renders the same view into a folder (offline-view.h).
//
//   viewer_options o;  o.input = "results.npz";
//   return run_viewer(o);                        // 0 success (also the offline fallback), 1 failure
#pragma once
#include <string>

namespace mdmp::viewer {

inline constexpr const char * default_motion = "/usr/share/assimp/models/BVH/01_01.bvh";

struct viewer_options {
    std::string input;            // results .npz, or a motion (.bvh, .npy) predicted at once; "": default_motion
    std::string model;            // "": the built-in model
    bool headless = false;        // skip the window: the offline view
    std::string ui_script;        // JSON actions (viewer/ui-script.h), one per frame
    int width = 0, height = 0;    // window size; 0: the saved one (or 1280 x 800)
    std::string out_dir = "mdmp-view"; // where the offline view goes
    bool vsync = true;
    std::string text;             // the prediction's text prompt
    int reps = 10;
    long long seed = 10;
    bool bf16 = false;            // predictions with bf16 matrix products (faster, opt-in)
    std::string calibration;      // calibrated zones (mdmp eval --calibrate); "": k·σ
};

int run_viewer(const viewer_options & opt);

} // namespace mdmp::viewer
