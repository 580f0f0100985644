// Clip and scene building (render/build-scene.h): the automatic camera keeps every joint in the image,
// strips fill it and run left to right, bad results give one-line errors naming the file and the field.
#include "render/math.h"
#include "tests/render/render-test-util.h"

#include <cmath>
#include <utility>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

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

// However far a prediction wanders (here: hidden straight behind the ground truth along the view), a
// strip shows every track of every keyframe: each skeleton in its own place in the row, none covering another.
TEST(RenderScene, StripShowsEveryTrackOfEveryKeyframe) {
    demo_clip_options o;
    o.frames = 60, o.reps = 2, o.prefix_frames = 10, o.bvh_path = "";
    prediction_results r = make_demo_results(o);
    for (int k = 0; k < r.reps; ++k)
        for (int f = 0; f < r.frames; ++f)
            for (int j = 0; j < 22; ++j)
                for (int a = 0; a < 3; ++a)
                    r.pred_xyz[((size_t(k) * r.frames + f) * 22 + j) * 3 + a] = r.gt_xyz[(size_t(f) * 22 + j) * 3 + a] - (a == 0 ? 1.5f : 0.0f);
    for (camera_mode m : {camera_mode::side, camera_mode::front, camera_mode::three_quarter}) {
        scene_options so;
        so.width = 1600, so.height = 400, so.camera = m, so.text = false, so.show_reps = false;
        const clip c = prepare_clip(r, "demo", so);
        const scene s = strip_scene(c, so, 6);
        // 6 keyframes: the observed first one alone, then the ground truth and the prediction of each.
        ASSERT_EQ(s.skeletons.size(), 11u) << name_of(m);
        const mat4 vp = view_projection(s.camera, 4.0f);
        std::vector<std::pair<float, float>> spans;
        for (const skeleton_draw & k : s.skeletons) {
            float lo = 1e9f, hi = -1e9f;
            for (const vec3 & p : k.joints) {
                float x = 0, y = 0;
                ASSERT_TRUE(project(vp, p, 1600, 400, x, y));
                ASSERT_TRUE(x >= 0 && x <= 1600 && y >= 0 && y <= 400) << name_of(m);
                lo = std::min(lo, x), hi = std::max(hi, x);
            }
            spans.push_back({lo, hi});
        }
        for (size_t i = 1; i < spans.size(); ++i) EXPECT_LT(spans[i - 1].second, spans[i].first + 2.0f) << name_of(m) << ": skeleton " << i << " covers the one before";
    }
}

TEST(RenderErrors, BadInputGivesOneLineErrors) {
    const scene_options so;
    prediction_results nan = small_results(6, 2, 2);
    nan.pred_xyz[(1 * 6 + 3) * 22 * 3 + 15 * 3 + 1] = std::nanf("");
    std::string m = error_message([&] { prepare_clip(nan, "nan.npz", so); });
    EXPECT_NE(m.find("nan.npz: array 'pred_xyz' has NaN or Inf (repetition 1, frame 3, joint 15)"), std::string::npos) << m;
    prediction_results gnan = small_results(6, 2, 2);
    gnan.gt_xyz[5] = INFINITY;
    m = error_message([&] { prepare_clip(gnan, "g.npz", so); });
    EXPECT_NE(m.find("g.npz: array 'gt_xyz' has NaN or Inf (frame 0, joint 1)"), std::string::npos) << m;
    prediction_results empty = small_results(6, 2, 2);
    empty.frames = 0;
    empty.pred_xyz.clear();
    m = error_message([&] { prepare_clip(empty, "e.npz", so); });
    EXPECT_NE(m.find("e.npz: the clip has zero length"), std::string::npos) << m;
    prediction_results missing = small_results(6, 2, 2);
    missing.unc_predicted_variance.clear();
    scene_options pv;
    pv.zones = zone_stat::predicted_variance;
    m = error_message([&] { prepare_clip(missing, "m.npz", pv); });
    EXPECT_NE(m.find("m.npz: --zones predicted_variance needs the array 'unc_predicted_variance', which the file lacks"), std::string::npos) << m;
    scene_options rep;
    rep.rep = 5;
    m = error_message([&] { prepare_clip(small_results(6, 2, 2), "r.npz", rep); });
    EXPECT_NE(m.find("--rep 5"), std::string::npos) << m;
    m = error_message([] { parse_camera_mode("fish-eye"); });
    EXPECT_NE(m.find("known cameras: front, side"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

// Calibrated zones (mdmp eval --calibrate): the radius is the calibration's scale times σ, per horizon
// and joint group, and the legend gives the calibration's label instead of k·σ.
TEST(RenderScene, CalibratedZonesUseTheirScaleAndLabel) {
    demo_clip_options o;
    o.frames = 40, o.reps = 3, o.prefix_frames = 10, o.bvh_path = "";
    const prediction_results r = make_demo_results(o);
    auto cal = std::make_shared<zone_calibration>();
    cal->target = 0.9;
    cal->calibrated_on = "cmu22:val";
    cal->horizons_s = {0.5f, 1.0f};
    cal->groups = default_joint_groups();
    for (size_t g = 0; g < cal->groups.size(); ++g) cal->scale.push_back({1.0 + double(g), 3.0 + double(g)});
    scene_options so;
    so.calibration = cal;
    const clip c = prepare_clip(r, "demo", so);
    ASSERT_EQ(c.zone_radii.size(), size_t(r.frames) * 22);
    for (int f : {10, 20, 30, 39})
        for (int j : {0, 10, 15, 20}) {
            const double t = double(f - r.prefix_frames) / r.fps;
            EXPECT_NEAR(zone_radius(c, so, f, j), cal->scale_at(t, j) * r.unc_md[size_t(f) * 22 + size_t(j)], 1e-5) << f << " " << j;
        }
    const scene s = frame_scene(c, so, 30);
    bool labelled = false;
    for (const text_overlay & t : s.texts) labelled = labelled || t.text.rfind("zones: 90 % zone (calibrated on cmu22:val)", 0) == 0;
    EXPECT_TRUE(labelled) << "the legend names the calibrated zone (not \"radius = 90 % zone\")";
}
