// Joining the observed prefix to the sampled futures (engine/prediction/prefix-join.h): the exact shift,
// its fade, the channels it leaves alone, and end to end that the step at the boundary becomes the
// model's own step from its reconstruction.
#include "engine/prediction/prefix-join.h"
#include "engine/prediction/prediction.h"
#include "tests/test-util.h"

#include <cmath>

using namespace mdmp;
using namespace mdmp::test;

namespace {

constexpr int R = 2, N = 30, F = 263, P = 10;

// A smooth made-up motion: every channel its own slow sine.
std::vector<float> motion(float phase) {
    std::vector<float> m(size_t(N) * F);
    for (int f = 0; f < N; ++f)
        for (int c = 0; c < F; ++c) m[size_t(f) * F + c] = std::sin(0.1f * f + 0.03f * c + phase);
    return m;
}

float at(const std::vector<float> & x, int r, int f, int c) { return x[(size_t(r) * N + f) * F + c]; }

} // namespace

TEST(PrefixJoin, PoseChannelsOfEachRepresentation) {
    const prefix_join h = pose_channels_join("hml_vec", 263, 50, 40);
    EXPECT_EQ(h.channel_begin, 3);
    EXPECT_EQ(h.channel_end, 193) << "root height, joint positions and rotations; not velocities or contacts";
    const prefix_join x = pose_channels_join("xyz", 66, 50, 40);
    EXPECT_EQ(x.channel_begin, 0);
    EXPECT_EQ(x.channel_end, 66);
    const prefix_join o = pose_channels_join("other", 10, 50, 40);
    EXPECT_EQ(o.channel_begin, o.channel_end) << "an unknown representation is only given its prefix";
}

TEST(PrefixJoin, ShiftsTheFutureByTheReconstructionErrorAndFadesIt) {
    const std::vector<float> observed = motion(0.0f);
    // Each repetition: the observed motion plus its own constant error (the model's reconstruction bias).
    std::vector<float> sampled(size_t(R) * N * F);
    for (int r = 0; r < R; ++r)
        for (int f = 0; f < N; ++f)
            for (int c = 0; c < F; ++c) sampled[(size_t(r) * N + f) * F + c] = observed[size_t(f) * F + c] + 0.2f * (r + 1) + 0.001f * c;
    const int fade = 8;
    std::vector<float> joined = sampled;
    join_observed_prefix(joined, R, N, F, observed, pose_channels_join("hml_vec", F, P, fade));
    for (int r = 0; r < R; ++r) {
        for (int f = 0; f < P; ++f)
            for (int c = 0; c < F; ++c) ASSERT_EQ(at(joined, r, f, c), observed[size_t(f) * F + c]) << "prefix frame " << f;
        for (int f = P; f < N; ++f) {
            const float w = f < P + fade ? 1.0f - float(f - P) / fade : 0.0f;
            for (int c = 0; c < F; ++c) {
                const bool pose = c >= 3 && c < 193;
                const float error = 0.2f * (r + 1) + 0.001f * c;
                const float want = pose ? at(sampled, r, f, c) - w * error : at(sampled, r, f, c);
                ASSERT_NEAR(at(joined, r, f, c), want, 1e-5f) << "rep " << r << " frame " << f << " channel " << c;
            }
        }
        // Frame P is the observed continuation exactly: the shift removed the whole error there.
        for (int c = 3; c < 193; ++c) ASSERT_NEAR(at(joined, r, P, c), observed[size_t(P) * F + c], 1e-5f);
    }
}

TEST(PrefixJoin, FadeZeroOnlyReplacesThePrefix) {
    const std::vector<float> observed = motion(0.0f), sampled0 = motion(1.0f);
    std::vector<float> sampled;
    for (int r = 0; r < R; ++r) sampled.insert(sampled.end(), sampled0.begin(), sampled0.end());
    std::vector<float> joined = sampled;
    join_observed_prefix(joined, R, N, F, observed, pose_channels_join("hml_vec", F, P, 0));
    for (int r = 0; r < R; ++r)
        for (int f = 0; f < N; ++f)
            for (int c = 0; c < F; ++c)
                ASSERT_EQ(at(joined, r, f, c), f < P ? observed[size_t(f) * F + c] : at(sampled, r, f, c)) << f << " " << c;
}

TEST(PrefixJoin, RefusesWrongSizes) {
    std::vector<float> x(size_t(R) * N * F), obs(size_t(P - 1) * F);
    EXPECT_THROW(join_observed_prefix(x, R, N, F, obs, pose_channels_join("hml_vec", F, P, 4)), mdmp::error) << "too few observed frames";
    std::vector<float> obs_ok(size_t(P) * F), short_x(size_t(R) * N * F - 1);
    EXPECT_THROW(join_observed_prefix(short_x, R, N, F, obs_ok, pose_channels_join("hml_vec", F, P, 4)), mdmp::error);
    EXPECT_THROW(join_observed_prefix(x, R, N, F, obs_ok, pose_channels_join("hml_vec", F, P, -1)), mdmp::error);
}

// End to end on the tiny model: the joined future's first step on the pose channels is the model's own
// step from its reconstructed frame P - 1 (same seed, --reconstructed-prefix), and past the fade the
// future is exactly as sampled.
TEST(PrefixJoin, BoundaryStepIsTheModelsOwnStep) {
    mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    safetensors_file g(fixture("tiny_hml.golden.safetensors"));
    const int Pm = m.config.prefix_frames, Nm = m.config.n_frames;
    prediction_request req;
    auto in = g.f32("input_features");
    req.motion.assign(in.begin(), in.end());
    req.motion_frames = int(g.get("input_features").shape[0]);
    req.reps = 2;
    req.denoising_fluctuation = false;
    thread_pool pool(2);
    req.observed_prefix = false;
    const prediction_results own = run_prediction(m, pool, req);
    req.observed_prefix = true;
    req.prefix_fade_frames = 12;
    const prediction_results joined = run_prediction(m, pool, req);
    EXPECT_EQ(joined.prefix_fade_frames, 12);
    double shifted = 0;
    for (int r = 0; r < req.reps; ++r) {
        const float * o = own.pred_features.data() + size_t(r) * Nm * F;
        const float * j = joined.pred_features.data() + size_t(r) * Nm * F;
        for (int c = 3; c < 193; ++c) {
            const float own_step = o[size_t(Pm) * F + c] - o[size_t(Pm - 1) * F + c];
            const float joined_step = j[size_t(Pm) * F + c] - j[size_t(Pm - 1) * F + c];
            ASSERT_NEAR(joined_step, own_step, 1e-4f * (1.0f + std::fabs(own_step))) << "rep " << r << " channel " << c;
            shifted = std::max(shifted, double(std::fabs(j[size_t(Pm) * F + c] - o[size_t(Pm) * F + c])));
            ASSERT_EQ(j[size_t(Pm - 1) * F + c], in[size_t(Pm - 1) * F + c]) << "the last prefix frame is the observed one";
        }
        for (int f = Pm + 12; f < Nm; ++f)
            for (int c = 0; c < F; ++c) ASSERT_EQ(j[size_t(f) * F + c], o[size_t(f) * F + c]) << "past the fade: frame " << f;
    }
    EXPECT_GT(shifted, 1e-3) << "the tiny model does not reconstruct its prefix exactly, so the join moved frame P";
}
