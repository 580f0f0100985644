// The timeline's expansion into output frames: play ranges and speeds, holds in frames and seconds,
// denoising steps, captions by directive and by time; errors name the directive.
#include "engine/core/error.h"
#include "script/frame-cues.h"
#include "script/script-json.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace mdmp;
using mdmp::script::parse_script;
using mdmp::script::expand_timeline;
using mdmp::script::frame_cue;
using mdmp::script::caption_at;
using json = nlohmann::json;

namespace {

script::script with_timeline(const char * timeline, const char * captions = "[]") {
    json j = json::parse(R"({"inputs": {"r": {"results": "r.npz"}}, "panels": [{}, {}], "outputs": [{"video": "o.mp4"}], "fps": 10})");
    j["timeline"] = json::parse(timeline);
    j["overlays"] = {{"captions", json::parse(captions)}};
    return parse_script(j, "s.json", "");
}

} // namespace

TEST(FrameCues, NoTimelinePlaysEveryFrameOnce) {
    const script::script s = with_timeline("[]");
    const auto cues = expand_timeline(s, 30, {0, 0});
    ASSERT_EQ(cues.size(), 30u);
    for (int i = 0; i < 30; ++i) EXPECT_DOUBLE_EQ(cues[size_t(i)].clip_frame, i);
}

TEST(FrameCues, PlaySpeedsHoldsAndDenoising) {
    const script::script s = with_timeline(R"([{"play": {"from": 10, "to": 12}}, {"play": {"from": 4, "to": 6, "speed": 0.5}},
        {"hold": {"frames": 3}}, {"hold": {"seconds": 0.5}}, {"play": {"from": 20, "speed": 4}},
        {"denoise": {"panel": 1, "frame": 7, "rep": 2, "frames-per-step": 2}}, {"hold": {"frames": 1}}])");
    const auto cues = expand_timeline(s, 30, {0, 5});
    std::vector<double> frames;
    for (const frame_cue & c : cues) frames.push_back(c.clip_frame);
    // 3 + 5 (4, 4.5, 5, 5.5, 6) + 3 + 5 (0.5 s at 10 fps) + 3 (20, 24, 28) + 10 (5 steps x 2) + 1
    ASSERT_EQ(cues.size(), 30u);
    const std::vector<double> head = {10, 11, 12, 4, 4.5, 5, 5.5, 6, 6, 6, 6, 6, 6, 6, 6, 6, 20, 24, 28};
    for (size_t i = 0; i < head.size(); ++i) EXPECT_DOUBLE_EQ(frames[i], head[i]) << i;
    for (size_t i = 19; i < 29; ++i) {
        EXPECT_EQ(cues[i].denoise_panel, 1) << i;
        EXPECT_EQ(cues[i].step, int(i - 19) / 2) << i;
        EXPECT_EQ(cues[i].steps, 5);
        EXPECT_EQ(cues[i].rep, 2);
        EXPECT_DOUBLE_EQ(cues[i].clip_frame, 7);
    }
    EXPECT_EQ(cues[29].denoise_panel, -1);
    EXPECT_DOUBLE_EQ(cues[29].clip_frame, 7); // the hold keeps the denoised frame
}

TEST(FrameCues, CaptionsComeFromTheDirectiveElseFromTheOverlayTimes) {
    const script::script s = with_timeline(R"([{"play": {"to": 9}}, {"play": {"to": 4}, "caption": "again"}])",
                                   R"([{"from": 0.5, "to": 1.0, "text": "first"}, {"from": 1.2, "text": "late"}])");
    const auto cues = expand_timeline(s, 30, {0, 0});
    ASSERT_EQ(cues.size(), 15u);
    EXPECT_EQ(cues[4].caption, "");
    EXPECT_EQ(cues[5].caption, "first"); // 0.5 s at 10 fps
    EXPECT_EQ(cues[9].caption, "first");
    EXPECT_EQ(cues[10].caption, "again"); // the directive's caption wins
    EXPECT_EQ(caption_at(s, 1.1), "");
    EXPECT_EQ(caption_at(s, 100), "late");
}

TEST(FrameCues, ErrorsNameTheDirective) {
    auto message = [](const script::script & s, int frames, std::vector<int> steps) {
        try {
            expand_timeline(s, frames, steps);
        } catch (const mdmp::error & e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    EXPECT_NE(message(with_timeline(R"([{"play": {}}, {"play": {"from": 40}}])"), 30, {0, 0}).find("/timeline/1/play/from: frame 40 is past the last frame of the inputs (29)"), std::string::npos);
    EXPECT_NE(message(with_timeline(R"([{"play": {"to": 30}}])"), 30, {0, 0}).find("/timeline/0/play/to"), std::string::npos);
    EXPECT_NE(message(with_timeline(R"([{"denoise": {"panel": 0}}])"), 30, {0, 5}).find("/timeline/0/panel: panel 0's input has no denoising steps"), std::string::npos);
    EXPECT_NE(message(with_timeline(R"([{"repeat": {"times": 1000, "timeline": [{"hold": {"frames": 1000}}]}}])"), 30, {0, 0}).find("more than"), std::string::npos);
}
