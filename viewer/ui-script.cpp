#include "viewer/ui-script.h"

#include "engine/core/atomic-file.h"

#include "engine/core/error.h"
#include "viewer/timeline.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace mdmp::viewer {

using nlohmann::json;

namespace {

enum class arg_kind { none, text, integer, number, reps, zones, predict, expect, wait_predict, layer, camera };

// Every action and what it takes: one table for parsing, running and the messages.
const std::map<std::string, arg_kind> & action_table() {
    static const std::map<std::string, arg_kind> t = {
        {"open", arg_kind::text},       {"frame", arg_kind::integer},     {"play", arg_kind::none},
        {"pause", arg_kind::none},      {"speed", arg_kind::number},      {"step", arg_kind::integer},
        {"toggle", arg_kind::layer},    {"reps", arg_kind::reps},         {"zones", arg_kind::zones},
        {"zone_scale", arg_kind::number}, {"camera", arg_kind::camera},   {"predict", arg_kind::predict},
        {"wait_predict", arg_kind::wait_predict}, {"wait_frames", arg_kind::integer}, {"cancel", arg_kind::none},
        {"denoise", arg_kind::integer}, {"screenshot", arg_kind::text},   {"dump_state", arg_kind::text},
        {"expect", arg_kind::expect},   {"quit", arg_kind::none},         {"frame_times", arg_kind::text},
    };
    return t;
}

const std::vector<std::string> layer_names = {"gt", "reps", "zones", "trails", "floor", "text", "ui"};
const std::vector<std::string> camera_names = {"front", "side", "top", "three-quarter"};
const std::vector<std::string> zone_names = {"mode_divergence", "denoising", "predicted_variance", "none"};

std::string joined(const std::vector<std::string> & v) {
    std::string s;
    for (const auto & x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
}

int index_of(const std::vector<std::string> & v, const std::string & s) {
    const auto it = std::find(v.begin(), v.end(), s);
    return it == v.end() ? -1 : int(it - v.begin());
}

[[noreturn]] void bad(const std::string & where, const std::string & ptr, const std::string & why) {
    fail("%s: %s: %s", where.c_str(), ptr.c_str(), why.c_str());
}

void check_name(const std::string & where, const std::string & ptr, const json & v, const std::vector<std::string> & names) {
    if (!v.is_string() || index_of(names, v.get<std::string>()) < 0) bad(where, ptr, "must be one of " + joined(names));
}

void check_predict(const std::string & where, const std::string & ptr, const json & v) {
    if (!v.is_object()) bad(where, ptr, "must be an object {text, reps, seed, guidance, precision, model, input, prefix_start}");
    for (const auto & [k, x] : v.items()) {
        const std::string p = ptr + "/" + k;
        if (k == "text" || k == "model" || k == "input") {
            if (!x.is_string()) bad(where, p, "must be a string");
        } else if (k == "reps" || k == "seed" || k == "prefix_start") {
            if (!x.is_number_integer() || x.get<int64_t>() < (k == "reps" ? 1 : 0)) bad(where, p, k == "reps" ? "must be an integer >= 1" : "must be an integer >= 0");
        } else if (k == "guidance") {
            if (!x.is_number()) bad(where, p, "must be a number");
        } else if (k == "precision") {
            check_name(where, p, x, {"fp32", "bf16"});
        } else {
            bad(where, p, "unknown key (text, reps, seed, guidance, precision, model, input, prefix_start)");
        }
    }
}

// Checks one action's value against its kind; throws naming the pointer.
void check_arg(const std::string & where, const std::string & op, const std::string & ptr, const json & v) {
    switch (action_table().at(op)) {
    case arg_kind::none: bad(where, ptr, "takes no value; write \"" + op + "\"");
    case arg_kind::text: if (!v.is_string() || v.get<std::string>().empty()) bad(where, ptr, "must be a non-empty string"); return;
    case arg_kind::integer:
        if (!v.is_number_integer()) bad(where, ptr, "must be an integer");
        if (op != "step" && v.get<int64_t>() < 0) bad(where, ptr, "must be >= 0");
        return;
    case arg_kind::number:
        if (!v.is_number()) bad(where, ptr, "must be a number");
        if (op == "speed" && (v.get<double>() < 0.1 || v.get<double>() > 4)) bad(where, ptr, "must be within 0.1..4");
        if (op == "zone_scale" && !(v.get<double>() > 0)) bad(where, ptr, "must be > 0");
        return;
    case arg_kind::reps:
        if (v.is_number_integer() && v.get<int64_t>() >= 0) return;
        if (v.is_string() && (v == "mean" || v == "all")) return;
        bad(where, ptr, "must be \"mean\", \"all\" or a repetition index >= 0");
    case arg_kind::zones:
        if (v.is_number_integer() && v.get<int64_t>() >= 0 && v.get<int64_t>() < int64_t(zone_names.size())) return;
        check_name(where, ptr, v, zone_names);
        return;
    case arg_kind::layer: check_name(where, ptr, v, layer_names); return;
    case arg_kind::camera: check_name(where, ptr, v, camera_names); return;
    case arg_kind::predict: check_predict(where, ptr, v); return;
    case arg_kind::wait_predict:
        if (!v.is_object() || v.size() != 1 || !v.contains("step") || !v["step"].is_number_integer() || v["step"].get<int64_t>() < 0)
            bad(where, ptr, "must be {\"step\": K} with an integer K >= 0, or the string \"wait_predict\"");
        return;
    case arg_kind::expect:
        if (!v.is_object() || v.empty()) bad(where, ptr, "must be a non-empty object {\"field.path\": value}");
        return;
    }
}

script_action parse_action(const std::string & where, const json & e, size_t i) {
    const std::string ptr = format("/%zu", i);
    script_action a;
    a.pointer = ptr;
    if (e.is_string()) {
        a.op = e.get<std::string>();
        if (!action_table().count(a.op)) bad(where, ptr, "unknown action '" + a.op + "'");
        const arg_kind k = action_table().at(a.op);
        if (k != arg_kind::none && k != arg_kind::wait_predict) bad(where, ptr, "'" + a.op + "' needs a value: {\"" + a.op + "\": ...}");
        return a;
    }
    if (!e.is_object() || e.size() != 1) bad(where, ptr, "must be an action name or an object with one key");
    a.op = e.begin().key();
    if (!action_table().count(a.op)) bad(where, ptr, "unknown action '" + a.op + "'");
    a.arg = e.begin().value();
    check_arg(where, a.op, ptr + "/" + a.op, a.arg);
    return a;
}

// A dotted path ("timeline.frame") in the state's JSON; nullptr when absent.
const json * lookup(const json & j, const std::string & path) {
    const json * cur = &j;
    std::stringstream ss(path);
    std::string part;
    while (std::getline(ss, part, '.')) {
        if (!cur->is_object() || !cur->contains(part)) return nullptr;
        cur = &(*cur)[part];
    }
    return cur;
}

bool same_value(const json & got, const json & want) {
    if (got.is_number() && want.is_number()) {
        const double a = got.get<double>(), b = want.get<double>();
        return std::fabs(a - b) <= 1e-4 * std::max(1.0, std::fabs(b));
    }
    return got == want;
}

const char * reps_name(reps_shown r) { return r == reps_shown::mean ? "mean" : r == reps_shown::one ? "one" : "all"; }

} // namespace

ui_script parse_ui_script_text(const std::string & text, const std::string & where) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error & e) {
        fail("%s: not valid JSON (%s)", where.c_str(), e.what());
    }
    if (!j.is_array()) fail("%s: expected a JSON array of actions", where.c_str());
    ui_script s;
    s.path = where;
    for (size_t i = 0; i < j.size(); ++i) s.actions.push_back(parse_action(where, j[i], i));
    return s;
}

