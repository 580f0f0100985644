// What a file may make the program allocate: sizes read from a file are multiplied without overflow and
// checked against the file's own size and these maxima before anything is allocated, so a 1 KB file
// cannot ask for 100 GB (docs/testing.md, "Resource limits").
#pragma once
#include <cstdint>
#include <optional>
#include <span>

namespace mdmp::limits {

// One array read from a file (an .npy, an .npz member, a tensor): 2^32 values (16 GiB as float32).
inline constexpr int64_t max_elements = int64_t(1) << 32;
// Dimensions of one array.
inline constexpr int max_dims = 32;
// An .npz member's inflated size against its compressed size: deflate cannot do better than 1032:1.
inline constexpr uint64_t max_deflate_ratio = 1032;
// BVH: joints in a hierarchy, nesting depth, declared frames, and joint-frames (positions computed).
inline constexpr int max_bvh_joints = 4096;
inline constexpr int max_bvh_depth = 256;
inline constexpr int64_t max_bvh_frames = 10'000'000;
inline constexpr int64_t max_bvh_joint_frames = int64_t(1) << 27;
// A motion resampled to the model's rate: frames (about 14 hours at 20 fps).
inline constexpr int64_t max_motion_frames = 1'000'000;

// a * b, or nothing when it overflows or is negative.
inline std::optional<int64_t> checked_mul(int64_t a, int64_t b) {
    if (a < 0 || b < 0) return std::nullopt;
    int64_t r = 0;
    if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
    return r;
}

// The number of elements of `shape`, or nothing when a dimension is negative or the product overflows.
inline std::optional<int64_t> checked_numel(std::span<const int64_t> shape) {
    int64_t n = 1;
    for (int64_t d : shape) {
        const auto m = checked_mul(n, d);
        if (!m) return std::nullopt;
        n = *m;
    }
    return n;
}

} // namespace mdmp::limits
