#include "engine/motion/humanml-features.h"

#include "engine/core/error.h"
#include "engine/motion/humanml.h"
#include "engine/motion/skeleton.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace mdmp::humanml {

namespace {

using v3 = std::array<double, 3>;
using q4 = std::array<double, 4>; // w, x, y, z

v3 sub(const v3 & a, const v3 & b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
v3 add(const v3 & a, const v3 & b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
v3 cross(const v3 & a, const v3 & b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(const v3 & a, const v3 & b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
v3 normalized(const v3 & a) {
    const double n = std::sqrt(dot(a, a));
    return {a[0] / n, a[1] / n, a[2] / n};
}

q4 qmul(const q4 & q, const q4 & r) {
    return {q[0] * r[0] - q[1] * r[1] - q[2] * r[2] - q[3] * r[3], q[0] * r[1] + q[1] * r[0] + q[2] * r[3] - q[3] * r[2],
            q[0] * r[2] - q[1] * r[3] + q[2] * r[0] + q[3] * r[1], q[0] * r[3] + q[1] * r[2] - q[2] * r[1] + q[3] * r[0]};
}
q4 qinv(const q4 & q) { return {q[0], -q[1], -q[2], -q[3]}; }
v3 qrot(const q4 & q, const v3 & v) {
    const v3 qv{q[1], q[2], q[3]};
    const v3 uv = cross(qv, v), uuv = cross(qv, uv);
    return {v[0] + 2 * (q[0] * uv[0] + uuv[0]), v[1] + 2 * (q[0] * uv[1] + uuv[1]), v[2] + 2 * (q[0] * uv[2] + uuv[2])};
}
// Rotation taking direction a onto b (HumanML3D's qbetween).
q4 qbetween(const v3 & a, const v3 & b) {
    const v3 v = cross(a, b);
    const double w = std::sqrt(dot(a, a) * dot(b, b)) + dot(a, b);
    const double n = std::sqrt(w * w + dot(v, v));
    if (n < 1e-9 * std::max(1e-300, dot(a, a))) {
        // Opposite directions: half a turn about the axis nearest to +Y that is perpendicular to a
        // (for a horizontal facing direction that is +Y itself, so up stays up).
        const double aa = dot(a, a);
        v3 axis{-a[0] * a[1] / aa, 1.0 - a[1] * a[1] / aa, -a[2] * a[1] / aa};
        if (dot(axis, axis) < 1e-12) axis = cross(a, {1, 0, 0});
        axis = normalized(axis);
        return {0, axis[0], axis[1], axis[2]};
    }
    return {w / n, v[0] / n, v[1] / n, v[2] / n};
}

// First two columns of the rotation matrix, ordered (m00, m10, m20, m01, m11, m21).
std::array<double, 6> cont6d(const q4 & q) {
    const double r = q[0], i = q[1], j = q[2], k = q[3];
    const double s = 2.0 / (r * r + i * i + j * j + k * k);
    return {1 - s * (j * j + k * k), s * (i * j + k * r), s * (i * k - j * r), s * (i * j - k * r), 1 - s * (i * i + k * k), s * (j * k + i * r)};
}

// scipy.ndimage.gaussian_filter1d(mode='nearest', truncate=4.0) along time, per component.
std::vector<v3> gaussian_smooth(const std::vector<v3> & x, double sigma) {
    const int T = int(x.size()), radius = int(4.0 * sigma + 0.5);
    std::vector<double> w(static_cast<size_t>(2 * radius + 1));
    double sum = 0;
    for (int i = -radius; i <= radius; ++i) sum += w[size_t(i + radius)] = std::exp(-0.5 * double(i) * i / (sigma * sigma));
    for (double & v : w) v /= sum;
    std::vector<v3> out(x.size(), v3{0, 0, 0});
    for (int t = 0; t < T; ++t)
        for (int i = -radius; i <= radius; ++i) {
            const int s = std::clamp(t + i, 0, T - 1);
            for (int c = 0; c < 3; ++c) out[size_t(t)][size_t(c)] += w[size_t(i + radius)] * x[size_t(s)][size_t(c)];
        }
    return out;
}

using pose = std::array<v3, skeleton::n_joints>;

// Root rotation per frame (turning the facing direction onto +Z; frame 0 the identity, signs kept
// continuous) and each joint's local rotation taking its rest direction onto its bone.
void inverse_kinematics(const std::vector<pose> & p, const extraction_options & opt, double sigma, std::vector<q4> & root,
                        std::vector<std::array<q4, skeleton::n_joints>> & local) {
    using namespace skeleton;
    const int T = int(p.size());
    const v3 up{0, 1, 0}, z{0, 0, 1};
    auto across = [&](const pose & f) {
        const v3 fixed = add(sub(f[r_hip], f[l_hip]), sub(f[r_shoulder], f[l_shoulder]));
        if (!opt.upstream_facing) return fixed;
        // Upstream's sum cancels when hips and shoulders are equally wide: then use the consistent one.
        const v3 up_across = add(sub(f[l_hip], f[r_hip]), sub(f[r_shoulder], f[l_shoulder]));
        return dot(up_across, up_across) > 1e-6 * dot(fixed, fixed) ? up_across : fixed;
    };
    std::vector<v3> fwd(static_cast<size_t>(T));
    for (int t = 0; t < T; ++t) fwd[size_t(t)] = cross(up, normalized(across(p[size_t(t)])));
    if (sigma > 0) fwd = gaussian_smooth(fwd, sigma);
    root.assign(static_cast<size_t>(T), q4{1, 0, 0, 0});
    for (int t = 1; t < T; ++t) root[size_t(t)] = qbetween(normalized(fwd[size_t(t)]), z);
    // Keep the sign continuous (q and −q are the same rotation): the stored angular velocity is
    // asin of the relative rotation's y, which is only the half-angle while w ≥ 0. Without this a
    // turn through 180° would be recovered as a jump.
    for (int t = 1; t < T; ++t) {
        const q4 & a = root[size_t(t - 1)];
        q4 & b = root[size_t(t)];
        if (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0) b = {-b[0], -b[1], -b[2], -b[3]};
    }
    local.assign(static_cast<size_t>(T), {});
    for (int t = 0; t < T; ++t) {
        local[size_t(t)][0] = root[size_t(t)];
        for (const auto & ch : chains) {
            q4 R = root[size_t(t)];
            for (int i = 0; i + 1 < ch.n; ++i) {
                const int a = ch.joints[size_t(i)], b = ch.joints[size_t(i + 1)];
                const v3 u{raw_offsets[size_t(b)][0], raw_offsets[size_t(b)][1], raw_offsets[size_t(b)][2]};
                const v3 bone = sub(p[size_t(t)][size_t(b)], p[size_t(t)][size_t(a)]);
                if (dot(bone, bone) < 1e-12)
                    fail("feature extraction: joints %s and %s coincide at frame %d (a joint map that puts two joints on one point?)",
                         names[size_t(a)], names[size_t(b)], t);
                const q4 loc = qmul(qinv(R), qbetween(u, normalized(bone)));
                local[size_t(t)][size_t(b)] = loc;
                R = qmul(R, loc);
            }
        }
    }
}

// HumanML3D's uniform_skeleton: IK on the input, FK with the target offsets, root scaled by the
// ratio of the (right) shin + thigh lengths.
void uniform_skeleton(std::vector<pose> & p, const extraction_options & opt) {
    using namespace skeleton;
    const auto & tgt = opt.uniform_offsets;
    if (tgt.size() != size_t(n_joints)) fail("feature extraction: uniform skeleton needs %d target offsets, got %zu", n_joints, tgt.size());
    auto len = [](const v3 & a) { return std::sqrt(dot(a, a)); };
    const double src_leg = len(sub(p[0][r_knee], p[0][r_hip])) + len(sub(p[0][r_ankle], p[0][r_knee]));
    const double tgt_leg = std::max({std::fabs(tgt[r_knee][0]), std::fabs(tgt[r_knee][1]), std::fabs(tgt[r_knee][2])}) +
                           std::max({std::fabs(tgt[r_ankle][0]), std::fabs(tgt[r_ankle][1]), std::fabs(tgt[r_ankle][2])});
    if (!(src_leg > 0)) fail("feature extraction: the input's right leg has zero length at frame 0");
    const double scale = tgt_leg / src_leg;
    std::vector<q4> root;
    std::vector<std::array<q4, n_joints>> local;
    inverse_kinematics(p, opt, 0.0, root, local);
    for (size_t t = 0; t < p.size(); ++t) {
        pose out;
        out[0] = {p[t][0][0] * scale, p[t][0][1] * scale, p[t][0][2] * scale};
        for (const auto & ch : chains) {
            q4 R = local[t][0];
            for (int i = 1; i < ch.n; ++i) {
                const int j = ch.joints[size_t(i)];
                R = qmul(R, local[t][size_t(j)]);
                out[size_t(j)] = add(qrot(R, {tgt[size_t(j)][0], tgt[size_t(j)][1], tgt[size_t(j)][2]}), out[size_t(ch.joints[size_t(i - 1)])]);
            }
        }
        p[t] = out;
    }
}

} // namespace

std::vector<std::array<float, 3>> cmu22_skeleton_offsets() {
    // Bone lengths of the corpus's common skeleton (its README: thigh 0.368, shin 0.454, upper arm
    // 0.282, forearm 0.237 m; the rest measured from a standing frame), along t2m_raw_offsets.
    static const float len[skeleton::n_joints] = {0,     0.0875f, 0.0875f, 0.105f, 0.368f, 0.368f, 0.125f, 0.454f, 0.454f, 0.055f, 0.127f,
                                                  0.127f, 0.21f,  0.08f,   0.08f,  0.11f,  0.12f,  0.12f,  0.282f, 0.282f, 0.237f, 0.237f};
    std::vector<std::array<float, 3>> o(skeleton::n_joints);
    for (int j = 0; j < skeleton::n_joints; ++j)
        for (int c = 0; c < 3; ++c) o[size_t(j)][size_t(c)] = skeleton::raw_offsets[size_t(j)][size_t(c)] * len[j];
    return o;
}

extracted_features features_from_positions(std::span<const float> positions, int T, const extraction_options & opt) {
    const int J = skeleton::n_joints;
    if (T < 2) fail("feature extraction needs at least 2 frames, got %d", T);
    if (positions.size() != size_t(T) * J * 3) fail("feature extraction: expected [%d, %d, 3] positions, got %zu values", T, J, positions.size());
    for (size_t i = 0; i < positions.size(); ++i)
        if (!std::isfinite(positions[i])) fail("feature extraction: NaN or Inf at frame %zu, joint %zu", i / (J * 3), (i / 3) % J);

    std::vector<std::array<v3, skeleton::n_joints>> p(static_cast<size_t>(T));
    for (int t = 0; t < T; ++t)
        for (int j = 0; j < J; ++j) {
            const float * s = positions.data() + (size_t(t) * J + j) * 3;
            p[size_t(t)][size_t(j)] = {s[0], s[1], s[2]};
        }
    if (!opt.uniform_offsets.empty()) uniform_skeleton(p, opt);
    double floor = INFINITY;
    for (const auto & f : p)
        for (const auto & j : f) floor = std::min(floor, j[1]);
    // Floor at y = 0, first root at the xz origin, first frame facing +Z.
    const v3 origin{p[0][0][0], floor, p[0][0][2]};
    for (auto & f : p)
        for (auto & j : f) j = sub(j, origin);
    using namespace skeleton;
    auto across_of = [&](const std::array<v3, n_joints> & f) { return add(sub(f[r_hip], f[l_hip]), sub(f[r_shoulder], f[l_shoulder])); };
    const v3 up{0, 1, 0}, z{0, 0, 1};
    const v3 fwd0 = normalized(cross(up, normalized(across_of(p[0]))));
    if (!std::isfinite(fwd0[0])) fail("feature extraction: cannot tell which way the first frame faces (hips and shoulders degenerate)");
    const q4 q0 = qbetween(fwd0, z);
    for (auto & f : p)
        for (auto & j : f) j = qrot(q0, j);
    const std::vector<std::array<v3, n_joints>> global = p;

    std::vector<q4> root;
    std::vector<std::array<q4, n_joints>> local;
    inverse_kinematics(p, opt, opt.smooth_sigma, root, local);

    extracted_features out;
    out.frames = T - 1;
    out.features.assign(size_t(T - 1) * n_feats, 0.0f);
    out.canonical.resize(size_t(T) * J * 3);
    for (int t = 0; t < T; ++t)
        for (int j = 0; j < J; ++j)
            for (int c = 0; c < 3; ++c) out.canonical[(size_t(t) * J + j) * 3 + c] = float(global[size_t(t)][size_t(j)][size_t(c)]);

    for (int t = 0; t + 1 < T; ++t) {
        float * f = out.features.data() + size_t(t) * n_feats;
        const auto & g0 = global[size_t(t)];
        const auto & g1 = global[size_t(t + 1)];
        const q4 rv = qmul(root[size_t(t + 1)], qinv(root[size_t(t)]));
        const v3 vel = qrot(root[size_t(t + 1)], sub(g1[0], g0[0]));
        f[0] = float(std::asin(std::clamp(rv[2], -1.0, 1.0)));
        f[1] = float(vel[0]);
        f[2] = float(vel[2]);
        f[3] = float(g0[0][1]);
        for (int j = 1; j < J; ++j) {
            const v3 rel{g0[size_t(j)][0] - g0[0][0], g0[size_t(j)][1], g0[size_t(j)][2] - g0[0][2]};
            const v3 r = qrot(root[size_t(t)], rel);
            for (int c = 0; c < 3; ++c) f[ric_begin + 3 * (j - 1) + c] = float(r[size_t(c)]);
            const auto c6 = cont6d(local[size_t(t)][size_t(j)]);
            for (int c = 0; c < 6; ++c) f[rot_begin + 6 * (j - 1) + c] = float(c6[size_t(c)]);
        }
        for (int j = 0; j < J; ++j) {
            const v3 lv = qrot(root[size_t(t)], sub(g1[size_t(j)], g0[size_t(j)]));
            for (int c = 0; c < 3; ++c) f[vel_begin + 3 * j + c] = float(lv[size_t(c)]);
        }
        const int feet[4] = {l_ankle, l_foot, r_ankle, r_foot};
        for (int k = 0; k < 4; ++k) {
            const v3 d = sub(g1[size_t(feet[k])], g0[size_t(feet[k])]);
            f[contact_begin + k] = dot(d, d) < opt.feet_threshold ? 1.0f : 0.0f;
        }
    }
    return out;
}

} // namespace mdmp::humanml
