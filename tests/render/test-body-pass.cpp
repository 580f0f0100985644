// render/body-pass.h on headless EGL: golden frames of both bodies (the procedural one and BCN_Epileptic.X
// when assimp-testmodels is installed), the GPU skinning's silhouette against the CPU skinning's projected
// vertices, translucent bodies letting the skeleton show, and the scene checks.
#include "engine/body/body-pose.h"
#include "engine/body/procedural-body.h"
#include "engine/body/rig-loader.h"
#include "render/body-pass.h"
#include "render/math.h"
#include "tests/render/render-test-util.h"

#include <filesystem>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

class RenderBody : public Render {
public:
    cv::Mat frame(const body::body_rig & rig, scene_options so, int f, int w, int h, scene * out = nullptr) {
        renderer r(ctx_.caps(), egl_context::loader(), {w, h, 4});
        so.width = w, so.height = h;
        so.body.rig = std::make_shared<const body::body_rig>(rig);
        so.body.mesh = r.upload_body_mesh(body_mesh_of(rig));
        const clip c = prepare_clip(small_results(), "demo", so);
        const scene s = frame_scene(c, so, f);
        if (out) *out = s;
        r.draw(s);
        std::vector<uint8_t> rgba;
        r.read_rgba(rgba);
        cv::Mat m(h, w, CV_8UC4, rgba.data()), bgr;
        cv::cvtColor(m, bgr, cv::COLOR_RGBA2BGR);
        return bgr.clone();
    }
    egl_context & ctx() { return ctx_; }
};

namespace {

scene_options body_options_for(body_mode mode, float alpha = -1) {
    scene_options so = small_options();
    so.text = false;
    so.zones = zone_stat::none;
    so.show_reps = false;
    so.camera = camera_mode::follow;
    so.body.mode = mode;
    so.body.alpha = alpha;
    return so;
}

bool have_default() { return body::have_rig_loader() && std::filesystem::exists(body::default_body_model); }

} // namespace

TEST_F(RenderBody, GoldenFrames) {
    // The prediction alone (the small clip's ground truth would cover it), a translucent observed body, the rig.
    const body::body_rig proc = body::procedural_body();
    scene_options pred = body_options_for(body_mode::mesh);
    pred.show_gt = false;
    expect_golden(frame(proc, pred, 20, 320, 180), "body-procedural-frame20.png");
    expect_golden(frame(proc, body_options_for(body_mode::both), 4, 320, 180), "body-procedural-both-frame4.png");
    if (!have_default()) GTEST_SKIP() << body::default_body_model << " is not installed (assimp-testmodels): its golden frame is not checked";
    expect_golden(frame(body::load_body_rig(body::default_body_model), pred, 20, 320, 180), "body-bcn-frame20.png");
}

TEST_F(RenderBody, GpuSkinningCoversTheCpuSkinnedVertices) {
    // Only the highlighted prediction, on a flat background: the drawn pixels' box is the box of the
    // CPU-skinned vertices projected with the same camera (within the 2-pixel rasterisation margin).
    scene_options so = body_options_for(body_mode::mesh);
    so.show_gt = false;
    so.trails = false;
    const body::body_rig rig = body::procedural_body();
    const int w = 320, h = 180;
    scene s;
    cv::Mat img = frame(rig, so, 20, w, h, &s);
    ASSERT_EQ(s.bodies.size(), 1u);
    s.floor.visible = false;
    renderer r(ctx().caps(), egl_context::loader(), {w, h, 1});
    s.bodies[0].mesh = r.upload_body_mesh(body_mesh_of(rig));
    r.draw(s);
    std::vector<uint8_t> px;
    r.read_rgba(px);
    int lo[2] = {w, h}, hi[2] = {-1, -1};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const uint8_t * p = &px[(size_t(y) * w + size_t(x)) * 4];
            const rgba & bg = s.background_top;
            if (std::abs(int(p[0]) - int(bg[0] * 255 + 0.5f)) + std::abs(int(p[1]) - int(bg[1] * 255 + 0.5f)) > 12)
                lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x), lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
        }
    body::body_pose pose;
    for (int j = 0; j < skeleton::n_joints; ++j)
        for (int k = 0; k < 12; ++k) pose.skin[size_t(j)][size_t(k)] = s.bodies[0].palette[size_t(j)][size_t(k)];
    const mat4 vp = view_projection(s.camera, float(w) / float(h));
    float plo[2] = {1e9f, 1e9f}, phi[2] = {-1e9f, -1e9f};
    for (const body::vec3f & v : body::skin_vertices(rig, pose)) {
        float x = 0, y = 0;
        ASSERT_TRUE(project(vp, {v[0], v[1], v[2]}, w, h, x, y));
        plo[0] = std::min(plo[0], x), phi[0] = std::max(phi[0], x), plo[1] = std::min(plo[1], y), phi[1] = std::max(phi[1], y);
    }
    ASSERT_GE(hi[0], 0) << "nothing drawn";
    EXPECT_NEAR(lo[0], plo[0], 2.0f);
    EXPECT_NEAR(hi[0], phi[0], 2.0f);
    EXPECT_NEAR(lo[1], plo[1], 2.0f);
    EXPECT_NEAR(hi[1], phi[1], 2.0f);
    (void)img;
}

TEST_F(RenderBody, TranslucentBodiesShowTheSkeletonInside) {
    // Against the skeleton alone: an opaque body hides the skeleton (a large change), a translucent one
    // lets it show (a smaller change), and more so the more transparent it is.
    const body::body_rig rig = body::procedural_body();
    scene_options so = body_options_for(body_mode::skeleton);
    so.show_gt = false;
    const cv::Mat skel = frame(rig, so, 20, 320, 180);
    auto change = [&](float alpha) {
        scene_options b = so;
        b.body.mode = body_mode::both;
        b.body.alpha = alpha;
        return cv::norm(frame(rig, b, 20, 320, 180), skel, cv::NORM_L1);
    };
    const double opaque = change(1.0f), half = change(0.5f), faint = change(0.2f);
    EXPECT_GT(opaque, 0);
    EXPECT_LT(half, opaque * 0.8) << opaque << " " << half;
    EXPECT_LT(faint, half) << half << " " << faint;
}

TEST_F(RenderBody, ScenesNameABadBody) {
    renderer r(ctx().caps(), egl_context::loader(), {64, 64, 1});
    scene s;
    s.bodies.push_back({});
    try {
        r.draw(s);
        FAIL() << "a body without an uploaded mesh was drawn";
    } catch (const mdmp::error & e) {
        EXPECT_NE(std::string(e.what()).find("scene.bodies[0]"), std::string::npos) << e.what();
    }
    body_mesh_data bad = body_mesh_of(body::procedural_body());
    bad.joints[3][1] = 200;
    EXPECT_THROW(r.upload_body_mesh(bad), mdmp::error);
}
