// Helpers shared by the renderer tests: the Render fixture (a headless EGL context, a scene drawn and read
// back through the PNG writer), the small demo clip, golden-image comparison and `mdmp render` runs.
// MDMP_UPDATE_GOLDEN=1 rewrites tests/render/golden/*.png from the current renderer.
#pragma once
#include "engine/core/error.h"
#include "engine/prediction/results.h"
#include "render/build-scene.h"
#include "render/egl-context.h"
#include "render/frame-writer.h"
#include "render/renderer.h"
#include "tests/support/demo-clip.h"
#include "tests/support/error-message.h"
#include "tests/support/pin-mesa.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

// A named namespace (not an anonymous one): gtest needs one fixture type for the Render suite, whose tests
// are in several files.
namespace mdmp::render::test {

namespace fs = std::filesystem;

inline constexpr int W = 160, H = 90;

using mdmp::test::mesa_pinned; // tests/support/pin-mesa.h: Mesa's driver stays loaded for LeakSanitizer

using mdmp::test::error_message; // tests/support/error-message.h

inline std::string out_dir() {
    const std::string d = MDMP_RENDER_TEST_OUT;
    fs::create_directories(d);
    return d;
}

inline prediction_results small_results(int frames = 24, int reps = 4, int prefix = 8) {
    demo_clip_options o;
    o.frames = frames;
    o.reps = reps;
    o.prefix_frames = prefix;
    o.bvh_path = ""; // procedural walk: the tests need no files outside the repository
    return make_demo_results(o);
}

class Render : public ::testing::Test {
protected:
    void SetUp() override {
        unsetenv("DISPLAY");
        unsetenv("WAYLAND_DISPLAY");
        try {
            ctx_ = egl_context::create({});
        } catch (const mdmp::error & e) {
            GTEST_SKIP() << "no EGL display can be created here: " << e.what();
        }
    }
    // Renders one scene and returns it as a BGR image with overlays, as the PNG writer would.
    cv::Mat draw(const scene & s, int w = W, int h = H, int msaa = 4) {
        renderer r(ctx_.caps(), egl_context::loader(), {w, h, msaa});
        r.draw(s);
        std::vector<uint8_t> rgba;
        r.read_rgba(rgba);
        const std::string path = out_dir() + "/tmp-" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".png";
        frame_writer fw({frame_output::kind::png_file, path, 0, 0}, w, h);
        fw.submit(std::move(rgba));
        fw.finish();
        cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
        fs::remove(path);
        return m;
    }
    egl_context ctx_;
};

inline scene_options small_options() {
    scene_options so;
    so.width = W;
    so.height = H;
    return so;
}

// Golden comparison: mean absolute difference <= 1.5 (0..255) and at most 1% of pixels off by > 40.
inline void expect_golden(const cv::Mat & img, const std::string & name) {
    const std::string path = std::string(MDMP_GOLDEN_DIR) + "/" + name;
    const char * upd = std::getenv("MDMP_UPDATE_GOLDEN");
    if (upd && std::string(upd) == "1") {
        ASSERT_TRUE(cv::imwrite(path, img));
        return;
    }
    const cv::Mat ref = cv::imread(path, cv::IMREAD_COLOR);
    ASSERT_FALSE(ref.empty()) << path << " is missing (run with MDMP_UPDATE_GOLDEN=1 to create it)";
    ASSERT_EQ(ref.size(), img.size());
    cv::Mat diff;
    cv::absdiff(ref, img, diff);
    const double mean = cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2];
    cv::Mat gray;
    cv::cvtColor(diff, gray, cv::COLOR_BGR2GRAY);
    const int off = cv::countNonZero(gray > 40);
    const bool ok = mean / 3 <= 1.5 && size_t(off) <= img.total() / 100;
    if (!ok) {
        cv::imwrite(out_dir() + "/actual-" + name, img);
        cv::imwrite(out_dir() + "/diff-" + name, diff * 4);
    }
    EXPECT_TRUE(ok) << name << ": mean abs diff " << mean / 3 << ", " << off << " pixels off by > 40; actual and diff in " << out_dir();
}

// Pixels tinted like the zones (blue-cyan) against the grey floor and background.
inline int zone_pixels(const cv::Mat & bgr) {
    int n = 0;
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x) {
            const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
            if (int(p[0]) - int(p[2]) > 18 && int(p[1]) - int(p[2]) > 6) ++n;
        }
    return n;
}

inline std::string run_cli(const std::string & args, int & rc) {
    // One log per test: ctest runs the tests in parallel in the same folder.
    const std::string log = out_dir() + "/cli-" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".log";
    // The CLI unloads Mesa at exit, so under ASan its driver's own leaks show as "<unknown module>" (see
    // mesa_pinned); leak checking of the renderer's code happens in-process in the other tests.
    const char * asan = std::getenv("ASAN_OPTIONS");
    const std::string cmd = std::string("env -u DISPLAY ASAN_OPTIONS='") + (asan ? asan : "") + ":detect_leaks=0' " + MDMP_BINARY +
                            " render " + args + " > " + log + " 2>&1";
    rc = std::system(cmd.c_str());
    rc = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    std::ifstream f(log);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}


} // namespace mdmp::render::test
