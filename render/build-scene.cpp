#include "render/build-scene.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"
#include "render/math.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mdmp::render {

namespace {

constexpr int J = skeleton::n_joints;

using palette = chain_palette; // right leg, left leg, spine, right arm, left arm
// Right side darker, left side lighter in every palette, so the sides read apart in print and in grey.
constexpr palette gt_palette = {{{0.12f, 0.33f, 0.60f, 1}, {0.45f, 0.72f, 0.92f, 1}, {0.25f, 0.50f, 0.75f, 1},
                                 {0.10f, 0.28f, 0.55f, 1}, {0.50f, 0.78f, 0.95f, 1}}};
constexpr palette pred_palette = {{{0.78f, 0.28f, 0.08f, 1}, {0.99f, 0.68f, 0.26f, 1}, {0.90f, 0.46f, 0.14f, 1},
                                   {0.74f, 0.24f, 0.06f, 1}, {1.00f, 0.73f, 0.30f, 1}}};
constexpr palette observed_palette = {{{0.26f, 0.28f, 0.33f, 1}, {0.62f, 0.64f, 0.69f, 1}, {0.43f, 0.45f, 0.50f, 1},
                                       {0.23f, 0.25f, 0.30f, 1}, {0.66f, 0.68f, 0.73f, 1}}};
constexpr rgba zone_color = {0.10f, 0.62f, 0.82f, 0.20f};
constexpr rgba zone_outside_color = {0.92f, 0.12f, 0.12f, 0.32f};
constexpr rgba tag_observed_box = {0.30f, 0.32f, 0.37f, 0.92f};
constexpr rgba tag_predicted_box = {0.90f, 0.42f, 0.10f, 0.92f};
constexpr rgba tag_box = {0.86f, 0.87f, 0.89f, 0.92f};   // behind the whole "observed | predicted" tag
constexpr rgba tag_dimmed = {0.52f, 0.54f, 0.58f, 1};     // the inactive word and the bar
constexpr rgba white = {1, 1, 1, 1};

palette pale(const palette & p, float amount, rgba toward = {0.95f, 0.95f, 0.96f, 1}) {
    palette q = p;
    for (rgba & c : q)
        for (int k = 0; k < 3; ++k) c[size_t(k)] = c[size_t(k)] + (toward[size_t(k)] - c[size_t(k)]) * amount;
    return q;
}

vec3 joint_at(const std::vector<float> & xyz, size_t frame, int j) {
    const float * p = &xyz[(frame * J + size_t(j)) * 3];
    return {p[0], p[1], p[2]};
}

pose_22 pose(const std::vector<float> & xyz, size_t frame) {
    pose_22 a;
    for (int j = 0; j < J; ++j) a[size_t(j)] = joint_at(xyz, frame, j);
    return a;
}

pose_22 rep_pose(const clip & c, int rep, int frame) {
    pose_22 a;
    const size_t base = (size_t(rep) * size_t(c.r.frames) + size_t(frame)) * J * 3;
    for (int j = 0; j < J; ++j) a[size_t(j)] = {c.r.pred_xyz[base + size_t(j) * 3], c.r.pred_xyz[base + size_t(j) * 3 + 1], c.r.pred_xyz[base + size_t(j) * 3 + 2]};
    return a;
}

// The chain each joint ends (its colour); the pelvis, which starts every chain, takes the spine's.
std::array<int, J> joint_chain_table() {
    constexpr int spine = 2;
    std::array<int, J> t{};
    t.fill(spine);
    for (size_t c = 0; c < skeleton::chains.size(); ++c)
        for (int k = 1; k < skeleton::chains[c].n; ++k) t[size_t(skeleton::chains[c].joints[size_t(k)])] = int(c);
    return t;
}

} // namespace

vec3 preset_direction(camera_mode m) {
    switch (m) {
    case camera_mode::front: return normalize({0, 0.18f, 1});
    case camera_mode::side: return normalize({1, 0.18f, 0});
    case camera_mode::top: return normalize({0, 1, 0.02f});
    default: return normalize({0.75f, 0.45f, 1.0f});
    }
}

float fit_distance(float r, float fov_y_deg, float aspect) {
    const float half_y = fov_y_deg * std::numbers::pi_v<float> / 360.0f;
    const float half_x = std::atan(std::tan(half_y) * aspect);
    return 1.06f * r / std::sin(std::min(half_y, half_x));
}

