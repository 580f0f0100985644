#include "engine/motion/humanml.h"

#include "engine/core/error.h"

#include <cmath>

namespace mdmp::humanml {

namespace {

using v3 = std::array<float, 3>;
struct quat {
    float w, x, y, z;
};

v3 cross(const v3 & a, const v3 & b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }

// qrot as upstream: uv = q⃗×v, uuv = q⃗×uv, v + 2·(w·uv + uuv), float32 throughout.
v3 qrot(const quat & q, const v3 & v) {
    const v3 qv{q.x, q.y, q.z};
    const v3 uv = cross(qv, v), uuv = cross(qv, uv);
    v3 r;
    for (int i = 0; i < 3; ++i) r[size_t(i)] = v[size_t(i)] + 2.0f * (q.w * uv[size_t(i)] + uuv[size_t(i)]);
    return r;
}

quat qinv(const quat & q) { return {q.w, -q.x, -q.y, -q.z}; }

void check_size(std::span<const float> f, int frames, int width, const char * what);

struct root_track {
    std::vector<quat> rot; // (cos a, 0, sin a, 0) per frame
    std::vector<v3> pos;   // [T, 3]
};

// Root rotation and position per frame from features [T, 263] (§5.3 steps 1–3).
root_track recover_root(std::span<const float> d, int T, const char * what) {
    check_size(d, T, n_feats, what);
    root_track tr;
    auto & rot = tr.rot;
    auto & pos = tr.pos;
    rot.resize(size_t(T));
    pos.resize(size_t(T));
    double acc = 0;
    for (int k = 0; k < T; ++k) {
        if (k > 0) acc += double(d[size_t(k - 1) * n_feats + 0]);
        const float a = float(acc);
        rot[size_t(k)] = {std::cos(a), 0.0f, std::sin(a), 0.0f};
    }
    double ax = 0, az = 0;
    for (int k = 0; k < T; ++k) {
        v3 r{0, 0, 0};
        if (k > 0) r = {d[size_t(k - 1) * n_feats + 1], 0.0f, d[size_t(k - 1) * n_feats + 2]};
        r = qrot(qinv(rot[size_t(k)]), r);
        ax += double(r[0]);
        az += double(r[2]);
        pos[size_t(k)] = {float(ax), d[size_t(k) * n_feats + 3], float(az)};
    }
    return tr;
}

using m3 = std::array<std::array<float, 3>, 3>; // m[row][col]

v3 normalized(const v3 & v) {
    const float n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return {v[0] / n, v[1] / n, v[2] / n};
}

// cont6d_to_matrix: x = a/|a|, z = normalize(x × b), y = z × x; columns [x, y, z].
m3 cont6d_to_matrix(const float * c) {
    const v3 x = normalized({c[0], c[1], c[2]});
    const v3 z = normalized(cross(x, {c[3], c[4], c[5]}));
    const v3 y = cross(z, x);
    m3 m;
    for (int r = 0; r < 3; ++r) m[size_t(r)] = {x[size_t(r)], y[size_t(r)], z[size_t(r)]};
    return m;
}

m3 quat_to_matrix(const quat & q) {
    const float r = q.w, i = q.x, j = q.y, k = q.z;
    const float s = 2.0f / (r * r + i * i + j * j + k * k);
    return {{{1 - s * (j * j + k * k), s * (i * j - k * r), s * (i * k + j * r)},
             {s * (i * j + k * r), 1 - s * (i * i + k * k), s * (j * k - i * r)},
             {s * (i * k - j * r), s * (j * k + i * r), 1 - s * (i * i + j * j)}}};
}

m3 mul(const m3 & a, const m3 & b) {
    m3 c{};
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) {
            float s = 0;
            for (int k = 0; k < 3; ++k) s += a[size_t(r)][size_t(k)] * b[size_t(k)][size_t(col)];
            c[size_t(r)][size_t(col)] = s;
        }
    return c;
}

void check_size(std::span<const float> f, int frames, int width, const char * what) {
    if (frames < 1 || f.size() != size_t(frames) * size_t(width)) fail("%s: expected [%d, %d] values, got %zu", what, frames, width, f.size());
}

} // namespace

void normalize(std::span<float> x, std::span<const float> mean, std::span<const float> std) {
    const size_t F = mean.size();
    for (size_t i = 0; i < x.size(); ++i) x[i] = (x[i] - mean[i % F]) / std[i % F];
}

void denormalize(std::span<float> x, std::span<const float> mean, std::span<const float> std) {
    const size_t F = mean.size();
    for (size_t i = 0; i < x.size(); ++i) x[i] = x[i] * std[i % F] + mean[i % F];
}

