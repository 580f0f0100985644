// Reading scripts: defaults, layouts, cameras, timelines and outputs as the format says
// (docs/script-format.md), every error named by its JSON pointer and all of them reported at once,
// batches with their substitutions.
#include "engine/core/error.h"
#include "script/script-json.h"
#include "tests/test-util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace mdmp;
using namespace mdmp::test;
using mdmp::script::parse_script;
using mdmp::script::read_script_file;
using mdmp::script::read_script_json;
using mdmp::script::batch_item;
using mdmp::script::directive;
using mdmp::script::camera_spec;
using json = nlohmann::json;

namespace {

json minimal() {
    return json::parse(R"({"inputs": {"r": {"results": "r.npz"}}, "outputs": [{"video": "out.mp4"}]})");
}

std::string error_of(const json & j) {
    try {
        parse_script(j, "s.json", "");
    } catch (const mdmp::error & e) {
        return e.what();
    }
    return "(no error)";
}

} // namespace

TEST(ScriptJson, MinimalScriptHasOnePanelOfItsInputAndTheDefaults) {
    const script::script s = parse_script(minimal(), "s.json", "/data");
    EXPECT_EQ(s.width, 1920);
    EXPECT_EQ(s.height, 1080);
    ASSERT_EQ(s.panels.size(), 1u);
    EXPECT_EQ(s.panels[0].input, "r");
    EXPECT_TRUE(s.panels[0].tracks.gt);
    EXPECT_TRUE(s.panels[0].tracks.reps);
    EXPECT_EQ(s.panels[0].tracks.highlight, -1);
    ASSERT_EQ(s.rects.size(), 1u);
    // The panel fills the image between the caption bar (legend, time) and the top.
    EXPECT_EQ(s.rects[0].x, 0);
    EXPECT_EQ(s.rects[0].y, 0);
    EXPECT_EQ(s.rects[0].width, 1920);
    EXPECT_EQ(s.rects[0].y + s.rects[0].height + s.caption_bar, 1080);
    EXPECT_TRUE(s.timeline.empty());
    EXPECT_EQ(s.inputs[0].path, "r.npz");
}

TEST(ScriptJson, GridLayoutTilesThePanelAreaWithGaps) {
    json j = minimal();
    j["size"] = {1000, 600};
    j["overlays"] = {{"title", "T"}, {"legend", false}, {"frame-time", false}};
    j["layout"] = {{"rows", 2}, {"columns", 3}, {"gap", 10}};
    j["panels"] = json::array();
    for (int i = 0; i < 6; ++i) j["panels"].push_back({{"input", "r"}});
    const script::script s = parse_script(j, "s.json", "");
    EXPECT_EQ(s.caption_bar, 0);
    ASSERT_GT(s.title_bar, 0);
    ASSERT_EQ(s.rects.size(), 6u);
    const int cw = (1000 - 20) / 3, ch = (600 - s.title_bar - 10) / 2;
    for (int i = 0; i < 6; ++i) {
        EXPECT_EQ(s.rects[size_t(i)].x, (i % 3) * (cw + 10)) << i;
        EXPECT_EQ(s.rects[size_t(i)].y, s.title_bar + (i / 3) * (ch + 10)) << i;
        EXPECT_EQ(s.rects[size_t(i)].width, cw);
        EXPECT_EQ(s.rects[size_t(i)].height, ch);
    }
    // Explicit rectangles are fractions of the panel area.
    j["layout"] = {{"rects", {{0, 0, 0.5, 1}, {0.5, 0, 0.5, 0.5}, {0.5, 0.5, 0.5, 0.5}, {0, 0, 0.1, 0.1}, {0, 0, 0.1, 0.1}, {0, 0, 0.1, 0.1}}}};
    const script::script r = parse_script(j, "s.json", "");
    EXPECT_EQ(r.rects[1], (render::pixel_rect{500, r.title_bar, 500, int(std::lround(0.5 * (600 - r.title_bar)))}));
}

