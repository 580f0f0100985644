#include "viewer/orbit-camera.h"

#include "render/math.h"
#include "tests/support/demo-clip.h"

#include <gtest/gtest.h>

using namespace mdmp;
using namespace mdmp::viewer;
using render::operator-;
using render::operator+;
using render::operator*;

namespace {

render::clip demo_clip(const render::scene_options & o = {}) {
    render::demo_clip_options d;
    d.bvh_path = "";
    d.frames = 80;
    d.reps = 4;
    d.prefix_frames = 20;
    return render::prepare_clip(render::make_demo_results(d), "demo", o);
}

void expect_near(render::vec3 a, render::vec3 b, float tol, const char * what) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[size_t(k)], b[size_t(k)], tol) << what << "[" << k << "]";
}

} // namespace

TEST(OrbitCamera, PresetsEqualMdmpRenderCameras) {
    const render::clip c = demo_clip();
    const std::pair<camera_preset, render::camera_mode> presets[] = {
        {camera_preset::front, render::camera_mode::front}, {camera_preset::side, render::camera_mode::side},
        {camera_preset::top, render::camera_mode::top}, {camera_preset::three_quarter, render::camera_mode::three_quarter}};
    for (auto [p, mode] : presets) {
        render::scene_options o;
        o.camera = mode;
        const render::camera_desc want = render::frame_scene(c, o, 30).camera;
        camera_state cs;
        set_preset(cs, p, c, float(o.width) / float(o.height));
        const render::camera_desc got = to_camera_desc(cs);
        expect_near(got.eye, want.eye, 2e-4f, render::name_of(mode));
        expect_near(got.target, want.target, 1e-6f, render::name_of(mode));
        EXPECT_FLOAT_EQ(got.fov_y_deg, want.fov_y_deg);
        EXPECT_NEAR(got.near_m, want.near_m, 2e-4f);
        EXPECT_NEAR(got.far_m, want.far_m, 2e-4f);
        // The up vectors differ (ours is orthogonal to the view) but give the same view matrix.
        const render::mat4 a = render::look_at(got.eye, got.target, got.up), b = render::look_at(want.eye, want.target, want.up);
        for (int i = 0; i < 16; ++i) EXPECT_NEAR(a[size_t(i)], b[size_t(i)], 5e-4f) << render::name_of(mode) << " view[" << i << "]";
    }
}

TEST(OrbitCamera, DefaultFramingIsThreeQuarter) {
    const render::clip c = demo_clip();
    camera_state a, b;
    update_camera(a, c, 16.0f / 9.0f, {}, 0);
    set_preset(b, camera_preset::three_quarter, c, 16.0f / 9.0f);
    EXPECT_TRUE(a.framed);
    EXPECT_FLOAT_EQ(a.yaw_deg, b.yaw_deg);
    EXPECT_FLOAT_EQ(a.distance_m, b.distance_m);
    // Framed once: a later update keeps the user's view.
    orbit(a, 50, 0);
    const float yaw = a.yaw_deg;
    update_camera(a, c, 16.0f / 9.0f, {}, 0);
    EXPECT_FLOAT_EQ(a.yaw_deg, yaw);
    // A preset asked for without a clip (scripts) is applied at the next update.
    a.preset = camera_preset::top;
    a.reframe = true;
    update_camera(a, c, 16.0f / 9.0f, {}, 0);
    EXPECT_FALSE(a.reframe);
    EXPECT_NEAR(a.pitch_deg, 88.854f, 0.01f);
}

