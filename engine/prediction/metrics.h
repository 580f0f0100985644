// Prediction metrics against ground truth.
#pragma once
#include <span>
#include <vector>

namespace mdmp {

struct horizon_errors {
    std::vector<float> horizons_s; // 0.5, 1.0, … (only those with ground truth)
    std::vector<float> mpjpe_mm;
};

// MPJPE at horizons 0.5 … 5.5 s after the prefix (frame P + round(h·fps)), mean over repetitions and
// the 22 joints of the Euclidean error, in millimetres. Only frames present in both the ground truth
// [G, 22, 3] and the predictions [R, N, 22, 3] count (upstream averaged zeros of short sequences in).
horizon_errors mpjpe_by_horizon(std::span<const float> pred_xyz, int reps, int frames, std::span<const float> gt_xyz, int gt_frames, int prefix,
                                float fps);

} // namespace mdmp
