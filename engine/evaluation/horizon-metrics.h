// MPJPE by horizon for a data set (docs/evaluation.md): per item, masked to the frames that exist, as
// the mean over repetitions (upstream's number), the best repetition (an oracle), the mean pose and
// root-relative; the zero- and constant-velocity baselines; upstream's zero-padded batch mean.
#pragma once
#include <array>
#include <span>
#include <vector>

namespace mdmp {

inline constexpr int n_horizons = 11; // 0.5, 1.0, … 5.5 s after the prefix

inline float horizon_s(int k) { return 0.5f * float(k + 1); }
int horizon_frame(int k, int prefix, float fps); // prefix + round(h·fps)

using per_horizon = std::array<double, n_horizons>; // NaN where the horizon's frame does not exist

// Millimetres at every horizon. pred [R, N, 22, 3], gt [G, 22, 3] metres; a horizon counts when its
// frame f < min(G, N). NaN elsewhere.
struct item_horizon_errors {
    per_horizon mean;          // mean over repetitions and joints of ‖x̂ − x‖ (upstream's MPJPE)
    per_horizon best;          // the best repetition at that horizon (oracle)
    per_horizon mean_pose;     // the error of the mean of the repetitions
    per_horizon root_relative; // mean over repetitions, pelvis subtracted in both (pose without trajectory)
};
item_horizon_errors horizon_errors(std::span<const float> pred_xyz, int reps, int frames, std::span<const float> gt_xyz, int gt_frames, int prefix,
                                   float fps);

// Baselines as a [N, 22, 3] "prediction": frames < P are the ground truth; after it the last observed
// pose held (zero velocity) or every joint moving on with its last observed velocity (constant velocity).
// Needs P ≥ 2 ground-truth frames.
std::vector<float> zero_velocity_baseline(std::span<const float> gt_xyz, int gt_frames, int prefix, int frames);
std::vector<float> constant_velocity_baseline(std::span<const float> gt_xyz, int gt_frames, int prefix, int frames);

// Aggregates over items, per horizon.
// masked: the mean over the items that have the horizon (ours), and how many.
struct masked_mean {
    per_horizon value;
    std::array<int, n_horizons> count;
};
masked_mean masked_horizon_mean(std::span<const per_horizon> items);
// Upstream's (eval/eval_mpjpe.py): every item enters every horizon, with error 0 where its sequence is
// too short (prediction and ground truth zeroed past the length), and a horizon is reported when any
// item is longer than its frame + 10. lengths: each item's frames (G, at most N). NaN: not reported.
per_horizon upstream_batch_mean(std::span<const per_horizon> items, std::span<const int> lengths, int prefix, float fps);

} // namespace mdmp
