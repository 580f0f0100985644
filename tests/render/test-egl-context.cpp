// The headless EGL context (render/egl-context.h): no DISPLAY needed, explicit platforms, unknown ones
// refused with the known list, GL and GLES giving the same frame.
#include "tests/render/render-test-util.h"

#include <cstdlib>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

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
