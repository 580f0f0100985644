// Scripted renders end to end on headless EGL: every output of a two-panel script (PNG sequence, MP4,
// contact sheet, strip) under its final name only, the same bytes on every run, a resumed render equal to
// an uninterrupted one, a golden frame, denoising steps drawn from the results' x̂0, and a bad script that
// writes nothing.
#include "engine/core/error.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/results.h"
#include "script/script-json.h"
#include "script/script-render.h"
#include "tests/render/render-test-util.h"
#include "tests/test-util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>

using namespace mdmp;
using namespace mdmp::test;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

// A small clip with 4 recorded denoising steps, written as a results file.
std::string write_demo(const temp_dir & d) {
    render::demo_clip_options o;
    o.frames = 24, o.reps = 3, o.prefix_frames = 8, o.bvh_path = "";
    prediction_results r = render::make_demo_results(o);
    r.steps = 4;
    for (int k = 0; k < r.steps; ++k)
        for (size_t i = 0; i < r.pred_xyz.size(); ++i) r.steps_x0_xyz.push_back(r.pred_xyz[i] + 0.3f * float(r.steps - 1 - k) * float((i % 7) - 3) / 3.0f);
    const std::string path = d.file("demo.npz");
    write_results(path, r);
    return path;
}

json two_panels(const std::string & results) {
    json j = json::parse(R"({
      "size": [320, 180], "msaa": 1,
      "inputs": {"demo": {"results": ""}},
      "panels": [{"title": "ground truth", "tracks": ["gt"]}, {"title": "prediction", "tracks": ["reps", "mean"]}],
      "timeline": [{"play": {"from": 4, "to": 12}, "caption": "play"}, {"hold": {"frames": 2}},
                   {"denoise": {"panel": 1, "frame": 16}}, {"play": {"from": 16, "speed": 0.5}}],
      "overlays": {"title": "two panels"},
      "outputs": [{"png": "frames"}, {"video": "v.mp4"}, {"contact-sheet": "sheet.png", "count": 6, "columns": 3},
                  {"strip": "strip.png", "panel": 1, "keyframes": 4, "size": [320, 120]}]
    })");
    j["inputs"]["demo"]["results"] = results;
    return j;
}

script::script load(const json & j, const temp_dir & d) {
    write_bytes(d.file("s.json"), j.dump());
    return script::read_script_file(d.file("s.json"))[0].s;
}

std::map<std::string, std::string> files_under(const fs::path & dir) {
    std::map<std::string, std::string> out;
    for (const auto & e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = read_bytes(e.path().string());
    return out;
}

class ScriptRender : public ::testing::Test {
protected:
    void SetUp() override {
        (void)test::mesa_pinned;
        unsetenv("DISPLAY");
        try {
            render::egl_context::create({});
        } catch (const mdmp::error & e) {
            GTEST_SKIP() << "no EGL display can be created here: " << e.what();
        }
    }
};

} // namespace

TEST_F(ScriptRender, WritesEveryOutputUnderItsFinalNameOnly) {
    temp_dir d;
    const std::string res = write_demo(d);
    const script::script s = load(two_panels(res), d);
    const script::render_report r = script::render_script(s, {.out_dir = d.file("out")});
    // 9 played + 2 held + 4 steps + 15 half-speed frames (16, 16.5, ..., 23).
    EXPECT_EQ(r.frames, 9 + 2 + 4 + 15);
    EXPECT_EQ(r.drawn, r.frames);
    const auto files = files_under(d.file("out"));
    int pngs = 0;
    for (const auto & [name, bytes] : files) {
        EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
        EXPECT_EQ(name.find(".frames"), std::string::npos) << name; // the video's frame cache is gone
        pngs += name.rfind("frames/frame_", 0) == 0;
    }
    EXPECT_EQ(pngs, r.frames);
    const cv::Mat f0 = cv::imread(d.file("out/frames/frame_00000.png"));
    EXPECT_EQ(f0.cols, 320);
    EXPECT_EQ(f0.rows, 180);
    cv::VideoCapture v(d.file("out/v.mp4"));
    ASSERT_TRUE(v.isOpened());
    EXPECT_EQ(int(v.get(cv::CAP_PROP_FRAME_COUNT)), r.frames);
    const cv::Mat sheet = cv::imread(d.file("out/sheet.png"));
    EXPECT_EQ(sheet.cols, 3 * (320 / 3));
    EXPECT_EQ(sheet.rows, 2 * int(std::lround(106.0 * 180 / 320)));
    const cv::Mat strip = cv::imread(d.file("out/strip.png"));
    EXPECT_EQ(strip.cols, 320);
    EXPECT_EQ(strip.rows, 120);
}

