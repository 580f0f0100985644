#include "engine/evaluation/item-metrics.h"
#include "engine/network/model.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <cmath>

using namespace mdmp;
using namespace mdmp::test;

TEST(ItemMetrics, ColumnsOfAKnownPrediction) {
    prediction_results r;
    r.reps = 2, r.frames = 80, r.prefix_frames = 50, r.gt_frames = 80, r.fps = 20;
    const size_t per = size_t(80) * 22 * 3;
    r.gt_xyz.assign(per, 0.0f);
    r.pred_xyz.assign(2 * per, 0.0f);
    for (size_t i = 0; i < per; i += 3) {
        r.gt_xyz[i + 1] = 0.05f;
        r.pred_xyz[i] = 0.1f, r.pred_xyz[per + i] = -0.1f;
    }
    // σ of two repetitions a, b is |a − b| / √2 per axis: x 0.1414, y and z 0; σ̄ their mean.
    const float sbar = 0.2f / std::sqrt(2.0f) / 3;
    r.unc_md.assign(size_t(80) * 22, sbar);
    item_record rec;
    add_prediction_metrics(rec, "text", r, true);
    EXPECT_NEAR(rec.get("text.mpjpe.0.5s"), 1000 * std::sqrt(0.01 + 0.0025), 1e-3);
    EXPECT_NEAR(rec.get("text.mean_pose.1.0s"), 50.0, 1e-3);
    EXPECT_NEAR(rec.get("text.root_relative.1.0s"), 0.0, 1e-3);
    EXPECT_TRUE(std::isnan(rec.get("text.mpjpe.1.5s"))); // frame 80 = G
    EXPECT_NEAR(rec.get("zone_score.0.5s.15"), 0.05 / sbar, 1e-4);
    EXPECT_TRUE(std::isnan(rec.get("zone_score.1.5s.0")));
    EXPECT_TRUE(std::isfinite(rec.get("text.npss.0-1s.wemd")));
    EXPECT_TRUE(std::isnan(rec.get("text.npss.1-2s.wemd"))); // needs frames up to 90
    // Every error is the same: every index's curve is flat and equal to the oracle's.
    EXPECT_NEAR(rec.get("sparsification.mode_divergence.mean.9"), rec.get("sparsification.oracle.mean.0"), 1e-3);
    EXPECT_TRUE(std::isnan(rec.get("sparsification.denoising.sum.0"))); // no such index in r
    item_record b;
    add_baseline_metrics(b, r.gt_xyz, 80, 50, 80, 20);
    EXPECT_NEAR(b.get("zero_velocity.mpjpe.0.5s"), 0.0, 1e-4); // the ground truth stands still
    EXPECT_NEAR(b.get("constant_velocity.npss.0-1s.wemd"), 0.0, 1e-6);
}

TEST(ItemMetrics, EvaluateAnItemWithATinyModel) {
    const mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    thread_pool pool(1);
    eval_item it;
    it.id = "synthetic";
    it.text = "walk";
    it.frames = 120;
    it.features.assign(size_t(120) * 263, 0.0f);
    for (size_t i = 0; i < it.features.size(); ++i) it.features[i] = 0.01f * float(i % 7);
    eval_options o;
    o.reps = 2;
    int steps = 0, total = 0;
    const glove_encoder enc = load_text_encoder();
    const item_record rec = evaluate_item(m, pool, &enc, it, 4, o, [&](int d, int t) { steps = d, total = t; });
    EXPECT_EQ(rec.index, 4u);
    EXPECT_EQ(steps, total);
    EXPECT_EQ(total, int(eval_conditions(m, o).size()) * m.config.diffusion_steps);
    EXPECT_TRUE(std::isfinite(rec.get("text.mpjpe.0.5s")));
    EXPECT_TRUE(std::isfinite(rec.get("zero_velocity.mpjpe.0.5s")));
    EXPECT_TRUE(std::isfinite(rec.get("sparsification.mode_divergence.mean.0")));
    EXPECT_TRUE(std::isnan(rec.get("text.mpjpe.3.5s"))); // frame 120 = the item's length
    it.frames = 40;
    it.features.resize(size_t(40) * 263);
    expect_error([&] { evaluate_item(m, pool, &enc, it, 5, o); }, {"synthetic", "40 frames"});
}
