// Sparsification curves and AUSE (docs/evaluation.md): remove the most uncertain fraction of the
// points and look at the error of the rest; the oracle removes the largest errors first. A useful
// uncertainty index gives a curve close to the oracle (a small area between them, AUSE).
#pragma once
#include <span>
#include <vector>

namespace mdmp {

struct sparsification_curve {
    std::vector<double> removed;    // fraction removed: 0, 1/bins, … (bins − 1)/bins
    std::vector<double> sum_share;  // upstream's form: error sum of the kept points / error sum of all
    std::vector<double> mean_error; // the usual form: mean error of the kept points (units of the errors)
};

// Keeps the k = ⌊(bins − i)·n / bins⌋ points of lowest uncertainty (ties: the earlier point first), as
// upstream's calculate_ause. errors and uncertainty have the same length n ≥ 1.
sparsification_curve sparsify(std::span<const float> errors, std::span<const float> uncertainty, int bins = 10);
// The oracle: the errors ranked by themselves.
inline sparsification_curve sparsify_oracle(std::span<const float> errors, int bins = 10) { return sparsify(errors, errors, bins); }

// Area between a curve and its oracle over the fractions removed (trapezoids from 0 to (bins − 1)/bins).
double area_between(std::span<const double> removed, std::span<const double> curve, std::span<const double> oracle);

} // namespace mdmp
