// mdmp's prediction pipeline against the PyTorch/numpy reference (tools/reference/make_humanml_fixtures.py).
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "engine/prediction/metrics.h"
#include "engine/prediction/uncertainty.h"
#include "engine/formats/npy.h"
#include "engine/prediction/prediction.h"
#include "tests/test-util.h"

#include <cmath>

using namespace mdmp;
using namespace mdmp::test;

TEST(HumanML, JointMapAndModeDivergenceMatchReference) {
    safetensors_file g(fixture("humanml.golden.safetensors"));
    auto in = g.f32("joint_map_in");
    auto out = humanml::features_to_joints(in, int(g.get("joint_map_in").shape[0]));
    auto ref = g.f32("joint_map_out");
    EXPECT_LE(max_abs_diff(out.data(), ref.data(), ref.size()), 1e-4f);
    const auto & s = g.get("md_pred").shape;
    mode_divergence md = compute_mode_divergence(g.f32("md_pred"), int(s[0]), int(s[1]));
    auto sd = g.f32("md_std"), mean = g.f32("md_mean");
    EXPECT_LE(max_abs_diff(md.xyz.data(), sd.data(), sd.size()), 1e-6f);
    EXPECT_LE(max_abs_diff(md.mean.data(), mean.data(), mean.size()), 1e-6f);
    const auto & ms = g.get("mp_pred").shape;
    horizon_errors he = mpjpe_by_horizon(g.f32("mp_pred"), int(ms[0]), int(ms[1]), g.f32("mp_gt"), int(g.get("mp_gt").shape[0]), 50, 20.0f);
    auto mm = g.f32("mp_mm"), hs = g.f32("mp_horizons_s");
    ASSERT_EQ(he.mpjpe_mm.size(), mm.size());
    EXPECT_LE(max_abs_diff(he.mpjpe_mm.data(), mm.data(), mm.size()), 1e-2f);
    EXPECT_EQ(he.horizons_s, std::vector<float>(hs.begin(), hs.end()));
}

TEST(Prediction, PipelineMatchesReference) {
    mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    safetensors_file g(fixture("tiny_hml.golden.safetensors"));
    const int R = 3, N = 196, F = 263, T = 50;
    // Deterministic test noise, the formula of the golden file's metadata "noise_formula".
    std::vector<float> noise(size_t(T + 1) * R * N * F);
    for (int k = 0; k <= T; ++k)
        for (int r = 0; r < R; ++r)
            for (int f = 0; f < N; ++f)
                for (int c = 0; c < F; ++c)
                    noise[((size_t(k) * R + r) * N + f) * F + c] =
                        float(std::sin(0.37 * (k + 1) + 1.3 * (r + 1) + 0.011 * f * (c + 1) + 0.5 * c) * 1.5);
    temp_dir d;
    write_npy(d.file("noise.npy"), {T + 1, R, N, F}, noise.data());
    prediction_request req;
    auto in = g.f32("input_features");
    req.motion.assign(in.begin(), in.end());
    req.motion_frames = int(g.get("input_features").shape[0]);
    req.reps = R;
    auto te = g.f32("text_embed");
    req.text_embed.assign(te.begin(), te.end());
    req.guidance = 2.5f;
    req.noise_file = d.file("noise.npy");
    req.observed_prefix = false; // the reference keeps the model's reconstruction of the prefix
    thread_pool pool(2);
    prediction_results r = run_prediction(m, pool, req);

    auto cmp = [&](const char * name, const std::vector<float> & ours, float tol) {
        auto ref = g.f32(name);
        ASSERT_EQ(ref.size(), ours.size()) << name;
        EXPECT_GT(max_abs(ref.data(), ref.size()), 0.0f) << name;
        EXPECT_LE(max_abs_diff(ours.data(), ref.data(), ref.size()), tol) << name;
    };
    if (g.get("pred_features").shape[0] == R) cmp("pred_features", r.pred_features, 2e-3f);
    cmp("pred_xyz", r.pred_xyz, 1e-3f);
    cmp("gt_xyz", r.gt_xyz, 1e-5f);
    cmp("unc_mode_divergence_xyz", r.unc_md_xyz, 1e-3f);
    cmp("unc_mode_divergence", r.unc_md, 1e-3f);
    cmp("mpjpe_mm", r.mpjpe_mm, 0.5f);
    cmp("mpjpe_horizons_s", r.mpjpe_horizons_s, 1e-6f);
    // Variance-like indices span decades (predicted variance 1e-6 … 1e-3): compare relatively.
    for (const char * name : {"unc_denoising", "unc_predicted_variance"}) {
        auto ref = g.f32(name);
        const auto & ours = std::string(name) == "unc_denoising" ? r.unc_denoising : r.unc_predicted_variance;
        ASSERT_EQ(ref.size(), ours.size()) << name;
        for (size_t i = 0; i < ref.size(); ++i) ASSERT_NEAR(ours[i], ref[i], 1e-4f * std::fabs(ref[i]) + 1e-9f) << name << " " << i;
    }
}
