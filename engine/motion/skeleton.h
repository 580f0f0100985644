// The 22-joint HumanML3D / SMPL skeleton: names, parents, drawing chains, sides. Shared by the engine
// (feature transforms, uncertainty) and the renderer.
#pragma once
#include <array>

namespace mdmp::skeleton {

inline constexpr int n_joints = 22;

enum joint : int {
    pelvis, l_hip, r_hip, spine1, l_knee, r_knee, spine2, l_ankle, r_ankle, spine3, l_foot,
    r_foot, neck, l_collar, r_collar, head, l_shoulder, r_shoulder, l_elbow, r_elbow, l_wrist, r_wrist,
};

inline constexpr std::array<const char *, n_joints> names = {
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
    "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
};

inline constexpr std::array<int, n_joints> parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};

enum class side { center, left, right };
inline constexpr std::array<side, n_joints> sides = {
    side::center, side::left,  side::right, side::center, side::left,  side::right, side::center, side::left,
    side::right,  side::center, side::left, side::right,  side::center, side::left, side::right,  side::center,
    side::left,   side::right,  side::left, side::right,  side::left,   side::right,
};

// Upstream's t2m_kinematic_chain, in drawing order (the order sets the colours).
struct chain {
    const char * name;
    int n;
    std::array<int, 6> joints;
};
inline constexpr std::array<chain, 5> chains = {{
    {"right_leg", 5, {0, 2, 5, 8, 11, -1}},
    {"left_leg", 5, {0, 1, 4, 7, 10, -1}},
    {"spine", 6, {0, 3, 6, 9, 12, 15}},
    {"right_arm", 5, {9, 14, 17, 19, 21, -1}},
    {"left_arm", 5, {9, 13, 16, 18, 20, -1}},
}};

// t2m_raw_offsets: unit direction of each joint's incoming bone in the rest pose.
inline constexpr std::array<std::array<float, 3>, n_joints> raw_offsets = {{
    {0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, -1, 0}, {0, 1, 0}, {0, -1, 0},
    {0, -1, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 0, 1},
    {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0},
}};

inline constexpr std::array<int, 5> end_effectors = {head, l_wrist, r_wrist, l_foot, r_foot};
// Joints that face detection uses: right hip, left hip, right shoulder, left shoulder.
inline constexpr std::array<int, 4> face_joints = {r_hip, l_hip, r_shoulder, l_shoulder};
inline constexpr std::array<int, 2> left_foot_joints = {l_ankle, l_foot};
inline constexpr std::array<int, 2> right_foot_joints = {r_ankle, r_foot};
// Default presence-zone joints: head, wrists, feet, pelvis.
inline constexpr std::array<int, 6> default_zone_joints = {head, l_wrist, r_wrist, l_foot, r_foot, pelvis};

} // namespace mdmp::skeleton
