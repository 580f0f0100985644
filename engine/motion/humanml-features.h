// HumanML3D feature extraction from 22 joint positions (reference §5.5, HumanML3D's process_file).
#pragma once
#include <array>
#include <span>
#include <vector>

namespace mdmp::humanml {

struct extraction_options {
    double feet_threshold = 0.002; // squared displacement per frame below which a foot is in contact
    double smooth_sigma = 20.0;    // Gaussian smoothing (frames) of the facing direction; 0 = off
    // HumanML3D's inverse kinematics takes the facing from (l_hip − r_hip) + (r_shoulder − l_shoulder):
    // the hip term is reversed against the first-frame canonicalisation. Datasets (and so trained
    // models) were built that way; false uses the consistent (r_hip − l_hip) + (r_shoulder − l_shoulder).
    bool upstream_facing = true;
    // HumanML3D's "uniform skeleton" step: retarget to these bone offsets ([22][3], raw direction ×
    // length) by inverse then forward kinematics, root trajectory scaled by the leg-length ratio.
    // Empty: keep the input's own bone lengths.
    std::vector<std::array<float, 3>> uniform_offsets;
};

// Bone offsets of the CMU 22-joint corpus's common skeleton (every actor retargeted to one body).
std::vector<std::array<float, 3>> cmu22_skeleton_offsets();

struct extracted_features {
    int frames = 0;               // T − 1
    std::vector<float> features;  // [T − 1, 263]
    std::vector<float> canonical; // [T, 22, 3] positions on the floor, first root at the origin, first frame facing +Z
};

// positions: [T, 22, 3] metres, Y up, T ≥ 2. Bone lengths are the input's own.
extracted_features features_from_positions(std::span<const float> positions, int frames, const extraction_options & opt = {});

} // namespace mdmp::humanml
