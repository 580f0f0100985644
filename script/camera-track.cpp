#include "script/camera-track.h"

#include "render/math.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mdmp::script {

using render::vec3;
using render::operator+;
using render::operator-;
using render::operator*;

namespace {

constexpr float deg = std::numbers::pi_v<float> / 180.0f;

struct view {
    float azimuth = 0, elevation = 0, distance = 1; // degrees, degrees, metres
    vec3 target{};
};

vec3 direction(float az_deg, float el_deg) {
    const float a = az_deg * deg, e = el_deg * deg;
    return {std::sin(a) * std::cos(e), std::sin(e), std::cos(a) * std::cos(e)};
}

void angles_of(vec3 d, float & az, float & el) {
    d = render::normalize(d);
    az = std::atan2(d[0], d[2]) / deg;
    el = std::asin(std::clamp(d[1], -1.0f, 1.0f)) / deg;
}

// The preset alone at this frame.
view preset_view(const camera_spec & c, const framing & f, int frame, float aspect) {
    view v;
    vec3 dir = render::preset_direction(c.preset);
    float radius = f.radius;
    v.target = f.center;
    if (c.preset == render::camera_mode::orbit) {
        const float a = std::numbers::pi_v<float> * float(frame) / float(std::max(f.frames, 1));
        const vec3 d0 = render::preset_direction(render::camera_mode::three_quarter);
        dir = render::normalize({d0[0] * std::cos(a) + d0[2] * std::sin(a), d0[1], -d0[0] * std::sin(a) + d0[2] * std::cos(a)});
    } else if (c.preset == render::camera_mode::follow && f.follow) {
        const vec3 root = render::follow_target(*f.follow, f.follow_opt, std::clamp(frame, 0, f.follow->frames - 1));
        v.target = {root[0], f.center[1], root[2]};
        radius = std::max(1.1f, f.pose_radius + 0.35f);
        dir = render::preset_direction(render::camera_mode::three_quarter);
    }
    angles_of(dir, v.azimuth, v.elevation);
    v.distance = render::fit_distance(radius, c.fov_deg, aspect);
    return v;
}

view keyframe_view(const camera_keyframe & k, const view & base) {
    view v = base;
    if (k.azimuth_deg) v.azimuth = *k.azimuth_deg;
    if (k.elevation_deg) v.elevation = *k.elevation_deg;
    if (k.distance_m) v.distance = *k.distance_m;
    if (k.target) v.target = *k.target;
    return v;
}

} // namespace

framing frame_clips(const std::vector<const render::clip *> & clips, const render::scene_options & follow_opt) {
    framing f;
    if (clips.empty()) return f;
    // The smallest sphere holding every clip's sphere, grown one clip at a time.
    f.center = clips[0]->bound_center;
    f.radius = clips[0]->bound_radius;
    for (size_t i = 1; i < clips.size(); ++i) {
        const vec3 c = clips[i]->bound_center;
        const float r = clips[i]->bound_radius, d = render::length(c - f.center);
        if (d + r <= f.radius) continue;
        if (d + f.radius <= r) {
            f.center = c, f.radius = r;
            continue;
        }
        const float nr = 0.5f * (d + f.radius + r);
        f.center = f.center + (c - f.center) * ((nr - f.radius) / d);
        f.radius = nr;
    }
    f.follow = clips[0];
    f.follow_opt = follow_opt;
    f.frames = clips[0]->frames;
    for (const render::clip * c : clips) f.pose_radius = std::max(f.pose_radius, c->max_pose_radius);
    return f;
}

render::camera_desc camera_at(const camera_spec & c, const framing & f, double t, int frame, float aspect) {
    const view base = preset_view(c, f, frame, aspect);
    view v = base;
    if (!c.keyframes.empty()) {
        const auto & ks = c.keyframes;
        if (t <= ks.front().t) {
            v = keyframe_view(ks.front(), base);
        } else if (t >= ks.back().t) {
            v = keyframe_view(ks.back(), base);
        } else {
            size_t i = 0;
            while (i + 1 < ks.size() && ks[i + 1].t <= t) ++i;
            const view a = keyframe_view(ks[i], base), b = keyframe_view(ks[i + 1], base);
            float u = float((t - ks[i].t) / (ks[i + 1].t - ks[i].t));
            if (c.smooth) u = u * u * (3 - 2 * u);
            v.azimuth = a.azimuth + (b.azimuth - a.azimuth) * u;
            v.elevation = a.elevation + (b.elevation - a.elevation) * u;
            v.distance = a.distance + (b.distance - a.distance) * u;
            v.target = a.target + (b.target - a.target) * u;
        }
    }
    render::camera_desc cam;
    cam.fov_y_deg = c.fov_deg;
    cam.target = v.target;
    cam.eye = v.target + direction(v.azimuth, v.elevation) * v.distance;
    cam.up = std::fabs(v.elevation) > 85.0f ? vec3{-std::sin(v.azimuth * deg), 0, -std::cos(v.azimuth * deg)} : vec3{0, 1, 0};
    const float r = std::max(f.radius, 0.3f);
    cam.near_m = std::max(0.02f, v.distance - 2.0f * r);
    cam.far_m = v.distance + 4.0f * r + 10.0f;
    return cam;
}

} // namespace mdmp::script