TEST(OrbitCamera, OrbitKeepsDistanceAndClampsPitch) {
    camera_state c;
    const float d0 = render::length(to_camera_desc(c).eye - c.target);
    orbit(c, 120, -40);
    EXPECT_NEAR(render::length(to_camera_desc(c).eye - c.target), d0, 1e-4f);
    EXPECT_NEAR(c.yaw_deg, 35 - 36, 1e-4f);
    EXPECT_NEAR(c.pitch_deg, 18 - 12, 1e-4f);
    orbit(c, 0, 10000);
    EXPECT_FLOAT_EQ(c.pitch_deg, max_pitch_deg);
    orbit(c, 0, -20000);
    EXPECT_FLOAT_EQ(c.pitch_deg, -max_pitch_deg);
    const render::camera_desc d = to_camera_desc(c);
    EXPECT_NEAR(render::dot(d.up, render::normalize(d.target - d.eye)), 0, 1e-5f); // never degenerate
}

TEST(OrbitCamera, PanMovesTheTargetInTheViewPlane) {
    camera_state c;
    const render::vec3 t0 = c.target;
    pan(c, 100, 0, 720);
    const render::vec3 moved = c.target - t0;
    EXPECT_NEAR(render::dot(moved, view_direction(c)), 0, 1e-5f);
    const float m_per_px = 2 * c.distance_m * std::tan(c.fov_y_deg * 3.14159265f / 360) / 720;
    EXPECT_NEAR(render::length(moved), 100 * m_per_px, 1e-4f);
    EXPECT_NEAR(moved[1], 0, 1e-6f); // horizontal drag: no height change
}

TEST(OrbitCamera, ZoomIsMultiplicativeAndClamped) {
    camera_state c;
    c.distance_m = 10;
    zoom(c, 1);
    EXPECT_NEAR(c.distance_m, 9, 1e-5f);
    zoom(c, -2);
    EXPECT_NEAR(c.distance_m, 9 / 0.81f, 1e-4f);
    zoom(c, 1000);
    EXPECT_FLOAT_EQ(c.distance_m, min_distance_m);
    zoom(c, -1000);
    EXPECT_FLOAT_EQ(c.distance_m, max_distance_m);
}

TEST(OrbitCamera, FollowRootIsFramerateIndependent) {
    camera_state a, b;
    a.target = b.target = {0, 1, 0};
    follow_root(a, {1, 5, 2}, 0.1);
    for (int i = 0; i < 6; ++i) follow_root(b, {1, 5, 2}, 0.1 / 6);
    EXPECT_NEAR(a.target[0], b.target[0], 1e-5f);
    EXPECT_NEAR(a.target[2], b.target[2], 1e-5f);
    EXPECT_NEAR(a.target[0], 1 - std::pow(0.88f, 2), 1e-5f); // two 20 fps frames of build-scene's 0.12
    EXPECT_FLOAT_EQ(a.target[1], 1);
}

TEST(OrbitCamera, PickFindsTheJointUnderTheCursor) {
    camera_state cs;
    const render::camera_desc cam = to_camera_desc(cs);
    const float aspect = 16.0f / 9.0f;
    const std::vector<render::vec3> joints = {{0, 1, 0}, {0.5f, 1.2f, 0}, {-0.4f, 0.3f, 0.2f}};
    const render::mat4 vp = render::view_projection(cam, aspect);
    for (size_t j = 0; j < joints.size(); ++j) {
        float px = 0, py = 0;
        ASSERT_TRUE(render::project(vp, joints[j], 1280, 720, px, py));
        const float nx = px / 1280 * 2 - 1 + 0.004f, ny = 1 - py / 720 * 2; // a couple of pixels off
        EXPECT_EQ(pick_joint(cam, aspect, joints, nx, ny, 12, 720), int(j));
    }
    EXPECT_EQ(pick_joint(cam, aspect, joints, 0.95f, 0.95f, 12, 720), -1);
    // Two joints on one ray: the nearer one wins.
    const render::vec3 dir = render::normalize(cam.eye - cam.target);
    const std::vector<render::vec3> stacked = {cam.target, cam.target + dir * 1.0f};
    EXPECT_EQ(pick_joint(cam, aspect, stacked, 0, 0, 12, 720), 1);
}