namespace {

// Camera looking along -dir at the centre of `pts`, as close as it can be with every point inside the
// view (a 6 % margin): tighter than a bounding sphere when the points spread along one direction.
camera_desc fit_points(const std::vector<vec3> & pts, vec3 dir, vec3 up, float fov_y_deg, float aspect) {
    camera_desc cam;
    cam.fov_y_deg = fov_y_deg;
    vec3 lo = pts[0], hi = pts[0];
    for (const vec3 & p : pts)
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    const vec3 target = (lo + hi) * 0.5f;
    const vec3 right = normalize(cross(up, dir)), cam_up = cross(dir, right);
    const float ty = std::tan(fov_y_deg * std::numbers::pi_v<float> / 360.0f) / 1.06f, tx = ty * aspect;
    float d = 0.5f, r = 0.1f;
    for (const vec3 & p : pts) {
        const vec3 q = p - target;
        const float depth = dot(q, dir); // towards the camera
        d = std::max({d, depth + std::fabs(dot(q, right)) / tx, depth + std::fabs(dot(q, cam_up)) / ty});
        r = std::max(r, length(q));
    }
    cam.target = target;
    cam.eye = target + dir * d;
    cam.up = up;
    cam.near_m = std::max(0.02f, d - 2.0f * r);
    cam.far_m = d + 4.0f * r + 10.0f;
    return cam;
}

} // namespace

vec3 follow_target(const clip & c, const scene_options & opt, int frame) {
    // The highlighted skeleton's root; the ground truth's where no prediction is drawn.
    vec3 t{};
    for (int f = 0; f <= frame; ++f) {
        const bool gt = !opt.show_highlight && f < c.r.gt_frames;
        const vec3 r = gt ? joint_at(c.r.gt_xyz, size_t(f), 0) : highlighted_joints(c, opt, f)[0];
        const vec3 root{r[0], c.bound_center[1], r[2]};
        t = f == 0 ? root : t + (root - t) * 0.12f;
    }
    return t;
}

skeleton_draw skeleton_22(const pose_22 & joints, const chain_palette & colors, float joint_radius_m, float bone_radius_m, bool detailed) {
    static const std::array<int, J> chain_of = joint_chain_table();
    skeleton_draw k;
    k.joints.assign(joints.begin(), joints.end());
    k.parents.assign(skeleton::parents.begin(), skeleton::parents.end());
    k.colors.resize(J);
    for (int j = 0; j < J; ++j) k.colors[size_t(j)] = colors[size_t(chain_of[size_t(j)])];
    k.joint_radius_m = joint_radius_m;
    k.bone_radius_m = bone_radius_m;
    k.detailed = detailed;
    k.contact_joints = {skeleton::pelvis, skeleton::l_ankle, skeleton::r_ankle, skeleton::l_foot, skeleton::r_foot};
    return k;
}

camera_mode parse_camera_mode(const std::string & s) {
    if (s == "front") return camera_mode::front;
    if (s == "side") return camera_mode::side;
    if (s == "top") return camera_mode::top;
    if (s == "three-quarter") return camera_mode::three_quarter;
    if (s == "follow") return camera_mode::follow;
    if (s == "orbit") return camera_mode::orbit;
    fail("camera '%s' is unknown; known cameras: front, side, top, three-quarter, follow, orbit", s.c_str());
}

zone_stat parse_zone_stat(const std::string & s) {
    if (s == "mode_divergence") return zone_stat::mode_divergence;
    if (s == "denoising") return zone_stat::denoising;
    if (s == "predicted_variance") return zone_stat::predicted_variance;
    if (s == "none") return zone_stat::none;
    fail("zones '%s' is unknown; known statistics: mode_divergence, denoising, predicted_variance, none", s.c_str());
}

const char * name_of(camera_mode m) {
    static const char * n[] = {"front", "side", "top", "three-quarter", "follow", "orbit"};
    return n[int(m)];
}
const char * name_of(zone_stat z) {
    static const char * n[] = {"mode_divergence", "denoising", "predicted_variance", "none"};
    return n[int(z)];
}

