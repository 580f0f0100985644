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

#include <memory>
#include <optional>
#include <string>

namespace mdmp::viewer {

struct viewer_options;

// The 3D view's rectangle in framebuffer pixels (GL lower-left origin) and in screen coordinates.
struct view_rect {
    int x = 0, y = 0, width = 1, height = 1;  // pixels
    float sx = 0, sy = 0, sw = 1, sh = 1;     // screen coordinates, top-left origin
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

    const viewer_options & opt_;
    viewer_state s_;
    viewer_settings settings_;
    std::string config_;
    panel_edits edits_;
    window win_;
    imgui_layer ui_;
    render::gl_api gl_;
    std::unique_ptr<render::renderer> r_;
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
};

} // namespace mdmp::viewer
