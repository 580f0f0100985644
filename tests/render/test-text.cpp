// Text overlays in GL (render/text-layer.h) against the CPU compositor (render/text.h) on the same flat
// background: the same layout to the pixel, and differences only where a glyph's coverage is partial.
#include "render/egl-context.h"
#include "render/renderer.h"
#include "render/gl.h"
#include "render/text-layer.h"
#include "render/text.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>

using namespace mdmp::render;

namespace {

constexpr int W = 480, H = 270;
constexpr int tolerance = 2; // per channel, where the coverage is 0 or 255: blend rounding only
const rgba background{0.95f, 0.95f, 0.96f, 1};

// Every anchor, two lines, a box, spans with their own colour, box and weight, several sizes, UTF-8.
std::vector<text_overlay> sample_overlays() {
    std::vector<text_overlay> t;
    t.push_back({"Ground truth – 01_01", text_anchor::top_left, 0, 0, {0.1f, 0.1f, 0.12f, 1}});
    t.push_back({"2σ zones × 10 futures", text_anchor::top_left, 1, 14, {0.2f, 0.3f, 0.7f, 1}});
    t.push_back({"frame 72 / 120", text_anchor::top_right, 0, 20, {0.9f, 0.4f, 0.1f, 1}, {1, 1, 1, 0.8f}});
    t.push_back({"observed | predicted", text_anchor::top_right, 1, 12, {0.45f, 0.45f, 0.5f, 1}});
    t.back().spans.push_back({11, 20, {1, 1, 1, 1}, {0.95f, 0.5f, 0.1f, 1}, true});
    t.push_back({"bottom left, bold", text_anchor::bottom_left, 0, 16, {0, 0, 0, 0.7f}});
    t.back().spans.push_back({13, 17, {0.8f, 0.1f, 0.1f, 1}, {0, 0, 0, 0}, true});
    t.push_back({"t = 1.10 s", text_anchor::bottom_right, 0, 28, {0.1f, 0.5f, 0.2f, 1}, {0, 0, 0, 0.25f}});
    t.push_back({"MDMP – σ × ∑", text_anchor::top_center, 0, 10, {0.3f, 0.1f, 0.4f, 1}});
    t.push_back({"", text_anchor::top_center, 1, 12});
    return t;
}

struct gl_fixture {
    egl_context ctx;
    gl_api gl;
    gl_texture color;
    gl_framebuffer fbo;
    std::optional<text_layer> layer;

    explicit gl_fixture(const std::string & api) {
        egl_options o;
        o.api = api;
        ctx = egl_context::create(o);
        gl = load_gl_api();
        color = make_texture(gl);
        gl.BindTexture(GL_TEXTURE_2D, color.id());
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, W, H, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
        fbo = make_framebuffer(gl);
        gl.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
        gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color.id(), 0);
        if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw std::runtime_error("incomplete FBO");
        layer.emplace(gl, ctx.info().gles, default_font_path());
    }

    // The raw read-back (window row 0 first) after clearing and drawing; the viewport may be a panel.
    std::vector<uint8_t> raw(const std::vector<text_overlay> & texts, bool top_row_first, std::array<int, 4> vp = {0, 0, W, H}) {
        gl.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
        gl.Viewport(0, 0, W, H);
        gl.ClearColor(background[0], background[1], background[2], background[3]);
        gl.Clear(GL_COLOR_BUFFER_BIT);
        gl.Viewport(vp[0], vp[1], vp[2], vp[3]);
        layer->draw(texts, vp[2], vp[3], top_row_first);
        std::vector<uint8_t> out(size_t(W) * H * 4);
        gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
        gl.ReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
        check_gl(gl, "the test frame");
        return out;
    }

    // BGR, image row 0 first (as the frame writer gets it), drawn with top_row_first.
    cv::Mat image(const std::vector<text_overlay> & texts) {
        std::vector<uint8_t> r = raw(texts, true);
        for (size_t i = 3; i < r.size(); i += 4) EXPECT_EQ(r[i], 255) << "destination alpha is kept";
        cv::Mat bgr;
        cv::cvtColor(cv::Mat(H, W, CV_8UC4, r.data()), bgr, cv::COLOR_RGBA2BGR);
        return bgr;
    }
};

// The CPU compositor on the background exactly as GL cleared it.
cv::Mat cpu_image(text_renderer & cpu, const cv::Mat & cleared, const std::vector<text_overlay> & texts) {
    cv::Mat m = cleared.clone();
    cpu.draw(m, texts);
    return m;
}

// Largest glyph coverage per pixel (0: none); boxes count as 255.
cv::Mat coverage(const std::vector<text_overlay> & texts, glyph_cache & g) {
    cv::Mat c(H, W, CV_8UC1, cv::Scalar(0));
    for (const text_quad & q : layout_text(texts, W, H, g))
        for (int y = std::max(q.y, 0); y < std::min(q.y + q.h, H); ++y)
            for (int x = std::max(q.x, 0); x < std::min(q.x + q.w, W); ++x) {
                const uint8_t a = q.glyph ? q.glyph->alpha[size_t(y - q.y) * size_t(q.w) + size_t(x - q.x)] : 255;
                c.at<uint8_t>(y, x) = std::max(c.at<uint8_t>(y, x), a);
            }
    return c;
}