std::vector<float> recover_from_ric(std::span<const float> d, int T) {
    const root_track tr = recover_root(d, T, "recover_from_ric");
    const auto & rot = tr.rot;
    const auto & root = tr.pos;
    const int J = skeleton::n_joints;
    std::vector<float> out(size_t(T) * J * 3);
    for (int k = 0; k < T; ++k) {
        float * o = out.data() + size_t(k) * J * 3;
        o[0] = root[size_t(k)][0];
        o[1] = root[size_t(k)][1];
        o[2] = root[size_t(k)][2];
        const quat qi = qinv(rot[size_t(k)]);
        for (int j = 1; j < J; ++j) {
            const float * p = d.data() + size_t(k) * n_feats + ric_begin + 3 * (j - 1);
            v3 r = qrot(qi, {p[0], p[1], p[2]});
            o[3 * j + 0] = r[0] + root[size_t(k)][0];
            o[3 * j + 1] = r[1];
            o[3 * j + 2] = r[2] + root[size_t(k)][2];
        }
    }
    return out;
}

std::array<std::array<float, 3>, skeleton::n_joints> offsets_from_positions(std::span<const float> xyz, int T) {
    const int J = skeleton::n_joints;
    check_size(xyz, T, J * 3, "offsets_from_positions");
    std::array<std::array<float, 3>, skeleton::n_joints> off{};
    for (int j = 1; j < J; ++j) {
        const int p = skeleton::parents[size_t(j)];
        double len = 0;
        for (int k = 0; k < T; ++k) {
            const float * a = xyz.data() + (size_t(k) * J + j) * 3;
            const float * b = xyz.data() + (size_t(k) * J + p) * 3;
            len += std::sqrt(double(a[0] - b[0]) * (a[0] - b[0]) + double(a[1] - b[1]) * (a[1] - b[1]) + double(a[2] - b[2]) * (a[2] - b[2]));
        }
        const float l = float(len / T);
        for (int c = 0; c < 3; ++c) off[size_t(j)][size_t(c)] = skeleton::raw_offsets[size_t(j)][size_t(c)] * l;
    }
    return off;
}

std::vector<float> recover_from_rot(std::span<const float> d, int T, const std::array<std::array<float, 3>, skeleton::n_joints> & offsets) {
    const root_track tr = recover_root(d, T, "recover_from_rot");
    const auto & rot = tr.rot;
    const auto & root = tr.pos;
    const int J = skeleton::n_joints;
    std::vector<float> out(size_t(T) * J * 3);
    for (int k = 0; k < T; ++k) {
        float * o = out.data() + size_t(k) * J * 3;
        for (int c = 0; c < 3; ++c) o[c] = root[size_t(k)][size_t(c)];
        const m3 root_m = quat_to_matrix(rot[size_t(k)]);
        for (const auto & ch : skeleton::chains) {
            m3 R = root_m;
            for (int i = 1; i < ch.n; ++i) {
                const int j = ch.joints[size_t(i)], prev = ch.joints[size_t(i - 1)];
                R = mul(R, cont6d_to_matrix(d.data() + size_t(k) * n_feats + rot_begin + 6 * (j - 1)));
                const auto & of = offsets[size_t(j)];
                for (int r = 0; r < 3; ++r)
                    o[3 * j + r] = R[size_t(r)][0] * of[0] + R[size_t(r)][1] * of[1] + R[size_t(r)][2] * of[2] + o[3 * prev + r];
            }
        }
    }
    return out;
}

std::vector<float> features_to_joints(std::span<const float> v, int rows) {
    check_size(v, rows, n_feats, "features_to_joints");
    const int J = skeleton::n_joints;
    std::vector<float> out(size_t(rows) * J);
    for (int r = 0; r < rows; ++r) {
        const float * f = v.data() + size_t(r) * n_feats;
        float * o = out.data() + size_t(r) * J;
        o[0] = f[0] + f[1] + f[2] + f[3] + f[vel_begin] + f[vel_begin + 1] + f[vel_begin + 2];
        for (int j = 1; j < J; ++j) {
            float s = 0;
            for (int c = 0; c < 3; ++c) s += f[ric_begin + 3 * (j - 1) + c];
            for (int c = 0; c < 6; ++c) s += f[rot_begin + 6 * (j - 1) + c];
            for (int c = 0; c < 3; ++c) s += f[vel_begin + 3 * j + c];
            o[j] = s;
        }
    }
    return out;
}

} // namespace mdmp::humanml
