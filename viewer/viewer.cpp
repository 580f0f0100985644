// `mdmp view` (see viewer.h): the state from the command line, the window when there is a display, the
// offline view otherwise.
#include "viewer/viewer.h"

#include "engine/core/error.h"
#include "viewer/imgui-layer.h"
#include "viewer/offline-view.h"
#include "viewer/predict-session.h"
#include "viewer/settings.h"
#include "viewer/timeline.h"
#include "viewer/ui-script.h"
#include "viewer/viewer-app.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

namespace mdmp::viewer {

namespace {

constexpr int exit_success = 0, exit_failure = 1;

// The state the viewer opens with: the results file, or a prediction request (returns true: predict now).
bool initial_state(const viewer_options & o, viewer_state & s) {
    s.predict.model_path = o.model;
    if (!o.calibration.empty()) s.layers.calibration = std::make_shared<const zone_calibration>(read_zone_calibration(o.calibration));
    s.predict.text = o.text;
    s.predict.reps = o.reps;
    s.predict.seed = uint64_t(o.seed);
    s.predict.precision = o.bf16 ? gemm_precision::bf16 : gemm_precision::fp32;
    const std::string in = o.input.empty() ? default_motion : o.input;
    if (std::filesystem::path(in).extension() == ".npz") {
        s.results = read_results(in);
        s.results_path = in;
        set_clip(s.timeline, s.results->pred_frames, s.results->prefix_frames, s.results->fps);
        return false;
    }
    if (!std::filesystem::exists(in)) fail("%s: no such file", in.c_str());
    s.predict.input_path = in;
    return true;
}

// Without a window: the prediction (when asked for) runs to the end here, then the view goes to a folder.
// why: the window's failure ("no display: glfwInit failed: ..."), appended to the one line printed.
int run_offline(const viewer_options & o, viewer_state & s, bool predict, const std::string & why) {
    if (predict) {
        std::fprintf(stderr, "predicting %s ...\n", s.predict.input_path.c_str());
        predict_session ps;
        ps.start(s.predict, nullptr);
        std::optional<predict_outcome> out;
        while (!(out = ps.finished())) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (!out->results) fail("%s", out->error.c_str());
        s.results = std::move(*out->results);
        set_clip(s.timeline, s.results->pred_frames, s.results->prefix_frames, s.results->fps);
    }
    offline_options oo;
    if (o.width > 0) oo.width = o.width & ~1;
    if (o.height > 0) oo.height = o.height & ~1;
    const offline_result r = render_offline(s, o.out_dir, oo);
    const std::string reason = why.rfind("no display: ", 0) == 0 ? why.substr(12) : why;
    std::printf("%s%s%s%s\n", r.message.c_str(), reason.empty() ? "" : " (", reason.c_str(), reason.empty() ? "" : ")");
    return exit_success;
}

} // namespace

int run_viewer(const viewer_options & o) {
    std::optional<ui_script> script;
    if (!o.ui_script.empty()) script = parse_ui_script(o.ui_script); // every action checked before a window opens
    viewer_state s;
    viewer_settings settings = load_settings(config_dir(false));
    s.recent_files = settings.recent_files;
    const bool predict = initial_state(o, s);
    if (!o.input.empty()) add_recent(s.recent_files, o.input);
    if (o.headless) return run_offline(o, s, predict, "");
    std::unique_ptr<viewer_app> app;
    try {
        app = std::make_unique<viewer_app>(o, s, settings, std::move(script));
    } catch (const no_display_error & e) {
        return run_offline(o, s, predict, e.what());
    }
    const int rc = app->run(predict);
    return rc == 0 ? exit_success : exit_failure;
}

} // namespace mdmp::viewer