ui_script parse_ui_script(const std::string & path) {
    std::ifstream f(path);
    if (!f) fail("%s: cannot read the UI script", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    return parse_ui_script_text(ss.str(), path);
}

json state_to_json(const viewer_state & s) {
    const timeline_state & t = s.timeline;
    const layer_state & l = s.layers;
    const camera_state & c = s.camera;
    const predict_state & p = s.predict;
    json results = nullptr;
    if (s.results) {
        const prediction_results & r = *s.results;
        results = {{"path", s.results_path}, {"reps", r.reps}, {"frames", r.frames}, {"prefix_frames", r.prefix_frames},
                   {"gt_frames", r.gt_frames}, {"steps", r.steps}, {"text", r.text}, {"fps", r.fps}};
    }
    return {
        {"results", results},
        {"live", s.live.has_value()},
        {"timeline", {{"frame", t.frame}, {"frames", t.frames}, {"prefix", t.prefix}, {"fps", t.fps}, {"playing", t.playing},
                      {"speed", t.speed}, {"loop", t.loop}, {"loop_begin", t.loop_begin}, {"loop_end", t.loop_end}}},
        {"layers", {{"gt", l.gt}, {"reps", reps_name(l.reps)}, {"rep", l.rep}, {"faint_reps", l.faint_reps},
                    {"zones", render::name_of(l.zones)}, {"zone_scale", l.zone_scale}, {"zone_joints", l.zone_joints},
                    {"trails", l.trails}, {"ghosts", l.ghosts}, {"floor", l.floor}, {"text", l.text}}},
        {"camera", {{"yaw_deg", c.yaw_deg}, {"pitch_deg", c.pitch_deg}, {"distance_m", c.distance_m},
                    {"target", {c.target[0], c.target[1], c.target[2]}}, {"fov_y_deg", c.fov_y_deg}, {"follow_root", c.follow_root},
                    {"framed", c.framed}, {"preset", camera_names[size_t(c.preset)]}}},
        {"predict", {{"model", p.model_path}, {"input", p.input_path}, {"prefix_start", p.prefix_start}, {"text", p.text},
                     {"guidance", p.guidance}, {"precision", gemm_precision_name(p.precision)}, {"reps", p.reps}, {"seed", p.seed},
                     {"running", p.running}, {"step", p.step},
                     {"steps", p.steps}, {"live_x0", p.live_x0}, {"error", p.error}}},
        {"denoise", {{"active", s.denoise.active}, {"step", s.denoise.step}, {"playing", s.denoise.playing}}},
        {"inspect", {{"joint", s.inspect.joint}, {"hovered", s.inspect.hovered}}},
        {"show_ui", s.show_ui},
        {"show_help", s.show_help},
        {"status", s.status},
    };
}

script_runner::script_runner(ui_script s) : script_(std::move(s)) {}

bool script_runner::fail(const script_action & a, const std::string & why) {
    error_ = format("%s: %s %s: %s", script_.path.c_str(), a.pointer.c_str(), a.op.c_str(), why.c_str());
    return true;
}

bool script_runner::step(viewer_state & s, script_host & host, double dt_s) {
    (void)dt_s;
    if (failed() || next_ >= script_.actions.size()) return false;
    const script_action & a = script_.actions[next_];
    bool finished = true;
    try {
        finished = run(a, s, host);
    } catch (const std::exception & e) {
        fail(a, e.what());
    }
    if (failed()) return false;
    if (finished) ++next_, waited_frames_ = 0;
    return next_ < script_.actions.size();
}

namespace {

void toggle_layer(viewer_state & s, const std::string & name) {
    layer_state & l = s.layers;
    if (name == "gt") l.gt = !l.gt;
    else if (name == "reps") l.faint_reps = !l.faint_reps;
    else if (name == "zones") l.zones = l.zones == render::zone_stat::none ? render::zone_stat::mode_divergence : render::zone_stat::none;
    else if (name == "trails") l.trails = !l.trails;
    else if (name == "floor") l.floor = !l.floor;
    else if (name == "text") l.text = !l.text;
    else if (name == "ui") s.show_ui = !s.show_ui;
}

void set_reps(layer_state & l, const json & v) {
    if (v.is_number_integer()) {
        l.reps = reps_shown::one;
        l.rep = v.get<int>();
    } else {
        l.reps = v == "all" ? reps_shown::all : reps_shown::mean;
    }
}

void set_predict(predict_state & p, const json & v) {
    if (v.contains("text")) p.text = v["text"].get<std::string>();
    if (v.contains("reps")) p.reps = v["reps"].get<int>();
    if (v.contains("seed")) p.seed = v["seed"].get<uint64_t>();
    if (v.contains("guidance")) p.guidance = v["guidance"].get<float>();
    if (v.contains("precision")) p.precision = v["precision"] == "bf16" ? gemm_precision::bf16 : gemm_precision::fp32;
    if (v.contains("model")) p.model_path = v["model"].get<std::string>();
    if (v.contains("input")) p.input_path = v["input"].get<std::string>();
    if (v.contains("prefix_start")) p.prefix_start = v["prefix_start"].get<int>();
}

void write_json(const std::string & path, const json & j) { write_file_atomically(path, j.dump(2) + "\n"); }

} // namespace

// Runs one action; false while it waits (the same action runs again next frame).
bool script_runner::run(const script_action & a, viewer_state & s, script_host & host) {
    const std::string & op = a.op;
    auto need = [&](const auto & fn, const char * what) {
        if (!fn) mdmp::fail("the viewer cannot %s here", what);
    };
    if (op == "open") need(host.open, "open files"), host.open(a.arg.get<std::string>());
    else if (op == "frame") scrub(s.timeline, a.arg.get<int>()), s.timeline.playing = false;
    else if (op == "play") s.timeline.playing = true, s.timeline.carry_s = 0;
    else if (op == "pause") s.timeline.playing = false;
    else if (op == "speed") set_speed(s.timeline, a.arg.get<float>());
    else if (op == "step") viewer::step(s.timeline, a.arg.get<int>());
    else if (op == "toggle") toggle_layer(s, a.arg.get<std::string>());
    else if (op == "reps") set_reps(s.layers, a.arg);
    else if (op == "zones") s.layers.zones = a.arg.is_number() ? render::zone_stat(a.arg.get<int>()) : render::parse_zone_stat(a.arg.get<std::string>());
    else if (op == "zone_scale") s.layers.zone_scale = a.arg.get<float>();
    else if (op == "camera") s.camera.preset = camera_preset(index_of(camera_names, a.arg.get<std::string>())), s.camera.reframe = true;
    else if (op == "predict") need(host.start_prediction, "predict"), set_predict(s.predict, a.arg), host.start_prediction();
    else if (op == "cancel") need(host.cancel_prediction, "cancel a prediction"), host.cancel_prediction();
    else if (op == "wait_predict") return wait_predict(a, s, host);
    else if (op == "wait_frames") return waited_frames_++ >= a.arg.get<int>();
    else if (op == "denoise") set_denoise(s, a.arg.get<int>());
    else if (op == "screenshot") need(host.take_screenshot, "take screenshots"), host.take_screenshot(a.arg.get<std::string>());
    else if (op == "dump_state") write_json(a.arg.get<std::string>(), state_to_json(s));
    else if (op == "expect") check_expect(a, s);
    else if (op == "frame_times") need(host.record_frame_times, "record frame times"), host.record_frame_times(a.arg.get<std::string>());
    else if (op == "quit") need(host.quit, "quit"), host.quit(), next_ = script_.actions.size() - 1;
    return true;
}

bool script_runner::wait_predict(const script_action & a, viewer_state & s, script_host & host) {
    if (!host.prediction_running) mdmp::fail("the viewer cannot predict here");
    if (!host.prediction_running()) return true;
    return a.arg.is_object() && s.predict.step >= a.arg["step"].get<int>();
}

void script_runner::set_denoise(viewer_state & s, int step) {
    if (!s.results) mdmp::fail("no results are open");
    if (s.results->steps <= 0) mdmp::fail("the results hold no denoising steps (predict with keep_steps)");
    if (step >= s.results->steps) mdmp::fail("step %d is outside 0..%d", step, s.results->steps - 1);
    s.denoise.active = true;
    s.denoise.step = step;
}

void script_runner::check_expect(const script_action & a, const viewer_state & s) {
    const json st = state_to_json(s);
    for (const auto & [path, want] : a.arg.items()) {
        const json * got = lookup(st, path);
        if (!got) mdmp::fail("%s is not a field of the state", path.c_str());
        if (!same_value(*got, want)) mdmp::fail("%s is %s, expected %s", path.c_str(), got->dump().c_str(), want.dump().c_str());
    }
}

} // namespace mdmp::viewer
