#include "script/script-json.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"
#include "render/render-job.h"
#include "script/json-reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <glob.h>
#include <map>
#include <regex>
#include <sstream>

namespace mdmp::script {

namespace {

constexpr const char * presets = "front|side|top|three-quarter|follow|orbit";
constexpr const char * zone_stats = "mode_divergence|denoising|predicted_variance|none";
constexpr int max_reps = 1000, max_repeat_depth = 8;

void read_size(const json * v, const std::string & p, issues & errs, int & w, int & h) {
    if (!v) return;
    if (!v->is_array() || v->size() != 2) {
        errs.add(p, mdmp::format("expected [width, height], got %s", json_kind(*v)));
        return;
    }
    const limits px{.min = render::min_image_size, .max = render::max_image_size};
    w = int(read_integer((*v)[0], p + "/0", errs, w, px));
    h = int(read_integer((*v)[1], p + "/1", errs, h, px));
}

void read_motion_trim(object_reader & o, std::optional<double> & start, std::optional<double> & duration, std::string & map) {
    start = o.optional_number("start", {.min = 0});
    duration = o.optional_number("duration", {.min = 0, .min_exclusive = true});
    map = o.text("map");
}

input_spec read_input(const std::string & name, const json & j, const std::string & p, issues & errs) {
    input_spec in;
    in.name = name;
    object_reader o(&j, p, errs, {"results", "motion", "predict", "start", "duration", "map"});
    if (!o.ok()) return in;
    const int kinds = int(o.has("results")) + int(o.has("motion")) + int(o.has("predict"));
    if (kinds != 1) {
        errs.add(p, "needs exactly one of \"results\" (a results file), \"motion\" (a motion file) or \"predict\" (a prediction to run)");
        return in;
    }
    if (!o.has("motion"))
        for (const char * k : {"start", "duration", "map"})
            if (o.has(k)) errs.add(o.at(k), "applies to \"motion\" inputs only (a prediction's trim goes inside \"predict\")");
    if (o.has("results")) {
        in.what = input_spec::kind::results;
        in.path = o.text("results");
    } else if (o.has("motion")) {
        in.what = input_spec::kind::motion;
        in.path = o.text("motion");
        read_motion_trim(o, in.start_s, in.duration_s, in.map);
    } else {
        in.what = input_spec::kind::predict;
        object_reader q(o.get("predict"), o.at("predict"), errs,
                        {"model", "input", "start", "duration", "map", "uniform-skeleton", "text", "guidance", "reps", "seed"});
        predict_spec & s = in.predict;
        s.model = q.text("model");
        if (q.ok() && !q.has("input")) errs.add(q.pointer(), "needs \"input\": the observed motion file");
        s.input = q.text("input");
        read_motion_trim(q, s.start_s, s.duration_s, s.map);
        s.uniform_skeleton = q.boolean("uniform-skeleton", false);
        s.text = q.text("text");
        s.guidance = float(q.number("guidance", -1, {.min = 0}));
        s.reps = int(q.integer("reps", 10, {.min = 1, .max = max_reps}));
        s.seed = uint64_t(q.integer("seed", 10, {.min = 0}));
    }
    if (in.what != input_spec::kind::predict && in.path.empty() && errs.lines.empty()) errs.add(p, "the file name is empty");
    return in;
}

track_set read_tracks(const json * v, const std::string & p, issues & errs) {
    track_set t;
    if (!v) return {.gt = true, .reps = true, .highlight = -1};
    if (!v->is_array() || v->empty()) {
        errs.add(p, "expected a non-empty array of \"gt\", \"reps\", \"mean\" or a repetition index");
        return t;
    }
    for (size_t i = 0; i < v->size(); ++i) {
        const json & e = (*v)[i];
        const std::string ep = p + "/" + std::to_string(i);
        int hl = -2;
        if (e.is_string() && e == "gt") t.gt = true;
        else if (e.is_string() && e == "reps") t.reps = true;
        else if (e.is_string() && e == "all") t.gt = t.reps = true, hl = -1;
        else if (e.is_string() && e == "mean") hl = -1;
        else if (e.is_number()) hl = int(read_integer(e, ep, errs, 0, {.min = 0, .max = max_reps - 1}));
        else errs.add(ep, e.is_string() ? "unknown track '" + e.get<std::string>() + "' (known: gt, reps, mean, all, or a repetition index)"
                                        : mdmp::format("expected a track name or a repetition index, got %s", json_kind(e)));
        if (hl == -2) continue;
        if (t.highlight != -2 && t.highlight != hl) errs.add(ep, "a panel highlights one track: the mean or one repetition");
        t.highlight = hl;
    }
    return t;
}

camera_spec read_camera(const json & j, const std::string & p, issues & errs) {
    camera_spec c;
    object_reader o(&j, p, errs, {"preset", "fov", "keyframes", "interpolation"});
    c.preset = render::parse_camera_mode(o.choice("preset", presets, "three-quarter"));
    c.fov_deg = float(o.number("fov", 40, {.min = 5, .max = 120}));
    c.smooth = o.choice("interpolation", "smooth|linear", "smooth") == "smooth";
    const json * ks = o.get("keyframes");
    if (!ks) return c;
    if (!ks->is_array()) {
        errs.add(o.at("keyframes"), mdmp::format("expected an array of keyframes, got %s", json_kind(*ks)));
        return c;
    }
    for (size_t i = 0; i < ks->size(); ++i) {
        const std::string kp = o.at("keyframes") + "/" + std::to_string(i);
        object_reader k(&(*ks)[i], kp, errs, {"t", "azimuth", "elevation", "distance", "target"});
        camera_keyframe f;
        if (k.ok() && !k.has("t")) errs.add(kp, "needs \"t\": the time of the keyframe in seconds of the video");
        f.t = k.number("t", 0, {.min = 0});
        if (auto a = k.optional_number("azimuth", {.min = -3600, .max = 3600})) f.azimuth_deg = float(*a);
        if (auto e = k.optional_number("elevation", {.min = -89, .max = 89})) f.elevation_deg = float(*e);
        if (auto d = k.optional_number("distance", {.min = 0, .max = 1000, .min_exclusive = true})) f.distance_m = float(*d);
        if (const json * t = k.get("target")) {
            if (!t->is_array() || t->size() != 3) errs.add(k.at("target"), "expected [x, y, z] in metres");
            else {
                render::vec3 v{};
                for (size_t a = 0; a < 3; ++a) v[a] = float(read_number((*t)[a], k.at("target") + "/" + std::to_string(a), errs, 0, {.min = -1e4, .max = 1e4}));
                f.target = v;
            }
        }
        if (!c.keyframes.empty() && f.t <= c.keyframes.back().t) errs.add(kp + "/t", mdmp::format("must be later than the previous keyframe's %g s (got %g)", c.keyframes.back().t, f.t));
        c.keyframes.push_back(f);
    }
    return c;
}

panel_spec read_panel(const json & j, const std::string & p, issues & errs, const script & s, const std::map<std::string, int> & named_cameras,
                      std::vector<camera_spec> & cameras) {
    panel_spec pn;
    object_reader o(&j, p, errs, {"input", "title", "tracks", "zones", "camera", "mpjpe", "phase", "trails", "outside", "ghosts", "ghost-step", "body"});
    if (!o.ok()) return pn;
    if (o.has("input")) {
        pn.input = o.text("input");
        const bool known = std::any_of(s.inputs.begin(), s.inputs.end(), [&](const input_spec & i) { return i.name == pn.input; });
        if (!known && o.get("input")->is_string()) {
            std::string list;
            for (const input_spec & i : s.inputs) list += (list.empty() ? "" : ", ") + i.name;
            errs.add(o.at("input"), "'" + pn.input + "' is not an input (inputs: " + list + ")");
        }
    } else if (s.inputs.size() == 1) {
        pn.input = s.inputs[0].name;
    } else {
        errs.add(p, "needs \"input\": which of the inputs it shows");
    }
    pn.title = o.text("title");
    pn.tracks = read_tracks(o.get("tracks"), o.at("tracks"), errs);
    if (const json * z = o.get("zones")) {
        pn.zones_given = true;
        if (z->is_boolean()) {
            if (!z->get<bool>()) pn.zones = render::zone_stat::none;
        } else {
            object_reader zo(z, o.at("zones"), errs, {"stat", "scale", "joints", "calibration"});
            pn.zones = render::parse_zone_stat(zo.choice("stat", zone_stats, "mode_divergence"));
            pn.zone_scale = float(zo.number("scale", 2, {.min = 0, .min_exclusive = true}));
            pn.calibration = zo.text("calibration");
            if (!pn.calibration.empty() && zo.has("scale")) errs.add(zo.at("calibration"), "give \"scale\" or \"calibration\": the calibration sets the zones' scale");
            if (!pn.calibration.empty() && pn.zones != render::zone_stat::mode_divergence) errs.add(zo.at("calibration"), "calibrated zones are mode_divergence zones");
            if (const json * js = zo.get("joints")) {
                if (!js->is_array()) errs.add(zo.at("joints"), mdmp::format("expected an array of joint indices, got %s", json_kind(*js)));
                else
                    for (size_t i = 0; i < js->size(); ++i)
                        pn.zone_joints.push_back(int(read_integer((*js)[i], zo.at("joints") + "/" + std::to_string(i), errs, 0, {.min = 0, .max = skeleton::n_joints - 1})));
            }
        }
    }
    pn.mpjpe = o.boolean("mpjpe", true);
    pn.phase = o.boolean("phase", true);
    pn.trails = o.boolean("trails", true);
    pn.outside = o.boolean("outside", true);
    pn.ghosts = int(o.integer("ghosts", 0, {.min = 0, .max = render::max_ghosts}));
    pn.ghost_step = int(o.integer("ghost-step", 5, {.min = 1, .max = 1000}));
    if (const json * b = o.get("body")) {
        if (b->is_string()) {
            pn.body = render::parse_body_mode(o.choice("body", "skeleton|mesh|both", "skeleton"));
        } else {
            object_reader bo(b, o.at("body"), errs, {"mode", "model", "bone-map", "alpha", "reps"});
            pn.body = render::parse_body_mode(bo.choice("mode", "skeleton|mesh|both", "mesh"));
            pn.body_model = bo.text("model");
            pn.bone_map = bo.text("bone-map");
            pn.body_alpha = float(bo.number("alpha", -1, {.min = 0, .max = 1}));
            if (!bo.has("alpha")) pn.body_alpha = -1;
            pn.body_all_reps = bo.choice("reps", "mean|all", "mean") == "all";
            if (pn.body_model == "procedural" && !pn.bone_map.empty()) errs.add(bo.at("bone-map"), "the procedural body has no bones to map");
        }
    }
    const json * c = o.get("camera");
    if (!c) {
        cameras.push_back({});
        pn.camera = int(cameras.size()) - 1;
    } else if (c->is_string()) {
        const std::string name = c->get<std::string>();
        auto it = named_cameras.find(name);
        if (it != named_cameras.end()) {
            pn.camera = it->second;
        } else {
            const std::string all = std::string("|") + presets + "|";
            if (all.find("|" + name + "|") == std::string::npos) {
                std::string list;
                for (const auto & [n, i] : named_cameras) list += ", " + n;
                errs.add(o.at("camera"), "'" + name + "' is neither a preset (front, side, top, three-quarter, follow, orbit) nor a camera of /cameras" +
                                             (list.empty() ? std::string("") : " (" + list.substr(2) + ")"));
            }
            camera_spec cs;
            if (all.find("|" + name + "|") != std::string::npos) cs.preset = render::parse_camera_mode(name);
            cameras.push_back(cs);
            pn.camera = int(cameras.size()) - 1;
        }
    } else {
        cameras.push_back(read_camera(*c, o.at("camera"), errs));
        pn.camera = int(cameras.size()) - 1;
    }
    return pn;
}

void read_timeline(const json & arr, const std::string & p, issues & errs, int panels, std::vector<directive> & out, int depth) {
    if (!arr.is_array()) {
        errs.add(p, mdmp::format("expected an array of directives, got %s", json_kind(arr)));
        return;
    }
    for (size_t i = 0; i < arr.size(); ++i) {
        const std::string dp = p + "/" + std::to_string(i);
        object_reader o(&arr[i], dp, errs, {"play", "hold", "denoise", "repeat", "caption"});
        if (!o.ok()) continue;
        const int kinds = int(o.has("play")) + int(o.has("hold")) + int(o.has("denoise")) + int(o.has("repeat"));
        if (kinds != 1) {
            errs.add(dp, "needs exactly one of \"play\", \"hold\", \"denoise\" or \"repeat\"");
            continue;
        }
        directive d;
        d.pointer = dp;
        d.caption = o.text("caption");
        if (o.has("play")) {
            object_reader q(o.get("play"), o.at("play"), errs, {"from", "to", "speed"});
            d.what = directive::kind::play;
            d.from = int(q.integer("from", 0, {.min = 0, .max = 1e6}));
            d.to = int(q.integer("to", -1, {.min = -1, .max = 1e6}));
            d.speed = q.number("speed", 1, {.min = 0.01, .max = 100});
            if (d.to >= 0 && d.to < d.from) errs.add(q.at("to"), mdmp::format("must be >= \"from\" (%d) (got %d)", d.from, d.to));
        } else if (o.has("hold")) {
            object_reader q(o.get("hold"), o.at("hold"), errs, {"frames", "seconds"});
            d.what = directive::kind::hold;
            if (q.ok() && q.has("frames") == q.has("seconds")) errs.add(q.pointer(), "needs one of \"frames\" or \"seconds\"");
            d.frames = int(q.integer("frames", 0, {.min = 1, .max = double(max_output_frames)}));
            d.seconds = q.number("seconds", 0, {.min = 0.001, .max = 3600});
        } else if (o.has("denoise")) {
            object_reader q(o.get("denoise"), o.at("denoise"), errs, {"panel", "frame", "rep", "frames-per-step"});
            d.what = directive::kind::denoise;
            d.panel = int(q.integer("panel", 0, {.min = 0, .max = double(panels - 1)}));
            d.frame = int(q.integer("frame", -1, {.min = -1, .max = 1e6}));
            d.rep = int(q.integer("rep", 0, {.min = 0, .max = max_reps - 1}));
            d.frames_per_step = int(q.integer("frames-per-step", 1, {.min = 1, .max = 1000}));
        } else {
            object_reader q(o.get("repeat"), o.at("repeat"), errs, {"times", "timeline"});
            const int times = int(q.integer("times", 2, {.min = 1, .max = 1000}));
            if (depth >= max_repeat_depth) {
                errs.add(o.at("repeat"), mdmp::format("repeats nest at most %d deep", max_repeat_depth));
                continue;
            }
            std::vector<directive> body;
            if (const json * t = q.get("timeline")) read_timeline(*t, q.at("timeline"), errs, panels, body, depth + 1);
            else if (q.ok()) errs.add(q.pointer(), "needs \"timeline\": the directives to repeat");
            if (!d.caption.empty())
                for (directive & b : body)
                    if (b.caption.empty()) b.caption = d.caption;
            for (int k = 0; k < times && out.size() < 100000; ++k) out.insert(out.end(), body.begin(), body.end());
            continue;
        }
        out.push_back(d);
    }
}

output_spec read_output(const json & j, const std::string & p, issues & errs, int panels) {
    output_spec out;
    object_reader o(&j, p, errs, {"video", "png", "strip", "contact-sheet", "fps", "pattern", "panel", "keyframes", "size", "count", "columns", "width"});
    if (!o.ok()) return out;
    const int kinds = int(o.has("video")) + int(o.has("png")) + int(o.has("strip")) + int(o.has("contact-sheet"));
    if (kinds != 1) {
        errs.add(p, "needs exactly one of \"video\" (FILE.mp4), \"png\" (a folder), \"strip\" (FILE.png) or \"contact-sheet\" (FILE.png)");
        return out;
    }
    auto only = [&](std::initializer_list<const char *> keys, const char * kind) {
        for (const char * k : {"fps", "pattern", "panel", "keyframes", "size", "count", "columns", "width"}) {
            bool ok = false;
            for (const char * a : keys) ok = ok || std::string(a) == k;
            if (!ok && o.has(k)) errs.add(o.at(k), std::string("does not apply to a ") + kind + " output");
        }
    };
    auto png_path = [&](const char * key) {
        out.path = o.text(key);
        if (o.get(key)->is_string() && (out.path.size() < 5 || out.path.substr(out.path.size() - 4) != ".png")) errs.add(o.at(key), "'" + out.path + "' must end in .png");
    };
    if (o.has("video")) {
        out.what = output_spec::kind::video;
        only({"fps"}, "video");
        out.path = o.text("video");
        if (o.get("video")->is_string() && (out.path.size() < 5 || out.path.substr(out.path.size() - 4) != ".mp4")) errs.add(o.at("video"), "'" + out.path + "' must end in .mp4");
        out.fps = float(o.number("fps", 0, {.min = 0.1, .max = 1000}));
    } else if (o.has("png")) {
        out.what = output_spec::kind::png;
        only({"pattern"}, "png");
        out.path = o.text("png");
        out.pattern = o.text("pattern", out.pattern);
        static const std::regex one_int(R"(^([^%]|%%)*%0?[0-9]*d([^%]|%%)*$)");
        if (!std::regex_match(out.pattern, one_int) || out.pattern.find('/') != std::string::npos || out.pattern.size() < 5 ||
            out.pattern.substr(out.pattern.size() - 4) != ".png")
            errs.add(o.at("pattern"), "'" + out.pattern + "' must be a file name ending in .png with one %d (e.g. frame_%05d.png)");
    } else if (o.has("strip")) {
        out.what = output_spec::kind::strip;
        only({"panel", "keyframes", "size"}, "strip");
        png_path("strip");
        out.panel = int(o.integer("panel", 0, {.min = 0, .max = double(panels - 1)}));
        out.keyframes = int(o.integer("keyframes", 8, {.min = 1, .max = 64}));
        read_size(o.get("size"), o.at("size"), errs, out.width, out.height);
    } else {
        out.what = output_spec::kind::contact_sheet;
        only({"count", "columns", "width"}, "contact-sheet");
        png_path("contact-sheet");
        out.count = int(o.integer("count", 12, {.min = 1, .max = 1000}));
        out.columns = int(o.integer("columns", 4, {.min = 1, .max = 100}));
        out.width = int(o.integer("width", 0, {.min = render::min_image_size, .max = render::max_image_size}));
    }
    if (out.path.empty() && errs.empty()) errs.add(p, "the output's path is empty");
    return out;
}

void layout_panels(script & s, object_reader & lay, issues & errs) {
    const int n = int(s.panels.size());
    const int top = s.title_bar, bottom = s.caption_bar;
    const int area_h = s.height - top - bottom, area_w = s.width;
    const int gap = int(lay.integer("gap", 4, {.min = 0, .max = 1000}));
    if (const json * rs = lay.get("rects")) {
        if (lay.has("rows") || lay.has("columns")) errs.add(lay.at("rects"), "give either \"rects\" or \"rows\"/\"columns\"");
        if (!rs->is_array() || int(rs->size()) != n) {
            errs.add(lay.at("rects"), mdmp::format("expected one [x, y, width, height] per panel (%d), fractions of the panel area", n));
            return;
        }
        for (int i = 0; i < n; ++i) {
            const json & r = (*rs)[size_t(i)];
            const std::string rp = lay.at("rects") + "/" + std::to_string(i);
            if (!r.is_array() || r.size() != 4) {
                errs.add(rp, "expected [x, y, width, height], fractions of the panel area (0..1)");
                continue;
            }
            double v[4];
            for (size_t a = 0; a < 4; ++a) v[a] = read_number(r[a], rp + "/" + std::to_string(a), errs, 0.5, {.min = 0, .max = 1});
            if (v[0] + v[2] > 1.0001 || v[1] + v[3] > 1.0001) errs.add(rp, "leaves the panel area (x + width and y + height must be <= 1)");
            render::pixel_rect px{int(std::lround(v[0] * area_w)), top + int(std::lround(v[1] * area_h)), int(std::lround(v[2] * area_w)), int(std::lround(v[3] * area_h))};
            px.width = std::min(px.width, s.width - px.x), px.height = std::min(px.height, top + area_h - px.y);
            if (px.width < render::min_image_size || px.height < render::min_image_size) errs.add(rp, mdmp::format("is %dx%d pixels, smaller than %d", px.width, px.height, render::min_image_size));
            s.rects.push_back(px);
        }
        return;
    }
    int rows = lay.has("rows") ? int(lay.integer("rows", 1, {.min = 1, .max = max_panels})) : 0;
    int cols = lay.has("columns") ? int(lay.integer("columns", 1, {.min = 1, .max = max_panels})) : 0;
    if (rows == 0 && cols == 0) rows = 1, cols = n;
    else if (cols == 0) cols = (n + rows - 1) / rows;
    else if (rows == 0) rows = (n + cols - 1) / cols;
    if (rows * cols < n) errs.add(lay.pointer(), mdmp::format("%d x %d cells cannot hold %d panels", rows, cols, n));
    const int cw = (area_w - gap * (cols - 1)) / cols, ch = (area_h - gap * (rows - 1)) / rows;
    if (cw < render::min_image_size || ch < render::min_image_size) {
        errs.add(lay.pointer(), mdmp::format("cells of %dx%d pixels are too small (at least %d)", cw, ch, render::min_image_size));
        return;
    }
    for (int i = 0; i < n; ++i) s.rects.push_back({(i % cols) * (cw + gap), top + (i / cols) * (ch + gap), cw, ch});
}

} // namespace

script parse_script(const json & j, const std::string & file, const std::string & folder, double scale) {
    issues errs;
    script s;
    s.file = file;
    s.folder = folder;
    object_reader top(&j, "", errs, {"$schema", "size", "fps", "msaa", "fxaa", "inputs", "layout", "panels", "cameras", "timeline", "overlays", "outputs"});
    read_size(top.get("size"), top.at("size"), errs, s.width, s.height);
    auto scaled = [scale](int px) { return px <= 0 ? px : std::clamp(int(std::lround(px * scale)), render::min_image_size, render::max_image_size); };
    s.width = scaled(s.width), s.height = scaled(s.height);
    s.fps = float(top.number("fps", 20, {.min = 1, .max = 1000}));
    s.msaa = int(top.integer("msaa", -1, {.min = -1, .max = 16}));
    if (top.has("fxaa")) s.fxaa = top.boolean("fxaa", false) ? 1 : 0;

    if (const json * ins = top.get("inputs"); ins && ins->is_object() && !ins->empty()) {
        for (auto it = ins->begin(); it != ins->end(); ++it) s.inputs.push_back(read_input(it.key(), it.value(), "/inputs/" + pointer_token(it.key()), errs));
    } else if (top.ok()) {
        errs.add("/inputs", ins ? "expected a non-empty object of named inputs" : "missing: the inputs (results files, motion files or predictions)");
    }

    std::map<std::string, int> named;
    if (const json * cs = top.get("cameras")) {
        if (!cs->is_object()) errs.add("/cameras", mdmp::format("expected an object of named cameras, got %s", json_kind(*cs)));
        else
            for (auto it = cs->begin(); it != cs->end(); ++it) {
                s.cameras.push_back(read_camera(it.value(), "/cameras/" + pointer_token(it.key()), errs));
                named[it.key()] = int(s.cameras.size()) - 1;
            }
    }
    const json * ps = top.get("panels");
    if (ps && ps->is_array() && !ps->empty() && ps->size() <= size_t(max_panels)) {
        for (size_t i = 0; i < ps->size(); ++i) s.panels.push_back(read_panel((*ps)[i], "/panels/" + std::to_string(i), errs, s, named, s.cameras));
    } else if (top.ok()) {
        if (!ps && !s.inputs.empty()) s.panels.push_back(read_panel(json::object(), "/panels/0", errs, s, named, s.cameras)); // one panel of the one input
        else errs.add("/panels", mdmp::format("expected an array of 1..%d panels", max_panels));
    }

    object_reader ov(top.get("overlays"), "/overlays", errs, {"title", "captions", "frame-time", "legend"});
    s.title = ov.text("title");
    s.frame_time = ov.boolean("frame-time", true);
    s.legend = ov.boolean("legend", true);
    if (const json * cs = ov.get("captions")) {
        if (!cs->is_array()) errs.add(ov.at("captions"), mdmp::format("expected an array of captions, got %s", json_kind(*cs)));
        else
            for (size_t i = 0; i < cs->size(); ++i) {
                const std::string cp = ov.at("captions") + "/" + std::to_string(i);
                object_reader c(&(*cs)[i], cp, errs, {"from", "to", "text"});
                caption_spec cap;
                cap.from_s = c.number("from", 0, {.min = 0});
                cap.to_s = c.number("to", 1e9, {.min = 0});
                cap.text = c.text("text");
                if (c.ok() && !c.has("text")) errs.add(cp, "needs \"text\"");
                if (cap.to_s <= cap.from_s) errs.add(cp + "/to", mdmp::format("must be later than \"from\" (%g s)", cap.from_s));
                s.captions.push_back(cap);
            }
    }
    if (const json * t = top.get("timeline")) read_timeline(*t, "/timeline", errs, std::max<int>(1, int(s.panels.size())), s.timeline, 0);
    const bool any_caption = !s.captions.empty() || std::any_of(s.timeline.begin(), s.timeline.end(), [](const directive & d) { return !d.caption.empty(); });
    s.title_bar = s.title.empty() ? 0 : std::max(16, int(std::lround(s.height * 0.065)));
    // Room for the caption (1.55 lines) above the time and the legend (a line each, the time above the
    // legend where they do not fit beside each other): script/panel-scene.cpp lays them out.
    const double px = std::max(11.0, s.height * 0.0165);
    s.caption_bar = any_caption || s.legend || s.frame_time ? int(std::lround(px * (any_caption ? 4.9 : 2.9))) : 0;

    object_reader lay(top.get("layout"), "/layout", errs, {"rows", "columns", "gap", "rects"});
    if (!s.panels.empty()) layout_panels(s, lay, errs);

    if (const json * os = top.get("outputs"); os && os->is_array() && !os->empty()) {
        for (size_t i = 0; i < os->size(); ++i) s.outputs.push_back(read_output((*os)[i], "/outputs/" + std::to_string(i), errs, std::max<int>(1, int(s.panels.size()))));
        for (output_spec & o : s.outputs) o.width = scaled(o.width), o.height = scaled(o.height);
    } else if (top.ok()) {
        errs.add("/outputs", os ? "expected a non-empty array of outputs" : "missing: what to write (video, png, strip, contact-sheet)");
    }
    if (!errs.empty()) {
        std::string msg;
        for (size_t i = 0; i < errs.lines.size(); ++i) msg += (i ? "\n" : "") + file + ": " + errs.lines[i];
        throw mdmp::error(msg);
    }
    return s;
}

namespace {

json substitute(const json & j, const std::map<std::string, std::string> & vars) {
    if (j.is_string()) {
        std::string s = j.get<std::string>();
        for (const auto & [k, v] : vars)
            for (size_t at = s.find(k); at != std::string::npos; at = s.find(k, at + v.size())) s.replace(at, k.size(), v);
        return s;
    }
    if (j.is_array()) {
        json out = json::array();
        for (const json & e : j) out.push_back(substitute(e, vars));
        return out;
    }
    if (j.is_object()) {
        json out = json::object();
        for (auto it = j.begin(); it != j.end(); ++it) out[it.key()] = substitute(it.value(), vars);
        return out;
    }
    return j;
}

std::vector<std::string> expand_batch_inputs(const json & list, const std::string & file, const std::string & folder) {
    if (!list.is_array() || list.empty()) throw mdmp::error(file + ": /batch/inputs: expected a non-empty array of files or glob patterns");
    std::vector<std::string> out;
    for (size_t i = 0; i < list.size(); ++i) {
        if (!list[i].is_string()) throw mdmp::error(mdmp::format("%s: /batch/inputs/%zu: expected a file name or a glob pattern, got %s", file.c_str(), i, json_kind(list[i])));
        const std::string pat = list[i].get<std::string>();
        const bool wild = pat.find_first_of("*?[") != std::string::npos;
        const std::string full = std::filesystem::path(pat).is_absolute() || folder.empty() ? pat : (std::filesystem::path(folder) / pat).string();
        if (!wild) {
            out.push_back(pat);
            continue;
        }
        glob_t g{};
        const int rc = ::glob(full.c_str(), 0, nullptr, &g);
        std::vector<std::string> hits;
        for (size_t k = 0; rc == 0 && k < g.gl_pathc; ++k) hits.push_back(g.gl_pathv[k]);
        globfree(&g);
        if (hits.empty()) throw mdmp::error(mdmp::format("%s: /batch/inputs/%zu: '%s' matches no file", file.c_str(), i, pat.c_str()));
        std::sort(hits.begin(), hits.end());
        out.insert(out.end(), hits.begin(), hits.end());
    }
    return out;
}

} // namespace

std::vector<batch_item> read_script_json(const json & j, const std::string & file, const std::string & folder, double scale) {
    if (!j.is_object() || !j.contains("batch")) return {batch_item{.name = "", .input = "", .error = "", .s = parse_script(j, file, folder, scale)}};
    const json & b = j["batch"];
    if (!b.is_object()) throw mdmp::error(file + ": /batch: expected an object with \"inputs\"");
    for (auto it = b.begin(); it != b.end(); ++it)
        if (it.key() != "inputs") throw mdmp::error(file + ": /batch/" + pointer_token(it.key()) + ": unknown key (known here: inputs)");
    if (!b.contains("inputs")) throw mdmp::error(file + ": /batch: needs \"inputs\": the files (or glob patterns) the template runs on");
    json tmpl = j;
    tmpl.erase("batch");
    std::vector<batch_item> items;
    const std::vector<std::string> inputs = expand_batch_inputs(b["inputs"], file, folder);
    for (size_t i = 0; i < inputs.size(); ++i) {
        batch_item it;
        it.input = inputs[i];
        it.name = std::filesystem::path(inputs[i]).stem().string();
        const json sj = substitute(tmpl, {{"{name}", it.name}, {"{input}", it.input}, {"{index}", std::to_string(i)}});
        try {
            it.s = parse_script(sj, file + " [" + it.name + "]", folder, scale);
        } catch (const mdmp::error & e) {
            it.error = e.what();
        }
        items.push_back(std::move(it));
    }
    return items;
}

std::vector<batch_item> read_script_file(const std::string & path, double scale) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw mdmp::error(path + ": cannot open the script");
    std::stringstream ss;
    ss << f.rdbuf();
    return read_script_text(ss.str(), path, scale);
}

std::vector<batch_item> read_script_text(const std::string & text, const std::string & path, double scale) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error & e) {
        // Byte offset -> line and column, which an editor can go to.
        const size_t at = std::min(size_t(e.byte > 0 ? e.byte - 1 : 0), text.size());
        const size_t line = size_t(std::count(text.begin(), text.begin() + long(at), '\n')) + 1;
        const size_t nl = text.rfind('\n', at == 0 ? 0 : at - 1);
        const size_t col = at - (nl == std::string::npos ? 0 : nl + 1) + 1;
        throw mdmp::error(mdmp::format("%s:%zu:%zu: not valid JSON", path.c_str(), line, col));
    } catch (const json::exception & e) { // a number out of range (out_of_range.406)
        throw mdmp::error(mdmp::format("%s: not valid JSON: %s", path.c_str(), e.what()));
    }
    std::string folder = std::filesystem::path(path).parent_path().string();
    return read_script_json(j, path, folder, scale);
}

} // namespace mdmp::script
