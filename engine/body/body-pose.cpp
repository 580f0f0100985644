#include "engine/body/body-pose.h"

#include "engine/core/error.h"
#include "engine/motion/joint-rotations.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace mdmp::body {

namespace {

constexpr int J = skeleton::n_joints;
using mat3d = Eigen::Matrix3d;
using vec3d = Eigen::Vector3d;

vec3d v3(const vec3f & a) { return {a[0], a[1], a[2]}; }

std::array<int, J> only_child() {
    std::array<int, J> c;
    std::array<int, J> n{};
    c.fill(-1);
    for (int j = 1; j < J; ++j) {
        const int p = skeleton::parents[size_t(j)];
        c[size_t(p)] = j, ++n[size_t(p)];
    }
    for (int j = 0; j < J; ++j)
        if (n[size_t(j)] != 1) c[size_t(j)] = -1;
    return c;
}

} // namespace

vec3f transform(const mat34 & m, const vec3f & p) {
    return {m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3], m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7],
            m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11]};
}

body_pose pose_body(const body_rig & rig, std::span<const float> xyz) {
    if (xyz.size() != size_t(J) * 3) fail("pose_body: expected [22, 3] joint positions, got %zu values", xyz.size());
    for (float v : xyz)
        if (!std::isfinite(v)) fail("pose_body: a joint position is NaN or Inf");
    static const std::array<int, J> child = only_child();
    const auto & R = rig.rest_joints;
    auto P = [&](int j) { return vec3d(xyz[size_t(j) * 3], xyz[size_t(j) * 3 + 1], xyz[size_t(j) * 3 + 2]); };
    std::array<std::array<float, 3>, J> offsets{};
    double rest_len = 0, obs_len = 0;
    for (int j = 1; j < J; ++j) {
        const int p = skeleton::parents[size_t(j)];
        const vec3d d = v3(R[size_t(j)]) - v3(R[size_t(p)]);
        for (int k = 0; k < 3; ++k) offsets[size_t(j)][size_t(k)] = float(d[k]);
        rest_len += d.norm();
        obs_len += (P(j) - P(p)).norm();
    }
    body_pose out;
    const double s = rest_len > 0 && obs_len > 0 ? obs_len / rest_len : 1.0;
    out.scale = float(s);
    const auto G = fit_world_rotations(offsets, xyz);
    for (int j = 0; j < J; ++j) {
        mat3d Rj;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) Rj(a, b) = G[size_t(j)][size_t(a * 3 + b)];
        mat3d S = mat3d::Identity() * s;
        out.stretch[size_t(j)] = 1;
        for (int a = 0; a < 9; ++a) out.rotation[size_t(j)][size_t(a)] = G[size_t(j)][size_t(a)];
        if (const int c = child[size_t(j)]; c >= 0) {
            const vec3d rest = v3(R[size_t(c)]) - v3(R[size_t(j)]);
            const double lr = rest.norm(), lo = (P(c) - P(j)).norm();
            if (lr > 1e-9 && lo > 1e-9) {
                const double k = std::clamp(lo / (s * lr), 0.2, 5.0);
                const vec3d d = rest / lr;
                S += s * (k - 1) * d * d.transpose();
                out.stretch[size_t(j)] = float(k);
            }
        }
        const mat3d A = Rj * S;
        const vec3d t = P(j) - A * v3(R[size_t(j)]);
        mat34 & m = out.skin[size_t(j)];
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) m[size_t(a * 4 + b)] = float(A(a, b));
            m[size_t(a * 4 + 3)] = float(t[a]);
        }
    }
    return out;
}

std::array<float, 9> bone_frame(const body_rig & rig, int j) {
    static const std::array<int, J> child = only_child();
    std::array<float, 9> out{1, 0, 0, 0, 1, 0, 0, 0, 1};
    const int c = child[size_t(j)];
    if (c < 0) return out;
    const vec3d d = v3(rig.rest_joints[size_t(c)]) - v3(rig.rest_joints[size_t(j)]);
    if (d.norm() < 1e-9) return out;
    const mat3d B = Eigen::Quaterniond::FromTwoVectors(vec3d(0, 1, 0), d.normalized()).toRotationMatrix();
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) out[size_t(a * 3 + b)] = float(B(a, b));
    return out;
}

std::vector<vec3f> skin_vertices(const body_rig & rig, const body_pose & p) {
    std::vector<vec3f> out(rig.positions.size());
    for (size_t v = 0; v < out.size(); ++v) {
        vec3f acc{0, 0, 0};
        for (int k = 0; k < 4; ++k) {
            const float w = rig.weights[v][size_t(k)];
            if (w == 0) continue;
            const vec3f q = transform(p.skin[rig.joints[v][size_t(k)]], rig.positions[v]);
            for (int a = 0; a < 3; ++a) acc[size_t(a)] += w * q[size_t(a)];
        }
        out[v] = acc;
    }
    return out;
}

} // namespace mdmp::body
