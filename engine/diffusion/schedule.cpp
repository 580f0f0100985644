#include "engine/diffusion/schedule.h"

#include "engine/core/error.h"

#include <cmath>
#include <numbers>

namespace mdmp {

std::vector<double> cosine_betas(int T) {
    auto abar = [](double s) {
        const double v = std::cos((s + 0.008) / 1.008 * std::numbers::pi / 2);
        return v * v;
    };
    std::vector<double> b(static_cast<size_t>(T));
    for (int i = 0; i < T; ++i) b[size_t(i)] = std::min(1.0 - abar(double(i + 1) / T) / abar(double(i) / T), 0.999);
    return b;
}

std::vector<double> linear_betas(int T) {
    const double scale = 1000.0 / T, lo = scale * 1e-4, hi = scale * 0.02;
    std::vector<double> b(static_cast<size_t>(T));
    // As numpy.linspace: start + i·step, the last element exactly `stop`.
    const double step = (hi - lo) / double(T - 1);
    for (int i = 0; i < T; ++i) b[size_t(i)] = lo + double(i) * step;
    b[size_t(T - 1)] = hi;
    return b;
}

diffusion_schedule make_schedule(noise_schedule_kind kind, int T) {
    if (T < 2) fail("diffusion schedule: need at least 2 steps, got %d", T);
    diffusion_schedule s;
    s.steps = T;
    std::vector<double> base = kind == noise_schedule_kind::cosine ? cosine_betas(T) : linear_betas(T);
    // SpacedDiffusion with all steps kept recomputes betas from the cumulative product.
    std::vector<double> ac(static_cast<size_t>(T));
    double p = 1.0;
    for (int i = 0; i < T; ++i) ac[size_t(i)] = p *= 1.0 - base[size_t(i)];
    s.betas.resize(size_t(T));
    double last = 1.0;
    for (int i = 0; i < T; ++i) {
        s.betas[size_t(i)] = 1.0 - ac[size_t(i)] / last;
        last = ac[size_t(i)];
    }
    const auto & b = s.betas;
    s.alphas_cumprod.resize(size_t(T));
    p = 1.0;
    for (int i = 0; i < T; ++i) s.alphas_cumprod[size_t(i)] = p *= 1.0 - b[size_t(i)];
    s.alphas_cumprod_prev.resize(size_t(T));
    for (int i = 0; i < T; ++i) s.alphas_cumprod_prev[size_t(i)] = i == 0 ? 1.0 : s.alphas_cumprod[size_t(i - 1)];
    const size_t n = size_t(T);
    s.posterior_variance.resize(n);
    s.posterior_log_variance_clipped.resize(n);
    s.posterior_mean_coef1.resize(n);
    s.posterior_mean_coef2.resize(n);
    s.log_betas.resize(n);
    s.fixed_large_log_variance.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const double a = s.alphas_cumprod[i], ap = s.alphas_cumprod_prev[i];
        s.posterior_variance[i] = b[i] * (1.0 - ap) / (1.0 - a);
        s.posterior_mean_coef1[i] = b[i] * std::sqrt(ap) / (1.0 - a);
        s.posterior_mean_coef2[i] = (1.0 - ap) * std::sqrt(1.0 - b[i]) / (1.0 - a);
        s.log_betas[i] = std::log(b[i]);
    }
    for (size_t i = 0; i < n; ++i) {
        s.posterior_log_variance_clipped[i] = std::log(i == 0 ? s.posterior_variance[1] : s.posterior_variance[i]);
        s.fixed_large_log_variance[i] = i == 0 ? std::log(s.posterior_variance[1]) : s.log_betas[i];
    }
    auto cast = [](const std::vector<double> & v) { return std::vector<float>(v.begin(), v.end()); };
    s.coef1 = cast(s.posterior_mean_coef1);
    s.coef2 = cast(s.posterior_mean_coef2);
    s.min_log = cast(s.posterior_log_variance_clipped);
    s.max_log = cast(s.log_betas);
    s.fixed_large_log = cast(s.fixed_large_log_variance);
    return s;
}

} // namespace mdmp
