#include "engine/motion/joint-rotations.h"

#include "engine/core/error.h"
#include "engine/motion/humanml.h"

#include <Eigen/Dense>

namespace mdmp {

namespace {

using mat3d = Eigen::Matrix3d;
using vec3d = Eigen::Vector3d;
constexpr int J = skeleton::n_joints;

// Smallest rotation taking direction a onto direction b.
mat3d rotation_between(const vec3d & a, const vec3d & b) { return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix(); }

// Best rotation R with R·rest[i] ≈ obs[i] (Kabsch).
mat3d fit_rotation(const std::vector<vec3d> & rest, const std::vector<vec3d> & obs) {
    mat3d H = mat3d::Zero();
    for (size_t i = 0; i < rest.size(); ++i) H += obs[i] * rest[i].transpose();
    Eigen::JacobiSVD<mat3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    mat3d D = mat3d::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    return svd.matrixU() * D * svd.matrixV().transpose();
}

vec3d offset(const joint_rotations & r, int j) { return vec3d(r.offsets[size_t(j)][0], r.offsets[size_t(j)][1], r.offsets[size_t(j)][2]); }

std::array<std::vector<int>, J> children_of() {
    std::array<std::vector<int>, J> ch;
    for (int j = 1; j < J; ++j) ch[size_t(skeleton::parents[size_t(j)])].push_back(j);
    return ch;
}

// Mean bone lengths along the T-pose directions, except around the branching joints (pelvis, spine3),
// whose children keep the first frame's layout (turned to face +Z): real hips sit below and beside the
// pelvis, not on a horizontal line, and the fit of the branching rotation needs the true shape.
void fit_rest_pose(joint_rotations & r, std::span<const float> xyz, const std::array<std::vector<int>, J> & children) {
    r.offsets = humanml::offsets_from_positions(xyz, r.frames);
    auto P0 = [&](int j) { return vec3d(xyz[size_t(j) * 3], xyz[size_t(j) * 3 + 1], xyz[size_t(j) * 3 + 2]); };
    using namespace skeleton;
    vec3d across = (P0(r_hip) - P0(l_hip)) + (P0(r_shoulder) - P0(l_shoulder));
    across.y() = 0;
    const vec3d fwd = vec3d(0, 1, 0).cross(across).normalized();
    const mat3d face = rotation_between(fwd, vec3d(0, 0, 1));
    for (int j = 1; j < J; ++j) {
        const int par = parents[size_t(j)];
        if (children[size_t(par)].size() < 2) continue;
        const vec3d d = (face * (P0(j) - P0(par))).normalized() * offset(r, j).norm();
        if (!d.allFinite()) continue;
        for (int c = 0; c < 3; ++c) r.offsets[size_t(j)][size_t(c)] = float(d[c]);
    }
}

joint_quat to_quat(const mat3d & m) {
    Eigen::Quaterniond q(m);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    return {q.w(), q.x(), q.y(), q.z()};
}

} // namespace

std::array<joint_mat3, J> fit_world_rotations(const std::array<std::array<float, 3>, J> & offsets, std::span<const float> xyz) {
    if (xyz.size() != size_t(J) * 3) fail("joint rotations: expected [%d, 3] positions, got %zu values", J, xyz.size());
    static const auto children = children_of();
    auto off = [&](int j) { return vec3d(offsets[size_t(j)][0], offsets[size_t(j)][1], offsets[size_t(j)][2]); };
    auto P = [&](int j) { return vec3d(xyz[size_t(j) * 3], xyz[size_t(j) * 3 + 1], xyz[size_t(j) * 3 + 2]); };
    std::array<mat3d, J> G;
    std::array<joint_mat3, J> out;
    for (int j = 0; j < J; ++j) { // parents come before their children
        const int par = skeleton::parents[size_t(j)];
        const mat3d Gp = par < 0 ? mat3d::Identity() : G[size_t(par)];
        const auto & ch = children[size_t(j)];
        mat3d Gj = Gp;
        if (ch.size() == 1) {
            const vec3d rest = Gp * off(ch[0]);
            const vec3d obs = P(ch[0]) - P(j);
            if (rest.norm() > 1e-9 && obs.norm() > 1e-9) Gj = rotation_between(rest, obs) * Gp;
        } else if (ch.size() > 1) {
            std::vector<vec3d> rest, obs;
            for (int c : ch) {
                rest.push_back(off(c));
                obs.push_back(P(c) - P(j));
            }
            Gj = fit_rotation(rest, obs);
        }
        G[size_t(j)] = Gj;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) out[size_t(j)][size_t(a * 3 + b)] = Gj(a, b);
    }
    return out;
}

joint_rotations rotations_from_positions(std::span<const float> xyz, int frames) {
    if (frames < 1 || xyz.size() != size_t(frames) * J * 3)
        fail("joint rotations: expected [frames, %d, 3] positions for %d frames, got %zu values", J, frames, xyz.size());
    joint_rotations r;
    r.frames = frames;
    const auto children = children_of();
    fit_rest_pose(r, xyz, children);
    const size_t n = size_t(frames) * J;
    r.local.resize(n), r.world.resize(n), r.world_matrix.resize(n);
    auto to_mat = [](const joint_mat3 & m) {
        mat3d g;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) g(a, b) = m[size_t(a * 3 + b)];
        return g;
    };
    for (int f = 0; f < frames; ++f) {
        const auto G = fit_world_rotations(r.offsets, xyz.subspan(size_t(f) * J * 3, size_t(J) * 3));
        for (int j = 0; j < J; ++j) {
            const int par = skeleton::parents[size_t(j)];
            const mat3d Gj = to_mat(G[size_t(j)]), Gp = par < 0 ? mat3d::Identity() : to_mat(G[size_t(par)]);
            const size_t at = size_t(f) * J + size_t(j);
            r.world_matrix[at] = G[size_t(j)];
            r.world[at] = to_quat(Gj);
            r.local[at] = to_quat(Gp.transpose() * Gj);
        }
    }
    return r;
}

joint_quat quat_multiply(const joint_quat & a, const joint_quat & b) {
    return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

std::array<double, 3> quat_rotate(const joint_quat & q, const std::array<double, 3> & v) {
    const joint_quat p = quat_multiply(quat_multiply(q, {0, v[0], v[1], v[2]}), {q[0], -q[1], -q[2], -q[3]});
    return {p[1], p[2], p[3]};
}

} // namespace mdmp
