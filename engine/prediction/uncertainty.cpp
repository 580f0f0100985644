#include "engine/prediction/uncertainty.h"

#include "engine/core/error.h"
#include "engine/motion/humanml.h"
#include "engine/motion/skeleton.h"

#include <cmath>

namespace mdmp {

mode_divergence compute_mode_divergence(std::span<const float> pred, int R, int N) {
    const int J = skeleton::n_joints;
    const size_t per = size_t(N) * J * 3;
    if (R < 2) fail("mode divergence needs at least 2 repetitions, got %d", R);
    if (pred.size() != size_t(R) * per) fail("mode divergence: expected [%d, %d, 22, 3] positions, got %zu values", R, N, pred.size());
    mode_divergence md;
    md.xyz.resize(per);
    md.mean.resize(size_t(N) * J);
    for (size_t i = 0; i < per; ++i) {
        double m = 0;
        for (int r = 0; r < R; ++r) m += pred[size_t(r) * per + i];
        m /= R;
        double s = 0;
        for (int r = 0; r < R; ++r) {
            const double d = pred[size_t(r) * per + i] - m;
            s += d * d;
        }
        md.xyz[i] = float(std::sqrt(s / (R - 1)));
    }
    for (size_t k = 0; k < size_t(N) * J; ++k) md.mean[k] = (md.xyz[3 * k] + md.xyz[3 * k + 1] + md.xyz[3 * k + 2]) / 3.0f;
    return md;
}

denoising_fluctuation::denoising_fluctuation(int reps, int frames, int feats)
    : reps_(reps), frames_(frames), feats_(feats), mean_(size_t(reps) * frames * feats), m2_(size_t(reps) * frames * feats) {}

void denoising_fluctuation::add(std::span<const float> x) {
    if (x.size() != mean_.size()) fail("denoising fluctuation: snapshot has %zu values, expected %zu", x.size(), mean_.size());
    ++n_;
    for (size_t i = 0; i < x.size(); ++i) { // Welford
        const double d = x[i] - mean_[i];
        mean_[i] += d / n_;
        m2_[i] += d * (x[i] - mean_[i]);
    }
}

std::vector<float> denoising_fluctuation::per_joint() const {
    if (n_ < 2) fail("denoising fluctuation needs at least 2 snapshots, got %d (fewer than 4 diffusion steps?)", n_);
    if (feats_ != humanml::n_feats) fail("denoising fluctuation per joint needs HumanML3D features (263), the model has %d", feats_);
    std::vector<float> var(m2_.size());
    for (size_t i = 0; i < var.size(); ++i) var[i] = float(m2_[i] / (n_ - 1));
    return humanml::features_to_joints(var, reps_ * frames_);
}

std::vector<float> predicted_variance_per_joint(std::span<const float> logvar, int R, int N, std::span<const float> std) {
    const size_t F = std.size();
    if (F != size_t(humanml::n_feats)) fail("predicted variance per joint needs HumanML3D features (263), the model has %zu", F);
    if (logvar.size() != size_t(R) * N * F) fail("predicted variance: expected [%d, %d, %zu] values, got %zu", R, N, F, logvar.size());
    std::vector<float> v(logvar.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = std::exp(logvar[i]) * std[i % F] * std[i % F];
    return humanml::features_to_joints(v, R * N);
}

} // namespace mdmp
