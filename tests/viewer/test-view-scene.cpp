#include "engine/body/procedural-body.h"
#include "viewer/view-scene.h"

#include "engine/core/error.h"
#include "tests/support/demo-clip.h"
#include "viewer/orbit-camera.h"

#include <gtest/gtest.h>

using namespace mdmp;
using namespace mdmp::viewer;

namespace {

prediction_results demo(int reps = 4) {
    render::demo_clip_options d;
    d.bvh_path = "";
    d.frames = 60;
    d.reps = reps;
    d.prefix_frames = 20;
    return render::make_demo_results(d);
}

viewer_state state_with(prediction_results r) {
    viewer_state s;
    s.results = std::move(r);
    s.timeline.frame = 40;
    return s;
}

void expect_same_skeletons(const render::scene & a, const render::scene & b) {
    ASSERT_EQ(a.skeletons.size(), b.skeletons.size());
    for (size_t k = 0; k < a.skeletons.size(); ++k) {
        EXPECT_EQ(a.skeletons[k].joints, b.skeletons[k].joints) << "skeleton " << k;
        EXPECT_EQ(a.skeletons[k].colors, b.skeletons[k].colors) << "skeleton " << k;
    }
}

} // namespace

TEST(ViewScene, DefaultStateIsMdmpRendersSceneWithTheViewersCamera) {
    viewer_state s = state_with(demo());
    const render::scene_options o = scene_options_of(s, 640, 360);
    const render::clip c = render::prepare_clip(results_to_show(s), "demo", o);
    frame_clip(s.camera, c, 640.0f / 360.0f);
    orbit(s.camera, 80, 10);
    const render::scene got = view_scene(s, c, 640, 360);
    render::scene_options ref;
    ref.width = 640, ref.height = 360;
    const render::scene want = render::frame_scene(c, ref, 40);
    expect_same_skeletons(got, want);
    ASSERT_EQ(got.spheres.size(), want.spheres.size());
    ASSERT_FALSE(got.spheres.empty()); // zones drawn by default
    for (size_t k = 0; k < got.spheres.size(); ++k) EXPECT_EQ(got.spheres[k].radius_m, want.spheres[k].radius_m);
    EXPECT_EQ(got.segments.size(), want.segments.size());
    ASSERT_EQ(got.texts.size(), want.texts.size());
    for (size_t k = 0; k < got.texts.size(); ++k) EXPECT_EQ(got.texts[k].text, want.texts[k].text);
    const render::camera_desc cam = to_camera_desc(s.camera);
    EXPECT_EQ(got.camera.eye, cam.eye);
    EXPECT_NE(got.camera.eye, want.camera.eye); // orbited away from the default
}

TEST(ViewScene, LayersChangeWhatIsDrawn) {
    viewer_state s = state_with(demo());
    const render::clip c = render::prepare_clip(results_to_show(s), "demo", scene_options_of(s, 320, 240));
    const render::scene all = view_scene(s, c, 320, 240);
    const prediction_results & r = *s.results;
    const size_t gt_first = size_t(40) * 22 * 3; // the GT pose at frame 40
    auto has_gt = [&](const render::scene & sc) {
        for (const auto & k : sc.skeletons)
            if (k.joints[0][0] == r.gt_xyz[gt_first] && k.joints[0][1] == r.gt_xyz[gt_first + 1] && k.joints[0][2] == r.gt_xyz[gt_first + 2]) return true;
        return false;
    };
    EXPECT_TRUE(has_gt(all));
    s.layers.gt = false;
    const render::scene no_gt = view_scene(s, c, 320, 240);
    EXPECT_FALSE(has_gt(no_gt));
    EXPECT_EQ(no_gt.skeletons.size(), all.skeletons.size() - 1);
    s.layers.faint_reps = false;
    EXPECT_EQ(view_scene(s, c, 320, 240).skeletons.size(), 1u); // only the mean
    s.layers.reps = reps_shown::all;
    EXPECT_EQ(view_scene(s, c, 320, 240).skeletons.size(), size_t(r.reps) + 1);
    s.layers.floor = s.layers.text = s.layers.trails = false;
    const render::scene bare = view_scene(s, c, 320, 240);
    EXPECT_FALSE(bare.floor.visible);
    EXPECT_TRUE(bare.texts.empty());
    EXPECT_TRUE(bare.segments.empty());
    s.layers.zones = render::zone_stat::none;
    EXPECT_TRUE(view_scene(s, c, 320, 240).spheres.empty());
}

TEST(ViewScene, BodyLayerDrawsBodiesWithTheRenderersHandle) {
    viewer_state s = state_with(demo());
    const render::clip c = render::prepare_clip(results_to_show(s), "demo", scene_options_of(s, 320, 240));
    s.timeline.frame = 40;
    s.layers.body = render::body_mode::mesh;
    s.layers.body_rig = std::make_shared<const body::body_rig>(body::procedural_body());
    EXPECT_TRUE(view_scene(s, c, 320, 240).bodies.empty()); // not uploaded: skeletons only
    const render::scene m = view_scene(s, c, 320, 240, {3});
    ASSERT_FALSE(m.bodies.empty());
    EXPECT_EQ(m.bodies[0].mesh.id, 3u);
    EXPECT_EQ(m.bodies[0].color[3], 1.0f);
    s.layers.body = render::body_mode::both;
    s.layers.body_alpha = 0.3f;
    EXPECT_FLOAT_EQ(view_scene(s, c, 320, 240, {3}).bodies[0].color[3], 0.3f);
}

