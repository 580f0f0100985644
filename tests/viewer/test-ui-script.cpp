#include "viewer/ui-script.h"

#include "engine/core/error.h"
#include "tests/support/demo-clip.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

using namespace mdmp;
using namespace mdmp::viewer;

namespace {

std::string parse_error(const std::string & text) {
    try {
        parse_ui_script_text(text, "s.json");
    } catch (const mdmp::error & e) {
        return e.what();
    }
    return "(no error)";
}

// A host that records what the script asked the window for.
struct fake_host {
    std::vector<std::string> calls;
    bool predicting = false;
    int predict_polls = 0;
    script_host host() {
        script_host h;
        h.take_screenshot = [this](const std::string & p) { calls.push_back("screenshot " + p); };
        h.start_prediction = [this] { calls.push_back("predict"), predicting = true; };
        h.cancel_prediction = [this] { calls.push_back("cancel"), predicting = false; };
        h.prediction_running = [this] { return predicting && ++predict_polls < 3; }; // ends after two frames
        h.open = [this](const std::string & p) { calls.push_back("open " + p); };
        h.quit = [this] { calls.push_back("quit"); };
        return h;
    }
};

viewer_state loaded_state() {
    render::demo_clip_options d;
    d.bvh_path = "";
    d.frames = 40;
    d.reps = 3;
    d.prefix_frames = 10;
    viewer_state s;
    s.results = render::make_demo_results(d);
    s.timeline.frames = 40;
    s.results->steps = 5;
    return s;
}

// Runs a script to its end; returns the frames it took.
int run_all(script_runner & r, viewer_state & s, script_host & h) {
    int frames = 0;
    while (r.step(s, h) && frames < 1000) ++frames;
    return frames + 1;
}

} // namespace

TEST(UiScript, ParseErrorsNameTheJsonPointer) {
    EXPECT_EQ(parse_error(R"([{"frame": 3}, "play", {"frame": "x"}])"), "s.json: /2/frame: must be an integer");
    EXPECT_EQ(parse_error(R"(["play", "jump"])"), "s.json: /1: unknown action 'jump'");
    EXPECT_EQ(parse_error(R"([{"toggle": "sky"}])"), "s.json: /0/toggle: must be one of gt, reps, zones, trails, floor, text, ui");
    EXPECT_EQ(parse_error(R"([{"predict": {"precision": "fp16"}}])"), "s.json: /0/predict/precision: must be one of fp32, bf16");
    EXPECT_EQ(parse_error(R"([{"predict": {"reps": 0}}])"), "s.json: /0/predict/reps: must be an integer >= 1");
    EXPECT_EQ(parse_error(R"([{"speed": 9}])"), "s.json: /0/speed: must be within 0.1..4");
    EXPECT_EQ(parse_error(R"(["frame"])"), "s.json: /0: 'frame' needs a value: {\"frame\": ...}");
    EXPECT_EQ(parse_error(R"([{"play": 1}])"), "s.json: /0/play: takes no value; write \"play\"");
    EXPECT_EQ(parse_error(R"({"frame": 1})"), "s.json: expected a JSON array of actions");
    EXPECT_NE(parse_error("[1,").find("s.json: not valid JSON"), std::string::npos);
    EXPECT_EQ(parse_error(R"([{"camera": "front", "frame": 2}])"), "s.json: /0: must be an action name or an object with one key");
    EXPECT_THROW(parse_ui_script("/nonexistent.json"), mdmp::error);
}

