// HumanML3D 263-feature representation (reference §5): normalisation and recovery of joint positions.
#pragma once
#include "engine/motion/skeleton.h"

#include <array>
#include <span>
#include <vector>

namespace mdmp::humanml {

inline constexpr int n_feats = 263;
inline constexpr int ric_begin = 4, rot_begin = 67, vel_begin = 193, contact_begin = 259;

// (x − mean) / std and back, in place over rows of F features.
void normalize(std::span<float> x, std::span<const float> mean, std::span<const float> std);
void denormalize(std::span<float> x, std::span<const float> mean, std::span<const float> std);

// 22 global joint positions [T, 22, 3] from features [T, 263], with upstream's float32 semantics
// (cumulative sums accumulate in double, as torch.cumsum on the CPU).
std::vector<float> recover_from_ric(std::span<const float> features, int frames);

// Bone offsets (raw directions × lengths) measured from positions [T, 22, 3]: mean bone length over frames.
std::array<std::array<float, 3>, skeleton::n_joints> offsets_from_positions(std::span<const float> xyz, int frames);

// Positions from the root track and the 6D local rotations (§5.4), forward kinematics with `offsets`.
std::vector<float> recover_from_rot(std::span<const float> features, int frames, const std::array<std::array<float, 3>, skeleton::n_joints> & offsets);

// Per-feature values [rows, 263] summed per joint [rows, 22]: root = features 0..3 and its velocity
// 193..195; joint j ≥ 1 = its ric (3), 6D rotation (6) and velocity (3) features. Foot contacts ignored.
// (Upstream maps the root velocity to 189..191 by mistake; see docs/uncertainty.md.)
std::vector<float> features_to_joints(std::span<const float> values, int rows);

} // namespace mdmp::humanml