// Bounding box {x0, y0, x1, y1} of the pixels that differ from the background.
cv::Rect ink(const cv::Mat & img, const cv::Mat & cleared) {
    cv::Mat d, mask;
    cv::absdiff(img, cleared, d);
    cv::cvtColor(d, mask, cv::COLOR_BGR2GRAY);
    return cv::boundingRect(mask > 0);
}

cv::Mat max_channel_diff(const cv::Mat & a, const cv::Mat & b) {
    cv::Mat d, ch[3], m;
    cv::absdiff(a, b, d);
    cv::split(d, ch);
    cv::max(ch[0], ch[1], m);
    cv::max(m, ch[2], m);
    return m;
}

struct difference { int max = 0; double mean = 0, mean_inked = 0; };

// Largest, mean over the image, mean over the pixels with any coverage (per-pixel largest channel).
difference summarize(const cv::Mat & d, const cv::Mat & cov) {
    double max_d = 0;
    cv::minMaxLoc(d, nullptr, &max_d);
    const cv::Mat inked = cov > 0;
    return {int(max_d), cv::mean(d)[0], cv::mean(d, inked)[0]};
}

// The blend of an 8-bit target rounds differently from the CPU's float arithmetic: by a level or two.
void expect_rounding_only(const difference & s) {
    EXPECT_LE(s.max, tolerance) << "partial coverage differs by rounding, not by shape";
    EXPECT_LT(s.mean_inked, 1.0);
}

class TextLayer : public ::testing::TestWithParam<const char *> {
protected:
    void SetUp() override {
        try {
            f.emplace(GetParam());
        } catch (const std::exception & e) {
            if (std::string(GetParam()) == "gles") GTEST_SKIP() << "no GLES context: " << e.what();
            FAIL() << e.what();
        }
        std::printf("[ context  ] %s\n", f->ctx.describe().c_str());
        cleared = f->image({});
    }
    std::optional<gl_fixture> f;
    text_renderer cpu{default_font_path()};
    glyph_cache glyphs{default_font_path()};
    cv::Mat cleared;
};

TEST_P(TextLayer, SameLayoutAsTheCpuCompositor) {
    for (const text_overlay & t : sample_overlays()) {
        const cv::Rect g = ink(f->image({t}), cleared), c = ink(cpu_image(cpu, cleared, {t}), cleared);
        if (t.text.empty()) {
            EXPECT_EQ(g.area(), 0) << "an empty overlay draws nothing";
            continue;
        }
        ASSERT_GT(c.area(), 0) << t.text;
        EXPECT_NEAR(g.x, c.x, 1) << t.text;
        EXPECT_NEAR(g.y, c.y, 1) << t.text;
        EXPECT_NEAR(g.br().x, c.br().x, 1) << t.text;
        EXPECT_NEAR(g.br().y, c.br().y, 1) << t.text;
    }
}

TEST_P(TextLayer, DiffersFromTheCpuOnlyInAntialiasing) {
    const std::vector<text_overlay> texts = sample_overlays();
    const cv::Mat d = max_channel_diff(f->image(texts), cpu_image(cpu, cleared, texts)), cov = coverage(texts, glyphs);
    int solid_over = 0, off_glyph = 0, inked = 0;
    std::array<int, 256> histogram{};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int v = d.at<uint8_t>(y, x), a = cov.at<uint8_t>(y, x);
            ++histogram[size_t(v)];
            inked += a > 0;
            off_glyph += v > 0 && a == 0;
            solid_over += (a == 0 || a == 255) && v > tolerance;
        }
    const difference s = summarize(d, cov);
    std::printf("[ text GL vs CPU ] %s: max |difference| %d, mean %.4f over the image, %.3f over the %d inked pixels "
                "(%d differ by 1, %d by 2, %d by more)\n", GetParam(), s.max, s.mean, s.mean_inked, inked,
                histogram[1], histogram[2], W * H - histogram[0] - histogram[1] - histogram[2]);
    EXPECT_GT(inked, 2000) << "the sample draws text";
    EXPECT_EQ(off_glyph, 0) << "every difference lies on a glyph or a box";
    EXPECT_EQ(solid_over, 0) << "where coverage is 0 or 255 only rounding differs (<= " << tolerance << ")";
    expect_rounding_only(s);
}

TEST_P(TextLayer, OrientationFlagMirrorsRows) {
    const std::vector<text_overlay> texts = sample_overlays();
    const std::vector<uint8_t> down = f->raw(texts, true), up = f->raw(texts, false);
    EXPECT_NE(down, up);
    size_t mismatched = 0;
    const size_t row = size_t(W) * 4;
    for (int y = 0; y < H; ++y)
        for (size_t i = 0; i < row; ++i) mismatched += down[size_t(y) * row + i] != up[size_t(H - 1 - y) * row + i];
    EXPECT_EQ(mismatched, 0u) << "top_row_first=false is the same image with its rows mirrored";
}

