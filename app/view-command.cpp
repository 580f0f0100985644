// `mdmp view`: the desktop viewer (viewer/viewer.h). This file parses and prints; the window, the UI and
// the offline fallback are in viewer/.
#include "app/commands.h"
#include "engine/network/gemm-backend.h"
#include "viewer/viewer.h"

#include <string>

namespace mdmp {

const option_table & view_options() {
    using t = option_type;
    static const option_table tb{
        .command = "view",
        .args = "[RESULTS.npz | MOTION.{bvh,npy}]",
        .min_args = 0,
        .max_args = 1,
        .summary = "opens the viewer: a window with the 3D view, a timeline and panels (predict, layers, zones, camera, inspect, export)",
        .options = {
            {.name = "model", .type = t::string, .value_name = "M.safetensors", .help = "model for predictions", .default_help = "the built-in model"},
            {.name = "text", .type = t::string, .value_name = "T", .help = "text prompt of the first prediction"},
            {.name = "reps", .type = t::integer, .default_text = "10", .min = 1, .max = max_reps, .value_name = "R", .help = "repetitions of the first prediction"},
            {.name = "seed", .type = t::integer, .default_text = "10", .min = 0, .value_name = "S", .help = "noise seed of the first prediction"},
            {.name = "precision", .type = t::choice, .default_text = "fp32", .choices = "fp32|bf16",
             .help = "matrix products of the predictions: fp32, or bf16 (faster, opt-in; needs oneDNN)"},
            {.name = "calibration", .type = t::string, .value_name = "FILE.json", .help = "calibrated zones instead of k\u00b7\u03c3 (mdmp eval --calibrate, docs/evaluation.md)"},
            {.name = "headless", .help = "no window: render the view into --out (as without a display)"},
            {.name = "out", .type = t::string, .default_text = "mdmp-view", .value_name = "DIR", .help = "where the headless view goes (view.mp4, frames/, still.png)"},
            {.name = "ui-script", .type = t::string, .value_name = "FILE.json", .help = "run a JSON list of UI actions, one per frame (tests, demos)"},
            {.name = "width", .type = t::integer, .min = 200, .max = 8192, .value_name = "W", .help = "window width", .default_help = "the last one, or 1280"},
            {.name = "height", .type = t::integer, .min = 150, .max = 8192, .value_name = "H", .help = "window height", .default_help = "the last one, or 800"},
            {.name = "no-vsync", .help = "draw frames as fast as possible"},
        },
        .footer = "Without an argument the built-in model predicts Debian's CMU clip 01_01.bvh (assimp-testmodels) at once; a\n"
                  "motion file is predicted at once too. Without a display (or with --headless) the same view is rendered\n"
                  "into --out and mdmp exits 0. Keys: space play/pause, left/right step, Home/End, [ ] loop, H or F1 help.\n"
                  "Frame timing: the UI script action {\"frame_times\": \"F.json\"} logs every frame's wall time (docs/viewer.md).\n",
    };
    return tb;
}

int cmd_view(int argc, char ** argv) {
    const option_values v = parse_options(view_options(), argc, argv, 2);
    viewer::viewer_options o;
    if (!v.args.empty()) o.input = v.args[0];
    o.model = v.text("model");
    o.text = v.text("text");
    o.reps = int(v.integer("reps"));
    o.seed = v.integer("seed");
    o.bf16 = parse_gemm_options("auto", v.text("precision"), "--precision").precision == gemm_precision::bf16;
    o.headless = v.flag("headless");
    o.out_dir = v.text("out");
    o.ui_script = v.text("ui-script");
    o.calibration = v.text("calibration");
    if (v.given("width")) o.width = int(v.integer("width"));
    if (v.given("height")) o.height = int(v.integer("height"));
    o.vsync = !v.flag("no-vsync");
    return viewer::run_viewer(o);
}

} // namespace mdmp
