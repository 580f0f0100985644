#include "engine/evaluation/horizon-metrics.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <cmath>

using namespace mdmp;

namespace {
constexpr int J = 22;
void offset(std::vector<float> & x, int frames_per_rep, int rep, int joint, int axis, float v) {
    for (int f = 0; f < frames_per_rep; ++f)
        for (int j = 0; j < J; ++j)
            if (joint < 0 || j == joint) x[((size_t(rep) * frames_per_rep + f) * J + j) * 3 + axis] += v;
}
} // namespace

TEST(HorizonMetrics, KnownErrorPattern) {
    const int R = 2, N = 80, G = 70, P = 50;
    std::vector<float> gt(size_t(G) * J * 3, 0.0f), pred(size_t(R) * N * J * 3, 0.0f);
    offset(pred, N, 0, -1, 0, 0.1f);  // rep 0: every joint 100 mm off in x
    offset(pred, N, 1, -1, 0, -0.3f); // rep 1: every joint 300 mm off the other way
    offset(pred, N, 1, 0, 1, 0.4f);   // and its pelvis 400 mm up: the pelvis is 500 mm off
    const item_horizon_errors e = horizon_errors(pred, R, N, gt, G, P, 20.0f);
    // 0.5 s = frame 60 exists; 1.0 s = frame 70 is past the ground truth.
    EXPECT_NEAR(e.mean[0], (100.0 + (21 * 300.0 + 500.0) / 22) / 2, 1e-3);
    EXPECT_NEAR(e.best[0], 100.0, 1e-3);
    // The mean pose: x = −0.1 everywhere, the pelvis also y = 0.2.
    EXPECT_NEAR(e.mean_pose[0], (21 * 100.0 + std::sqrt(0.01 + 0.04) * 1000) / 22, 1e-3);
    // Root-relative: rep 0 has no pose error; rep 1's joints are all 400 mm from the pelvis's offset.
    EXPECT_NEAR(e.root_relative[0], (0.0 + 21 * 400.0 / 22) / 2, 1e-3);
    for (int k = 1; k < n_horizons; ++k) EXPECT_TRUE(std::isnan(e.mean[size_t(k)])) << k;
    EXPECT_EQ(horizon_frame(10, P, 20.0f), 160);
    EXPECT_THROW(horizon_errors(pred, R, N - 1, gt, G, P, 20.0f), mdmp::error);
}

TEST(HorizonMetrics, Baselines) {
    const int G = 100, P = 50, N = 120;
    std::vector<float> gt(size_t(G) * J * 3);
    for (int f = 0; f < G; ++f)
        for (int j = 0; j < J; ++j) gt[(size_t(f) * J + j) * 3 + 2] = 0.01f * f; // walks 0.2 m/s in z
    const auto zero = zero_velocity_baseline(gt, G, P, N), cv = constant_velocity_baseline(gt, G, P, N);
    ASSERT_EQ(zero.size(), size_t(N) * J * 3);
    EXPECT_FLOAT_EQ(zero[(size_t(60) * J) * 3 + 2], 0.49f); // the pose of frame 49 held
    EXPECT_NEAR(cv[(size_t(119) * J) * 3 + 2], 1.19f, 1e-5);
    const item_horizon_errors ez = horizon_errors(zero, 1, N, gt, G, P, 20.0f), ec = horizon_errors(cv, 1, N, gt, G, P, 20.0f);
    EXPECT_NEAR(ez.mean[0], 110.0, 1e-3); // frame 60: 0.60 − 0.49
    EXPECT_NEAR(ez.mean[1], 210.0, 1e-3);
    EXPECT_NEAR(ec.mean[0], 0.0, 1e-3);
    EXPECT_NEAR(ez.root_relative[0], 0.0, 1e-3); // the pose itself does not change
    EXPECT_TRUE(std::isfinite(ez.mean[3]));
    EXPECT_TRUE(std::isnan(ez.mean[4])); // frame 100 = G
    EXPECT_THROW(zero_velocity_baseline(gt, G, 1, N), mdmp::error);
}

// Upstream's number: zero-pad every item to N frames (prediction and ground truth zero past the length),
// take the error of the whole batch at each horizon frame.
TEST(HorizonMetrics, UpstreamCompatIsTheZeroPaddedBatchMean) {
    const int N = 196, P = 50, R = 2;
    const std::vector<int> lengths = {65, 90, 196};
    std::vector<per_horizon> items;
    std::vector<std::vector<float>> preds, gts;
    for (size_t i = 0; i < lengths.size(); ++i) {
        const int G = lengths[i];
        std::vector<float> gt(size_t(G) * J * 3), pred(size_t(R) * N * J * 3, 0.0f);
        for (size_t v = 0; v < gt.size(); ++v) gt[v] = 0.001f * float((v * 7 + i) % 13);
        for (int r = 0; r < R; ++r)
            for (int f = 0; f < N; ++f)
                for (int c = 0; c < J * 3; ++c) pred[(size_t(r) * N + f) * J * 3 + c] = 0.05f * float(r + 1) * float(i + 1) + 0.002f * float(c % 5);
        items.push_back(horizon_errors(pred, R, N, gt, G, P, 20.0f).mean);
        std::vector<float> pad(size_t(N) * J * 3, 0.0f);
        std::copy(gt.begin(), gt.end(), pad.begin());
        for (int r = 0; r < R; ++r)
            for (size_t v = size_t(G) * J * 3; v < size_t(N) * J * 3; ++v) pred[size_t(r) * N * J * 3 + v] = 0; // upstream zeroes past the length
        gts.push_back(pad);
        preds.push_back(pred);
    }
    const per_horizon u = upstream_batch_mean(items, lengths, P, 20.0f);
    for (int k = 0; k < n_horizons; ++k) {
        const int f = 50 + 10 * (k + 1);
        double batch = 0;
        for (size_t i = 0; i < lengths.size(); ++i)
            for (int r = 0; r < R; ++r)
                for (int j = 0; j < J; ++j) {
                    const float * p = preds[i].data() + ((size_t(r) * N + f) * J + j) * 3;
                    const float * g = gts[i].data() + (size_t(f) * J + j) * 3;
                    batch += std::sqrt(double(p[0] - g[0]) * (p[0] - g[0]) + double(p[1] - g[1]) * (p[1] - g[1]) + double(p[2] - g[2]) * (p[2] - g[2]));
                }
        batch = 1000 * batch / (lengths.size() * R * J);
        EXPECT_NEAR(u[size_t(k)], batch, 1e-3) << "horizon " << k;
    }
    // Ours: only the items that have the frame. At 1.5 s (frame 80) two of three.
    const masked_mean m = masked_horizon_mean(items);
    EXPECT_EQ(m.count[0], 3);
    EXPECT_EQ(m.count[2], 2);
    EXPECT_EQ(m.count[4], 1);
    EXPECT_NEAR(m.value[4], items[2][4], 1e-9);
    EXPECT_GT(m.value[4], u[4]); // the zero errors bias upstream's number low
    // The "+10" rule: with every item at most 80 frames long, 1.0 s (frame 70) is not reported.
    const std::vector<int> short_len = {65, 80, 80};
    EXPECT_TRUE(std::isnan(upstream_batch_mean(items, short_len, P, 20.0f)[1]));
}
