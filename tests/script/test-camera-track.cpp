// Cameras of scripted panels: a preset looks at the clip's framing from its direction and far enough to
// hold it; keyframes are reached exactly at their times and blended between; linked framings hold
// every clip.
#include "render/math.h"
#include "script/camera-track.h"
#include "tests/support/demo-clip.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace mdmp;
using mdmp::script::camera_at;
using mdmp::script::camera_spec;
using mdmp::script::frame_clips;
using mdmp::script::framing;
using namespace mdmp::render;

namespace {

clip demo(float drift, int frames = 60) {
    demo_clip_options o;
    o.frames = frames, o.reps = 3, o.prefix_frames = 10, o.bvh_path = "", o.drift_m = drift;
    scene_options so;
    so.text = false;
    return prepare_clip(make_demo_results(o), "demo", so);
}

float azimuth_of(const camera_desc & c) {
    const vec3 d = c.eye - c.target;
    return std::atan2(d[0], d[2]) * 180.0f / 3.14159265f;
}

} // namespace

TEST(CameraTrack, PresetHoldsTheWholeClipInView) {
    const clip c = demo(0.4f);
    const framing f = frame_clips({&c}, {});
    for (camera_mode m : {camera_mode::front, camera_mode::side, camera_mode::three_quarter, camera_mode::top}) {
        camera_spec spec;
        spec.preset = m;
        const camera_desc cam = camera_at(spec, f, 0, 0, 16.0f / 9);
        EXPECT_LT(length(cam.target - c.bound_center), 1e-4f) << name_of(m);
        const mat4 vp = view_projection(cam, 16.0f / 9);
        for (int fr = 0; fr < c.frames; fr += 7)
            for (int j = 0; j < 22; ++j) {
                const float * p = &c.r.gt_xyz[(size_t(fr) * 22 + size_t(j)) * 3];
                float x = 0, y = 0;
                ASSERT_TRUE(project(vp, {p[0], p[1], p[2]}, 1600, 900, x, y));
                EXPECT_TRUE(x >= 0 && x <= 1600 && y >= 0 && y <= 900) << name_of(m) << " frame " << fr << " joint " << j;
            }
    }
}

TEST(CameraTrack, KeyframesAreReachedAndBlended) {
    const clip c = demo(0.2f);
    const framing f = frame_clips({&c}, {});
    camera_spec spec;
    spec.keyframes = {{.t = 1, .azimuth_deg = 10.0f, .elevation_deg = 20.0f, .distance_m = 4.0f, .target = vec3{0, 1, 0}},
                      {.t = 3, .azimuth_deg = 90.0f, .elevation_deg = 20.0f, .distance_m = 6.0f, .target = vec3{1, 1, 0}}};
    for (bool smooth : {true, false}) {
        spec.smooth = smooth;
        const camera_desc a = camera_at(spec, f, 0.2, 0, 1), b = camera_at(spec, f, 1, 0, 1), m = camera_at(spec, f, 2, 0, 1), e = camera_at(spec, f, 9, 0, 1);
        EXPECT_NEAR(azimuth_of(a), 10, 1e-3);  // before the first keyframe: the first
        EXPECT_NEAR(azimuth_of(b), 10, 1e-3);
        EXPECT_NEAR(length(b.eye - b.target), 4, 1e-4);
        EXPECT_NEAR(azimuth_of(e), 90, 1e-3);  // after the last: the last
        EXPECT_NEAR(length(e.eye - e.target), 6, 1e-4);
        // Half-way in time is half-way in both interpolations (smoothstep(0.5) = 0.5).
        EXPECT_NEAR(azimuth_of(m), 50, 1e-3);
        EXPECT_NEAR(length(m.eye - m.target), 5, 1e-4);
        EXPECT_NEAR(m.target[0], 0.5f, 1e-5);
        const camera_desc q = camera_at(spec, f, 1.5, 0, 1); // a quarter: smoothstep lags behind linear
        EXPECT_NEAR(azimuth_of(q), smooth ? 10 + 80 * 0.15625f : 30, 1e-3);
    }
    // A keyframe without a distance keeps the preset's framing distance.
    camera_spec only_angle;
    only_angle.keyframes = {{.t = 0, .azimuth_deg = 45.0f}};
    camera_spec plain;
    EXPECT_NEAR(length(camera_at(only_angle, f, 0, 0, 1).eye - c.bound_center), length(camera_at(plain, f, 0, 0, 1).eye - c.bound_center), 1e-4);
}

TEST(CameraTrack, LinkedFramingHoldsEveryClip) {
    const clip a = demo(0.1f), b = demo(2.5f);
    const framing f = frame_clips({&a, &b}, {});
    for (const clip * c : {&a, &b}) EXPECT_LE(length(c->bound_center - f.center) + c->bound_radius, f.radius + 1e-4f);
    EXPECT_GE(f.radius, std::max(a.bound_radius, b.bound_radius));
}
