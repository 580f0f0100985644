#include "engine/diffusion/schedule.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

// Values printed by upstream's code (10 significant digits), reference §2.2.
TEST(Schedule, CosineMatchesUpstreamTable) {
    diffusion_schedule s = make_schedule(noise_schedule_kind::cosine, 50);
    auto near = [](double got, double want) { EXPECT_NEAR(got, want, std::fabs(want) * 1e-9 + 1e-15); };
    near(s.betas[0], 0.001747513534);
    near(s.betas[1], 0.003688954727);
    near(s.betas[25], 0.06304977735);
    EXPECT_EQ(s.betas[49], 0.999); // the cap
    near(s.alphas_cumprod[49], 9.711930299e-07);
    near(s.posterior_mean_coef1[1], 0.6787689312);
    near(s.posterior_mean_coef2[1], 0.3212302608);
    near(s.posterior_mean_coef1[49], 0.03113283633);
    near(s.posterior_mean_coef2[49], 0.03159209546);
    near(s.posterior_log_variance_clipped[0], -6.736161335);
    near(s.posterior_log_variance_clipped[2], -5.887940387);
    near(s.log_betas[30], -2.456476981);
    near(s.fixed_large_log_variance[0], -6.736161335);
    near(s.fixed_large_log_variance[10], -3.826271782);
    // At t = 0 the posterior mean is exactly the x0 prediction after the float32 cast.
    EXPECT_EQ(s.coef1[0], 1.0f);
    EXPECT_EQ(s.coef2[0], 0.0f);
}

TEST(Schedule, MatchesReferenceGoldenExactly) {
    safetensors_file g(fixture("schedule.golden.safetensors"));
    for (auto [prefix, kind] : {std::pair{"cosine50.", noise_schedule_kind::cosine}, std::pair{"linear50.", noise_schedule_kind::linear}}) {
        diffusion_schedule s = make_schedule(kind, 50);
        const std::pair<const char *, const std::vector<double> *> arrays[] = {
            {"betas", &s.betas},
            {"alphas_cumprod", &s.alphas_cumprod},
            {"alphas_cumprod_prev", &s.alphas_cumprod_prev},
            {"posterior_variance", &s.posterior_variance},
            {"posterior_log_variance_clipped", &s.posterior_log_variance_clipped},
            {"posterior_mean_coef1", &s.posterior_mean_coef1},
            {"posterior_mean_coef2", &s.posterior_mean_coef2},
            {"log_betas", &s.log_betas},
            {"fixed_large_log_variance", &s.fixed_large_log_variance},
        };
        for (auto [name, ours] : arrays) {
            auto ref = g.f64(std::string(prefix) + name);
            ASSERT_EQ(ref.size(), ours->size()) << prefix << name;
            for (size_t i = 0; i < ref.size(); ++i) {
                EXPECT_NEAR((*ours)[i], ref[i], std::fabs(ref[i]) * 1e-14) << prefix << name << "[" << i << "]";
                EXPECT_EQ(float((*ours)[i]), float(ref[i])) << prefix << name << "[" << i << "] float32 cast";
            }
        }
    }
}