TEST(ScriptJson, TracksCamerasAndLinkedCameras) {
    json j = minimal();
    j["cameras"] = {{"shared", {{"preset", "side"}, {"keyframes", {{{"t", 0}, {"azimuth", 10}}, {{"t", 2}, {"azimuth", 50}, {"distance", 3}}}}}}};
    j["panels"] = {{{"tracks", {"gt"}}, {"camera", "shared"}}, {{"tracks", {"reps", 3}}, {"camera", "shared"}}, {{"camera", "top"}}};
    const script::script s = parse_script(j, "s.json", "");
    EXPECT_EQ(s.panels[0].tracks.highlight, -2);
    EXPECT_TRUE(s.panels[0].tracks.gt);
    EXPECT_EQ(s.panels[1].tracks.highlight, 3);
    EXPECT_FALSE(s.panels[1].tracks.gt);
    EXPECT_EQ(s.panels[0].camera, s.panels[1].camera); // linked
    EXPECT_NE(s.panels[2].camera, s.panels[0].camera);
    EXPECT_EQ(s.cameras[size_t(s.panels[2].camera)].preset, render::camera_mode::top);
    const camera_spec & c = s.cameras[size_t(s.panels[0].camera)];
    ASSERT_EQ(c.keyframes.size(), 2u);
    EXPECT_FLOAT_EQ(*c.keyframes[1].azimuth_deg, 50);
    EXPECT_FALSE(c.keyframes[0].distance_m.has_value());
}

TEST(ScriptJson, RepeatsExpandAndCaptionsCarryOver) {
    json j = minimal();
    j["timeline"] = json::parse(R"([{"play": {"from": 2, "to": 5}}, {"repeat": {"times": 3, "timeline": [{"hold": {"frames": 2}}, {"play": {"speed": 0.5}}]}, "caption": "again"}])");
    const script::script s = parse_script(j, "s.json", "");
    ASSERT_EQ(s.timeline.size(), 7u);
    EXPECT_EQ(s.timeline[0].what, directive::kind::play);
    EXPECT_EQ(s.timeline[1].what, directive::kind::hold);
    EXPECT_EQ(s.timeline[6].what, directive::kind::play);
    EXPECT_DOUBLE_EQ(s.timeline[6].speed, 0.5);
    EXPECT_EQ(s.timeline[6].caption, "again");
    EXPECT_EQ(s.timeline[0].caption, "");
}

