// Diffusion schedule (reference §2.2): computed in float64 as upstream, used as float32 casts.
#pragma once
#include "engine/network/model-config.h"

#include <vector>

namespace mdmp {

struct diffusion_schedule {
    int steps = 0;
    // float64, as upstream's numpy arrays
    std::vector<double> betas, alphas_cumprod, alphas_cumprod_prev, posterior_variance, posterior_log_variance_clipped,
        posterior_mean_coef1, posterior_mean_coef2, log_betas, fixed_large_log_variance;
    // float32 casts, used by the sampler
    std::vector<float> coef1, coef2, min_log, max_log, fixed_large_log;
};

std::vector<double> cosine_betas(int steps);
std::vector<double> linear_betas(int steps);
diffusion_schedule make_schedule(noise_schedule_kind kind, int steps);

} // namespace mdmp
