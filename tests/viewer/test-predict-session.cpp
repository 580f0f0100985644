#include "viewer/predict-session.h"

#include "engine/core/error.h"
#include "engine/core/thread-pool.h"
#include "engine/network/gemm-onednn.h"
#include "engine/network/model.h"
#include "engine/prediction/pipeline.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

using namespace mdmp;
using namespace mdmp::viewer;

namespace {

const std::string bvh = "/usr/share/assimp/models/BVH/01_01.bvh";

std::string fixture(const std::string & name) { return std::string(MDMP_FIXTURES_DIR) + "/" + name; }

predict_state tiny_request(int reps = 2) {
    predict_state p;
    p.model_path = fixture("tiny_hml.model.safetensors");
    p.input_path = bvh;
    p.reps = reps;
    p.seed = 3;
    return p;
}

// Polls like the UI thread would, each call returning at once; gives up after `limit`.
template <class F>
bool poll_until(predict_session & ps, F done, std::chrono::seconds limit = std::chrono::seconds(120)) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < limit) {
        if (done(ps.poll())) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
}

} // namespace

TEST(PredictSession, SnapshotsArriveAndResultsEqualADirectRun) {
    if (!std::filesystem::exists(bvh)) GTEST_SKIP() << bvh << " is missing (assimp-testmodels)";
    predict_session ps(2);
    const auto t0 = std::chrono::steady_clock::now();
    ps.start(tiny_request(), nullptr);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(200)); // no work on the caller
    EXPECT_TRUE(ps.running());
    std::vector<int> steps;
    int frames = 0;
    ASSERT_TRUE(poll_until(ps, [&](const predict_poll & p) {
        if (p.live) steps.push_back(p.live_step), frames = p.live->frames;
        return !p.running;
    }));
    ASSERT_FALSE(steps.empty());
    for (size_t i = 1; i < steps.size(); ++i) EXPECT_GT(steps[i], steps[i - 1]);
    EXPECT_EQ(frames, 196);
    std::optional<predict_outcome> o = ps.finished();
    ASSERT_TRUE(o);
    ASSERT_TRUE(o->results) << o->error;
    EXPECT_FALSE(ps.finished()); // handed out once
    EXPECT_EQ(o->results->steps, 50); // keep_steps for the denoise slider
    EXPECT_FALSE(o->notes.empty());

    prepared_prediction pp = prepare_prediction(tiny_request(), nullptr);
    thread_pool pool(2);
    const prediction_results direct = run_prediction(*pp.model, pool, pp.request);
    EXPECT_EQ(o->results->pred_xyz, direct.pred_xyz); // bitwise
    EXPECT_EQ(o->results->steps_x0_xyz, direct.steps_x0_xyz);
}

TEST(PredictSession, FromTheLoadedGroundTruth) {
    if (!std::filesystem::exists(bvh)) GTEST_SKIP() << bvh << " is missing (assimp-testmodels)";
    // Results whose ground truth is the BVH's positions: predicting from them at frame 0 makes the
    // same request as predicting from the file (features are extracted from the same positions).
    predict_state p = tiny_request();
    prepared_prediction from_file = prepare_prediction(p, nullptr);
    prediction_results loaded;
    loaded.fps = 20;
    {
        motion_load_options mo;
        mo.fps = 20.0;
        const loaded_motion m = load_motion(bvh, mo);
        loaded.gt_frames = m.frames;
        loaded.gt_xyz = m.xyz;
    }
    p.input_path = "";
    prepared_prediction from_gt = prepare_prediction(p, &loaded);
    EXPECT_EQ(from_gt.request.motion, from_file.request.motion);
    p.prefix_start = 10;
    prepared_prediction later = prepare_prediction(p, &loaded);
    EXPECT_EQ(later.request.motion_frames, from_file.request.motion_frames - 10);
    p.prefix_start = loaded.gt_frames;
    EXPECT_THROW(prepare_prediction(p, &loaded), mdmp::error);
}