TEST(UiScript, ActionsChangeTheState) {
    const ui_script sc = parse_ui_script_text(R"([
        {"open": "r.npz"}, {"frame": 12}, {"step": 1}, {"speed": 2}, {"toggle": "gt"}, {"toggle": "ui"},
        {"reps": 1}, {"zones": "denoising"}, {"zone_scale": 1.5}, {"camera": "top"}, {"denoise": 4},
        {"expect": {"timeline.frame": 13, "timeline.speed": 2, "layers.gt": false, "layers.reps": "one", "layers.rep": 1,
                    "layers.zones": "denoising", "layers.zone_scale": 1.5, "show_ui": false, "denoise.step": 4}},
        {"screenshot": "a.png"}, "play", "quit", {"frame": 0}])", "s.json");
    viewer_state s = loaded_state();
    fake_host fh;
    script_host h = fh.host();
    script_runner r(sc);
    const int frames = run_all(r, s, h);
    EXPECT_TRUE(r.done()) << r.error();
    EXPECT_EQ(frames, 15); // one action per frame; quit ends the script
    EXPECT_EQ(s.timeline.frame, 13);
    EXPECT_TRUE(s.timeline.playing);
    EXPECT_TRUE(s.camera.reframe);
    EXPECT_EQ(s.camera.preset, camera_preset::top);
    EXPECT_TRUE(s.denoise.active);
    EXPECT_EQ(fh.calls, (std::vector<std::string>{"open r.npz", "screenshot a.png", "quit"}));
}

TEST(UiScript, ExpectFailsWithOneLine) {
    viewer_state s = loaded_state();
    fake_host fh;
    script_host h = fh.host();
    script_runner r(parse_ui_script_text(R"([{"frame": 11}, {"expect": {"timeline.frame": 12}}, "quit"])", "s.json"));
    run_all(r, s, h);
    EXPECT_TRUE(r.failed());
    EXPECT_EQ(r.error(), "s.json: /1 expect: timeline.frame is 11, expected 12");
    EXPECT_TRUE(fh.calls.empty()); // stopped before quit
    script_runner q(parse_ui_script_text(R"([{"expect": {"timeline.nope": 1}}])", "s.json"));
    run_all(q, s, h);
    EXPECT_EQ(q.error(), "s.json: /0 expect: timeline.nope is not a field of the state");
    script_runner d(parse_ui_script_text(R"([{"denoise": 9}])", "s.json"));
    run_all(d, s, h);
    EXPECT_EQ(d.error(), "s.json: /0 denoise: step 9 is outside 0..4");
}

TEST(UiScript, PredictWaitsAndSetsTheRequest) {
    viewer_state s = loaded_state();
    fake_host fh;
    script_host h = fh.host();
    script_runner r(parse_ui_script_text(R"([{"predict": {"text": "jump", "reps": 3, "seed": 7, "guidance": 1.5, "precision": "bf16"}}, "wait_predict",
        {"wait_frames": 3}, "cancel"])", "s.json"));
    const int frames = run_all(r, s, h);
    EXPECT_TRUE(r.done()) << r.error();
    EXPECT_EQ(s.predict.text, "jump");
    EXPECT_EQ(s.predict.reps, 3);
    EXPECT_EQ(s.predict.seed, 7u);
    EXPECT_FLOAT_EQ(s.predict.guidance, 1.5f);
    EXPECT_EQ(s.predict.precision, gemm_precision::bf16);
    EXPECT_EQ(frames, 1 + 3 + 4 + 1); // wait_predict held 2 frames; wait_frames 3 held 3
    EXPECT_EQ(fh.calls, (std::vector<std::string>{"predict", "cancel"}));
    // Without a host callback, the action fails with a message instead of crashing.
    script_host none;
    script_runner n(parse_ui_script_text(R"([{"screenshot": "x.png"}])", "s.json"));
    run_all(n, s, none);
    EXPECT_EQ(n.error(), "s.json: /0 screenshot: the viewer cannot take screenshots here");
}

TEST(UiScript, DumpStateWritesJson) {
    viewer_state s = loaded_state();
    s.results_path = "demo.npz";
    const std::string path = ::testing::TempDir() + "/mdmp-ui-state.json";
    fake_host fh;
    script_host h = fh.host();
    script_runner r(parse_ui_script_text(R"([{"frame": 7}, {"dump_state": ")" + path + R"("}])", "s.json"));
    run_all(r, s, h);
    ASSERT_TRUE(r.done()) << r.error();
    std::ifstream f(path);
    const nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_EQ(j["timeline"]["frame"], 7);
    EXPECT_EQ(j["results"]["path"], "demo.npz");
    EXPECT_EQ(j["results"]["reps"], 3);
    EXPECT_EQ(j["layers"]["zones"], "mode_divergence");
    EXPECT_EQ(j, state_to_json(s));
    std::remove(path.c_str());
}
