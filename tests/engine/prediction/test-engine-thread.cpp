#include "engine/prediction/engine-thread.h"
#include "engine/core/error.h"
#include "engine/motion/humanml.h"
#include "tests/test-util.h"

#include <chrono>
#include <thread>

using namespace mdmp;
using namespace mdmp::test;

namespace {

std::shared_ptr<const mdmp_model> tiny_hml() { return std::make_shared<const mdmp_model>(load_model(fixture("tiny_hml.model.safetensors"))); }

prediction_request request(const mdmp_model & m, int reps, int frames = 80) {
    safetensors_file g(fixture("tiny_hml.golden.safetensors"));
    auto in = g.f32("input_features");
    prediction_request r;
    r.motion.assign(in.begin(), in.begin() + size_t(frames) * m.config.n_feats);
    r.motion_frames = frames;
    r.reps = reps;
    r.seed = 5;
    r.observed_prefix = false; // the last x̂0 snapshot is compared with the result, prefix included
    return r;
}

} // namespace

TEST(EngineThread, TwoJobsInARowMatchADirectRun) {
    auto m = tiny_hml();
    thread_pool pool(2);
    prediction_results direct = run_prediction(*m, pool, request(*m, 2));
    engine_thread eng(2);
    std::atomic<int> progress_calls{0};
    auto a = eng.submit(m, request(*m, 2), true, [&](const prediction_progress &) { ++progress_calls; });
    auto b = eng.submit(m, request(*m, 3));
    prediction_results ra = a->wait(), rb = b->wait();
    EXPECT_TRUE(a->finished());
    EXPECT_EQ(a->step(), 50);
    EXPECT_EQ(progress_calls.load(), 50);
    EXPECT_EQ(ra.pred_xyz, direct.pred_xyz); // same request, same numbers on the engine thread
    EXPECT_EQ(rb.reps, 3);
    // Repetitions do not depend on the batch: b's first two equal a's.
    EXPECT_LE(max_abs_diff(rb.pred_xyz.data(), ra.pred_xyz.data(), ra.pred_xyz.size()), 1e-4f);
    int step = -1;
    std::vector<float> snap;
    ASSERT_TRUE(a->snapshot(step, snap));
    EXPECT_EQ(step, 49);
    EXPECT_EQ(snap.size(), ra.pred_xyz.size());
    EXPECT_LE(max_abs_diff(snap.data(), ra.pred_xyz.data(), snap.size()), 1e-5f); // last x̂0 is the result
    EXPECT_FALSE(b->snapshot(step, snap)); // not requested
}

TEST(EngineThread, CancelMidwayStopsTheJob) {
    auto m = tiny_hml();
    engine_thread eng(1);
    auto job = eng.submit(m, request(*m, 4), false, [](const prediction_progress &) { std::this_thread::sleep_for(std::chrono::milliseconds(5)); });
    while (job->step() < 3) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    job->cancel();
    EXPECT_THROW(job->wait(), sample_cancelled);
    EXPECT_LT(job->step(), 50);
    EXPECT_TRUE(job->finished());
    // The engine thread keeps serving jobs after a cancel.
    auto next = eng.submit(m, request(*m, 2));
    EXPECT_EQ(next->wait().reps, 2);
}

TEST(EngineThread, ErrorsInsideAJobReachTheCaller) {
    auto m = tiny_hml();
    engine_thread eng(1);
    auto bad = eng.submit(m, request(*m, 2, 30)); // 30 frames < 50-frame prefix
    try {
        bad->wait();
        ADD_FAILURE() << "expected an error";
    } catch (const mdmp::error & e) {
        EXPECT_NE(std::string(e.what()).find("shorter than the 50-frame prefix"), std::string::npos) << e.what();
    }
    auto good = eng.submit(m, request(*m, 2));
    EXPECT_EQ(good->wait().frames, 196);
}

TEST(EngineThread, DestructorCancelsQueuedJobs) {
    auto m = tiny_hml();
    std::shared_ptr<prediction_job> first, queued;
    {
        engine_thread eng(1);
        first = eng.submit(m, request(*m, 2), false, [](const prediction_progress &) { std::this_thread::sleep_for(std::chrono::milliseconds(2)); });
        queued = eng.submit(m, request(*m, 2));
    }
    EXPECT_TRUE(first->finished());
    EXPECT_TRUE(queued->finished());
    EXPECT_THROW(queued->wait(), sample_cancelled);
}