TEST(PredictSession, CancelStopsEarlyWithoutResults) {
    if (!std::filesystem::exists(bvh)) GTEST_SKIP() << bvh << " is missing (assimp-testmodels)";
    predict_session ps(1);
    ps.start(tiny_request(8), nullptr);
    ASSERT_TRUE(poll_until(ps, [](const predict_poll & p) { return p.step >= 2 || !p.running; }));
    ps.cancel();
    ASSERT_TRUE(poll_until(ps, [](const predict_poll & p) { return !p.running; }));
    const predict_poll last = ps.poll();
    EXPECT_LT(last.step, 50);
    std::optional<predict_outcome> o = ps.finished();
    ASSERT_TRUE(o);
    EXPECT_TRUE(o->cancelled);
    EXPECT_FALSE(o->results);
    EXPECT_TRUE(o->error.empty());
    // The session serves the next start, and a cancel right after a start is clean too.
    ps.start(tiny_request(1), nullptr);
    ps.cancel();
    ASSERT_TRUE(poll_until(ps, [](const predict_poll & p) { return !p.running; }));
    o = ps.finished();
    ASSERT_TRUE(o);
    EXPECT_TRUE(o->cancelled);
}

TEST(PredictSession, BadModelPathIsAnErrorLine) {
    predict_session ps(1);
    predict_state p = tiny_request();
    p.model_path = "/nonexistent/model.safetensors";
    ps.start(p, nullptr);
    ASSERT_TRUE(poll_until(ps, [](const predict_poll & q) { return !q.running; }));
    std::optional<predict_outcome> o = ps.finished();
    ASSERT_TRUE(o);
    EXPECT_FALSE(o->results);
    EXPECT_FALSE(o->cancelled);
    EXPECT_NE(o->error.find("/nonexistent/model.safetensors"), std::string::npos) << o->error;
    EXPECT_EQ(o->error.find('\n'), std::string::npos);
    // Nothing to predict from.
    p = tiny_request();
    p.input_path = "";
    ps.start(p, nullptr);
    ASSERT_TRUE(poll_until(ps, [](const predict_poll & q) { return !q.running; }));
    o = ps.finished();
    ASSERT_TRUE(o);
    EXPECT_NE(o->error.find("nothing to predict from"), std::string::npos) << o->error;
}

TEST(PredictSession, Bf16ReachesTheEngine) {
    // The panel's "bf16 (faster)" box: the request carries it, and the futures are the bf16 engine's.
    if (!std::filesystem::exists(bvh)) GTEST_SKIP() << bvh << " is missing (assimp-testmodels)";
    if (!onednn_available()) GTEST_SKIP() << "bf16 needs oneDNN in this build";
    predict_state p = tiny_request();
    p.precision = gemm_precision::bf16;
    prepared_prediction pp = prepare_prediction(p, nullptr);
    EXPECT_EQ(pp.request.gemm.precision, gemm_precision::bf16);
    thread_pool pool(2);
    const prediction_results bf16 = run_prediction(*pp.model, pool, pp.request);
    prepared_prediction pf = prepare_prediction(tiny_request(), nullptr);
    EXPECT_EQ(pf.request.gemm.precision, gemm_precision::fp32);
    const prediction_results fp32 = run_prediction(*pf.model, pool, pf.request);
    ASSERT_EQ(bf16.pred_xyz.size(), fp32.pred_xyz.size());
    EXPECT_NE(bf16.pred_xyz, fp32.pred_xyz);
    double mean = 0;
    for (size_t i = 0; i < fp32.pred_xyz.size(); ++i) mean += std::fabs(double(bf16.pred_xyz[i]) - fp32.pred_xyz[i]);
    mean /= double(fp32.pred_xyz.size());
    EXPECT_LT(mean, 0.05); // metres: a rounding of the same prediction, not another one
}