pose_22 highlighted_joints(const clip & c, const scene_options & opt, int frame) {
    if (opt.rep >= 0) return rep_pose(c, opt.rep, frame);
    return pose(c.mean_xyz, size_t(frame));
}

float zone_radius(const clip & c, const scene_options & opt, int frame, int j) {
    const size_t N = size_t(c.r.frames), fj = size_t(frame) * J + size_t(j);
    switch (opt.zones) {
    case zone_stat::none: return 0;
    case zone_stat::mode_divergence: return c.zone_radii.empty() ? opt.zone_scale * c.r.unc_md[fj] : c.zone_radii[fj];
    case zone_stat::denoising:
    case zone_stat::predicted_variance: {
        const std::vector<float> & u = opt.zones == zone_stat::denoising ? c.r.unc_denoising : c.r.unc_predicted_variance;
        float v = 0;
        if (opt.rep >= 0) {
            v = u[size_t(opt.rep) * N * J + fj];
        } else {
            for (int r = 0; r < c.r.reps; ++r) v += u[size_t(r) * N * J + fj];
            v /= float(c.r.reps);
        }
        return opt.zone_scale * std::sqrt(std::max(v, 0.0f));
    }
    }
    return 0;
}

float mpjpe_mm_at(const clip & c, const scene_options & opt, int frame) {
    if (frame >= c.r.gt_frames) return -1;
    const pose_22 h = highlighted_joints(c, opt, frame);
    float s = 0;
    for (int j = 0; j < J; ++j) s += length(h[size_t(j)] - joint_at(c.r.gt_xyz, size_t(frame), j));
    return 1000.0f * s / float(J);
}

