// render/renderer-layer.cpp on headless EGL: a renderer that keeps its frames between draws (restoring the
// background + floor layer only where the previous frame drew) gives, frame by frame, exactly the image a
// fresh renderer gives for that frame alone: for a still camera, a moving one, one that stops, text that
// changes, geometry that jumps, with FXAA, without, and with MSAA.
#include "tests/render/render-test-util.h"

#include <array>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

namespace {

struct config {
    const char * name;
    int msaa;
    bool fxaa;
};

std::vector<uint8_t> read(renderer & r) {
    std::vector<uint8_t> rgba;
    r.read_rgba(rgba);
    return rgba;
}

// Pixels whose RGBA differs at all.
size_t differing(const std::vector<uint8_t> & a, const std::vector<uint8_t> & b) {
    size_t n = 0;
    for (size_t i = 0; i + 3 < std::min(a.size(), b.size()); i += 4)
        n += a[i] != b[i] || a[i + 1] != b[i + 1] || a[i + 2] != b[i + 2] || a[i + 3] != b[i + 3];
    return n + (a.size() != b.size() ? 1 : 0);
}

} // namespace

TEST_F(Render, KeptFramesEqualFreshFrames) {
    const int w = 320, h = 180;
    scene_options so = small_options();
    so.width = w, so.height = h;
    const clip still = prepare_clip(small_results(), "demo", so);
    scene_options follow = so;
    follow.camera = camera_mode::follow;
    const clip moving = prepare_clip(small_results(), "demo", follow);
    // Frames out of order, so the geometry jumps across the image and the frame counter's text changes.
    std::vector<scene> frames;
    for (int f : {4, 20, 5, 23, 0, 12}) frames.push_back(frame_scene(still, so, f));
    for (int f : {8, 9, 10}) frames.push_back(frame_scene(moving, follow, f)); // the camera moves every frame
    for (int f : {13, 14, 15, 3}) {                                              // then stops: the same camera
        scene s = frame_scene(moving, follow, f);
        s.camera = frames.back().camera;
        frames.push_back(s);
    }
    frames.push_back(frame_scene(still, so, 12)); // back to the first camera, cached before
    frames.back().texts.clear();                   // and the text gone: its pixels are the layer again
    frames.push_back(frame_scene(still, so, 6));
    for (const config & cf : {config{"1 sample + FXAA", 1, true}, config{"1 sample", 1, false}, config{"MSAA 4", 4, false},
                              config{"MSAA 4 + FXAA", 4, true}}) {
        renderer_options ro{w, h, cf.msaa};
        ro.fxaa = cf.fxaa;
        renderer kept(ctx_.caps(), egl_context::loader(), ro);
        for (size_t i = 0; i < frames.size(); ++i) {
            kept.draw(frames[i]);
            const std::vector<uint8_t> a = read(kept);
            renderer fresh(ctx_.caps(), egl_context::loader(), ro);
            fresh.draw(frames[i]);
            EXPECT_EQ(differing(a, read(fresh)), 0u) << cf.name << ", frame " << i << " of the sequence";
        }
    }
}

TEST_F(Render, KeptFramesFollowResize) {
    // A resize drops the layer and what was kept: the next frame is complete at the new size.
    scene_options so = small_options();
    const clip c = prepare_clip(small_results(), "demo", so);
    renderer_options ro{W, H, 1};
    ro.fxaa = true;
    renderer kept(ctx_.caps(), egl_context::loader(), ro);
    for (int f : {4, 5, 6}) kept.draw(frame_scene(c, so, f));
    kept.resize(2 * W, 2 * H);
    scene_options big = so;
    big.width = 2 * W, big.height = 2 * H;
    const clip cb = prepare_clip(small_results(), "demo", big);
    ro.width = 2 * W, ro.height = 2 * H;
    for (int f : {7, 8}) {
        kept.draw(frame_scene(cb, big, f));
        renderer fresh(ctx_.caps(), egl_context::loader(), ro);
        fresh.draw(frame_scene(cb, big, f));
        EXPECT_EQ(differing(read(kept), read(fresh)), 0u) << "frame " << f << " after the resize";
    }
}
