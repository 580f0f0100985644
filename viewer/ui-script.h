// `mdmp view --ui-script FILE`: a JSON array of actions for tests and demos, checked whole before the first
// one runs (errors name the JSON pointer: "s.json: /3/frame: must be an integer"), then run one action per
// UI frame (waits hold the script on a frame). Each element is a string ("play") or a one-key object:
//   {"open": PATH} {"frame": N} (pauses) "play" "pause" {"speed": S} {"step": 1|-1}
//   {"toggle": "gt|reps|zones|trails|floor|text|ui"} {"reps": "mean"|"all"|N} {"zones": INDEX|NAME}
//   {"zone_scale": K} {"camera": "front|side|top|three-quarter"}
//   {"predict": {"text", "reps", "seed", "guidance", "model", "input"}}  (all optional)
//   "wait_predict" | {"wait_predict": {"step": K}}  (until finished, or until step K is reached)
//   {"wait_frames": N} "cancel" {"denoise": STEP} {"screenshot": PATH} {"dump_state": PATH}
//   {"expect": {"timeline.frame": 12, "layers.gt": false}}  (dotted paths into state_to_json) "quit"
//   {"frame_times": PATH}  (from the next frame on, each frame's wall time; JSON written when the window closes)
//
//   ui_script s = parse_ui_script("demo.json");            // throws mdmp::error before the window opens
//   script_runner run(std::move(s));
//   script_host host{.take_screenshot = ..., .open = ..., .quit = ...};
//   // each UI frame, before drawing:
//   if (!run.step(state, host, dt) && run.failed()) { print(run.error()); exit 1; }
#pragma once
#include "viewer/viewer-state.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace mdmp::viewer {

struct script_action {
    std::string op;           // "frame", "play", ...
    nlohmann::json arg;       // the value (null for string actions)
    std::string pointer;      // "/3" for messages
};

struct ui_script {
    std::string path;
    std::vector<script_action> actions;
};

// Throws mdmp::error "PATH: /i/key: why" on the first bad element, or naming the file when it is unreadable.
ui_script parse_ui_script(const std::string & path);
ui_script parse_ui_script_text(const std::string & json_text, const std::string & where);

// What the window does for the script; VW fills it. Unset members make their actions fail with a message.
struct script_host {
    std::function<void(const std::string &)> take_screenshot; // the view of the state as it is now, PNG
    std::function<void()> start_prediction;                   // from state.predict (the script set its fields)
    std::function<void()> cancel_prediction;
    std::function<bool()> prediction_running;
    std::function<void(const std::string &)> open;            // a results file (sets state.results, timeline)
    std::function<void()> quit;
    std::function<void(const std::string &)> record_frame_times; // start the frame log (viewer-app.h frame_log)
};

class script_runner {
public:
    explicit script_runner(ui_script s);
    // Runs the next action (or keeps waiting). Returns false when the script has ended: done() or failed().
    bool step(viewer_state & s, script_host & host, double dt_s = 0);
    bool done() const { return next_ >= script_.actions.size() && !failed(); }
    bool failed() const { return !error_.empty(); }
    const std::string & error() const { return error_; } // "s.json: /4 expect: timeline.frame is 11, expected 12"
    size_t next_index() const { return next_; }

private:
    bool run(const script_action & a, viewer_state & s, script_host & host); // false: still waiting
    bool wait_predict(const script_action & a, viewer_state & s, script_host & host);
    void set_denoise(viewer_state & s, int step);
    void check_expect(const script_action & a, const viewer_state & s);
    bool fail(const script_action & a, const std::string & why);

    ui_script script_;
    size_t next_ = 0;
    int waited_frames_ = 0;
    std::string error_;
};

// The state as JSON for dump_state and expect (results summarised: reps, frames, text, path; no arrays).
nlohmann::json state_to_json(const viewer_state & s);

} // namespace mdmp::viewer