TEST(ViewScene, OneRepetitionIsHighlighted) {
    viewer_state s = state_with(demo());
    s.layers.reps = reps_shown::one;
    s.layers.rep = 2;
    const render::scene_options o = scene_options_of(s, 320, 240);
    EXPECT_EQ(o.rep, 2);
    s.layers.rep = 99;
    EXPECT_EQ(scene_options_of(s, 320, 240).rep, 3); // clamped to the file's repetitions
}

TEST(ViewScene, MissingZoneArraysFallBackToNone) {
    prediction_results r = demo();
    r.unc_predicted_variance.clear();
    viewer_state s = state_with(r);
    s.layers.zones = render::zone_stat::predicted_variance;
    EXPECT_EQ(scene_options_of(s, 320, 240).zones, render::zone_stat::none);
    EXPECT_NO_THROW(render::prepare_clip(results_to_show(s), "demo", scene_options_of(s, 320, 240)));
}

TEST(ViewScene, DenoiseStepShowsThatStepsJoints) {
    prediction_results r = demo(2);
    const size_t n = r.pred_xyz.size();
    r.steps = 3;
    for (int k = 0; k < 3; ++k)
        for (size_t i = 0; i < n; ++i) r.steps_x0_xyz.push_back(r.pred_xyz[i] + (i % 3 == 0 ? 0.1f * float(k + 1) : 0.0f));
    for (int k = 0; k < 3; ++k) {
        const prediction_results d = clip_at_denoise_step(r, k);
        ASSERT_EQ(d.pred_xyz.size(), n);
        EXPECT_FLOAT_EQ(d.pred_xyz[0], r.pred_xyz[0] + 0.1f * float(k + 1));
    }
    EXPECT_EQ(clip_at_denoise_step(r, 99).pred_xyz, clip_at_denoise_step(r, 2).pred_xyz);
    viewer_state s = state_with(r);
    s.denoise.active = true;
    s.denoise.step = 1;
    s.layers.faint_reps = false;
    const render::clip c = render::prepare_clip(results_to_show(s), "demo", scene_options_of(s, 320, 240));
    const render::scene sc = view_scene(s, c, 320, 240);
    const render::pose_22 mean_final = render::highlighted_joints(render::prepare_clip(r, "r", {}), {}, 40);
    EXPECT_NEAR(sc.skeletons.back().joints[5][0], mean_final[5][0] + 0.2f, 1e-5f);
    EXPECT_NEAR(sc.skeletons.back().joints[5][1], mean_final[5][1], 1e-6f);
}

TEST(ViewScene, SnapshotResultsCarryTheBase) {
    const prediction_results base = demo(3);
    std::vector<float> x0(base.pred_xyz.size(), 0.5f);
    const prediction_results s = results_from_snapshot(base, x0, 3, base.frames);
    EXPECT_EQ(s.pred_xyz, x0);
    EXPECT_EQ(s.gt_xyz, base.gt_xyz);
    EXPECT_EQ(s.prefix_frames, base.prefix_frames);
    EXPECT_EQ(s.unc_md, base.unc_md);
    const prediction_results two = results_from_snapshot(base, std::vector<float>(size_t(2) * base.frames * 66, 0.f), 2, base.frames);
    EXPECT_TRUE(two.unc_denoising.empty()); // shaped for 3 repetitions
    EXPECT_THROW(results_from_snapshot(base, x0, 2, base.frames), mdmp::error);
}

// `mdmp view --calibration FILE`: mode-divergence zones take the calibration's scale, other statistics
// keep k·σ.
TEST(ViewScene, CalibratedZonesReplaceKSigma) {
    viewer_state s = state_with(demo());
    auto cal = std::make_shared<zone_calibration>();
    cal->calibrated_on = "cmu22:val";
    cal->horizons_s = {0.5f};
    cal->groups = default_joint_groups();
    cal->scale.assign(cal->groups.size(), {3.5});
    s.layers.calibration = cal;
    render::scene_options o = scene_options_of(s, 640, 360);
    ASSERT_EQ(o.calibration, cal);
    const render::clip c = render::prepare_clip(results_to_show(s), "demo", o);
    const render::scene got = view_scene(s, c, 640, 360);
    ASSERT_FALSE(got.spheres.empty());
    s.layers.calibration = nullptr;
    s.layers.zone_scale = 3.5f;
    const render::scene_options k = scene_options_of(s, 640, 360);
    const render::scene want = view_scene(s, render::prepare_clip(results_to_show(s), "demo", k), 640, 360);
    ASSERT_EQ(got.spheres.size(), want.spheres.size());
    for (size_t i = 0; i < got.spheres.size(); ++i) EXPECT_NEAR(got.spheres[i].radius_m, want.spheres[i].radius_m, 1e-6);
    s.layers.calibration = cal;
    s.layers.zones = render::zone_stat::denoising;
    EXPECT_EQ(scene_options_of(s, 640, 360).calibration, nullptr);
}