clip prepare_clip(prediction_results r, const std::string & where, const scene_options & opt) {
    const char * w = where.c_str();
    const size_t N = size_t(std::max(r.frames, 0)), R = size_t(std::max(r.reps, 0));
    if (R == 0 || N == 0 || r.pred_xyz.empty()) fail("%s: the clip has zero length (pred_xyz has %d repetitions of %d frames)", w, r.reps, r.frames);
    if (r.pred_xyz.size() != R * N * J * 3) fail("%s: array 'pred_xyz' has %zu values, expected R*N*22*3 = %zu", w, r.pred_xyz.size(), R * N * J * 3);
    if (r.gt_xyz.size() != size_t(std::max(r.gt_frames, 0)) * J * 3) fail("%s: array 'gt_xyz' has %zu values, expected %d*22*3", w, r.gt_xyz.size(), r.gt_frames);
    for (size_t i = 0; i < r.pred_xyz.size(); ++i)
        if (!std::isfinite(r.pred_xyz[i]))
            fail("%s: array 'pred_xyz' has NaN or Inf (repetition %zu, frame %zu, joint %zu)", w, i / (N * J * 3), (i / (J * 3)) % N, (i / 3) % J);
    for (size_t i = 0; i < r.gt_xyz.size(); ++i)
        if (!std::isfinite(r.gt_xyz[i])) fail("%s: array 'gt_xyz' has NaN or Inf (frame %zu, joint %zu)", w, i / (J * 3), (i / 3) % J);
    if (r.prefix_frames < 0 || r.prefix_frames > r.frames) fail("%s: prefix_frames %d outside [0, %d]", w, r.prefix_frames, r.frames);
    if (opt.rep >= r.reps) fail("%s: --rep %d asked for, but the file has %d repetitions (0..%d)", w, opt.rep, r.reps, r.reps - 1);
    if (opt.rep < -1) fail("rep %d: expected a repetition index or -1 (the mean)", opt.rep);
    if (!(opt.zone_scale > 0) || !std::isfinite(opt.zone_scale)) fail("zone_scale %g: expected a positive number", double(opt.zone_scale));
    for (int j : opt.zone_joints)
        if (j < 0 || j >= J) fail("zone joint %d is outside 0..%d", j, J - 1);
    auto need = [&](const std::vector<float> & a, size_t n, const char * name) {
        if (a.empty()) fail("%s: --zones %s needs the array '%s', which the file lacks", w, name_of(opt.zones), name);
        if (a.size() != n) fail("%s: array '%s' has %zu values, expected %zu", w, name, a.size(), n);
        for (size_t i = 0; i < a.size(); ++i)
            if (!std::isfinite(a[i]) || a[i] < 0) fail("%s: array '%s' has a NaN, Inf or negative value at index %zu", w, name, i);
    };
    if (opt.zones == zone_stat::mode_divergence) need(r.unc_md, N * J, "unc_mode_divergence");
    if (opt.zones == zone_stat::denoising) need(r.unc_denoising, R * N * J, "unc_denoising");
    if (opt.zones == zone_stat::predicted_variance) need(r.unc_predicted_variance, R * N * J, "unc_predicted_variance");

    clip c;
    c.where = where;
    c.r = std::move(r);
    c.frames = c.r.pred_frames > 0 ? std::min(c.r.pred_frames, c.r.frames) : c.r.frames;
    if (opt.calibration && opt.zones == zone_stat::mode_divergence)
        c.zone_radii = calibrated_radii(*opt.calibration, c.r.unc_md, int(N), c.r.prefix_frames, c.r.fps);
    c.mean_xyz.assign(N * J * 3, 0.0f);
    for (size_t k = 0; k < R; ++k)
        for (size_t i = 0; i < N * J * 3; ++i) c.mean_xyz[i] += c.r.pred_xyz[k * N * J * 3 + i] / float(R);

    // Bounds over every joint that may be drawn, plus zone spheres.
    vec3 lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
    std::vector<vec3> pts;
    auto add = [&](vec3 p, float rad) {
        for (int k = 0; k < 3; ++k) {
            lo[size_t(k)] = std::min(lo[size_t(k)], p[size_t(k)] - rad);
            hi[size_t(k)] = std::max(hi[size_t(k)], p[size_t(k)] + rad);
        }
        pts.push_back(p);
    };
    const std::vector<int> & zj = opt.zone_joints.empty() ? std::vector<int>(skeleton::default_zone_joints.begin(), skeleton::default_zone_joints.end()) : opt.zone_joints;
    float max_extra = 0.05f;
    for (int f = 0; f < c.frames; ++f) {
        for (size_t k = 0; k < R; ++k)
            for (int j = 0; j < J; ++j) add(rep_pose(c, int(k), f)[size_t(j)], 0.05f);
        if (f < c.r.gt_frames)
            for (int j = 0; j < J; ++j) add(joint_at(c.r.gt_xyz, size_t(f), j), 0.05f);
        if (f >= c.r.prefix_frames)
            for (int j : zj) max_extra = std::max(max_extra, zone_radius(c, opt, f, j));
    }
    c.floor_y = lo[1] + 0.05f;
    c.bound_center = (lo + hi) * 0.5f;
    float rad = 0;
    for (const vec3 & p : pts) rad = std::max(rad, length(p - c.bound_center));
    c.bound_radius = std::max(rad + max_extra, 0.3f);
    return c;
}

