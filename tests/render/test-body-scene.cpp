// render/body-scene.h with build-scene.h: which tracks get bodies and skeletons in each --body mode, the
// materials of ground truth and predictions, the opacity rule, and posed bodies on the joints (no GL).
#include "engine/body/body-pose.h"
#include "engine/body/procedural-body.h"
#include "render/body-scene.h"
#include "tests/render/render-test-util.h"

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

namespace {

scene_options with_body(body_mode mode, bool all_reps = false) {
    scene_options so = small_options();
    so.body.mode = mode;
    so.body.all_reps = all_reps;
    so.body.rig = std::make_shared<const body::body_rig>(body::procedural_body());
    so.body.mesh = {1}; // a handle as a renderer would give it; nothing is drawn here
    return so;
}

size_t visible_skeletons(const scene & s) {
    size_t n = 0;
    for (const skeleton_draw & k : s.skeletons)
        n += std::any_of(k.parents.begin(), k.parents.end(), [](int p) { return p >= 0; });
    return n;
}

} // namespace

TEST(BodyScene, ModesChooseSkeletonsBodiesOrBoth) {
    const prediction_results r = small_results(24, 4, 8);
    const clip c = prepare_clip(r, "demo", small_options());
    const scene sk = frame_scene(c, with_body(body_mode::skeleton), 20);
    EXPECT_TRUE(sk.bodies.empty());
    const size_t tracks = visible_skeletons(sk); // GT, 4 faint repetitions, the mean
    EXPECT_EQ(tracks, 6u);

    const scene mesh = frame_scene(c, with_body(body_mode::mesh), 20);
    ASSERT_EQ(mesh.bodies.size(), 2u); // GT and the mean; the repetitions stay faint skeletons
    EXPECT_EQ(visible_skeletons(mesh), 4u);
    EXPECT_EQ(mesh.bodies[0].color, body_gt_color);
    EXPECT_EQ(mesh.bodies[1].color, body_pred_color);
    EXPECT_EQ(mesh.skeletons.size(), sk.skeletons.size()); // hidden ones keep their contact shadows

    const scene all = frame_scene(c, with_body(body_mode::mesh, true), 20);
    EXPECT_EQ(all.bodies.size(), 6u);
    EXPECT_EQ(visible_skeletons(all), 0u);
    EXPECT_LT(all.bodies[1].color[3], 1.0f); // repetitions: faint

    const scene both = frame_scene(c, with_body(body_mode::both), 20);
    EXPECT_EQ(both.bodies.size(), 2u);
    EXPECT_EQ(visible_skeletons(both), 6u);
    EXPECT_NEAR(both.bodies[0].color[3], 0.45f, 1e-6f); // auto: translucent, so the skeleton shows

    const scene observed = frame_scene(c, with_body(body_mode::mesh), 2);
    ASSERT_EQ(observed.bodies.size(), 1u);
    EXPECT_EQ(observed.bodies[0].color, body_observed_color);
    // Without a handle (nothing uploaded) the mode draws skeletons only.
    scene_options none = with_body(body_mode::mesh);
    none.body.mesh = {};
    EXPECT_TRUE(frame_scene(c, none, 20).bodies.empty());
}

TEST(BodyScene, PosedBodyStartsEveryBoneAtItsJoint) {
    const body::body_rig rig = body::procedural_body();
    const clip c = prepare_clip(small_results(24, 4, 8), "demo", small_options());
    const pose_22 p = highlighted_joints(c, small_options(), 20);
    const body_draw b = posed_body(rig, {1}, p, {1, 0, 0, 0.5f});
    ASSERT_EQ(b.palette.size(), size_t(skeleton::n_joints));
    for (int j = 0; j < skeleton::n_joints; ++j) {
        const body::vec3f q = body::transform(b.palette[size_t(j)], rig.rest_joints[size_t(j)]);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(q[size_t(k)], p[size_t(j)][size_t(k)], 1e-4f);
        for (int k = 0; k < 3; ++k) EXPECT_TRUE(b.lo[size_t(k)] < p[size_t(j)][size_t(k)] && p[size_t(j)][size_t(k)] < b.hi[size_t(k)]);
    }
    EXPECT_EQ(parse_body_mode("both"), body_mode::both);
    EXPECT_THROW(parse_body_mode("skin"), mdmp::error);
}
