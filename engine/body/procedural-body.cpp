#include "engine/body/procedural-body.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mdmp::body {

namespace {

using namespace skeleton;
constexpr int stacks = 10, slices = 14;

vec3f add(vec3f a, vec3f b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
vec3f sub(vec3f a, vec3f b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
vec3f mul(vec3f a, float k) { return {a[0] * k, a[1] * k, a[2] * k}; }
float dot(vec3f a, vec3f b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
vec3f cross(vec3f a, vec3f b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
vec3f unit(vec3f a) { return mul(a, 1.0f / std::sqrt(std::max(dot(a, a), 1e-12f))); }
float smooth(float e0, float e1, float x) {
    const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3 - 2 * t);
}

// Each joint's offset from its parent in the rest pose (metres).
std::array<vec3f, n_joints> rest_offsets() {
    std::array<vec3f, n_joints> o{};
    o[pelvis] = {0, 0.93f, 0};
    o[l_hip] = {0.075f, -0.085f, 0}, o[r_hip] = {-0.075f, -0.085f, 0};
    o[spine1] = {0, 0.11f, -0.01f};
    o[l_knee] = o[r_knee] = {0, -0.39f, 0.005f};
    o[spine2] = {0, 0.13f, 0.005f};
    o[l_ankle] = o[r_ankle] = {0, -0.40f, -0.03f};
    o[spine3] = {0, 0.06f, 0.01f};
    o[l_foot] = o[r_foot] = {0, -0.055f, 0.13f};
    o[neck] = {0, 0.21f, -0.02f};
    o[l_collar] = {0.075f, 0.115f, -0.01f}, o[r_collar] = {-0.075f, 0.115f, -0.01f};
    o[head] = {0, 0.09f, 0.03f};
    o[l_shoulder] = {0.11f, 0.04f, -0.01f}, o[r_shoulder] = {-0.11f, 0.04f, -0.01f};
    o[l_elbow] = {0.26f, 0, 0}, o[r_elbow] = {-0.26f, 0, 0};
    o[l_wrist] = {0.25f, 0, 0}, o[r_wrist] = {-0.25f, 0, 0};
    return o;
}

// A tapered ellipsoid from `a` to `b` (extended by `ext` of its length at both ends), radii (across,
// depth) at a and at b. Vertices near b blend into joint jb, near a into ja_blend (-1: none).
struct blob {
    vec3f a, b;
    std::array<float, 2> ra, rb;
    float ext;
    int joint, joint_b, joint_a; // main joint; blended towards joint_b at b and joint_a at a (-1: none)
};

void add_blob(body_rig & rig, const blob & k) {
    const vec3f axis = sub(k.b, k.a);
    const float len = std::sqrt(dot(axis, axis));
    const vec3f ay = unit(axis);
    const vec3f ref = std::fabs(ay[0]) < 0.9f ? vec3f{1, 0, 0} : vec3f{0, 0, 1};
    const vec3f ax = unit(sub(ref, mul(ay, dot(ref, ay))));
    const vec3f az = cross(ax, ay);
    const uint32_t base = uint32_t(rig.positions.size());
    const float pi = std::numbers::pi_v<float>;
    for (int i = 0; i <= stacks; ++i) {
        const float th = pi * float(i) / float(stacks);
        const float t = -k.ext + (1 + 2 * k.ext) * 0.5f * (1 - std::cos(th)); // 0 at a, 1 at b
        const float u = std::clamp(t, 0.0f, 1.0f);
        const float rx = (k.ra[0] + (k.rb[0] - k.ra[0]) * u) * std::sin(th), rz = (k.ra[1] + (k.rb[1] - k.ra[1]) * u) * std::sin(th);
        const float wb = k.joint_b >= 0 ? 0.5f * smooth(0.7f, 1.0f, t) + 0.5f * smooth(1.0f, 1.3f, t) : 0.0f;
        const float wa = k.joint_a >= 0 ? 0.5f * smooth(0.3f, 0.0f, t) + 0.5f * smooth(0.0f, -0.3f, t) : 0.0f;
        for (int j = 0; j <= slices; ++j) {
            const float ph = 2 * pi * float(j) / float(slices);
            const vec3f p = add(add(k.a, mul(ay, t * len)), add(mul(ax, rx * std::cos(ph)), mul(az, rz * std::sin(ph))));
            rig.positions.push_back(p);
            rig.normals.push_back({0, 0, 0});
            rig.joints.push_back({uint8_t(k.joint), uint8_t(std::max(k.joint_b, 0)), uint8_t(std::max(k.joint_a, 0)), 0});
            rig.weights.push_back({1 - wa - wb, wb, wa, 0});
        }
    }
    for (int i = 0; i < stacks; ++i)
        for (int j = 0; j < slices; ++j) {
            const uint32_t a = base + uint32_t(i * (slices + 1) + j), b = a + uint32_t(slices + 1);
            // Counter-clockwise seen from outside (d/dph x d/dth points inwards, so the other order).
            rig.indices.insert(rig.indices.end(), {a, b, a + 1, a + 1, b, b + 1});
        }
}

// Smooth normals: area-weighted face normals summed per vertex (the seams of each blob close up).
void make_normals(body_rig & rig) {
    for (size_t i = 0; i + 2 < rig.indices.size(); i += 3) {
        const uint32_t a = rig.indices[i], b = rig.indices[i + 1], c = rig.indices[i + 2];
        const vec3f n = cross(sub(rig.positions[b], rig.positions[a]), sub(rig.positions[c], rig.positions[a]));
        for (uint32_t v : {a, b, c}) rig.normals[v] = add(rig.normals[v], n);
    }
    for (vec3f & n : rig.normals) n = dot(n, n) > 1e-20f ? unit(n) : vec3f{0, 1, 0};
}

} // namespace

body_rig procedural_body() {
    body_rig rig;
    rig.name = rig.source = "procedural";
    const auto o = rest_offsets();
    for (int j = 0; j < n_joints; ++j) rig.rest_joints[size_t(j)] = parents[size_t(j)] < 0 ? o[size_t(j)] : add(rig.rest_joints[size_t(parents[size_t(j)])], o[size_t(j)]);
    const auto & P = rig.rest_joints;
    auto seg = [&](int a, int b, std::array<float, 2> ra, std::array<float, 2> rb, float ext, bool blend_b = true, bool blend_a = true) {
        const int pa = parents[size_t(a)];
        add_blob(rig, {P[size_t(a)], P[size_t(b)], ra, rb, ext, a, blend_b ? b : -1, blend_a && pa >= 0 ? pa : -1});
    };
    for (int s = 0; s < 2; ++s) {
        const int hip = s ? r_hip : l_hip, knee = s ? r_knee : l_knee, ankle = s ? r_ankle : l_ankle, foot = s ? r_foot : l_foot;
        const int collar = s ? r_collar : l_collar, sh = s ? r_shoulder : l_shoulder, el = s ? r_elbow : l_elbow, wr = s ? r_wrist : l_wrist;
        seg(hip, knee, {0.082f, 0.085f}, {0.052f, 0.055f}, 0.12f);
        seg(knee, ankle, {0.052f, 0.055f}, {0.036f, 0.038f}, 0.08f);
        // The foot from the heel to past the toes, flat.
        const vec3f heel = add(P[size_t(ankle)], {0, -0.03f, -0.05f});
        add_blob(rig, {heel, add(P[size_t(foot)], {0, -0.025f, 0.04f}), {0.040f, 0.032f}, {0.042f, 0.022f}, 0.05f, ankle, -1, knee});
        seg(collar, sh, {0.045f, 0.045f}, {0.050f, 0.050f}, 0.25f, true, false);
        seg(sh, el, {0.050f, 0.050f}, {0.040f, 0.040f}, 0.10f);
        seg(el, wr, {0.040f, 0.040f}, {0.028f, 0.025f}, 0.08f);
        // The hand beyond the wrist, along the forearm, flat.
        const vec3f dir = unit(sub(P[size_t(wr)], P[size_t(el)]));
        add_blob(rig, {P[size_t(wr)], add(P[size_t(wr)], mul(dir, 0.17f)), {0.024f, 0.040f}, {0.018f, 0.030f}, 0.05f, wr, -1, el});
    }
    // Torso: pelvis, belly and chest as wide, flat ellipsoids along the spine; neck; head.
    add_blob(rig, {add(P[pelvis], {0, -0.10f, 0}), P[spine1], {0.150f, 0.105f}, {0.135f, 0.095f}, 0.15f, pelvis, spine1, -1});
    seg(spine1, spine2, {0.135f, 0.095f}, {0.145f, 0.10f}, 0.2f);
    add_blob(rig, {P[spine2], add(P[spine3], {0, 0.14f, 0}), {0.145f, 0.10f}, {0.165f, 0.095f}, 0.12f, spine3, -1, spine2});
    seg(neck, head, {0.050f, 0.050f}, {0.045f, 0.045f}, 0.4f, true, true);
    add_blob(rig, {add(P[head], {0, -0.06f, 0.01f}), add(P[head], {0, 0.17f, 0.01f}), {0.078f, 0.092f}, {0.070f, 0.082f}, 0.0f, head, -1, -1});
    make_normals(rig);
    check_rig(rig);
    return rig;
}

} // namespace mdmp::body
