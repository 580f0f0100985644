// The frame rate of HumanML3D motion and of every model here: BVH input is resampled to it, and a
// positions .npy is taken to run at it unless told otherwise.
#pragma once

namespace mdmp {

inline constexpr double default_fps = 20;

} // namespace mdmp