namespace {

camera_desc make_camera(const clip & c, const scene_options & opt, int frame) {
    camera_desc cam;
    const float aspect = float(opt.width) / float(opt.height);
    vec3 dir = preset_direction(opt.camera);
    vec3 target = c.bound_center;
    float radius = c.bound_radius;
    if (opt.camera == camera_mode::orbit) {
        const float a = std::numbers::pi_v<float> * float(frame) / float(std::max(c.frames, 1)); // half a turn over the clip
        const vec3 d0 = preset_direction(camera_mode::three_quarter);
        dir = normalize({d0[0] * std::cos(a) + d0[2] * std::sin(a), d0[1], -d0[0] * std::sin(a) + d0[2] * std::cos(a)});
    } else if (opt.camera == camera_mode::follow) {
        target = follow_target(c, opt, frame);
        // The radius that keeps everything drawn at this frame in view around the smoothed target.
        float r = 0.3f;
        auto cover = [&](vec3 p, float extra) { r = std::max(r, length(p - target) + extra); };
        for (int k = 0; k < c.r.reps; ++k)
            for (const vec3 & p : rep_pose(c, k, frame)) cover(p, 0.05f);
        if (frame < c.r.gt_frames)
            for (int j = 0; j < J; ++j) cover(joint_at(c.r.gt_xyz, size_t(frame), j), 0.05f);
        const pose_22 h = highlighted_joints(c, opt, frame);
        for (int j = 0; j < J; ++j) cover(h[size_t(j)], zone_radius(c, opt, frame, j));
        radius = std::max(r, 1.1f);
        dir = preset_direction(camera_mode::three_quarter);
    }
    const float d = fit_distance(radius, cam.fov_y_deg, aspect);
    cam.target = target;
    cam.eye = target + dir * d;
    cam.up = opt.camera == camera_mode::top ? vec3{0, 0, -1} : vec3{0, 1, 0};
    cam.near_m = std::max(0.02f, d - 2.0f * radius);
    cam.far_m = d + 4.0f * radius + 10.0f;
    return cam;
}

void add_trail(scene & s, const std::vector<vec3> & path, float y, const rgba & col) {
    for (size_t i = 1; i < path.size(); ++i) {
        vec3 a = path[i - 1], b = path[i];
        a[1] = b[1] = y;
        s.segments.push_back({a, b, 0.011f, col});
    }
}

// One track: its skeleton and/or its posed body (opt.body). Without the skeleton, a detailed track keeps an
// invisible one for its contact shadows.
void add_track(scene & s, const scene_options & opt, const pose_22 & p, const chain_palette & pal, rgba body_color, bool body,
               float joint_r = 0.035f, float bone_r = 0.022f, bool detailed = true) {
    const body_options & b = opt.body;
    const bool with_body = body && b.draws_bodies();
    if (!with_body || b.draws_skeletons()) {
        s.skeletons.push_back(skeleton_22(p, pal, joint_r, bone_r, detailed));
    } else if (detailed) {
        skeleton_draw k = skeleton_22(p, pal, 0.0f, 0.0f, true);
        std::fill(k.parents.begin(), k.parents.end(), -1);
        s.skeletons.push_back(std::move(k));
    }
    if (with_body) s.bodies.push_back(posed_body(*b.rig, b.mesh, p, body_color));
}

rgba with_alpha(rgba c, float a) { return c[3] = a, c; }

void base_scene(scene & s, const clip & c, const scene_options & opt, const camera_desc & cam) {
    s.camera = cam;
    s.floor.height_m = c.floor_y;
    s.floor.center = {c.bound_center[0], c.floor_y, c.bound_center[2]};
    s.floor.half_size_m = c.bound_radius * 1.5f + 1.0f;
    s.floor.cell_m = 0.5f;
    (void)opt;
}

} // namespace

text_overlay phase_tag(bool observed, float size_px) {
    text_overlay t{std::string(phase_tag_text), text_anchor::top_right, 0, size_px, tag_dimmed, tag_box};
    const size_t bar = t.text.find(" | ");
    // The active word: bold white on its phase's colour; the other word and the bar stay dimmed.
    t.spans.push_back(observed ? text_span{0, bar, white, tag_observed_box, true} : text_span{bar + 3, t.text.size(), white, tag_predicted_box, true});
    return t;
}