TEST(ScriptJson, ErrorsNameTheJsonPointerAndAllAreReported) {
    struct bad {
        const char * patch;  // merged into the minimal script
        const char * expect; // in the message
    };
    const bad cases[] = {
        {R"({"panels": [{}, {}, {"zones": {"scale": -1}}]})", "s.json: /panels/2/zones/scale: must be > 0 (got -1)"},
        {R"({"panels": [{"tracks": ["gt", "bones"]}]})", "/panels/0/tracks/1: unknown track 'bones'"},
        {R"({"panels": [{"input": "missing"}]})", "/panels/0/input: 'missing' is not an input (inputs: r)"},
        {R"({"panels": [{"zoness": true}]})", "/panels/0/zoness: unknown key"},
        {R"({"size": [1920, "tall"]})", "/size/1: expected an integer, got a string"},
        {R"({"size": [8, 1080]})", "/size/0: must be in 16..8192 (got 8)"},
        {R"({"fps": "fast"})", "/fps: expected a number, got a string"},
        {R"({"timeline": [{"play": {"from": 10, "to": 5}}]})", "/timeline/0/play/to: must be >= \"from\" (10) (got 5)"},
        {R"({"timeline": [{"play": {}, "hold": {"frames": 2}}]})", "/timeline/0: needs exactly one of"},
        {R"({"timeline": [{"hold": {}}]})", "/timeline/0/hold: needs one of \"frames\" or \"seconds\""},
        {R"({"timeline": [{"denoise": {"panel": 3}}]})", "/timeline/0/denoise/panel: must be in 0..0 (got 3)"},
        {R"({"outputs": [{"video": "out.avi"}]})", "/outputs/0/video: 'out.avi' must end in .mp4"},
        {R"({"outputs": [{"png": "f", "pattern": "frame.png"}]})", "/outputs/0/pattern: 'frame.png' must be a file name ending in .png with one %d"},
        {R"({"outputs": [{"video": "a.mp4", "keyframes": 3}]})", "/outputs/0/keyframes: does not apply to a video output"},
        {R"({"inputs": {"r": {"results": "r.npz", "start": 1}}})", "/inputs/r/start: applies to \"motion\" inputs only"},
        {R"({"inputs": {"r": {"results": null, "predict": {"text": "walk"}}}})", "/inputs/r/predict: needs \"input\""},
        {R"({"inputs": {"r": {"results": null, "predict": {"input": "a.bvh", "reps": 0}}}})", "/inputs/r/predict/reps: must be in 1..1000 (got 0)"},
        {R"({"cameras": {"c": {"preset": "sideways"}}})", "/cameras/c/preset: 'sideways' is not one of front, side, top, three-quarter, follow, orbit"},
        {R"({"panels": [{"camera": "nowhere"}]})", "/panels/0/camera: 'nowhere' is neither a preset"},
        {R"({"cameras": {"c": {"keyframes": [{"t": 2}, {"t": 1}]}}})", "/cameras/c/keyframes/1/t: must be later than the previous keyframe's 2 s (got 1)"},
        {R"({"layout": {"rows": 1, "columns": 1}, "panels": [{}, {}]})", "/layout: 1 x 1 cells cannot hold 2 panels"},
    };
    for (const bad & b : cases) {
        json j = minimal();
        j.merge_patch(json::parse(b.patch));
        const std::string m = error_of(j);
        EXPECT_NE(m.find(b.expect), std::string::npos) << b.patch << "\n  gave: " << m;
    }
    // Several errors: one line each, in the order of the file.
    json j = minimal();
    j.merge_patch(json::parse(R"({"fps": -1, "panels": [{"tracks": ["x"]}], "outputs": [{"strip": "s.jpg"}]})"));
    const std::string m = error_of(j);
    EXPECT_EQ(std::count(m.begin(), m.end(), '\n'), 2) << m;
    EXPECT_NE(m.find("/fps"), std::string::npos);
    EXPECT_NE(m.find("/panels/0/tracks/0"), std::string::npos);
    EXPECT_NE(m.find("/outputs/0/strip"), std::string::npos);
}

TEST(ScriptJson, FilesWithBrokenJsonNameTheLineAndColumn) {
    temp_dir d;
    write_bytes(d.file("s.json"), "{\n  \"inputs\": {\n    \"r\": {\"results\": \"r.npz\",}\n  }\n}\n");
    try {
        read_script_file(d.file("s.json"));
        FAIL() << "no error";
    } catch (const mdmp::error & e) {
        EXPECT_NE(std::string(e.what()).find("s.json:3:"), std::string::npos) << e.what();
    }
    EXPECT_THROW(read_script_file(d.file("absent.json")), mdmp::error);
}

