// Small column-major 4x4 matrix helpers for cameras (the renderer needs nothing more).
#pragma once
#include "render/scene.h"

#include <cmath>
#include <numbers>

namespace mdmp::render {

using mat4 = std::array<float, 16>; // column-major, m[col * 4 + row]

inline vec3 operator+(vec3 a, vec3 b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline vec3 operator-(vec3 a, vec3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline vec3 operator*(vec3 a, float s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline float dot(vec3 a, vec3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline vec3 cross(vec3 a, vec3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
inline float length(vec3 a) { return std::sqrt(dot(a, a)); }
inline vec3 normalize(vec3 a) {
    const float l = length(a);
    return l > 0 ? a * (1.0f / l) : vec3{0, 0, 0};
}

// The point p (w = 1) transformed by the column-major matrix m, without the perspective divide.
inline vec3 transform_point(const mat4 & m, vec3 p) {
    return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12], m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
            m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]};
}

inline mat4 mul(const mat4 & a, const mat4 & b) {
    mat4 r{};
    for (int c = 0; c < 4; ++c)
        for (int rr = 0; rr < 4; ++rr) {
            float s = 0;
            for (int k = 0; k < 4; ++k) s += a[k * 4 + rr] * b[c * 4 + k];
            r[c * 4 + rr] = s;
        }
    return r;
}

// The inverse of m (cofactors over the determinant); all zeros when m is singular.
inline mat4 inverse(const mat4 & m) {
    mat4 r{};
    r[0] = m[5] * m[10] * m[15] - m[5] * m[11] * m[14] - m[9] * m[6] * m[15] + m[9] * m[7] * m[14] + m[13] * m[6] * m[11] - m[13] * m[7] * m[10];
    r[4] = -m[4] * m[10] * m[15] + m[4] * m[11] * m[14] + m[8] * m[6] * m[15] - m[8] * m[7] * m[14] - m[12] * m[6] * m[11] + m[12] * m[7] * m[10];
    r[8] = m[4] * m[9] * m[15] - m[4] * m[11] * m[13] - m[8] * m[5] * m[15] + m[8] * m[7] * m[13] + m[12] * m[5] * m[11] - m[12] * m[7] * m[9];
    r[12] = -m[4] * m[9] * m[14] + m[4] * m[10] * m[13] + m[8] * m[5] * m[14] - m[8] * m[6] * m[13] - m[12] * m[5] * m[10] + m[12] * m[6] * m[9];
    r[1] = -m[1] * m[10] * m[15] + m[1] * m[11] * m[14] + m[9] * m[2] * m[15] - m[9] * m[3] * m[14] - m[13] * m[2] * m[11] + m[13] * m[3] * m[10];
    r[5] = m[0] * m[10] * m[15] - m[0] * m[11] * m[14] - m[8] * m[2] * m[15] + m[8] * m[3] * m[14] + m[12] * m[2] * m[11] - m[12] * m[3] * m[10];
    r[9] = -m[0] * m[9] * m[15] + m[0] * m[11] * m[13] + m[8] * m[1] * m[15] - m[8] * m[3] * m[13] - m[12] * m[1] * m[11] + m[12] * m[3] * m[9];
    r[13] = m[0] * m[9] * m[14] - m[0] * m[10] * m[13] - m[8] * m[1] * m[14] + m[8] * m[2] * m[13] + m[12] * m[1] * m[10] - m[12] * m[2] * m[9];
    r[2] = m[1] * m[6] * m[15] - m[1] * m[7] * m[14] - m[5] * m[2] * m[15] + m[5] * m[3] * m[14] + m[13] * m[2] * m[7] - m[13] * m[3] * m[6];
    r[6] = -m[0] * m[6] * m[15] + m[0] * m[7] * m[14] + m[4] * m[2] * m[15] - m[4] * m[3] * m[14] - m[12] * m[2] * m[7] + m[12] * m[3] * m[6];
    r[10] = m[0] * m[5] * m[15] - m[0] * m[7] * m[13] - m[4] * m[1] * m[15] + m[4] * m[3] * m[13] + m[12] * m[1] * m[7] - m[12] * m[3] * m[5];
    r[14] = -m[0] * m[5] * m[14] + m[0] * m[6] * m[13] + m[4] * m[1] * m[14] - m[4] * m[2] * m[13] - m[12] * m[1] * m[6] + m[12] * m[2] * m[5];
    r[3] = -m[1] * m[6] * m[11] + m[1] * m[7] * m[10] + m[5] * m[2] * m[11] - m[5] * m[3] * m[10] - m[9] * m[2] * m[7] + m[9] * m[3] * m[6];
    r[7] = m[0] * m[6] * m[11] - m[0] * m[7] * m[10] - m[4] * m[2] * m[11] + m[4] * m[3] * m[10] + m[8] * m[2] * m[7] - m[8] * m[3] * m[6];
    r[11] = -m[0] * m[5] * m[11] + m[0] * m[7] * m[9] + m[4] * m[1] * m[11] - m[4] * m[3] * m[9] - m[8] * m[1] * m[7] + m[8] * m[3] * m[5];
    r[15] = m[0] * m[5] * m[10] - m[0] * m[6] * m[9] - m[4] * m[1] * m[10] + m[4] * m[2] * m[9] + m[8] * m[1] * m[6] - m[8] * m[2] * m[5];
    const float det = m[0] * r[0] + m[1] * r[4] + m[2] * r[8] + m[3] * r[12];
    const float inv = det != 0 ? 1.0f / det : 0.0f;
    for (float & x : r) x *= inv;
    return r;
}

inline mat4 look_at(vec3 eye, vec3 target, vec3 up) {
    const vec3 f = normalize(target - eye);
    vec3 s = normalize(cross(f, up));
    if (length(s) < 1e-6f) s = normalize(cross(f, vec3{0, 0, -1})); // looking straight down
    const vec3 u = cross(s, f);
    return {s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1};
}

inline mat4 perspective(float fov_y_deg, float aspect, float near_m, float far_m) {
    const float t = 1.0f / std::tan(fov_y_deg * std::numbers::pi_v<float> / 360.0f);
    return {t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (far_m + near_m) / (near_m - far_m), -1,
            0, 0, 2 * far_m * near_m / (near_m - far_m), 0};
}

inline mat4 view_projection(const camera_desc & c, float aspect) {
    return mul(perspective(c.fov_y_deg, aspect, c.near_m, c.far_m), look_at(c.eye, c.target, c.up));
}

// Projects a world point to pixel coordinates (x right, y down); false when behind the camera.
inline bool project(const mat4 & vp, vec3 p, int width, int height, float & px, float & py) {
    const float x = vp[0] * p[0] + vp[4] * p[1] + vp[8] * p[2] + vp[12];
    const float y = vp[1] * p[0] + vp[5] * p[1] + vp[9] * p[2] + vp[13];
    const float w = vp[3] * p[0] + vp[7] * p[1] + vp[11] * p[2] + vp[15];
    if (w <= 1e-6f) return false;
    px = (x / w * 0.5f + 0.5f) * float(width);
    py = (1.0f - (y / w * 0.5f + 0.5f)) * float(height);
    return true;
}

} // namespace mdmp::render
