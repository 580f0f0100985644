#include "engine/diffusion/sampler.h"
#include "tests/test-util.h"

#include <cstring>

using namespace mdmp;
using namespace mdmp::test;

namespace {

struct golden_sample {
    safetensors_file g;
    int T = 0, R = 0, N = 0, F = 0;
    float guidance = 1;
    explicit golden_sample(const std::string & name) : g(fixture(name + ".golden.safetensors")) {
        const auto & s = g.get("sample.noise").shape;
        T = int(s[0]) - 1;
        R = int(s[1]);
        N = int(s[2]);
        F = int(s[3]);
        guidance = g.f32("sample.guidance")[0];
    }
    size_t rnf() const { return size_t(R) * N * F; }
    const float * at(const char * name, int k) const { return g.f32(name).data() + size_t(k) * rnf(); }
    const float * text() const { return g.has("sample.text_embed") ? g.f32("sample.text_embed").data() : nullptr; }
    noise_source noise() const {
        auto n = g.f32("sample.noise");
        return noise_source::injected_from(std::vector<float>(n.begin(), n.end()), g.get("sample.noise").shape, T, R, N, F, "golden");
    }
};

void teacher_forced(const std::string & name) {
    mdmp_model m = load_model(fixture(name + ".model.safetensors"));
    golden_sample gs(name);
    ASSERT_EQ(gs.T, m.config.diffusion_steps);
    thread_pool pool(2);
    sampler smp(m, pool, gs.R);
    std::vector<float> x0(gs.rnf()), lv(gs.rnf()), next(gs.rnf());
    float worst_x0 = 0, worst_next = 0, worst_lv = 0;
    for (int k = 0; k < gs.T; ++k) {
        const int t = gs.T - 1 - k;
        smp.step(t, gs.R, gs.at("sample.xt", k), gs.g.f32("sample.motion").data(), true, m.config.prefix_frames, gs.text(), gs.guidance,
                 gs.at("sample.noise", k + 1), x0.data(), lv.data(), next.data());
        worst_x0 = std::max(worst_x0, max_abs_diff(x0.data(), gs.at("sample.x0", k), gs.rnf()));
        worst_lv = std::max(worst_lv, max_abs_diff(lv.data(), gs.at("sample.logvar", k), gs.rnf()));
        const float * want = k + 1 < gs.T ? gs.at("sample.xt", k + 1) : gs.g.f32("sample.final").data();
        worst_next = std::max(worst_next, max_abs_diff(next.data(), want, gs.rnf()));
    }
    EXPECT_LE(worst_x0, 1e-4f) << name;
    EXPECT_LE(worst_lv, 1e-4f) << name;
    EXPECT_LE(worst_next, 1e-4f) << name;
}

void free_running(const std::string & name) {
    mdmp_model m = load_model(fixture(name + ".model.safetensors"));
    golden_sample gs(name);
    thread_pool pool(2);
    sampler smp(m, pool, gs.R);
    noise_source noise = gs.noise();
    sample_request req;
    req.reps = gs.R;
    req.motion = gs.g.f32("sample.motion").data();
    req.motion_per_rep = true;
    req.text_embed = gs.text();
    req.guidance = gs.guidance;
    req.noise = &noise;
    req.record_steps = true;
    int calls = 0;
    req.on_step = [&](const step_info & s) {
        EXPECT_EQ(s.step, calls);
        EXPECT_EQ(s.t, gs.T - 1 - calls);
        ++calls;
        return true;
    };
    sample_result r = smp.run(req);
    EXPECT_EQ(calls, gs.T);
    auto fin = gs.g.f32("sample.final");
    EXPECT_GT(max_abs(fin.data(), fin.size()), 0.05f);
    EXPECT_LE(max_abs_diff(r.sample.data(), fin.data(), fin.size()), 1e-3f) << name;
    EXPECT_LE(max_abs_diff(r.rec_x0.data(), gs.g.f32("sample.x0").data(), r.rec_x0.size()), 1e-3f) << name;
    EXPECT_LE(max_abs_diff(r.rec_xt.data(), gs.g.f32("sample.xt").data(), r.rec_xt.size()), 1e-3f) << name;
    // t = 0: the sample is the x0 prediction bitwise (coef1 = 1, coef2 = 0, noise masked).
    EXPECT_EQ(0, std::memcmp(r.sample.data(), r.rec_x0.data() + size_t(gs.T - 1) * gs.rnf(), gs.rnf() * sizeof(float)));
}

} // namespace

