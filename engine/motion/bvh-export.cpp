#include "engine/motion/bvh-export.h"

#include "engine/core/error.h"
#include "engine/motion/joint-rotations.h"
#include "engine/motion/skeleton.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mdmp {

namespace {

using mat3 = Eigen::Matrix3d;
using vec3 = Eigen::Vector3d;
constexpr int J = skeleton::n_joints;

// R = Rz(z)·Ry(y)·Rx(x), angles in degrees.
vec3 euler_zyx(const mat3 & R) {
    const double y = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    double x, z;
    if (std::fabs(R(2, 0)) < 1 - 1e-9) {
        x = std::atan2(R(2, 1), R(2, 2));
        z = std::atan2(R(1, 0), R(0, 0));
    } else { // gimbal lock: put everything into z
        x = 0;
        z = std::atan2(-R(0, 1), R(1, 1));
    }
    return vec3(z, y, x) * (180.0 / std::numbers::pi);
}

} // namespace

bvh_motion bvh_from_positions(std::span<const float> positions, int T, double fps) {
    if (T < 1 || positions.size() != size_t(T) * J * 3) fail("BVH export: expected [frames, %d, 3] positions, got %zu values", J, positions.size());
    if (!(fps > 0)) fail("BVH export: fps must be > 0");
    const joint_rotations rot = rotations_from_positions(positions, T);
    const auto & off = rot.offsets;
    std::vector<std::vector<int>> children(static_cast<size_t>(J));
    for (int j = 1; j < J; ++j) children[size_t(skeleton::parents[size_t(j)])].push_back(j);

    bvh_motion m;
    m.frame_time = 1.0 / fps;
    m.frames = T;
    // Depth-first order so that every joint follows its parent and its subtree is contiguous.
    std::vector<int> order, bvh_index(size_t(J), -1);
    std::vector<int> stack{0};
    while (!stack.empty()) {
        const int j = stack.back();
        stack.pop_back();
        order.push_back(j);
        for (auto it = children[size_t(j)].rbegin(); it != children[size_t(j)].rend(); ++it) stack.push_back(*it);
    }
    // Emit joints; leaves get an End Site continuing their bone by 5 cm.
    for (int j : order) {
        bvh_joint b;
        b.name = skeleton::names[size_t(j)];
        b.parent = j == 0 ? -1 : bvh_index[size_t(skeleton::parents[size_t(j)])];
        for (int c = 0; c < 3; ++c) b.offset[size_t(c)] = j == 0 ? 0.0 : double(off[size_t(j)][size_t(c)]);
        b.first_channel = m.channels;
        if (j == 0) b.channels = {bvh_channel::x_position, bvh_channel::y_position, bvh_channel::z_position};
        for (auto c : {bvh_channel::z_rotation, bvh_channel::y_rotation, bvh_channel::x_rotation}) b.channels.push_back(c);
        m.channels += int(b.channels.size());
        bvh_index[size_t(j)] = int(m.joints.size());
        m.joints.push_back(b);
        if (children[size_t(j)].empty()) {
            bvh_joint e;
            e.name = b.name + "_end";
            e.parent = bvh_index[size_t(j)];
            e.end_site = true;
            vec3 d(skeleton::raw_offsets[size_t(j)][0], skeleton::raw_offsets[size_t(j)][1], skeleton::raw_offsets[size_t(j)][2]);
            if (d.norm() == 0) d = vec3(0, 1, 0);
            for (int c = 0; c < 3; ++c) e.offset[size_t(c)] = 0.05 * d[c];
            m.joints.push_back(e);
        }
    }
    m.values.assign(size_t(T) * size_t(m.channels), 0.0);

    // Euler angles of the fitted rotations, from the exact matrices (not the quaternions).
    auto world = [&](int f, int j) {
        const joint_mat3 & g = rot.world_matrix[size_t(f) * J + size_t(j)];
        mat3 G;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) G(a, b) = g[size_t(a * 3 + b)];
        return G;
    };
    for (int f = 0; f < T; ++f) {
        double * row = m.values.data() + size_t(f) * size_t(m.channels);
        for (int j : order) {
            const int par = skeleton::parents[size_t(j)];
            const mat3 Gp = par < 0 ? mat3::Identity() : world(f, par);
            const mat3 local = Gp.transpose() * world(f, j);
            const vec3 e = euler_zyx(local);
            const bvh_joint & b = m.joints[size_t(bvh_index[size_t(j)])];
            int k = b.first_channel;
            if (j == 0) {
                const float * p = positions.data() + size_t(f) * J * 3;
                row[k++] = p[0], row[k++] = p[1], row[k++] = p[2];
            }
            row[k++] = e[0], row[k++] = e[1], row[k++] = e[2];
        }
    }
    return m;
}

} // namespace mdmp
