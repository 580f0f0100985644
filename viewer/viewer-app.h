// The windowed viewer, one frame at a time (viewer/viewer.h runs it): input -> script -> prediction
// updates -> timeline -> clip -> 3D view -> panels -> exports -> swap. Owns the window, the UI, the
// renderer, the engine thread and the video export; everything the user sees is in viewer_state.
#pragma once
#include "render/build-scene.h"
#include "render/renderer.h"
#include "viewer/export.h"
#include "viewer/imgui-layer.h"
#include "viewer/panels.h"
#include "viewer/predict-session.h"
#include "viewer/settings.h"
#include "viewer/ui-script.h"
#include "viewer/viewer-state.h"
#include "viewer/window.h"

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mdmp::viewer {

struct viewer_options;

// The 3D view's rectangle in framebuffer pixels (GL lower-left origin) and in screen coordinates.
struct view_rect {
    int x = 0, y = 0, width = 1, height = 1;  // pixels
    float sx = 0, sy = 0, sw = 1, sh = 1;     // screen coordinates, top-left origin
};

// Frame timing for benchmarks (the UI script's {"frame_times": PATH}; bench/viewer.sh): every frame's wall
// time from its start to the next frame's start (what the user sees), and per prediction the time from
// Predict to the first frame that shows its x̂0 (after that frame's swap) and to its end. Written as JSON
// when the window closes.
struct frame_log {
    struct frame {
        float ms = 0;
        bool predicting = false;   // a prediction was preparing or sampling during the frame
        int view_w = 0, view_h = 0; // the 3D view drawn (pixels)
    };
    struct prediction {
        int start_frame = 0;       // index into frames
        double first_x0_ms = -1;   // -1: no x̂0 was shown
        int first_x0_frame = -1;
        double duration_ms = -1;   // Predict to the outcome taken by the UI
        std::string outcome;       // "done", "cancelled", the error; "" while running
    };
    std::string path;              // "": not recording
    std::vector<frame> frames;
    std::vector<prediction> predictions;
    std::chrono::steady_clock::time_point predict_start;
    bool x0_pending = false;       // the current prediction's first x̂0 arrived this frame
};

class viewer_app {
public:
    // Opens the window (throws no_display_error) with the state already loaded.
    viewer_app(const viewer_options & opt, viewer_state state, viewer_settings settings, std::optional<ui_script> script);
    ~viewer_app();
    int run(bool predict_at_start); // until the window closes or the script quits; the exit code

    // Actions (panels, keys, drops, scripts).
    void open_file(const std::string & path);
    void start_prediction();
    void cancel_prediction();

private:
    void frame(double dt);
    void handle_events();
    void run_script(double dt);
    void poll_prediction();
    void advance_denoise(double dt);
    void update_layout();
    void ensure_clip();
    void handle_mouse();
    void draw_view();
    void mark_joints(render::scene & sc) const;
    void do_actions(const panel_actions & a);
    void take_pending_screenshot();
    void make_script_host();
    void log_frame(double ms);
    void write_frame_log() const;

    const viewer_options & opt_;
    viewer_state s_;
    viewer_settings settings_;
    std::string config_;
    panel_edits edits_;
    window win_;
    imgui_layer ui_;
    render::gl_api gl_;
    std::unique_ptr<render::renderer> r_;
    std::unique_ptr<render::renderer> r_predicting_; // software renderer: MSAA 1 while the engine shares the cores
    std::map<const render::renderer *, std::pair<const body::body_rig *, render::body_mesh_handle>> body_meshes_; // uploaded bodies
    render::body_mesh_handle body_mesh_for(render::renderer & r);
    predict_session session_;
    video_export video_;
    std::optional<script_runner> script_;
    script_host host_;
    bool script_over_ = false;
    int exit_code_ = 0;

    // The clip drawn and what it was made from (rebuilt when any of it changes).
    std::optional<render::clip> clip_;
    render::scene_options clip_opt_;
    std::string clip_key_;
    long results_gen_ = 0;      // bumped whenever results or live change
    long clip_gen_ = -1;        // the generation the timeline was set for

    view_rect view_;
    int fb_w_ = 1, fb_h_ = 1;
    float win_w_ = 1, win_h_ = 1;
    std::string pending_shot_;
    bool pending_shot_view_ = false;
    double denoise_carry_ = 0;
    float fps_ui_ = 0;
    bool dragged_ = false;      // the left button moved since it went down (a click selects only without)
    frame_log log_;
    int msaa_ = 4;              // of r_; r_predicting_ has 1
};

} // namespace mdmp::viewer
