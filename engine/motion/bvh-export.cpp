#include "engine/motion/bvh-export.h"

#include "engine/core/error.h"
#include "engine/motion/humanml.h"
#include "engine/motion/skeleton.h"

#include <Eigen/Dense>

#include <cmath>

namespace mdmp {

namespace {

using mat3 = Eigen::Matrix3d;
using vec3 = Eigen::Vector3d;

// Smallest rotation taking direction a onto direction b.
mat3 rotation_between(const vec3 & a, const vec3 & b) { return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix(); }

// Best rotation R with R·rest[i] ≈ obs[i] (Kabsch).
mat3 fit_rotation(const std::vector<vec3> & rest, const std::vector<vec3> & obs) {
    mat3 H = mat3::Zero();
    for (size_t i = 0; i < rest.size(); ++i) H += obs[i] * rest[i].transpose();
    Eigen::JacobiSVD<mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    mat3 D = mat3::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    return svd.matrixU() * D * svd.matrixV().transpose();
}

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
    return vec3(z, y, x) * (180.0 / M_PI);
}

} // namespace

bvh_motion bvh_from_positions(std::span<const float> positions, int T, double fps) {
    const int J = skeleton::n_joints;
    if (T < 1 || positions.size() != size_t(T) * J * 3) fail("BVH export: expected [frames, 22, 3] positions, got %zu values", positions.size());
    if (!(fps > 0)) fail("BVH export: fps must be > 0");
    auto off = humanml::offsets_from_positions(positions, T);
    std::vector<std::vector<int>> children(static_cast<size_t>(J));
    for (int j = 1; j < J; ++j) children[size_t(skeleton::parents[size_t(j)])].push_back(j);
    // Rest pose: T-pose directions, except around the branching joints (pelvis, spine3), whose
    // children keep the first frame's layout (turned to face +Z): real hips sit below and beside the
    // pelvis, not on a horizontal line, and the fit of the branching rotation needs the true shape.
    {
        auto P0 = [&](int j) { return vec3(positions[size_t(j) * 3], positions[size_t(j) * 3 + 1], positions[size_t(j) * 3 + 2]); };
        using namespace skeleton;
        vec3 across = (P0(r_hip) - P0(l_hip)) + (P0(r_shoulder) - P0(l_shoulder));
        across.y() = 0;
        const vec3 fwd = vec3(0, 1, 0).cross(across).normalized();
        const mat3 face = rotation_between(fwd, vec3(0, 0, 1));
        for (int j = 1; j < J; ++j) {
            const int par = parents[size_t(j)];
            if (children[size_t(par)].size() < 2) continue;
            const double len = vec3(off[size_t(j)][0], off[size_t(j)][1], off[size_t(j)][2]).norm();
            const vec3 d = (face * (P0(j) - P0(par))).normalized() * len;
            if (!d.allFinite()) continue;
            for (int c = 0; c < 3; ++c) off[size_t(j)][size_t(c)] = float(d[c]);
        }
    }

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

    std::vector<mat3> G(static_cast<size_t>(J));
    for (int f = 0; f < T; ++f) {
        auto P = [&](int j) {
            const float * p = positions.data() + (size_t(f) * J + size_t(j)) * 3;
            return vec3(p[0], p[1], p[2]);
        };
        double * row = m.values.data() + size_t(f) * size_t(m.channels);
        for (int j : order) {
            const int par = skeleton::parents[size_t(j)];
            const mat3 Gp = par < 0 ? mat3::Identity() : G[size_t(par)];
            const auto & ch = children[size_t(j)];
            mat3 Gj = Gp;
            if (ch.size() == 1) {
                const int c = ch[0];
                const vec3 rest = Gp * vec3(off[size_t(c)][0], off[size_t(c)][1], off[size_t(c)][2]);
                const vec3 obs = P(c) - P(j);
                if (rest.norm() > 1e-9 && obs.norm() > 1e-9) Gj = rotation_between(rest, obs) * Gp;
            } else if (ch.size() > 1) {
                std::vector<vec3> rest, obs;
                for (int c : ch) {
                    rest.emplace_back(off[size_t(c)][0], off[size_t(c)][1], off[size_t(c)][2]);
                    obs.push_back(P(c) - P(j));
                }
                Gj = fit_rotation(rest, obs);
            }
            G[size_t(j)] = Gj;
            const mat3 local = Gp.transpose() * Gj;
            const vec3 e = euler_zyx(local);
            const bvh_joint & b = m.joints[size_t(bvh_index[size_t(j)])];
            int k = b.first_channel;
            if (j == 0) {
                const vec3 p = P(0);
                row[k++] = p[0], row[k++] = p[1], row[k++] = p[2];
            }
            row[k++] = e[0], row[k++] = e[1], row[k++] = e[2];
        }
    }
    return m;
}

} // namespace mdmp
