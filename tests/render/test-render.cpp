// Renderer tests on headless EGL: context creation with no DISPLAY, golden images (with a tolerance),
// invariants that do not depend on the goldens, MP4 round trips, determinism and error messages.
// MDMP_UPDATE_GOLDEN=1 rewrites tests/render/golden/*.png from the current renderer.
#include "engine/core/error.h"
#include "engine/prediction/results.h"
#include "render/build-scene.h"
#include "tests/support/demo-clip.h"
#include "render/egl-context.h"
#include "render/frame-writer.h"
#include "render/math.h"
#include "render/png-encoder.h"
#include "render/renderer.h"
#include "render/text.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <dlfcn.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

using namespace mdmp;
using namespace mdmp::render;
namespace fs = std::filesystem;

namespace {

constexpr int W = 160, H = 90;

// Mesa unloads its driver at eglTerminate, so LeakSanitizer would report the driver's own small leaks from
// "<unknown module>", which no suppression can name. Keeping the driver libraries loaded (RTLD_NODELETE)
// lets tests/render/lsan.supp name them; leaks in our code are still reported.
[[maybe_unused]] const bool mesa_pinned = [] {
    for (const char * lib : {"libEGL_mesa.so.0", "libglapi.so.0", "/usr/lib/x86_64-linux-gnu/dri/swrast_dri.so"})
        dlopen(lib, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE);
    return true;
}();

std::string out_dir() {
    const std::string d = MDMP_RENDER_TEST_OUT;
    fs::create_directories(d);
    return d;
}

prediction_results small_results(int frames = 24, int reps = 4, int prefix = 8) {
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

scene_options small_options() {
    scene_options so;
    so.width = W;
    so.height = H;
    return so;
}

// Golden comparison: mean absolute difference <= 1.5 (0..255) and at most 1% of pixels off by > 40.
void expect_golden(const cv::Mat & img, const std::string & name) {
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
int zone_pixels(const cv::Mat & bgr) {
    int n = 0;
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x) {
            const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
            if (int(p[0]) - int(p[2]) > 18 && int(p[1]) - int(p[2]) > 6) ++n;
        }
    return n;
}

std::string run_cli(const std::string & args, int & rc) {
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

} // namespace

TEST_F(Render, ContextIsHeadlessAndDescribed) {
    EXPECT_EQ(std::getenv("DISPLAY"), nullptr);
    const egl_context_info & i = ctx_.info();
    EXPECT_FALSE(i.renderer.empty());
    EXPECT_GE(i.major, 3);
    EXPECT_NE(ctx_.describe().find(i.renderer), std::string::npos);
    if (i.renderer.find("llvmpipe") != std::string::npos) {
        EXPECT_TRUE(i.software);
        EXPECT_NE(ctx_.describe().find("software"), std::string::npos);
    }
}

TEST_F(Render, ExplicitPlatformsWork) {
    ctx_ = egl_context(); // only one context at a time in this test
    for (const char * p : {"surfaceless", "device"}) {
        egl_options o;
        o.platform = p;
        egl_context c = egl_context::create(o);
        EXPECT_NE(c.info().platform.find(p), std::string::npos) << p;
    }
    egl_options bad;
    bad.platform = "wayland-please";
    try {
        egl_context::create(bad);
        FAIL() << "an unknown platform was accepted";
    } catch (const mdmp::error & e) {
        EXPECT_NE(std::string(e.what()).find("known platforms: device, surfaceless"), std::string::npos) << e.what();
    }
}

TEST_F(Render, GlesGivesTheSameFrame) {
    const clip c = prepare_clip(small_results(), "demo", small_options());
    const scene s = frame_scene(c, small_options(), 20);
    const cv::Mat gl = draw(s);
    ctx_ = egl_context();
    egl_options o;
    o.api = "gles";
    ctx_ = egl_context::create(o);
    ASSERT_TRUE(ctx_.info().gles);
    const cv::Mat es = draw(s);
    cv::Mat diff;
    cv::absdiff(gl, es, diff);
    const cv::Scalar m = cv::mean(diff);
    EXPECT_LE(m[0] + m[1] + m[2], 1.0) << "GL and GLES frames differ";
}

TEST_F(Render, GoldenFrames) {
    // Geometry at 160x90 without text; the overlays at 320x180, where they are legible.
    scene_options so = small_options();
    so.text = false;
    const clip c = prepare_clip(small_results(), "demo", so);
    expect_golden(draw(frame_scene(c, so, 4)), "observed-frame4.png");
    expect_golden(draw(frame_scene(c, so, 20)), "predicted-frame20.png");
    scene_options side = so;
    side.camera = camera_mode::side;
    expect_golden(draw(strip_scene(c, side, 4)), "strip4-side.png");
    scene_options big = small_options();
    big.width = 320, big.height = 180;
    big.camera = camera_mode::follow;
    big.ghosts = 2;
    expect_golden(draw(frame_scene(prepare_clip(small_results(), "demo", big), big, 16), 320, 180), "overlays-follow-320.png");
}

TEST_F(Render, ZonesGrowWithSigma) {
    scene_options so = small_options();
    so.show_gt = so.show_reps = so.trails = so.text = false;
    so.camera = camera_mode::front;
    const prediction_results r = small_results();
    so.zones = zone_stat::none;
    const int none = zone_pixels(draw(frame_scene(prepare_clip(r, "demo", so), so, 23)));
    int prev = none;
    so.zones = zone_stat::mode_divergence;
    // The same camera for every k: the framing includes the largest zones.
    for (float k : {0.5f, 1.0f, 2.0f}) {
        so.zone_scale = k;
        clip c = prepare_clip(r, "demo", so);
        scene_options big = so;
        big.zone_scale = 2.0f;
        const clip framing = prepare_clip(r, "demo", big);
        c.bound_center = framing.bound_center;
        c.bound_radius = framing.bound_radius;
        c.floor_y = framing.floor_y;
        const int n = zone_pixels(draw(frame_scene(c, so, 23)));
        EXPECT_GT(n, prev) << "k = " << k;
        prev = n;
    }
    EXPECT_GT(prev, none + 50);
}

TEST_F(Render, PrefixTagFlipsAtThePrefixFrame) {
    const prediction_results r = small_results(24, 4, 8);
    scene_options so = small_options();
    so.width = 320, so.height = 180;
    const clip c = prepare_clip(r, "demo", so);
    text_renderer tr(default_font_path());
    for (int f : {7, 8}) {
        const bool observed = f < 8;
        const scene s = frame_scene(c, so, f);
        // In the scene: one tag with both words, the current one highlighted (bold on its colour).
        const text_overlay * tag = nullptr;
        for (const auto & o : s.texts)
            if (o.text == "observed | predicted") tag = &o;
        ASSERT_NE(tag, nullptr) << "frame " << f;
        ASSERT_EQ(tag->spans.size(), 1u);
        const text_span & hl = tag->spans[0];
        EXPECT_TRUE(hl.bold);
        EXPECT_EQ(tag->text.substr(hl.begin, hl.end - hl.begin), observed ? "observed" : "predicted") << "frame " << f;
        EXPECT_GT(hl.box[3], 0.5f);
        // In pixels: the word left of the bar and the word right of it, laid out as text_renderer does.
        const int size = int(std::lround(tag->size_px)), margin = std::max(4, size / 2);
        const int x0 = 320 - margin - tr.measure(tag->text, size, tag->spans);
        const int split = x0 + tr.measure(tag->text.substr(0, tag->text.find('|') + 1), size, tag->spans);
        const cv::Mat m = draw(s, 320, 180);
        struct counts { int orange = 0, dark = 0, dim = 0; };
        auto count = [&](int xa, int xb) {
            counts n;
            for (int y = 0; y <= margin + size; ++y) // down to the baseline: the next line's ascenders start below
                for (int x = std::max(xa, 0); x < std::min(xb, 320); ++x) {
                    const cv::Vec3b p = m.at<cv::Vec3b>(y, x); // BGR
                    const int lo = std::min({p[0], p[1], p[2]}), hi = std::max({p[0], p[1], p[2]});
                    n.orange += int(p[2]) - int(p[0]) > 100;
                    n.dark += hi < 110 && hi - lo < 40;               // the grey "observed" box
                    n.dim += lo >= 100 && hi <= 185 && hi - lo < 30;  // dimmed glyphs on the light tag box
                }
            return n;
        };
        const counts left = count(x0 - margin, split), right = count(split, 320);
        if (observed) {
            EXPECT_GT(left.dark, 100) << "the active 'observed' sits on the grey box";
            EXPECT_EQ(left.orange + right.orange, 0) << "no orange before the prefix frame";
            EXPECT_GT(right.dim, 15) << "'predicted' is drawn, dimmed";
        } else {
            EXPECT_GT(right.orange, 100) << "the active 'predicted' sits on the orange box";
            EXPECT_EQ(left.orange + left.dark, 0) << "'observed' is no longer highlighted";
            EXPECT_GT(left.dim, 15) << "'observed' is drawn, dimmed";
        }
    }
}

// Two translucent spheres on the camera axis, the near one smaller, over a flat background without floor.
scene two_spheres_on_axis(const rgba & near_color, const rgba & far_color) {
    scene s;
    s.floor.visible = false;
    s.camera.eye = {0, 0, 5};
    s.camera.target = {0, 0, 0};
    s.camera.near_m = 0.5f;
    s.camera.far_m = 20.0f;
    s.spheres.push_back({{0, 0, 1}, 0.3f, near_color});  // front surface 3.7 m from the eye
    s.spheres.push_back({{0, 0, -1}, 1.0f, far_color});  // front surface 5.0 m from the eye
    return s;
}

// What shaders/mesh.frag gives a translucent sphere where it faces the eye: colour and alpha.
void shade_facing(const rgba & c, vec3 & out_rgb, float & out_alpha) {
    const vec3 n{0, 0, 1}, l = normalize(vec3{0.35f, 0.9f, 0.45f}), h = normalize(l + n);
    const float diff = std::max(dot(n, l), 0.0f), spec = std::pow(std::max(dot(n, h), 0.0f), 48.0f);
    for (int k = 0; k < 3; ++k) out_rgb[size_t(k)] = c[size_t(k)] * (0.75f + 0.35f * diff) + 0.15f * spec;
    out_alpha = std::clamp(c[3] * 0.55f, 0.0f, 0.85f); // rim term 0 where the surface faces the eye
}

TEST_F(Render, OverlappingZonesDoNotDependOnSubmissionOrder) {
    scene s = two_spheres_on_axis({0.9f, 0.15f, 0.1f, 0.6f}, {0.1f, 0.3f, 0.9f, 0.6f});
    s.spheres[0].center = {-0.25f, 0.1f, 0.8f}; // overlapping, off-centre: silhouettes cross inside the image
    s.spheres[0].radius_m = 0.6f;
    scene swapped = s;
    std::swap(swapped.spheres[0], swapped.spheres[1]);
    for (int msaa : {1, 4})
        for (bool one_pass : {true, false}) {
            renderer r(ctx_.caps(), egl_context::loader(), {96, 64, msaa, true, one_pass});
            ASSERT_NE(r.transparency().find("weighted blended OIT"), std::string::npos) << r.transparency();
            std::vector<uint8_t> a, b;
            r.draw(s);
            r.read_rgba(a);
            r.draw(swapped);
            r.read_rgba(b);
            // Sums and products commute, but each blend rounds to half floats, so the order can move the
            // last bit: at most 1/255, and only in a few pixels where the spheres overlap.
            int max_diff = 0, n_diff = 0;
            for (size_t i = 0; i < a.size(); ++i) {
                const int d = std::abs(int(a[i]) - int(b[i]));
                max_diff = std::max(max_diff, d);
                n_diff += d > 0;
            }
            const char * how = one_pass ? ", one pass" : ", two passes";
            EXPECT_LE(max_diff, 1) << "MSAA " << msaa << how << ": the order of the spheres changed the image";
            EXPECT_LE(n_diff, int(a.size() / 100)) << "MSAA " << msaa << how;
        }
}

TEST_F(Render, OitCompositeMatchesTheWeightedBlendedFormula) {
    // Where both spheres face the eye (the centre pixel of an odd-sized image): colours and alphas follow
    // from mesh.frag, weights from render::oit_weight, and the composite from McGuire & Bavoil (2013):
    // background * prod(1 - a_i) + (sum c_i a_i w_i / sum a_i w_i) * (1 - prod(1 - a_i)).
    const rgba near_c{0.9f, 0.15f, 0.1f, 1.0f}, far_c{0.1f, 0.3f, 0.9f, 1.0f};
    const scene s = two_spheres_on_axis(near_c, far_c);
    vec3 cn, cf;
    float an = 0, af = 0;
    shade_facing(near_c, cn, an);
    shade_facing(far_c, cf, af);
    const float wn = oit_weight(3.7f, an), wf = oit_weight(5.0f, af), reveal = (1 - an) * (1 - af);
    const float bg[3] = {std::round(s.background_bottom[0] * 255) / 255, std::round(s.background_bottom[1] * 255) / 255,
                         std::round(s.background_bottom[2] * 255) / 255};
    float oit[3], over[3];
    for (int k = 0; k < 3; ++k) {
        const float avg = (cn[size_t(k)] * an * wn + cf[size_t(k)] * af * wf) / (an * wn + af * wf);
        oit[k] = 255 * (bg[k] * reveal + avg * (1 - reveal));
        over[k] = 255 * (an * cn[size_t(k)] + (1 - an) * (af * cf[size_t(k)] + (1 - af) * bg[k])); // sorted "over"
    }
    // The case discriminates: OIT and sorted blending differ here by more than the tolerance below.
    EXPECT_GT(std::max({std::fabs(oit[0] - over[0]), std::fabs(oit[1] - over[1]), std::fabs(oit[2] - over[2])}), 5.0f);
    constexpr int size = 65; // odd: the centre pixel's centre is on the camera axis
    auto centre = [&](const renderer_options & o) {
        renderer r(ctx_.caps(), egl_context::loader(), o);
        r.draw(s);
        std::vector<uint8_t> rgba;
        r.read_rgba(rgba);
        const uint8_t * p = &rgba[(size_t(size / 2) * size + size / 2) * 4];
        return std::array<int, 3>{p[0], p[1], p[2]};
    };
    for (int msaa : {1, 4})
        for (bool one_pass : {true, false}) {
            const std::array<int, 3> got = centre({size, size, msaa, true, one_pass});
            for (int k = 0; k < 3; ++k)
                EXPECT_NEAR(got[size_t(k)], oit[k], 1.5) << "channel " << k << ", MSAA " << msaa << (one_pass ? ", one pass" : ", two passes");
        }
    const std::array<int, 3> sorted = centre({size, size, 4, false, true});
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(sorted[size_t(k)], over[k], 1.5) << "sorted blending, channel " << k;
}

TEST(RenderScene, AutoFrameKeepsEveryJointInside) {
    demo_clip_options o;
    o.frames = 60;
    o.reps = 5;
    o.prefix_frames = 10;
    o.bvh_path = "";
    o.drift_m = 2.5f; // predictions wander far
    const prediction_results r = make_demo_results(o);
    for (camera_mode m : {camera_mode::front, camera_mode::side, camera_mode::top, camera_mode::three_quarter, camera_mode::follow, camera_mode::orbit}) {
        for (auto [w, h] : {std::pair{1280, 720}, std::pair{90, 160}}) {
            scene_options so;
            so.width = w, so.height = h, so.camera = m;
            const clip c = prepare_clip(r, "demo", so);
            for (int f = 0; f < c.frames; f += 3) {
                const scene s = frame_scene(c, so, f);
                const mat4 vp = view_projection(s.camera, float(w) / float(h));
                auto inside = [&](vec3 p) {
                    float x = 0, y = 0;
                    return project(vp, p, w, h, x, y) && x >= 0 && x <= float(w) && y >= 0 && y <= float(h);
                };
                for (int k = 0; k < r.reps; ++k)
                    for (int j = 0; j < 22; ++j) {
                        const float * p = &r.pred_xyz[((size_t(k) * 60 + size_t(f)) * 22 + size_t(j)) * 3];
                        ASSERT_TRUE(inside({p[0], p[1], p[2]})) << name_of(m) << " " << w << "x" << h << " frame " << f << " rep " << k << " joint " << j;
                    }
                for (int j = 0; j < 22; ++j) {
                    const float * p = &r.gt_xyz[(size_t(f) * 22 + size_t(j)) * 3];
                    ASSERT_TRUE(inside({p[0], p[1], p[2]})) << name_of(m) << " GT frame " << f << " joint " << j;
                }
            }
        }
    }
}

TEST(RenderScene, StripFillsTheImageAndRunsLeftToRight) {
    demo_clip_options o;
    o.frames = 60;
    o.reps = 3;
    o.prefix_frames = 10;
    o.bvh_path = "";
    const prediction_results r = make_demo_results(o);
    for (camera_mode m : {camera_mode::side, camera_mode::three_quarter, camera_mode::front}) {
        for (auto [w, h] : {std::pair{1600, 500}, std::pair{400, 400}}) {
            scene_options so;
            so.width = w, so.height = h, so.camera = m;
            so.text = false; // with text the camera steps back to leave room for it
            const clip c = prepare_clip(r, "demo", so);
            const scene s = strip_scene(c, so, 6);
            const mat4 vp = view_projection(s.camera, float(w) / float(h));
            float lo_x = 1e9f, hi_x = -1e9f, lo_y = 1e9f, hi_y = -1e9f;
            for (const skeleton_draw & k : s.skeletons)
                for (const vec3 & p : k.joints) {
                    float x = 0, y = 0;
                    ASSERT_TRUE(project(vp, p, w, h, x, y)) << name_of(m);
                    ASSERT_TRUE(x >= 0 && x <= float(w) && y >= 0 && y <= float(h)) << name_of(m) << " " << w << "x" << h << ": a joint is outside";
                    lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x), lo_y = std::min(lo_y, y), hi_y = std::max(hi_y, y);
                }
            // Tight: the keyframes span most of the image in at least one direction.
            EXPECT_GT(std::max((hi_x - lo_x) / float(w), (hi_y - lo_y) / float(h)), 0.6f) << name_of(m) << " " << w << "x" << h;
            if (m == camera_mode::side) {
                float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
                project(vp, s.skeletons.front().joints[0], w, h, x0, y0);
                project(vp, s.skeletons.back().joints[0], w, h, x1, y1);
                EXPECT_LT(x0, x1) << "side strips read left to right in time";
            }
        }
    }
}

TEST_F(Render, Mp4RoundTrip) {
    const prediction_results r = small_results(12, 3, 4);
    for (auto [w, h] : {std::pair{160, 90}, std::pair{161, 91}}) {
        scene_options so = small_options();
        so.width = w, so.height = h;
        const clip c = prepare_clip(r, "demo", so);
        renderer rr(ctx_.caps(), egl_context::loader(), {w, h, 4});
        const std::string path = out_dir() + "/round-trip-" + std::to_string(w) + ".mp4";
        fs::remove(path);
        {
            frame_writer fw({frame_output::kind::video, path, 20, 0}, w, h);
            for (int f = 0; f < c.frames; ++f) {
                const scene s = frame_scene(c, so, f);
                rr.draw(s);
                std::vector<uint8_t> rgba;
                rr.read_rgba(rgba);
                fw.submit(std::move(rgba));
            }
            EXPECT_FALSE(fs::exists(path)) << "the video must appear only when complete";
            fw.finish();
        }
        cv::VideoCapture cap(path, cv::CAP_FFMPEG);
        ASSERT_TRUE(cap.isOpened()) << path;
        int n = 0;
        cv::Mat m;
        while (cap.read(m)) {
            EXPECT_EQ(m.cols, w + (w & 1));
            EXPECT_EQ(m.rows, h + (h & 1));
            ++n;
        }
        EXPECT_EQ(n, 12);
        // No temporary left behind (other tests run in parallel in the same folder: check only ours).
        for (const auto & e : fs::directory_iterator(out_dir())) EXPECT_NE(e.path().filename().string().rfind(".round-trip-", 0), 0u) << e.path();
    }
}

TEST_F(Render, IdenticalInputGivesIdenticalBytes) {
    ctx_ = egl_context();
    const std::string npz = out_dir() + "/det.npz";
    write_results(npz, small_results(10, 3, 4));
    std::string bytes[2];
    for (int i = 0; i < 2; ++i) {
        const std::string png = out_dir() + "/det-" + std::to_string(i) + ".png";
        int rc = 0;
        const std::string log = run_cli(npz + " --still 6 --width 160 --height 90 --out " + png, rc);
        ASSERT_EQ(rc, 0) << log;
        std::ifstream f(png, std::ios::binary);
        std::stringstream ss;
        ss << f.rdbuf();
        bytes[i] = ss.str();
    }
    EXPECT_GT(bytes[0].size(), 1000u);
    EXPECT_EQ(bytes[0], bytes[1]);
}

TEST_F(Render, CliWritesSequenceAndVideo) {
    ctx_ = egl_context();
    const std::string npz = out_dir() + "/cli.npz", dir = out_dir() + "/cli-frames", mp4 = out_dir() + "/cli.mp4";
    fs::remove_all(dir);
    write_results(npz, small_results(10, 3, 4));
    int rc = 0;
    const std::string log = run_cli(npz + " --out " + dir + " --video " + mp4 + " --width 160 --height 90 --msaa 1 --camera follow", rc);
    ASSERT_EQ(rc, 0) << log;
    int n = 0;
    for (const auto & e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
    EXPECT_EQ(n, 10);
    EXPECT_TRUE(fs::exists(dir + "/frame_00009.png"));
    cv::VideoCapture cap(mp4, cv::CAP_FFMPEG);
    EXPECT_EQ(int(cap.get(cv::CAP_PROP_FRAME_COUNT)), 10);
}

TEST(RenderPng, EncoderRoundTripsExactly) {
    png_encoder enc;
    cv::RNG rng(7);
    for (auto [w, h] : {std::pair{1, 1}, std::pair{37, 23}, std::pair{160, 90}}) {
        cv::Mat noise(h, w, CV_8UC3), smooth(h, w, CV_8UC3);
        rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) smooth.at<cv::Vec3b>(y, x) = {uint8_t(x * 3), uint8_t(y * 2), uint8_t(200)};
        for (const cv::Mat & img : {noise, smooth}) {
            std::string png;
            enc.encode(img, png);
            const cv::Mat back = cv::imdecode(std::vector<uint8_t>(png.begin(), png.end()), cv::IMREAD_UNCHANGED);
            ASSERT_EQ(back.type(), CV_8UC3) << w << "x" << h << " (" << png_encoder::method() << ")";
            ASSERT_EQ(back.size(), img.size());
            EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0) << w << "x" << h;
        }
    }
}