TEST(Sampler, TeacherForcedFixedVariance) { teacher_forced("tiny_fixed"); }
TEST(Sampler, TeacherForcedLearnedVarianceGuided) { teacher_forced("tiny_lv"); }
TEST(Sampler, TeacherForcedLinearSchedule) { teacher_forced("tiny_linear"); }
TEST(Sampler, FreeRunningFixedVariance) { free_running("tiny_fixed"); }
TEST(Sampler, FreeRunningLearnedVarianceGuided) { free_running("tiny_lv"); }
TEST(Sampler, FreeRunningLinearSchedule) { free_running("tiny_linear"); }

TEST(Sampler, GuidancePassesAndEffect) {
    thread_pool pool(2);
    for (const char * name : {"tiny_fixed", "tiny_lv"}) {
        mdmp_model m = load_model(fixture(std::string(name) + ".model.safetensors"));
        golden_sample gs(name);
        sampler smp(m, pool, gs.R);
        std::vector<float> text(size_t(m.config.text_embed_dim), 0.5f);
        noise_source noise = noise_source::seeded_with(3);
        sample_request req;
        req.reps = gs.R;
        req.motion = gs.g.f32("sample.motion").data();
        req.motion_per_rep = true;
        req.text_embed = text.data();
        req.noise = &noise;
        req.guidance = 1.0f;
        sample_result a = smp.run(req);
        req.guidance = 2.5f;
        sample_result b = smp.run(req);
        if (m.config.text_always_masked) {
            EXPECT_EQ(smp.passes(2.5f, true), 1);
            EXPECT_NE(smp.guidance_note(2.5f, true).find("upstream"), std::string::npos);
            EXPECT_EQ(a.sample, b.sample) << "guidance must be a no-op under upstream text masking";
        } else {
            EXPECT_EQ(b.forwards_per_step, 2);
            EXPECT_EQ(a.forwards_per_step, 1);
            EXPECT_GT(max_abs_diff(a.sample.data(), b.sample.data(), a.sample.size()), 1e-3f);
            EXPECT_EQ(smp.passes(2.5f, false), 1);
        }
    }
}

TEST(Sampler, SeededRunsAreReproducibleAndCancellable) {
    mdmp_model m = load_model(fixture("tiny_lv.model.safetensors"));
    golden_sample gs("tiny_lv");
    thread_pool pool(2);
    sampler smp(m, pool, 3);
    noise_source noise = noise_source::seeded_with(42);
    sample_request req;
    req.reps = 3;
    req.motion = gs.g.f32("sample.motion").data(); // rep 0's motion shared by all
    req.noise = &noise;
    sample_result a = smp.run(req), b = smp.run(req);
    EXPECT_EQ(a.sample, b.sample);
    EXPECT_EQ(a.logvar.size(), a.sample.size());
    // Repetition r's noise does not depend on the batch: the first 2 of 3 equal a 2-rep run.
    req.reps = 2;
    sample_result c = smp.run(req);
    EXPECT_LE(max_abs_diff(c.sample.data(), a.sample.data(), c.sample.size()), 1e-5f);
    // Learned variance at t = 0 lies in [min_log, max_log] of the schedule.
    const auto & s = smp.schedule();
    for (float v : a.logvar) {
        ASSERT_GE(v, std::min(s.min_log[0], s.max_log[0]) - 1e-6f);
        ASSERT_LE(v, std::max(s.min_log[0], s.max_log[0]) + 1e-6f);
    }
    int seen = 0;
    req.on_step = [&](const step_info &) { return ++seen < 5; };
    EXPECT_THROW(smp.run(req), sample_cancelled);
    EXPECT_EQ(seen, 5);
}

TEST(Sampler, RejectsBadRequests) {
    mdmp_model m = load_model(fixture("tiny_fixed.model.safetensors"));
    thread_pool pool(1);
    sampler smp(m, pool, 2);
    noise_source noise = noise_source::seeded_with(1);
    std::vector<float> motion(size_t(m.config.n_frames) * m.config.n_feats, 0.1f);
    sample_request req;
    req.reps = 2;
    req.motion = motion.data();
    req.noise = &noise;
    motion[size_t(3) * m.config.n_feats + 4] = std::nanf("");
    expect_error([&] { smp.run(req); }, {"NaN", "frame 3", "feature 4"});
    motion[size_t(3) * m.config.n_feats + 4] = 0;
    req.reps = 3;
    expect_error([&] { smp.run(req); }, {"3 repetitions"});
    req.reps = 1;
    req.prefix_frames = m.config.n_frames;
    expect_error([&] { smp.run(req); }, {"prefix"});
    req.prefix_frames = -1;
    req.motion = nullptr;
    expect_error([&] { smp.run(req); }, {"no observed motion"});
}
