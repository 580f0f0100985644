#include "engine/motion/retarget.h"

#include "engine/core/error.h"
#include "engine/core/size-limits.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace mdmp {

extern const char * const builtin_maps_json[];
extern const int builtin_maps_count;

joint_map parse_joint_map(const std::string & text, const std::string & where) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const std::exception & e) {
        fail("%s: joint map is not valid JSON: %s", where.c_str(), e.what());
    }
    if (!j.is_object()) fail("%s: a joint map is a JSON object", where.c_str());
    for (const char * key : {"name", "description"})
        if (j.contains(key) && !j[key].is_string()) fail("%s: '%s' must be a string", where.c_str(), key);
    joint_map m;
    m.name = j.value("name", where);
    m.description = j.value("description", "");
    if (j.contains("scale_to_m")) {
        if (!j["scale_to_m"].is_number() || !(j["scale_to_m"].get<double>() > 0) || !std::isfinite(j["scale_to_m"].get<double>())) fail("%s: 'scale_to_m' must be a positive number", where.c_str());
        m.scale_to_m = j["scale_to_m"].get<double>();
    }
    if (!j.contains("joints") || !j["joints"].is_object()) fail("%s: joint map needs a 'joints' object", where.c_str());
    const auto & js = j["joints"];
    for (auto it = js.begin(); it != js.end(); ++it) {
        bool known = false;
        for (int k = 0; k < skeleton::n_joints; ++k) known |= it.key() == skeleton::names[size_t(k)];
        if (!known) fail("%s: joints: '%s' is not one of the 22 joint names (pelvis, left_hip, ...)", where.c_str(), it.key().c_str());
    }
    for (int k = 0; k < skeleton::n_joints; ++k) {
        const char * name = skeleton::names[size_t(k)];
        if (!js.contains(name)) fail("%s: joints: no source for '%s'", where.c_str(), name);
        const auto & v = js[name];
        joint_source s;
        if (v.is_string()) {
            s.a = v.get<std::string>();
        } else if (v.is_array() && v.size() == 3 && v[0].is_string() && v[1].is_string() && v[2].is_number()) {
            s.a = v[0].get<std::string>();
            s.b = v[1].get<std::string>();
            s.t = v[2].get<double>();
        } else {
            fail("%s: joints: '%s' must be a joint name or [name, name, t]", where.c_str(), name);
        }
        m.joints[size_t(k)] = s;
    }
    return m;
}

joint_map load_joint_map(const std::string & path) {
    std::ifstream f(path);
    if (!f) fail("%s: cannot open", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    return parse_joint_map(ss.str(), path);
}

std::vector<joint_map> builtin_joint_maps() {
    std::vector<joint_map> v;
    for (int i = 0; i < builtin_maps_count; ++i) v.push_back(parse_joint_map(builtin_maps_json[i], "built-in map " + std::to_string(i)));
    return v;
}

static std::vector<std::string> missing_joints(const bvh_motion & m, const joint_map & map) {
    std::vector<std::string> miss;
    for (const auto & s : map.joints) {
        if (m.find(s.a) < 0) miss.push_back(s.a);
        if (!s.b.empty() && m.find(s.b) < 0) miss.push_back(s.b);
    }
    return miss;
}

joint_map pick_joint_map(const bvh_motion & m, const std::string & where) {
    std::string tried;
    for (const joint_map & map : builtin_joint_maps()) {
        const auto miss = missing_joints(m, map);
        if (miss.empty()) return map;
        tried += (tried.empty() ? "" : "; ") + map.name + " lacks " + miss.front();
    }
    fail("%s: no built-in joint map fits this skeleton (%s); give a joint map file (map_path; docs/motion-formats.md)", where.c_str(), tried.c_str());
}

retargeted retarget_bvh(const bvh_motion & m, const joint_map & map, double fps, const std::string & where) {
    const auto miss = missing_joints(m, map);
    if (!miss.empty()) fail("%s: joint map '%s' names '%s', which the file does not have", where.c_str(), map.name.c_str(), miss.front().c_str());
    const std::vector<double> all = bvh_positions(m);
    const size_t JB = m.joints.size();
    const int J = skeleton::n_joints;
    auto src = [&](int f, int k, int c) {
        const joint_source & s = map.joints[size_t(k)];
        const double a = all[(size_t(f) * JB + size_t(m.find(s.a))) * 3 + size_t(c)];
        if (s.b.empty()) return a;
        const double b = all[(size_t(f) * JB + size_t(m.find(s.b))) * 3 + size_t(c)];
        return a + (b - a) * s.t;
    };
    // Indices are looked up once per joint, not per sample.
    std::vector<double> mapped(size_t(m.frames) * J * 3);
    for (int f = 0; f < m.frames; ++f)
        for (int k = 0; k < J; ++k)
            for (int c = 0; c < 3; ++c) mapped[(size_t(f) * J + k) * 3 + c] = src(f, k, c);

    retargeted r;
    r.map_name = map.name;
    r.scale_to_m = map.scale_to_m;
    if (r.scale_to_m <= 0) {
        // Height of the first frame (often a T-pose) decides the unit.
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < J; ++k) lo = std::min(lo, mapped[size_t(k) * 3 + 1]), hi = std::max(hi, mapped[size_t(k) * 3 + 1]);
        const double h = hi - lo;
        if (h > 0.9 && h < 2.5) r.scale_to_m = 1;
        else if (h > 90 && h < 250) r.scale_to_m = 0.01;
        else if (h > 900 && h < 2500) r.scale_to_m = 0.001;
        else if (h > 35 && h < 90) r.scale_to_m = 0.0254;
        else fail("%s: cannot tell the units from a skeleton %.3g units tall; set \"scale_to_m\" in the joint map", where.c_str(), h);
    }
    const double src_fps = m.fps();
    r.fps = fps > 0 ? fps : src_fps;
    const double duration = (m.frames - 1) / src_fps;
    const double frames = std::floor(duration * r.fps + 1e-9) + 1;
    if (!(frames <= double(limits::max_motion_frames)))
        fail("%s: %d frames at %g fps are %.0f frames at %g fps, more than %lld", where.c_str(), m.frames, src_fps, frames, r.fps, (long long) limits::max_motion_frames);
    r.frames = std::max(1, int(frames));
    r.positions.resize(size_t(r.frames) * J * 3);
    for (int k = 0; k < r.frames; ++k) {
        const double s = k / r.fps * src_fps;
        const int i0 = std::min(int(std::floor(s)), m.frames - 1), i1 = std::min(i0 + 1, m.frames - 1);
        const double w = s - i0;
        for (size_t e = 0; e < size_t(J) * 3; ++e)
            r.positions[size_t(k) * J * 3 + e] = float(((1 - w) * mapped[size_t(i0) * J * 3 + e] + w * mapped[size_t(i1) * J * 3 + e]) * r.scale_to_m);
    }
    return r;
}

} // namespace mdmp
