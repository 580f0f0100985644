#include "script/panel-scene.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"

#include <algorithm>
#include <cmath>

namespace mdmp::script {

using render::rgba;
using render::scene;
using render::text_anchor;
using render::text_overlay;

namespace {

constexpr rgba bar_color = {0.97f, 0.97f, 0.98f, 1};
constexpr rgba title_box = {1, 1, 1, 0.78f};
constexpr rgba ink = {0.10f, 0.10f, 0.12f, 1};
constexpr rgba muted = {0.35f, 0.35f, 0.40f, 1};

scene text_scene(int height_px, std::vector<text_overlay> texts) {
    scene s;
    s.background_top = s.background_bottom = bar_color;
    s.floor.visible = false;
    s.floor.contact_shadows = false;
    s.texts = std::move(texts);
    (void)height_px;
    return s;
}

const render::clip & step_clip(panel_clip & pc, int step, int rep) {
    if (pc.step != step || pc.step_rep != rep || !pc.step_clip) {
        const prediction_results & r = pc.clip.r;
        const size_t per = size_t(r.reps) * size_t(r.frames) * skeleton::n_joints * 3;
        prediction_results q = r;
        q.pred_xyz.assign(r.steps_x0_xyz.begin() + long(size_t(step) * per), r.steps_x0_xyz.begin() + long(size_t(step + 1) * per));
        q.steps_x0_xyz.clear();
        render::scene_options o = pc.opt;
        o.zones = render::zone_stat::none;
        o.rep = rep;
        pc.step_clip = std::make_shared<render::clip>(render::prepare_clip(std::move(q), pc.clip.where, o));
        pc.step = step, pc.step_rep = rep;
    }
    return *pc.step_clip;
}

} // namespace

render::scene_options panel_options(const panel_spec & p, int width, int height) {
    render::scene_options o;
    o.width = width, o.height = height;
    o.camera = render::camera_mode::three_quarter;
    o.zones = p.zones;
    o.zone_scale = p.zone_scale;
    o.zone_joints = p.zone_joints;
    o.rep = p.tracks.highlight >= 0 ? p.tracks.highlight : -1;
    o.show_highlight = p.tracks.highlight != -2;
    o.show_reps = p.tracks.reps;
    o.show_gt = p.tracks.gt;
    o.trails = p.trails;
    o.highlight_outside = p.outside;
    o.ghosts = p.ghosts;
    o.ghost_step = p.ghost_step;
    o.body.mode = p.body;
    o.body.alpha = p.body_alpha;
    o.body.all_reps = p.body_all_reps;
    o.text = false;
    return o;
}

panel_clip make_panel_clip(const panel_spec & p, int index, const prediction_results & r, const std::string & where, int width, int height,
                           std::shared_ptr<const zone_calibration> calibration) {
    panel_clip pc;
    pc.index = index;
    pc.opt = panel_options(p, width, height);
    pc.opt.calibration = calibration;
    pc.clip = render::prepare_clip(r, where, pc.opt);
    return pc;
}

scene blend_scenes(const scene & a, const scene & b, float u) {
    if (a.skeletons.size() != b.skeletons.size() || a.spheres.size() != b.spheres.size()) return a;
    for (size_t i = 0; i < a.skeletons.size(); ++i)
        if (a.skeletons[i].joints.size() != b.skeletons[i].joints.size()) return a;
    scene s = a;
    auto mix = [u](render::vec3 x, render::vec3 y) { return render::vec3{x[0] + (y[0] - x[0]) * u, x[1] + (y[1] - x[1]) * u, x[2] + (y[2] - x[2]) * u}; };
    for (size_t i = 0; i < s.skeletons.size(); ++i)
        for (size_t j = 0; j < s.skeletons[i].joints.size(); ++j) s.skeletons[i].joints[j] = mix(a.skeletons[i].joints[j], b.skeletons[i].joints[j]);
    if (a.bodies.size() == b.bodies.size()) // slow motion: the skinning matrices blended like the joints
        for (size_t i = 0; i < s.bodies.size(); ++i)
            for (size_t j = 0; j < s.bodies[i].palette.size() && j < b.bodies[i].palette.size(); ++j)
                for (size_t k = 0; k < 12; ++k) s.bodies[i].palette[j][k] += (b.bodies[i].palette[j][k] - a.bodies[i].palette[j][k]) * u;
    for (size_t i = 0; i < s.spheres.size(); ++i) {
        s.spheres[i].center = mix(a.spheres[i].center, b.spheres[i].center);
        s.spheres[i].radius_m = a.spheres[i].radius_m + (b.spheres[i].radius_m - a.spheres[i].radius_m) * u;
    }
    return s;
}

scene panel_scene(panel_clip & pc, const panel_spec & p, const frame_cue & cue, const render::camera_desc & camera) {
    const render::clip & base = pc.clip;
    const double at = std::clamp(cue.clip_frame, 0.0, double(base.frames - 1));
    const int f0 = int(std::floor(at));
    const float u = float(at - f0);
    render::scene_options o = pc.opt;
    const render::clip * c = &base;
    if (cue.denoise_panel == pc.index) {
        c = &step_clip(pc, cue.step, cue.rep);
        o.zones = render::zone_stat::none;
        o.rep = cue.rep;
        o.show_highlight = true;
        o.show_reps = true;
    }
    scene s;
    s = render::frame_scene(*c, o, f0);
    if (u > 1e-4f && f0 + 1 < c->frames) s = blend_scenes(s, render::frame_scene(*c, o, f0 + 1), u);
    s.camera = camera;

    const float px = std::max(12.0f, float(o.height) / 24.0f);
    const bool observed = f0 < c->r.prefix_frames;
    if (!p.title.empty()) s.texts.push_back({p.title, text_anchor::top_left, 0, px * 1.05f, ink, title_box});
    if (c == &base && p.phase && base.r.prefix_frames > 0) {
        // Bottom right: narrow panels have no room for it beside the title.
        text_overlay tag = render::phase_tag(observed, px * 0.8f);
        tag.anchor = text_anchor::bottom_right;
        s.texts.push_back(std::move(tag));
    }
    if (c != &base) {
        s.texts.push_back({mdmp::format("denoising step %d / %d, repetition %d", cue.step + 1, cue.steps, cue.rep),
                           text_anchor::top_left, p.title.empty() ? 0 : 1, px * 0.8f, ink, title_box});
    } else if (p.mpjpe && o.show_highlight && !observed) {
        const float e = render::mpjpe_mm_at(base, o, f0);
        if (e >= 0) s.texts.push_back({mdmp::format("MPJPE %.0f mm", double(e)), text_anchor::top_right, 0, px * 0.8f, ink, title_box});
    }
    return s;
}

scene title_bar_scene(const script & s) {
    const float px = float(s.title_bar) * 0.52f;
    return text_scene(s.title_bar, {{s.title, text_anchor::top_center, 0, px, ink}});
}

scene caption_bar_scene(const script & s, const frame_cue & cue, int frames, float fps) {
    // Sizes follow the image height, so the legend and the time fit one line beside each other.
    const float px = std::max(11.0f, float(s.height) * 0.0165f);
    std::vector<text_overlay> t;
    if (!cue.caption.empty()) t.push_back({cue.caption, text_anchor::top_center, 0, px * 1.55f, ink});
    if (s.legend) {
        bool gt = false, reps = false, mean = false, rep = false, zones = false;
        render::zone_stat stat = render::zone_stat::none;
        float scale = 2;
        std::string calibrated;
        for (const panel_spec & p : s.panels) {
            gt = gt || p.tracks.gt, reps = reps || p.tracks.reps;
            mean = mean || p.tracks.highlight == -1, rep = rep || p.tracks.highlight >= 0;
            if (p.zones != render::zone_stat::none && p.tracks.highlight != -2 && !zones) zones = true, stat = p.zones, scale = p.zone_scale, calibrated = p.calibration_label;
        }
        std::string who = "grey: observed";
        if (gt) who += "   blue: ground truth";
        if (mean || rep) who += mean && rep ? "   orange: prediction" : mean ? "   orange: mean" : "   orange: one repetition";
        if (reps) who += "   pale: repetitions";
        if (zones && !calibrated.empty()) who += "   zones: " + calibrated;
        else if (zones)
            who += stat == render::zone_stat::mode_divergence ? mdmp::format("   zones: %g\u00b7\u03c3 (mode divergence)", double(scale))
                                                              : mdmp::format("   zones: %g\u00b7\u221au (%s)", double(scale), render::name_of(stat));
        t.push_back({who, text_anchor::bottom_left, 0, px, muted});
    }
    if (s.frame_time) {
        const int f = int(std::floor(cue.clip_frame));
        std::string when = mdmp::format("frame %d / %d   %.2f s", f, frames, double(float(f) / fps));
        // DejaVu Sans averages about 0.55 em a character: above the legend where both do not fit one line.
        const float chars = float(when.size() + (s.legend && !t.empty() ? t.back().text.size() : 0) + 4);
        const int line = s.legend && chars * 0.55f * px > float(s.width) ? 1 : 0;
        t.push_back({std::move(when), text_anchor::bottom_right, line, px, muted});
    }
    return text_scene(s.caption_bar, std::move(t));
}

} // namespace mdmp::script
