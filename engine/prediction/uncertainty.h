// The three uncertainty indices of MDMP, per joint and frame (docs/uncertainty.md).
#pragma once
#include <span>
#include <vector>

namespace mdmp {

// Mode divergence: unbiased std over R ≥ 2 repetitions of global positions [R, N, 22, 3].
struct mode_divergence {
    std::vector<float> xyz;  // [N, 22, 3]
    std::vector<float> mean; // [N, 22], mean over x, y, z
};
mode_divergence compute_mode_divergence(std::span<const float> pred_xyz, int reps, int frames);

// Denoising fluctuations: the sampler's x_{t−1} after the steps with t ∈ {19, 17, …, 1} (normalised
// features), unbiased variance over those snapshots per element, then summed per joint.
class denoising_fluctuation {
public:
    denoising_fluctuation(int reps, int frames, int feats);
    // True for the timesteps whose output is a snapshot.
    static bool is_snapshot(int t) { return t >= 1 && t <= 19 && t % 2 == 1; }
    void add(std::span<const float> sample); // [R, N, F]
    int count() const { return n_; }
    std::vector<float> per_joint() const;    // [R, N, 22]; needs ≥ 2 snapshots and F = 263

private:
    int reps_, frames_, feats_, n_ = 0;
    std::vector<double> mean_, m2_;
};

// Predicted variance of a learned-variance model: exp(log σ²) · std² (the variance in feature units;
// upstream de-normalised the log-variance like a feature, a bug), summed per joint. [R, N, 22].
std::vector<float> predicted_variance_per_joint(std::span<const float> logvar, int reps, int frames, std::span<const float> std);

} // namespace mdmp
