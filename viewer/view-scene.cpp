#include "viewer/view-scene.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"
#include "viewer/orbit-camera.h"

#include <algorithm>

namespace mdmp::viewer {

namespace {

constexpr size_t J = skeleton::n_joints;

// The results the zones would be read from (live x̂0, else the opened results).
const prediction_results * shown(const viewer_state & s) { return s.live ? &*s.live : s.results ? &*s.results : nullptr; }

bool has_zone_array(const prediction_results & r, render::zone_stat z) {
    const size_t nj = size_t(r.frames) * J, rnj = size_t(r.reps) * nj;
    switch (z) {
    case render::zone_stat::mode_divergence: return r.unc_md.size() == nj;
    case render::zone_stat::denoising: return r.unc_denoising.size() == rnj;
    case render::zone_stat::predicted_variance: return r.unc_predicted_variance.size() == rnj;
    case render::zone_stat::none: return true;
    }
    return false;
}

} // namespace

render::scene_options scene_options_of(const viewer_state & s, int width, int height) {
    const layer_state & l = s.layers;
    const prediction_results * r = shown(s);
    render::scene_options o;
    o.width = std::max(width, 1);
    o.height = std::max(height, 1);
    o.zones = r && !has_zone_array(*r, l.zones) ? render::zone_stat::none : l.zones;
    o.zone_scale = l.zone_scale;
    if (o.zones == render::zone_stat::mode_divergence) o.calibration = l.calibration;
    o.zone_joints = l.zone_joints;
    const int reps = r ? r->reps : 0;
    o.rep = l.reps == reps_shown::one && reps > 0 ? std::clamp(l.rep, 0, reps - 1) : -1;
    o.show_reps = l.reps == reps_shown::all || l.faint_reps;
    o.show_gt = l.gt;
    o.trails = l.trails;
    o.ghosts = std::max(l.ghosts, 0);
    o.text = l.text;
    o.body.mode = l.body;
    o.body.alpha = l.body_alpha;
    o.body.all_reps = l.body_all_reps;
    return o;
}

render::scene view_scene(const viewer_state & s, const render::clip & c, int width, int height, render::body_mesh_handle body) {
    render::scene_options o = scene_options_of(s, width, height);
    o.body.rig = s.layers.body_rig;
    o.body.mesh = body;
    const int frame = std::clamp(s.timeline.frame, 0, std::max(c.frames - 1, 0));
    render::scene sc = render::frame_scene(c, o, frame);
    // The viewer's camera once it is framed; before that build-scene's (the same three-quarter view).
    if (s.camera.framed) sc.camera = to_camera_desc(s.camera);
    sc.floor.visible = s.layers.floor;
    return sc;
}

prediction_results clip_at_denoise_step(const prediction_results & r, int k) {
    const size_t step_values = size_t(r.reps) * size_t(r.frames) * J * 3;
    if (r.steps <= 0 || step_values == 0 || r.steps_x0_xyz.size() != size_t(r.steps) * step_values) return r;
    k = std::clamp(k, 0, r.steps - 1);
    prediction_results out = r;
    const auto first = r.steps_x0_xyz.begin() + std::ptrdiff_t(size_t(k) * step_values);
    out.pred_xyz.assign(first, first + std::ptrdiff_t(step_values));
    return out;
}

prediction_results results_from_snapshot(const prediction_results & base, const std::vector<float> & x0_xyz, int reps, int frames) {
    const size_t n = size_t(std::max(reps, 0)) * size_t(std::max(frames, 0)) * J * 3;
    if (n == 0 || x0_xyz.size() != n)
        fail("x̂0 snapshot has %zu values, expected %d reps x %d frames x 22 x 3 = %zu", x0_xyz.size(), reps, frames, n);
    prediction_results r;
    r.reps = reps;
    r.frames = frames;
    r.pred_frames = frames;
    r.feats = base.feats;
    r.prefix_frames = std::clamp(base.prefix_frames, 0, frames);
    r.fps = base.fps;
    r.text = base.text;
    r.seed = base.seed;
    r.guidance = base.guidance;
    r.model_name = base.model_name;
    r.input = base.input;
    r.pred_xyz = x0_xyz;
    r.gt_frames = base.gt_frames;
    r.gt_xyz = base.gt_xyz;
    // Uncertainty of the base only where its shape fits the snapshot (e.g. a rerun of the same request).
    if (base.frames == frames) {
        if (base.unc_md.size() == size_t(frames) * J) r.unc_md = base.unc_md, r.unc_md_xyz = base.unc_md_xyz;
        if (base.reps == reps) r.unc_denoising = base.unc_denoising, r.unc_predicted_variance = base.unc_predicted_variance;
    }
    return r;
}

prediction_results results_to_show(const viewer_state & s) {
    if (s.live) return *s.live;
    if (!s.results) fail("nothing to show: no results are open");
    if (s.denoise.active) return clip_at_denoise_step(*s.results, s.denoise.step);
    return *s.results;
}

} // namespace mdmp::viewer