TEST_P(TextLayer, DrawsIntoTheViewportOfAGridPanel) {
    // The right half as a panel: the same pixels as the CPU compositor on a half-width image, none outside.
    const int pw = W / 2;
    std::vector<uint8_t> r = f->raw(sample_overlays(), true, {pw, 0, pw, H});
    cv::Mat bgr;
    cv::cvtColor(cv::Mat(H, W, CV_8UC4, r.data()), bgr, cv::COLOR_RGBA2BGR);
    text_renderer half(default_font_path());
    const cv::Mat c = cpu_image(half, cleared(cv::Rect(0, 0, pw, H)), sample_overlays());
    EXPECT_EQ(cv::countNonZero(max_channel_diff(bgr(cv::Rect(0, 0, pw, H)), cleared(cv::Rect(0, 0, pw, H)))), 0) << "left half untouched";
    const cv::Mat d = max_channel_diff(bgr(cv::Rect(pw, 0, pw, H)).clone(), c);
    expect_rounding_only(summarize(d, max_channel_diff(c, cleared(cv::Rect(0, 0, pw, H)))));
    EXPECT_GT(cv::countNonZero(max_channel_diff(c, cleared(cv::Rect(0, 0, pw, H)))), 1000);
}

TEST_P(TextLayer, AtlasGrowsAndKeepsEveryGlyph) {
    // Many sizes overflow the first atlas page; glyphs placed before the growth must still draw right.
    const std::vector<text_overlay> first = sample_overlays();
    f->image(first);
    const int h0 = f->layer->atlas_height();
    std::vector<text_overlay> many;
    for (int s = 8; s <= 60; s += 2)
        many.push_back({"ABCDEFGHIJKLMNOPQRSTUVWXYZ abcdefghijklmnopqrstuvwxyz", text_anchor::top_left, (s - 8) / 8, float(s), {0.1f, 0.1f, 0.1f, 1}});
    f->image(many);
    EXPECT_GT(f->layer->atlas_height(), h0) << "the atlas grew";
    for (const std::vector<text_overlay> * texts : std::array{&first, static_cast<const std::vector<text_overlay> *>(&many)}) {
        const cv::Mat d = max_channel_diff(f->image(*texts), cpu_image(cpu, cleared, *texts));
        expect_rounding_only(summarize(d, coverage(*texts, glyphs)));
    }
}

INSTANTIATE_TEST_SUITE_P(Api, TextLayer, ::testing::Values("gl", "gles"));

TEST(RendererText, FramesWithoutOverlaysLoadNoFont) {
    // A font that cannot load: a frame without overlays is drawn, one with overlays fails naming the font.
    egl_context ctx = egl_context::create({});
    renderer_options o;
    o.width = 64;
    o.height = 32;
    o.msaa = 1;
    o.font_path = "/nonexistent/font.ttf";
    renderer r(ctx.caps(), egl_context::loader(), o);
    scene s;
    EXPECT_NO_THROW(r.draw(s));
    s.texts.push_back(text_overlay{"x"});
    std::string error;
    try {
        r.draw(s);
    } catch (const std::exception & e) {
        error = e.what();
    }
    EXPECT_NE(error.find("/nonexistent/font.ttf"), std::string::npos) << "error: " << error;
}

TEST(RendererText, OverlaysAreInTheReadBackFrame) {
    // The renderer draws the overlays itself: the read-back frame equals the CPU compositor's result on the
    // same frame drawn without them, up to the blend rounding.
    egl_context ctx = egl_context::create({});
    renderer r(ctx.caps(), egl_context::loader(), {W, H, 4});
    scene s;
    s.background_top = s.background_bottom = background;
    std::vector<uint8_t> plain, with_text;
    r.draw(s);
    r.read_rgba(plain);
    s.texts = sample_overlays();
    r.draw(s);
    r.read_rgba(with_text);
    cv::Mat bgr;
    cv::cvtColor(cv::Mat(H, W, CV_8UC4, plain.data()), bgr, cv::COLOR_RGBA2BGR);
    text_renderer cpu{default_font_path()};
    cpu.draw(bgr, s.texts);
    cv::Mat gl_bgr, d;
    cv::cvtColor(cv::Mat(H, W, CV_8UC4, with_text.data()), gl_bgr, cv::COLOR_RGBA2BGR);
    cv::absdiff(gl_bgr, bgr, d);
    double lo = 0, hi = 0;
    cv::minMaxLoc(d.reshape(1), &lo, &hi);
    EXPECT_LE(hi, tolerance) << "GL text in the renderer differs from the CPU compositor by " << hi << " levels";
    EXPECT_GT(cv::countNonZero(cv::Mat(cv::abs(gl_bgr - cv::Mat(H, W, CV_8UC3, cv::Scalar(gl_bgr.at<cv::Vec3b>(H / 2, W / 2))))).reshape(1)), 1000)
        << "no text in the frame";
}

} // namespace
