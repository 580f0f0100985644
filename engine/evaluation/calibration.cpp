#include "engine/evaluation/calibration.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace mdmp {

double conformal_quantile(std::vector<float> s, double target) {
    if (s.empty()) fail("conformal quantile: no scores");
    if (!(target > 0 && target < 1)) fail("conformal quantile: target %g outside (0, 1)", target);
    const size_t n = s.size();
    size_t r = size_t(std::ceil(double(n + 1) * target - 1e-9));
    r = std::clamp(r, size_t(1), n);
    std::nth_element(s.begin(), s.begin() + ptrdiff_t(r - 1), s.end());
    return double(s[r - 1]);
}

const std::vector<joint_group> & default_joint_groups() {
    using namespace skeleton;
    static const std::vector<joint_group> g = {
        {"pelvis", {pelvis}},
        {"spine and head", {spine1, spine2, spine3, neck, head}},
        {"arms", {l_collar, r_collar, l_shoulder, r_shoulder, l_elbow, r_elbow, l_wrist, r_wrist}},
        {"legs", {l_hip, r_hip, l_knee, r_knee, l_ankle, r_ankle, l_foot, r_foot}},
    };
    return g;
}

double zone_calibration::scale_at(double t, int joint) const {
    for (size_t g = 0; g < groups.size(); ++g) {
        if (std::find(groups[g].joints.begin(), groups[g].joints.end(), joint) == groups[g].joints.end()) continue;
        const std::vector<double> & s = scale[g];
        if (s.empty()) break;
        if (t <= horizons_s.front()) return s.front();
        for (size_t h = 1; h < horizons_s.size(); ++h)
            if (t <= horizons_s[h]) {
                const double a = (t - horizons_s[h - 1]) / (horizons_s[h] - horizons_s[h - 1]);
                return s[h - 1] + a * (s[h] - s[h - 1]);
            }
        return s.back();
    }
    fail("zone calibration: joint %d is in no group", joint);
}

std::string zone_calibration::label() const {
    return format("%g %% zone (calibrated on %s)", std::round(target * 1000) / 10, calibrated_on.c_str());
}

zone_calibration fit_zone_calibration(const std::vector<std::vector<std::vector<float>>> & scores, std::span<const float> hs, double target,
                                      const std::vector<joint_group> & groups) {
    if (scores.size() != hs.size()) fail("zone calibration: scores for %zu horizons, %zu horizons given", scores.size(), hs.size());
    zone_calibration c;
    c.target = target;
    c.horizons_s.assign(hs.begin(), hs.end());
    c.groups = groups;
    c.scale.assign(groups.size(), {});
    for (size_t g = 0; g < groups.size(); ++g)
        for (size_t h = 0; h < hs.size(); ++h) {
            std::vector<float> pool;
            for (int j : groups[g].joints) {
                if (j < 0 || size_t(j) >= scores[h].size()) fail("zone calibration: group %s names joint %d, scores hold %zu", groups[g].name.c_str(), j, scores[h].size());
                pool.insert(pool.end(), scores[h][size_t(j)].begin(), scores[h][size_t(j)].end());
            }
            if (pool.empty()) fail("zone calibration: no scores for %s at %.1f s", groups[g].name.c_str(), double(hs[h]));
            c.scale[g].push_back(conformal_quantile(std::move(pool), target));
        }
    return c;
}

std::string encode_zone_calibration(const zone_calibration & c) {
    nlohmann::ordered_json j;
    j["format"] = "mdmp-zone-calibration-1";
    j["target"] = c.target;
    j["calibrated_on"] = c.calibrated_on;
    j["items"] = c.items;
    j["model"] = c.model;
    j["config_hash"] = c.config_hash;
    j["horizons_s"] = c.horizons_s;
    nlohmann::ordered_json gs = nlohmann::ordered_json::array();
    for (size_t g = 0; g < c.groups.size(); ++g) {
        std::vector<double> s;
        // Rounded up: a stored scale below the fitted quantile would drop the scores at the quantile out of the zone.
        for (double v : c.scale[g]) s.push_back(std::isfinite(v) ? std::ceil(v * 1e4) / 1e4 : 1e30);
        gs.push_back({{"name", c.groups[g].name}, {"joints", c.groups[g].joints}, {"scale", s}});
    }
    j["groups"] = gs;
    return j.dump(1) + "\n";
}

zone_calibration read_zone_calibration(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(ss.str());
    } catch (const nlohmann::json::exception & e) {
        fail("%s: not valid JSON: %s", path.c_str(), e.what());
    }
    const char * p = path.c_str();
    if (j.value("format", "") != "mdmp-zone-calibration-1") fail("%s: format: expected \"mdmp-zone-calibration-1\"", p);
    zone_calibration c;
    try {
        c.target = j.at("target").get<double>();
        c.calibrated_on = j.value("calibrated_on", "");
        c.items = j.value("items", 0);
        c.model = j.value("model", "");
        c.config_hash = j.value("config_hash", "");
        c.horizons_s = j.at("horizons_s").get<std::vector<float>>();
        for (const auto & g : j.at("groups")) {
            c.groups.push_back({g.at("name").get<std::string>(), g.at("joints").get<std::vector<int>>()});
            c.scale.push_back(g.at("scale").get<std::vector<double>>());
        }
    } catch (const nlohmann::json::exception & e) {
        fail("%s: %s", p, e.what());
    }
    if (!(c.target > 0 && c.target < 1)) fail("%s: target: %g outside (0, 1)", p, c.target);
    if (c.horizons_s.empty()) fail("%s: horizons_s: empty", p);
    for (size_t h = 1; h < c.horizons_s.size(); ++h)
        if (!(c.horizons_s[h] > c.horizons_s[h - 1])) fail("%s: horizons_s: not increasing at %zu", p, h);
    std::vector<int> seen(skeleton::n_joints, 0);
    for (size_t g = 0; g < c.groups.size(); ++g) {
        if (c.scale[g].size() != c.horizons_s.size()) fail("%s: groups/%zu/scale: %zu values for %zu horizons", p, g, c.scale[g].size(), c.horizons_s.size());
        for (double v : c.scale[g])
            if (!(v > 0)) fail("%s: groups/%zu/scale: %g is not a positive scale", p, g, v);
        for (int jt : c.groups[g].joints) {
            if (jt < 0 || jt >= skeleton::n_joints) fail("%s: groups/%zu/joints: %d outside [0, 22)", p, g, jt);
            ++seen[size_t(jt)];
        }
    }
    for (int jt = 0; jt < skeleton::n_joints; ++jt)
        if (seen[size_t(jt)] != 1) fail("%s: groups: joint %d (%s) is in %d groups, expected 1", p, jt, skeleton::names[size_t(jt)], seen[size_t(jt)]);
    return c;
}

std::vector<float> calibrated_radii(const zone_calibration & c, std::span<const float> sigma, int N, int P, float fps) {
    const int J = skeleton::n_joints;
    if (sigma.size() != size_t(N) * J) fail("calibrated zones: sigma has %zu values, expected [%d, 22]", sigma.size(), N);
    std::vector<float> r(sigma.size());
    for (int f = 0; f < N; ++f)
        for (int j = 0; j < J; ++j) r[size_t(f) * J + size_t(j)] = float(c.scale_at(double(f - P) / fps, j)) * sigma[size_t(f) * J + size_t(j)];
    return r;
}

} // namespace mdmp