TEST(RenderErrors, BadInputGivesOneLineErrors) {
    auto message = [](auto && f) {
        try {
            f();
        } catch (const mdmp::error & e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    const scene_options so;
    prediction_results nan = small_results(6, 2, 2);
    nan.pred_xyz[(1 * 6 + 3) * 22 * 3 + 15 * 3 + 1] = std::nanf("");
    std::string m = message([&] { prepare_clip(nan, "nan.npz", so); });
    EXPECT_NE(m.find("nan.npz: array 'pred_xyz' has NaN or Inf (repetition 1, frame 3, joint 15)"), std::string::npos) << m;
    prediction_results gnan = small_results(6, 2, 2);
    gnan.gt_xyz[5] = INFINITY;
    m = message([&] { prepare_clip(gnan, "g.npz", so); });
    EXPECT_NE(m.find("g.npz: array 'gt_xyz' has NaN or Inf (frame 0, joint 1)"), std::string::npos) << m;
    prediction_results empty = small_results(6, 2, 2);
    empty.frames = 0;
    empty.pred_xyz.clear();
    m = message([&] { prepare_clip(empty, "e.npz", so); });
    EXPECT_NE(m.find("e.npz: the clip has zero length"), std::string::npos) << m;
    prediction_results missing = small_results(6, 2, 2);
    missing.unc_predicted_variance.clear();
    scene_options pv;
    pv.zones = zone_stat::predicted_variance;
    m = message([&] { prepare_clip(missing, "m.npz", pv); });
    EXPECT_NE(m.find("m.npz: --zones predicted_variance needs the array 'unc_predicted_variance', which the file lacks"), std::string::npos) << m;
    scene_options rep;
    rep.rep = 5;
    m = message([&] { prepare_clip(small_results(6, 2, 2), "r.npz", rep); });
    EXPECT_NE(m.find("--rep 5"), std::string::npos) << m;
    m = message([] { parse_camera_mode("fish-eye"); });
    EXPECT_NE(m.find("known cameras: front, side"), std::string::npos) << m;
    m = message([] { frame_writer w({frame_output::kind::video, "/nonexistent-dir/x.mp4", 20, 0}, 16, 16); });
    EXPECT_NE(m.find("/nonexistent-dir/x.mp4: cannot open for writing"), std::string::npos) << m;
    for (const std::string & s : {m}) EXPECT_EQ(s.find('\n'), std::string::npos);
}

TEST(RenderErrors, CliReportsBadInputOnOneLine) {
    int rc = 0;
    std::string log = run_cli("/nonexistent/r.npz --still 0", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
    EXPECT_NE(log.find("mdmp render: error: /nonexistent/r.npz"), std::string::npos) << log;
    const std::string npz = out_dir() + "/err.npz";
    write_results(npz, small_results(6, 2, 2));
    log = run_cli(npz, rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("nothing to render"), std::string::npos) << log;
    log = run_cli(npz + " --video /nonexistent-dir/v.mp4", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("cannot open for writing"), std::string::npos) << log;
    log = run_cli(npz + " --zones fancy --still 0", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("known statistics"), std::string::npos) << log;
    log = run_cli(npz + " --still 99", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("--still 99: the clip has frames 0..5"), std::string::npos) << log;
}
