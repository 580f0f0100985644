// A results file made without a model, for tests, benchmarks and demos: ground truth from a BVH file
// (retargeted to the 22 joints) or, when it cannot be read, a procedural walk; R predictions that follow
// the ground truth and drift apart smoothly after the prefix; mode divergence computed from them, and
// denoising / predicted-variance indices derived from it. Deterministic.
#pragma once
#include "engine/prediction/results.h"

#include <string>

namespace mdmp::render {

struct demo_clip_options {
    std::string bvh_path = "/usr/share/assimp/models/BVH/01_01.bvh"; // "" or unreadable: procedural walk
    int frames = 196;
    int reps = 10;
    int prefix_frames = 50;
    float drift_m = 0.35f;    // spread of the predictions at the last frame, metres
    bool with_gt = true;
    std::string text = "a person walks forward and turns";
};

prediction_results make_demo_results(const demo_clip_options & opt);

} // namespace mdmp::render
