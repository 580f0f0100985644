#include "viewer/offline-view.h"

#include "engine/core/error.h"
#include "tests/support/demo-clip.h"
#include "tests/support/pin-mesa.h"
#include "viewer/orbit-camera.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>

using namespace mdmp;
using namespace mdmp::viewer;
namespace fs = std::filesystem;

TEST(OfflineView, RendersVideoFramesAndStill) {
    render::demo_clip_options d;
    d.bvh_path = "";
    d.frames = 12;
    d.reps = 3;
    d.prefix_frames = 4;
    viewer_state s;
    s.results = render::make_demo_results(d);
    s.timeline.frame = 8;
    const fs::path dir = fs::path(::testing::TempDir()) / "mdmp-offline-view";
    fs::remove_all(dir);
    offline_options o;
    o.width = 160, o.height = 96;
    int progress = 0;
    int total_seen = 0;
    o.on_frame = [&](int done, int total) { progress = done, total_seen = total; };
    offline_result r;
    try {
        r = render_offline(s, dir.string(), o);
    } catch (const mdmp::error & e) {
        if (std::string(e.what()).find("EGL") != std::string::npos) GTEST_SKIP() << e.what();
        throw;
    }
    EXPECT_EQ(r.message, "no display: rendered the view headlessly into " + dir.string() + " (view.mp4, frames/, still.png)");
    EXPECT_EQ(r.frames, 12);
    EXPECT_EQ(progress, 12);
    EXPECT_EQ(total_seen, 12);
    const cv::Mat still = cv::imread(r.still);
    ASSERT_FALSE(still.empty());
    EXPECT_EQ(still.cols, 160);
    EXPECT_EQ(still.rows, 96);
    // The still is frame 8 of the sequence (the same scene and camera).
    const cv::Mat f8 = cv::imread((fs::path(r.frames_dir) / "frame_00008.png").string());
    ASSERT_FALSE(f8.empty());
    EXPECT_EQ(cv::norm(still, f8, cv::NORM_INF), 0);
    const cv::Mat f0 = cv::imread((fs::path(r.frames_dir) / "frame_00000.png").string());
    EXPECT_GT(cv::norm(f0, f8, cv::NORM_INF), 0); // the skeleton moved
    cv::Scalar mean, sd;
    cv::meanStdDev(still, mean, sd);
    EXPECT_GT(sd[0], 5); // something is drawn, not a flat background
    cv::VideoCapture v(r.video);
    ASSERT_TRUE(v.isOpened());
    EXPECT_EQ(int(v.get(cv::CAP_PROP_FRAME_COUNT)), 12);
    // The viewer's camera is used: a top view gives another image.
    s.camera.preset = camera_preset::top;
    s.camera.reframe = true;
    o.video = o.frames = false;
    const offline_result top = render_offline(s, (dir / "top").string(), o);
    EXPECT_TRUE(top.video.empty());
    EXPECT_GT(cv::norm(cv::imread(top.still), still, cv::NORM_INF), 0);
    fs::remove_all(dir);
}

TEST(OfflineView, NothingOpenIsAnError) {
    EXPECT_THROW(render_offline(viewer_state{}, "/tmp/unused-mdmp-offline"), mdmp::error);
}