scene frame_scene(const clip & c, const scene_options & opt, int frame) {
    if (frame < 0 || frame >= c.frames) fail("%s: frame %d is outside the clip (0..%d)", c.where.c_str(), frame, c.frames - 1);
    scene s;
    base_scene(s, c, opt, make_camera(c, opt, frame));
    const bool observed = frame < c.r.prefix_frames;
    const bool has_gt = opt.show_gt && frame < c.r.gt_frames;
    const pose_22 h = highlighted_joints(c, opt, frame);

    // Root trails on the floor: GT (grey while observed, then blue) and the highlighted prediction.
    if (opt.trails) {
        const float y = c.floor_y + 0.003f;
        std::vector<vec3> obs, gt, pred;
        const int gt_last = std::min(frame, c.r.gt_frames - 1);
        for (int f = 0; f <= gt_last; f += 2) (f <= c.r.prefix_frames ? obs : gt).push_back(joint_at(c.r.gt_xyz, size_t(f), 0));
        if (!gt.empty() && !obs.empty()) gt.insert(gt.begin(), obs.back());
        for (int f = std::min(c.r.prefix_frames, frame); f <= frame; f += 2) pred.push_back(highlighted_joints(c, opt, f)[0]);
        if (!observed) pred.push_back(h[0]);
        add_trail(s, obs, y, observed_palette[2]);
        add_trail(s, gt, y, gt_palette[2]);
        // A little higher than the ground truth's: where the two run together the prediction is on top instead
        // of the two tubes crossing pixel by pixel.
        if (!observed && opt.show_highlight) add_trail(s, pred, y + 0.003f, pred_palette[2]);
    }
    // Ghosts: earlier frames of the main skeleton, paler with age.
    for (int g = opt.ghosts; g >= 1; --g) {
        const int f = frame - g * std::max(opt.ghost_step, 1);
        if (f < 0) continue;
        const bool obs_g = f < c.r.prefix_frames;
        s.skeletons.push_back(skeleton_22(obs_g && f < c.r.gt_frames ? pose(c.r.gt_xyz, size_t(f)) : highlighted_joints(c, opt, f),
                                          pale(obs_g ? observed_palette : pred_palette, 0.45f + 0.4f * float(g) / float(opt.ghosts + 1)),
                                          0.028f, 0.016f, false));
    }
    const float body_a = opt.body.opacity();
    if (observed) {
        add_track(s, opt, has_gt ? pose(c.r.gt_xyz, size_t(frame)) : h, observed_palette, with_alpha(body_observed_color, body_a), true);
    } else {
        if (has_gt) add_track(s, opt, pose(c.r.gt_xyz, size_t(frame)), gt_palette, with_alpha(body_gt_color, body_a), true);
        if (opt.show_reps && c.r.reps > 1)
            for (int k = 0; k < c.r.reps; ++k) {
                if (k == opt.rep) continue;
                add_track(s, opt, rep_pose(c, k, frame), pale(pred_palette, 0.62f), with_alpha(body_rep_color, std::min(body_a, 0.3f)),
                          opt.body.all_reps, 0.0f, 0.013f, false);
            }
        if (opt.show_highlight) add_track(s, opt, h, pred_palette, with_alpha(body_pred_color, body_a), true);
        if (opt.show_highlight && opt.zones != zone_stat::none) {
            const std::vector<int> zj = opt.zone_joints.empty() ? std::vector<int>(skeleton::default_zone_joints.begin(), skeleton::default_zone_joints.end()) : opt.zone_joints;
            for (int j : zj) {
                const float rad = zone_radius(c, opt, frame, j);
                if (rad <= 1e-4f) continue;
                bool outside = false;
                if (opt.highlight_outside && frame < c.r.gt_frames) outside = length(joint_at(c.r.gt_xyz, size_t(frame), j) - h[size_t(j)]) > rad;
                s.spheres.push_back({h[size_t(j)], rad, outside ? zone_outside_color : zone_color});
            }
        }
    }
    if (opt.text) {
        const float px = std::max(float(opt.height) / 28.0f, 10.0f);
        s.texts.push_back({c.r.text.empty() ? "(no text prompt)" : "\u201c" + c.r.text + "\u201d", text_anchor::top_left, 0, px * 1.1f});
        s.texts.push_back({mdmp::format("frame %d / %d   %.2f s", frame, c.frames, double(float(frame) / c.r.fps)), text_anchor::top_left, 1, px * 0.85f});
        s.texts.push_back(phase_tag(observed, px));
        s.texts.push_back({mdmp::format("predicted from frame %d", c.r.prefix_frames),
                           text_anchor::top_right, 1, px * 0.7f, {0.35f, 0.35f, 0.4f, 1}});
        const float e = mpjpe_mm_at(c, opt, frame);
        if (e >= 0 && !observed) s.texts.push_back({mdmp::format("MPJPE %.0f mm", double(e)), text_anchor::top_right, 2, px * 0.85f});
        std::string who = c.r.gt_frames > 0 ? "blue: ground truth   " : "";
        who += opt.rep >= 0 ? mdmp::format("orange: repetition %d", opt.rep) : std::string("orange: mean of repetitions");
        if (opt.show_reps && c.r.reps > 1) who += mdmp::format("   pale: %d repetitions", c.r.reps);
        who += "   grey: observed";
        s.texts.push_back({who, text_anchor::bottom_left, 0, px * 0.75f});
        if (opt.zones != zone_stat::none) {
            // A calibrated zone is named by what it holds ("90 % zone (calibrated on ...)"), a k-sigma one by its radius.
            const std::string stat = opt.zones == zone_stat::mode_divergence && opt.calibration ? opt.calibration->label()
                                   : opt.zones == zone_stat::mode_divergence ? mdmp::format("radius = %g\u00b7\u03c3 mode divergence (m)", double(opt.zone_scale))
                                   : mdmp::format("radius = %g\u00b7\u221au %s", double(opt.zone_scale), name_of(opt.zones));
            s.texts.push_back({"zones: " + stat + (c.r.gt_frames > 0 && opt.highlight_outside ? ", red: GT outside" : ""),
                               text_anchor::bottom_left, 1, px * 0.75f});
        }
    }
    return s;
}

