// Biovision hierarchy (.bvh) motion: reading, forward kinematics, and writing.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace mdmp {

enum class bvh_channel { x_position, y_position, z_position, x_rotation, y_rotation, z_rotation };

struct bvh_joint {
    std::string name;
    int parent = -1;
    std::array<double, 3> offset{0, 0, 0};
    std::vector<bvh_channel> channels;
    int first_channel = 0; // column of its first channel in a frame row
    bool end_site = false;
};

struct bvh_motion {
    std::vector<bvh_joint> joints;
    int channels = 0;           // columns per frame
    int frames = 0;
    double frame_time = 0;      // seconds
    std::vector<double> values; // [frames, channels]
    std::string warning;        // tolerated irregularities (e.g. a frame count one off)

    double fps() const { return frame_time > 0 ? 1.0 / frame_time : 0; }
    int find(const std::string & name) const; // -1 when absent
};

// Throws mdmp::error "FILE:LINE: what" on malformed input.
bvh_motion read_bvh(const std::string & path);
bvh_motion parse_bvh(const std::string & text, const std::string & where);

// Global joint positions [frames, joints, 3] in file units (rotation channels applied in file order).
std::vector<double> bvh_positions(const bvh_motion & m);

// Writes through a temporary name renamed when complete.
void write_bvh(const std::string & path, const bvh_motion & m);
std::string format_bvh(const bvh_motion & m);

} // namespace mdmp