TEST(ScriptJson, BatchSubstitutesEachInputAndABadItemFailsAlone) {
    temp_dir d;
    for (const char * n : {"b.bvh", "a.bvh", "c.bvh"}) write_bytes(d.file(n), "x");
    json j = json::parse(R"({"batch": {"inputs": ["*.bvh", "extra/z.npz"]},
        "inputs": {"m": {"predict": {"input": "{input}", "reps": 2}}},
        "panels": [{"title": "{name} #{index}"}],
        "outputs": [{"video": "out/{name}.mp4"}]})");
    std::vector<batch_item> items = read_script_json(j, d.file("s.json"), d.path.string());
    ASSERT_EQ(items.size(), 4u);
    EXPECT_EQ(items[0].name, "a"); // glob matches sorted
    EXPECT_EQ(items[2].name, "c");
    EXPECT_EQ(items[3].name, "z");
    EXPECT_EQ(items[1].s.panels[0].title, "b #1");
    EXPECT_EQ(items[3].s.outputs[0].path, "out/z.mp4");
    EXPECT_EQ(items[0].s.inputs[0].predict.input, d.file("a.bvh"));
    // An item whose substituted script is wrong carries its error; the others are fine.
    j["outputs"][0]["video"] = "out/{input}";
    j["batch"]["inputs"] = {"x.mp4", "y"};
    items = read_script_json(j, "s.json", "");
    ASSERT_EQ(items.size(), 2u);
    EXPECT_TRUE(items[0].error.empty()) << items[0].error;
    EXPECT_NE(items[1].error.find("/outputs/0/video: 'out/y' must end in .mp4"), std::string::npos) << items[1].error;
    // A pattern that matches nothing is an error of the batch itself.
    j["batch"]["inputs"] = {"*.nothing"};
    EXPECT_THROW(read_script_json(j, "s.json", d.path.string()), mdmp::error);
}

TEST(ScriptJson, ScaleMultipliesEverySize) {
    json j = minimal();
    j["outputs"].push_back({{"strip", "s.png"}, {"size", {1600, 400}}});
    const script::script s = parse_script(j, "s.json", "", 0.25);
    EXPECT_EQ(s.width, 480);
    EXPECT_EQ(s.height, 270);
    EXPECT_EQ(s.outputs[1].width, 400);
    EXPECT_EQ(s.outputs[1].height, 100);
}

TEST(ScriptJson, PanelBodies) {
    json j = minimal();
    j["panels"] = json::array({{{"body", "mesh"}}, {{"body", {{"model", "procedural"}, {"alpha", 0.5}, {"reps", "all"}}}}, json::object()});
    const script::script s = parse_script(j, "s.json", "");
    ASSERT_EQ(s.panels.size(), 3u);
    EXPECT_EQ(s.panels[0].body, render::body_mode::mesh);
    EXPECT_LT(s.panels[0].body_alpha, 0.0f); // auto
    EXPECT_EQ(s.panels[1].body, render::body_mode::mesh);
    EXPECT_EQ(s.panels[1].body_model, "procedural");
    EXPECT_FLOAT_EQ(s.panels[1].body_alpha, 0.5f);
    EXPECT_TRUE(s.panels[1].body_all_reps);
    EXPECT_EQ(s.panels[2].body, render::body_mode::skeleton);
    j["panels"] = json::array({{{"body", "skin"}}});
    EXPECT_NE(error_of(j).find("/panels/0/body"), std::string::npos) << error_of(j);
    j["panels"] = json::array({{{"body", {{"alpha", 2}}}}});
    EXPECT_NE(error_of(j).find("/panels/0/body/alpha"), std::string::npos) << error_of(j);
    j["panels"] = json::array({{{"body", {{"model", "procedural"}, {"bone-map", "m.json"}}}}});
    EXPECT_NE(error_of(j).find("/panels/0/body/bone-map"), std::string::npos) << error_of(j);
}

// Inputs fuzz_script found crashing (tests/fuzz/regressions/script/): a number beyond double's range
// escaped as nlohmann's out_of_range instead of a one-line error.
TEST(ScriptJson, FuzzRegressions) {
    mdmp::test::replay_fuzz_regressions("script", [](const std::string & bytes, const std::string & name) {
        mdmp::script::read_script_text(bytes, "/nonexistent/" + name);
    });
    mdmp::test::expect_error([] { mdmp::script::read_script_text("[1e999999]", "big.json"); }, {"big.json", "not valid JSON", "number overflow"});
}
