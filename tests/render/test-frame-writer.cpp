// Frame writers (render/frame-writer.h): an MP4 round trip (every frame, odd sizes padded to even, the
// decoded pictures close to the rendered ones, the same bytes for the same frames, the file appears only
// when complete), and unwritable paths named in the error.
#include "tests/render/render-test-util.h"

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

TEST_F(Render, Mp4RoundTrip) {
    const prediction_results r = small_results(12, 3, 4);
    for (auto [w, h] : {std::pair{160, 90}, std::pair{161, 91}}) {
        scene_options so = small_options();
        so.width = w, so.height = h;
        const clip c = prepare_clip(r, "demo", so);
        renderer rr(ctx_.caps(), egl_context::loader(), {w, h, 4});
        const std::string path = out_dir() + "/round-trip-" + std::to_string(w) + ".mp4", again = out_dir() + "/round-trip-again-" + std::to_string(w) + ".mp4";
        fs::remove(path);
        std::vector<std::vector<uint8_t>> frames;
        for (int f = 0; f < c.frames; ++f) {
            rr.draw(frame_scene(c, so, f));
            frames.emplace_back();
            rr.read_rgba(frames.back());
        }
        for (const std::string & p : {path, again}) {
            frame_writer fw({frame_output::kind::video, p, 20, 0}, w, h);
            for (const auto & f : frames) fw.submit(std::vector<uint8_t>(f));
            EXPECT_FALSE(fs::exists(p)) << "the video must appear only when complete";
            fw.finish();
            EXPECT_EQ(fw.codec(), "avc1") << fw.video_backend();
        }
        std::ifstream fa(path, std::ios::binary), fb(again, std::ios::binary);
        const std::string ba((std::istreambuf_iterator<char>(fa)), {}), bb((std::istreambuf_iterator<char>(fb)), {});
        EXPECT_EQ(ba, bb) << "the same frames gave different MP4 bytes";
        cv::VideoCapture cap(path, cv::CAP_FFMPEG);
        ASSERT_TRUE(cap.isOpened()) << path;
        int n = 0;
        cv::Mat m;
        while (cap.read(m)) {
            EXPECT_EQ(m.cols, w + (w & 1));
            EXPECT_EQ(m.rows, h + (h & 1));
            // The decoded picture against the rendered one (4:2:0 and x264 at its default quality).
            ASSERT_LT(size_t(n), frames.size());
            cv::Mat src_bgr;
            cv::cvtColor(cv::Mat(h, w, CV_8UC4, frames[size_t(n)].data()), src_bgr, cv::COLOR_RGBA2BGR);
            const double psnr = cv::PSNR(src_bgr, m(cv::Rect(0, 0, w, h)));
            EXPECT_GT(psnr, 28.0) << "frame " << n << " of " << path; // a swapped channel or a shift by a pixel gives < 24
            const cv::Scalar ms = cv::mean(src_bgr), md = cv::mean(m(cv::Rect(0, 0, w, h)));
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(ms[k], md[k], 3.0) << "channel " << k << ", frame " << n;
            ++n;
        }
        EXPECT_EQ(n, 12);
        fs::remove(again);
        // No temporary left behind (other tests run in parallel in the same folder: check only ours).
        for (const auto & e : fs::directory_iterator(out_dir())) EXPECT_NE(e.path().filename().string().rfind(".round-trip-", 0), 0u) << e.path();
    }
}

TEST(FrameWriter, PngSequenceKeepsEveryPixelAndNumbersFromTheFirstIndex) {
    const std::string dir = out_dir() + "/seq-first-index";
    fs::remove_all(dir);
    fs::create_directories(dir);
    constexpr int w = 37, h = 21; // odd: no row padding hides an off-by-one
    std::vector<std::vector<uint8_t>> frames;
    for (int f = 0; f < 5; ++f) {
        std::vector<uint8_t> rgba(size_t(w) * h * 4);
        for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = uint8_t(i * 13 + size_t(f) * 71);
        for (size_t i = 3; i < rgba.size(); i += 4) rgba[i] = 255; // opaque, as the renderer reads back
        frames.push_back(rgba);
    }
    {
        frame_writer fw({frame_output::kind::png_sequence, dir, 20, 5, 2}, w, h);
        for (const auto & f : frames) fw.submit(std::vector<uint8_t>(f));
        fw.finish();
        EXPECT_EQ(fw.frames_written(), 5);
    }
    int n = 0;
    for (const auto & e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
    EXPECT_EQ(n, 5) << "only the frames, no temporaries";
    for (int f = 0; f < 5; ++f) {
        const std::string path = format("%s/frame_%05d.png", dir.c_str(), f + 5);
        const cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
        ASSERT_EQ(m.cols, w) << path;
        ASSERT_EQ(m.rows, h) << path;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const uint8_t * p = &frames[size_t(f)][(size_t(y) * w + size_t(x)) * 4];
                const cv::Vec3b q = m.at<cv::Vec3b>(y, x); // BGR, top row first like the input
                ASSERT_TRUE(q[2] == p[0] && q[1] == p[1] && q[0] == p[2]) << path << " pixel " << x << "," << y;
            }
    }
}

TEST(RenderErrors, FrameWriterNamesTheUnwritablePath) {
    std::string m = "(no error)";
    try {
        frame_writer w({frame_output::kind::video, "/nonexistent-dir/x.mp4", 20, 0}, 16, 16);
    } catch (const mdmp::error & e) {
        m = e.what();
    }
    EXPECT_NE(m.find("/nonexistent-dir/x.mp4: cannot open for writing"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}