namespace {

// The side of the motion, not of the world: perpendicular to the main direction of travel of the
// keyframes' roots on the floor, seen from where time runs left to right. `fallback` when it hardly travels.
vec3 side_of_travel(const std::vector<vec3> & roots, vec3 up, vec3 fallback) {
    double mx = 0, mz = 0, sxx = 0, sxz = 0, szz = 0;
    const double m = double(roots.size());
    for (const vec3 & r : roots) mx += r[0] / m, mz += r[2] / m;
    for (const vec3 & r : roots) {
        const double x = r[0] - mx, z = r[2] - mz;
        sxx += x * x, sxz += x * z, szz += z * z;
    }
    if (sxx + szz <= 0.04 * m) return fallback; // travels less than ~20 cm
    const double a = 0.5 * std::atan2(2.0 * sxz, sxx - szz);
    float vx = float(-std::sin(a)), vz = float(std::cos(a));
    if (dot(roots.back() - roots.front(), cross(up, vec3{vx, 0, vz})) < 0) vx = -vx, vz = -vz;
    return normalize({vx, 0.18f, vz});
}

} // namespace

constexpr float strip_fov_deg = 12.0f;

scene strip_scene(const clip & c, const scene_options & opt_in, int n) {
    if (n < 1) fail("strip %d: expected at least one keyframe", n);
    scene_options opt = opt_in;
    if (opt.camera == camera_mode::follow || opt.camera == camera_mode::orbit) opt.camera = camera_mode::side;
    scene s;
    base_scene(s, c, opt, make_camera(c, opt, 0));
    n = std::min(n, c.frames);
    // Each keyframe's skeletons (the observed pose, or the ground truth and the prediction) as one group,
    // laid out side by side along the view's right axis, so every track of every keyframe stays in view
    // however far the prediction wanders from the truth: a strip shows poses in time, not places.
    struct group {
        size_t first = 0, count = 0;
        vec3 ref{};
    };
    std::vector<group> groups;
    std::vector<vec3> roots;
    for (int i = 0; i < n; ++i) {
        const int f = n == 1 ? 0 : int(std::lround(double(i) * (c.frames - 1) / double(n - 1)));
        const float fade = 0.55f * (1.0f - float(i + 1) / float(n)); // earlier keyframes paler
        const bool observed = f < c.r.prefix_frames;
        const bool has_gt = f < c.r.gt_frames;
        group g{s.skeletons.size(), 0, {}};
        if (has_gt && (opt.show_gt || observed))
            s.skeletons.push_back(skeleton_22(pose(c.r.gt_xyz, size_t(f)), pale(observed ? observed_palette : gt_palette, fade)));
        if ((!observed || !has_gt) && opt.show_highlight)
            s.skeletons.push_back(skeleton_22(highlighted_joints(c, opt, f), pale(pred_palette, fade)));
        g.count = s.skeletons.size() - g.first;
        if (g.count == 0) continue;
        g.ref = s.skeletons[g.first].joints[0];
        roots.push_back(g.ref);
        groups.push_back(g);
    }
    if (!groups.empty()) {
        const camera_desc base = s.camera;
        vec3 dir = normalize(base.eye - base.target);
        if (opt.camera == camera_mode::side) dir = side_of_travel(roots, base.up, dir);
        const vec3 right = normalize(vec3{cross(base.up, dir)[0], 0, cross(base.up, dir)[2]});
        const vec3 depth = normalize(vec3{dir[0], 0, dir[2]});
        if (length(cross(base.up, dir)) > 1e-3f && opt.camera != camera_mode::top) {
            // Every skeleton at its own place in the row: the ground truth, then the prediction, keyframe
            // after keyframe (closer within a keyframe than between keyframes), each root at the first's depth.
            float x = 0;
            bool first = true;
            for (const group & g : groups)
                for (size_t k = g.first; k < g.first + g.count; ++k) {
                    skeleton_draw & sk = s.skeletons[k];
                    const vec3 root = sk.joints[0];
                    float lo = 1e30f, hi = -1e30f;
                    for (const vec3 & p : sk.joints) lo = std::min(lo, dot(p - root, right)), hi = std::max(hi, dot(p - root, right));
                    if (!first) x += -lo + (k == g.first ? 0.22f : 0.04f);
                    first = false;
                    const vec3 shift = right * (x - dot(root - groups[0].ref, right)) + depth * (-dot(root - groups[0].ref, depth));
                    for (vec3 & p : sk.joints) p = p + shift;
                    x += hi;
                }
        }
        const float aspect = float(opt.width) / float(opt.height);
        auto fit = [&] {
            std::vector<vec3> drawn;
            for (const skeleton_draw & k : s.skeletons)
                for (const vec3 & p : k.joints) drawn.push_back(p);
            // A long lens: little perspective, so the row keeps its spacing on screen.
            s.camera = fit_points(drawn, dir, base.up, strip_fov_deg, aspect);
        };
        fit();
        // Perspective still widens the joints nearer the camera: push apart, on screen, what touches
        // there, and frame again (converges in a few rounds).
        for (int round = 0; round < 6 && s.skeletons.size() > 1; ++round) {
            const mat4 vp = view_projection(s.camera, aspect);
            const float w = float(opt.width);
            std::vector<float> lo(s.skeletons.size(), 1e30f), hi(s.skeletons.size(), -1e30f);
            for (size_t k = 0; k < s.skeletons.size(); ++k)
                for (const vec3 & p : s.skeletons[k].joints) {
                    float x = 0, y = 0;
                    project(vp, p, opt.width, opt.height, x, y);
                    lo[k] = std::min(lo[k], x), hi[k] = std::max(hi[k], x);
                }
            const float metres_per_px = 2.0f * std::tan(std::atan(std::tan(strip_fov_deg * std::numbers::pi_v<float> / 360.0f) * aspect)) *
                                        length(s.camera.eye - s.camera.target) / w;
            float push = 0;
            bool moved = false;
            for (size_t k = 1; k < s.skeletons.size(); ++k) {
                const float need = hi[k - 1] + 0.01f * w - lo[k]; // at least 1 % of the width between figures
                if (need > 0) push += need * metres_per_px * 1.1f, moved = true;
                if (push > 0)
                    for (vec3 & p : s.skeletons[k].joints) p = p + right * push;
            }
            if (!moved) break;
            fit();
        }
        // Keep room above the figures for the two text lines.
        if (opt.text) s.camera.eye = s.camera.target + (s.camera.eye - s.camera.target) * 1.25f;
        s.floor.center = {s.camera.target[0], c.floor_y, s.camera.target[2]};
    }
    if (opt.body.draws_bodies()) // each keyframe's figure as a body in its skeleton's (spine) colour
        for (skeleton_draw & k : s.skeletons) {
            pose_22 p;
            std::copy(k.joints.begin(), k.joints.end(), p.begin());
            s.bodies.push_back(posed_body(*opt.body.rig, opt.body.mesh, p, with_alpha(k.colors[skeleton::pelvis], opt.body.opacity())));
            if (!opt.body.draws_skeletons()) k.joint_radius_m = 0, std::fill(k.parents.begin(), k.parents.end(), -1);
        }
    s.floor.contact_shadows = false;
    if (opt.text) {
        const float px = std::max(float(opt.height) / 28.0f, 10.0f);
        s.texts.push_back({c.r.text.empty() ? "(no text prompt)" : "\u201c" + c.r.text + "\u201d", text_anchor::top_left, 0, px * 1.1f});
        s.texts.push_back({mdmp::format("%d keyframes over %.2f s, left to right; grey: observed, orange: predicted%s", n,
                                        double(float(c.frames) / c.r.fps), c.r.gt_frames > 0 && opt.show_gt ? ", blue: ground truth" : ""),
                           text_anchor::top_left, 1, px * 0.8f});
    }
    return s;
}

} // namespace mdmp::render
