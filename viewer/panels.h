// The viewer's panels, immediate mode over viewer_state (Dear ImGui): a left sidebar (files, predict,
// layers, camera, inspect, denoising, export), a bottom timeline bar (scrubbing, playback, loop range, the
// observed | predicted boundary, the zone-size strip) and the help overlay. Panels only edit the state;
// what needs the window, GL or the engine thread comes back as panel_actions for viewer.cpp to do.
#pragma once
#include "render/build-scene.h"
#include "viewer/viewer-state.h"

#include <optional>
#include <string>
#include <vector>

namespace mdmp::viewer {

// The default layout in screen coordinates: the 3D view is what the sidebar and the bar leave free.
inline constexpr float sidebar_width = 340, timeline_height = 176;

// Text being edited in the panels (paths not yet acted on); kept by the viewer between frames.
struct panel_edits {
    std::string open_path;
    std::string screenshot_path = "mdmp-screenshot.png";
    bool screenshot_view_only = true;   // the 3D view only, or the whole window with the panels
    std::string video_path = "mdmp-view.mp4";
    std::string save_path = "mdmp-results.npz";
};

// What the viewer knows that is not viewer_state: the clip drawn, jobs in flight.
struct panel_context {
    const render::clip * clip = nullptr;            // null: nothing loaded
    const render::scene_options * scene_opt = nullptr;
    bool video_running = false;
    int video_done = 0, video_total = 0;
    std::string video_status;                       // "" or the last export's outcome
    float fps_ui = 0;                               // frames drawn per second
};

struct panel_actions {
    std::string open;                   // a file to open
    bool predict = false, cancel = false;
    std::string screenshot;             // PNG path
    bool screenshot_view_only = true;
    std::string video;                  // MP4 of this view
    std::string save;                   // the current results
    std::optional<camera_preset> preset;
    bool reframe = false;
    bool quit = false;
};

// Draws every panel for one frame; width and height are the window's (screen coordinates).
panel_actions draw_panels(viewer_state & s, panel_edits & e, const panel_context & c, float width, float height);

// Keyboard shortcuts (also listed by the help overlay): space, left/right, Home/End, [ ], H/F1, U (panels).
// Returns true when the key was one of them.
bool handle_shortcut(viewer_state & s, int glfw_key);

// Mean σ over the zone joints per frame (the timeline strip), and one joint's σ and error against the
// ground truth per frame (the inspector; error < 0 where GT ends). Metres.
std::vector<float> zone_size_series(const render::clip & c, const render::scene_options & o);
std::vector<float> joint_sigma_series(const render::clip & c, const render::scene_options & o, int joint);
std::vector<float> joint_error_series(const render::clip & c, const render::scene_options & o, int joint);

} // namespace mdmp::viewer