TEST_F(ScriptRender, SameBytesEveryRunAndResumeCompletesAnInterruptedRender) {
    temp_dir d;
    const std::string res = write_demo(d);
    json j = two_panels(res);
    j["outputs"] = json::parse(R"([{"video": "v.mp4"}, {"contact-sheet": "sheet.png", "count": 4}])"); // the video keeps its own frame cache
    const script::script s = load(j, d);
    script::render_script(s, {.out_dir = d.file("a")});
    script::render_script(s, {.out_dir = d.file("b")});
    const auto a = files_under(d.file("a")), b = files_under(d.file("b"));
    ASSERT_EQ(a.size(), 2u);
    EXPECT_TRUE(a == b) << "two runs of one script differ";

    // An interrupted run: the first 10 frames of the video's frame cache complete, no video, no sheet yet.
    script::render_options o{.out_dir = d.file("c")};
    json k = j;
    k["outputs"] = json::parse(R"([{"png": ".v.mp4.frames"}])");
    script::render_script(load(k, d), o);
    for (const auto & e : fs::directory_iterator(d.file("c/.v.mp4.frames")))
        if (e.path().filename().string() >= "frame_00010.png") fs::remove(e.path());
    o.resume = true;
    const script::render_report r = script::render_script(s, o);
    EXPECT_EQ(r.drawn, r.frames - 10);
    EXPECT_TRUE(files_under(d.file("c")) == a) << "the resumed render differs from an uninterrupted one";
}

TEST_F(ScriptRender, GoldenFrameAndDenoisingSteps) {
    temp_dir d;
    const std::string res = write_demo(d);
    const script::script s = load(two_panels(res), d);
    script::render_script(s, {.out_dir = d.file("out")});
    render::test::expect_golden(cv::imread(d.file("out/frames/frame_00006.png")), "two-panels-frame6.png");
    // The denoising steps (frames 11..14) differ from one another in the denoised panel only.
    const cv::Mat a = cv::imread(d.file("out/frames/frame_00011.png")), b = cv::imread(d.file("out/frames/frame_00014.png"));
    const cv::Rect left = cv::Rect(s.rects[0].x, s.rects[0].y, s.rects[0].width, s.rects[0].height);
    const cv::Rect right = cv::Rect(s.rects[1].x, s.rects[1].y + 40, s.rects[1].width, s.rects[1].height - 40);
    EXPECT_EQ(cv::norm(a(left), b(left), cv::NORM_L1), 0.0);
    EXPECT_GT(cv::norm(a(right), b(right), cv::NORM_L1), 1000.0);
}

TEST_F(ScriptRender, BadInputsAreReportedBeforeAnythingIsWritten) {
    temp_dir d;
    const std::string res = write_demo(d);
    json j = two_panels(res);
    j["inputs"]["gone"] = {{"results", d.file("missing.npz")}};
    j["panels"][0]["input"] = "gone";
    j["panels"][1]["input"] = "demo";
    j["panels"][1]["tracks"] = {"reps", 7};
    j["timeline"][2]["denoise"]["panel"] = 0;
    std::string msg;
    try {
        script::render_script(load(j, d), {.out_dir = d.file("out")});
    } catch (const mdmp::error & e) {
        msg = e.what();
    }
    EXPECT_NE(msg.find("/inputs/gone: " + d.file("missing.npz")), std::string::npos) << msg;
    EXPECT_NE(msg.find("/panels/1/tracks: repetition 7, but input 'demo' has 3 (0..2)"), std::string::npos) << msg;
    EXPECT_FALSE(fs::exists(d.file("out/v.mp4")));
    EXPECT_FALSE(fs::exists(d.file("out/frames/frame_00000.png")));
    // A results file without x̂0 steps cannot be denoised.
    prediction_results r = read_results(res);
    r.steps = 0, r.steps_x0_xyz.clear();
    write_results(d.file("nosteps.npz"), r);
    j = two_panels(d.file("nosteps.npz"));
    try {
        script::render_script(load(j, d), {.out_dir = d.file("out")});
        FAIL() << "no error";
    } catch (const mdmp::error & e) {
        EXPECT_NE(std::string(e.what()).find("/timeline/2/panel: panel 1's input 'demo' has no denoising steps"), std::string::npos) << e.what();
    }
}

TEST_F(ScriptRender, PanelsDrawBodies) {
    // A body panel and a skeleton panel side by side, with a strip of the body panel: the body panel
    // differs from the same panel drawn as skeletons.
    temp_dir d;
    const std::string res = write_demo(d);
    auto frame_of = [&](const json & body, const std::string & out) {
        json j = two_panels(res);
        j["timeline"] = json::parse(R"([{"play": {"from": 14, "to": 14}}])");
        j["outputs"] = json::parse(R"([{"png": "frames"}, {"strip": "strip.png", "panel": 1, "keyframes": 3, "size": [320, 120]}])");
        if (!body.is_null()) j["panels"][1]["body"] = body;
        script::render_script(load(j, d), {.out_dir = d.file(out)});
        return cv::imread(d.file(out + "/frames/frame_00000.png"));
    };
    const cv::Mat skel = frame_of(nullptr, "skel"), mesh = frame_of({{"model", "procedural"}}, "mesh");
    ASSERT_FALSE(skel.empty());
    ASSERT_FALSE(mesh.empty());
    const cv::Rect left(0, 0, 150, 150), right(170, 0, 150, 150);
    EXPECT_EQ(cv::norm(skel(left), mesh(left), cv::NORM_L1), 0.0);
    EXPECT_GT(cv::norm(skel(right), mesh(right), cv::NORM_L1), 1000.0);
    EXPECT_TRUE(fs::exists(d.file("mesh/strip.png")));
}
