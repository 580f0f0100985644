// Zone coverage (docs/evaluation.md): a presence zone is the sphere of radius k·σ̄ around the mean of the
// predicted repetitions (σ̄: the mode-divergence std, mean over x, y, z; as mdmp render draws it). A
// ground-truth joint is covered when it lies inside. The score ‖x − x̄‖ / σ̄ of a joint is the smallest k
// that covers it, so the coverage at k is the fraction of scores ≤ k, and calibration (calibration.h)
// works on the scores alone.
#pragma once
#include <span>
#include <vector>

namespace mdmp {

// ‖x − center‖ / σ̄ for one joint; +inf when σ̄ ≤ 0 and the joint is off the centre, 0 when on it.
float zone_score(const float * gt3, const float * center3, float sigma);

// Scores of the 22 joints at frame f: center [N, 22, 3], sigma [N, 22], gt [G, 22, 3] (f < N, f < G).
std::vector<float> zone_scores_at(std::span<const float> center, std::span<const float> sigma, std::span<const float> gt, int frame);

// Fraction of scores ≤ k (0 for no scores).
double coverage(std::span<const float> scores, double k);

// Coverage of an isotropic 3D Gaussian error of std σ per axis by the sphere of radius k·σ: the χ
// distribution with 3 degrees of freedom, erf(k/√2) − √(2/π)·k·exp(−k²/2) (k = 2: 0.739).
double gaussian_zone_coverage(double k);

} // namespace mdmp
