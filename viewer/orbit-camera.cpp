#include "viewer/orbit-camera.h"

#include "render/math.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mdmp::viewer {

using render::vec3;
// vec3 is a std::array, so ADL does not find render's operators.
using render::operator+;
using render::operator-;
using render::operator*;

namespace {

constexpr float deg = std::numbers::pi_v<float> / 180.0f;

vec3 camera_right(const camera_state & c) { return {std::cos(c.yaw_deg * deg), 0, -std::sin(c.yaw_deg * deg)}; }

} // namespace

vec3 view_direction(const camera_state & c) {
    const float y = c.yaw_deg * deg, p = c.pitch_deg * deg;
    return {std::cos(p) * std::sin(y), std::sin(p), std::cos(p) * std::cos(y)};
}

render::camera_desc to_camera_desc(const camera_state & c) {
    render::camera_desc d;
    const vec3 dir = view_direction(c);
    d.target = c.target;
    d.eye = c.target + dir * c.distance_m;
    // The true up of the view (orthogonal to it), so looking almost straight down stays well defined.
    d.up = render::normalize(render::cross(dir, camera_right(c)));
    d.fov_y_deg = c.fov_y_deg;
    // build-scene's near/far rule around the clip's bounding sphere.
    const float r = c.scene_radius_m;
    d.near_m = std::max(0.02f, c.distance_m - 2.0f * r);
    d.far_m = c.distance_m + 4.0f * r + 10.0f;
    return d;
}

void orbit(camera_state & c, float dx_px, float dy_px) {
    c.yaw_deg = std::remainder(c.yaw_deg - dx_px * orbit_deg_per_px, 360.0f);
    c.pitch_deg = std::clamp(c.pitch_deg + dy_px * orbit_deg_per_px, -max_pitch_deg, max_pitch_deg);
}

void pan(camera_state & c, float dx_px, float dy_px, int viewport_height_px) {
    // Metres per pixel at the target's depth: the visible height there is 2·d·tan(fov/2).
    const float m_per_px = 2.0f * c.distance_m * std::tan(c.fov_y_deg * deg * 0.5f) / float(std::max(viewport_height_px, 1));
    const vec3 dir = view_direction(c), right = camera_right(c), up = render::normalize(render::cross(dir, right));
    c.target = c.target - right * (dx_px * m_per_px) + up * (dy_px * m_per_px);
}

void zoom(camera_state & c, float notches) {
    if (!std::isfinite(notches)) return;
    c.distance_m = std::clamp(c.distance_m * std::pow(0.9f, notches), min_distance_m, max_distance_m);
}

void direction_to_angles(vec3 dir, float & yaw_deg, float & pitch_deg) {
    dir = render::normalize(dir);
    yaw_deg = std::atan2(dir[0], dir[2]) / deg;
    pitch_deg = std::asin(std::clamp(dir[1], -1.0f, 1.0f)) / deg;
}

vec3 preset_direction(camera_preset p) {
    // render/build-scene.cpp preset_direction, the same vectors.
    switch (p) {
    case camera_preset::front: return render::normalize({0, 0.18f, 1});
    case camera_preset::side: return render::normalize({1, 0.18f, 0});
    case camera_preset::top: return render::normalize({0, 1, 0.02f});
    case camera_preset::three_quarter: break;
    }
    return render::normalize({0.75f, 0.45f, 1.0f});
}

float fit_distance(float r, float fov_y_deg, float aspect) {
    const float half_y = fov_y_deg * deg * 0.5f;
    const float half_x = std::atan(std::tan(half_y) * aspect);
    return 1.06f * r / std::sin(std::min(half_y, half_x));
}

void set_preset(camera_state & c, camera_preset p, const render::clip & clip, float aspect) {
    direction_to_angles(preset_direction(p), c.yaw_deg, c.pitch_deg);
    c.target = clip.bound_center;
    c.scene_radius_m = clip.bound_radius;
    c.distance_m = fit_distance(clip.bound_radius, c.fov_y_deg, aspect);
    c.preset = p;
    c.framed = true;
    c.reframe = false;
}

void frame_clip(camera_state & c, const render::clip & clip, float aspect) { set_preset(c, camera_preset::three_quarter, clip, aspect); }

void follow_root(camera_state & c, vec3 root, double dt_s) {
    // build-scene's follow camera moves 0.12 of the way per 20 fps frame; the same rate for any dt.
    const float a = 1.0f - float(std::pow(1.0 - 0.12, std::max(dt_s, 0.0) * 20.0));
    c.target[0] += (root[0] - c.target[0]) * a;
    c.target[2] += (root[2] - c.target[2]) * a;
}

void update_camera(camera_state & c, const render::clip & clip, float aspect, vec3 root, double dt_s) {
    if (c.reframe) set_preset(c, c.preset, clip, aspect);
    else if (!c.framed) frame_clip(c, clip, aspect);
    if (c.follow_root) follow_root(c, root, dt_s);
}

int pick_joint(const render::camera_desc & cam, float aspect, const std::vector<vec3> & joints, float mx, float my, float radius_px,
               int viewport_height_px) {
    const render::mat4 vp = render::view_projection(cam, aspect);
    const int h = std::max(viewport_height_px, 1), w = std::max(int(std::lround(float(h) * aspect)), 1);
    const float cx = (mx * 0.5f + 0.5f) * float(w), cy = (1.0f - (my * 0.5f + 0.5f)) * float(h);
    int best = -1;
    float best_d2 = 0, best_depth = 0;
    for (size_t j = 0; j < joints.size(); ++j) {
        float px = 0, py = 0;
        if (!render::project(vp, joints[j], w, h, px, py)) continue;
        const float d2 = (px - cx) * (px - cx) + (py - cy) * (py - cy);
        if (d2 > radius_px * radius_px) continue;
        const float depth = render::length(joints[j] - cam.eye);
        // Within a pixel of the best, the joint nearer the eye wins (it is drawn on top).
        if (best < 0 || d2 < best_d2 - 1.0f || (d2 <= best_d2 + 1.0f && depth < best_depth)) best = int(j), best_d2 = d2, best_depth = depth;
    }
    return best;
}

} // namespace mdmp::viewer
