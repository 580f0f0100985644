// A prediction and its uncertainty as stored in results.npz (docs/results-format.md).
#pragma once
#include "engine/core/frame-rate.h"

#include <cstdint>
#include <string>
#include <vector>

namespace mdmp {

class npz_file;

inline constexpr int results_format_version = 1;

struct prediction_results {
    int reps = 0, frames = 0, feats = 0; // R, N, F
    int pred_frames = 0;                 // meaningful frames (N unless imported)
    int prefix_frames = 0;
    float fps = float(default_fps);
    std::string text;
    int64_t seed = -1;
    float guidance = 1.0f;
    std::string model_name, model_file, config_hash, representation, noise_kind, input;
    // Frames < P of pred_*: "observed" (the input, pasted after sampling) or "reconstructed" (the model's
    // own output there, as upstream); "" in files that predate the field.
    std::string prefix_source;
    int prefix_fade_frames = 0;   // observed prefix: frames over which the future was shifted to continue it

    std::vector<float> pred_xyz;      // [R, N, 22, 3]
    std::vector<float> pred_features; // [R, N, F]
    int gt_frames = 0;                // G (0: no ground truth)
    std::vector<float> gt_xyz;        // [G, 22, 3]
    std::vector<float> gt_features;   // [G, F]
    std::vector<float> unc_md_xyz;    // [N, 22, 3]
    std::vector<float> unc_md;        // [N, 22]
    std::vector<float> unc_denoising; // [R, N, 22]
    std::vector<float> unc_predicted_variance; // [R, N, 22]
    std::vector<float> mpjpe_horizons_s, mpjpe_mm;
    int steps = 0;                    // T when steps_x0_xyz is kept
    std::vector<float> steps_x0_xyz;  // [T, R, N, 22, 3]

    std::string meta_json() const;
};

void write_results(const std::string & path, const prediction_results & r);
// Reads and checks a results file; throws naming the file and the array.
prediction_results read_results(const std::string & path);
prediction_results read_results(const npz_file & z);

} // namespace mdmp
