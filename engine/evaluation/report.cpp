#include "engine/evaluation/report.h"

#include "engine/evaluation/coverage.h"
#include "engine/evaluation/item-metrics.h"
#include "engine/evaluation/npss.h"
#include "engine/evaluation/sparsification.h"
#include "engine/motion/skeleton.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

namespace mdmp {

namespace {

constexpr int J = skeleton::n_joints;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

per_horizon horizons_of(const item_record & r, const std::string & name) {
    per_horizon v;
    for (int k = 0; k < n_horizons; ++k) v[size_t(k)] = r.get(name + "." + horizon_name(k));
    return v;
}

bool has_column(const item_record & r, const std::string & name) {
    for (const auto & [k, v] : r.values)
        if (k == name) return true;
    return false;
}

nlohmann::ordered_json num(double v) { return std::isfinite(v) ? nlohmann::ordered_json(std::round(v * 1e4) / 1e4) : nlohmann::ordered_json(nullptr); }

nlohmann::ordered_json horizons_json(const per_horizon & v) {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (int k = 0; k < n_horizons; ++k) j[horizon_name(k)] = num(v[size_t(k)]);
    return j;
}

} // namespace

eval_summary summarize(const std::vector<item_record> & rows, int P, float fps, const zone_calibration * cal) {
    eval_summary s;
    std::vector<const item_record *> ok;
    for (const auto & r : rows) (r.ok() ? (void) ok.push_back(&r) : (void) ++s.skipped);
    s.items = int(ok.size());
    if (ok.empty()) return s;
    for (const char * c : {"text", "motion", "zero_velocity", "constant_velocity"})
        if (has_column(*ok[0], std::string(c) + ".mpjpe.0.5s")) s.conditions.push_back(c);
    std::vector<int> lengths;
    for (const item_record * r : ok) lengths.push_back(int(r->get("frames")));
    for (const std::string & c : s.conditions) {
        const bool model = c == "text" || c == "motion";
        for (const char * variant : {"mpjpe", "best", "mean_pose", "root_relative"}) {
            if (!model && (std::string(variant) == "best" || std::string(variant) == "mean_pose")) continue;
            std::vector<per_horizon> v;
            for (const item_record * r : ok) v.push_back(horizons_of(*r, c + "." + variant));
            const std::string key = std::string(variant) == "mpjpe" ? c : c + "." + variant;
            s.mpjpe[key] = masked_horizon_mean(v);
            if (std::string(variant) == "mpjpe") s.upstream_mpjpe[c] = upstream_batch_mean(v, lengths, P, fps);
        }
        std::vector<double> np;
        for (const char * range : npss_ranges) {
            npss_sum t;
            for (const item_record * r : ok) {
                const double w = r->get(c + ".npss." + range + ".wemd"), p = r->get(c + ".npss." + range + ".power");
                if (std::isfinite(w) && std::isfinite(p)) t.add({w, p});
            }
            np.push_back(t.power > 0 ? t.value() : nan);
        }
        s.npss[c] = np;
    }
    // Sparsification: the curves averaged over the items that have them; AUSE against the oracle's mean curve.
    for (const char * idx : uncertainty_indices) {
        curve_summary cs;
        std::vector<double> sum(10, 0.0), mean(10, 0.0), osum(10, 0.0), omean(10, 0.0);
        for (const item_record * r : ok) {
            const std::string b = std::string("sparsification.") + idx;
            if (!std::isfinite(r->get(b + ".sum.9"))) continue;
            ++cs.items;
            for (int i = 0; i < 10; ++i) {
                sum[size_t(i)] += r->get(b + ".sum." + std::to_string(i));
                mean[size_t(i)] += r->get(b + ".mean." + std::to_string(i));
                osum[size_t(i)] += r->get("sparsification.oracle.sum." + std::to_string(i));
                omean[size_t(i)] += r->get("sparsification.oracle.mean." + std::to_string(i));
            }
        }
        if (cs.items == 0) continue;
        for (int i = 0; i < 10; ++i) {
            cs.removed.push_back(i / 10.0);
            cs.sum_share.push_back(sum[size_t(i)] / cs.items);
            cs.mean_error.push_back(mean[size_t(i)] / cs.items);
            osum[size_t(i)] /= cs.items;
            omean[size_t(i)] /= cs.items;
        }
        cs.ause_sum = area_between(cs.removed, cs.sum_share, osum);
        cs.ause_mean = area_between(cs.removed, cs.mean_error, omean);
        s.sparsification[idx] = cs;
    }
    // Coverage from the zone scores.
    s.zone_scores.assign(n_horizons, std::vector<std::vector<float>>(J));
    std::vector<float> all;
    for (const item_record * r : ok)
        for (int k = 0; k < n_horizons; ++k)
            for (int j = 0; j < J; ++j) {
                const double v = r->get("zone_score." + horizon_name(k) + "." + std::to_string(j));
                if (std::isnan(v)) continue;
                s.zone_scores[size_t(k)][size_t(j)].push_back(float(v));
                all.push_back(float(v));
            }
    for (int i = 1; i <= 24; ++i) {
        s.scales.push_back(0.25 * i);
        s.coverage_by_scale.push_back(all.empty() ? nan : coverage(all, 0.25 * i));
    }
    for (int k = 0; k < n_horizons; ++k) {
        std::vector<float> h;
        for (const auto & v : s.zone_scores[size_t(k)]) h.insert(h.end(), v.begin(), v.end());
        s.coverage_by_horizon.push_back({h.empty() ? nan : coverage(h, 1), h.empty() ? nan : coverage(h, 2), h.empty() ? nan : coverage(h, 3)});
        if (cal) {
            size_t in = 0, n = 0;
            for (int j = 0; j < J; ++j) {
                const double scale = cal->scale_at(horizon_s(k), j);
                for (float v : s.zone_scores[size_t(k)][size_t(j)]) in += double(v) <= scale, ++n;
            }
            s.calibrated_coverage.push_back(n ? double(in) / double(n) : nan);
        }
    }
    return s;
}

std::string encode_metrics_json(const eval_summary & s, const eval_run_info & run) {
    nlohmann::ordered_json j;
    j["format"] = "mdmp-eval-1";
    j["data"] = run.data;
    j["model"] = run.model;
    j["config_hash"] = run.config_hash;
    j["reps"] = run.reps;
    j["seed"] = run.seed;
    j["windows"] = run.windows;
    j["items"] = s.items;
    j["skipped"] = s.skipped;
    j["conditions"] = s.conditions;
    nlohmann::ordered_json m = nlohmann::ordered_json::object();
    for (const auto & [k, v] : s.mpjpe) {
        nlohmann::ordered_json e = horizons_json(v.value);
        nlohmann::ordered_json n = nlohmann::ordered_json::object();
        for (int h = 0; h < n_horizons; ++h) n[horizon_name(h)] = v.count[size_t(h)];
        m[k] = {{"mm", e}, {"items", n}};
    }
    j["mpjpe"] = m;
    nlohmann::ordered_json u = nlohmann::ordered_json::object();
    for (const auto & [k, v] : s.upstream_mpjpe) u[k] = horizons_json(v);
    j["mpjpe_upstream_compat"] = u;
    nlohmann::ordered_json np = nlohmann::ordered_json::object();
    for (const auto & [k, v] : s.npss) {
        nlohmann::ordered_json e = nlohmann::ordered_json::object();
        for (size_t i = 0; i < v.size(); ++i) e[npss_ranges[i]] = num(v[i]);
        np[k] = e;
    }
    j["npss"] = np;
    nlohmann::ordered_json sp = nlohmann::ordered_json::object();
    for (const auto & [k, c] : s.sparsification) {
        nlohmann::ordered_json e;
        e["items"] = c.items;
        e["removed"] = c.removed;
        nlohmann::ordered_json a = nlohmann::ordered_json::array(), b = nlohmann::ordered_json::array();
        for (size_t i = 0; i < c.removed.size(); ++i) a.push_back(num(c.sum_share[i])), b.push_back(num(c.mean_error[i]));
        e["sum_share"] = a;
        e["mean_error_mm"] = b;
        if (k != "oracle") {
            e["ause_sum_share"] = num(c.ause_sum);
            e["ause_mean_error_mm"] = num(c.ause_mean);
        }
        sp[k] = e;
    }
    j["sparsification"] = sp;
    nlohmann::ordered_json cov;
    cov["zone"] = "sphere k * sigma (mode divergence) around the mean of the repetitions";
    nlohmann::ordered_json by_h = nlohmann::ordered_json::object();
    for (int h = 0; h < int(s.coverage_by_horizon.size()); ++h) {
        nlohmann::ordered_json e = {{"k1", num(s.coverage_by_horizon[size_t(h)][0])}, {"k2", num(s.coverage_by_horizon[size_t(h)][1])},
                                    {"k3", num(s.coverage_by_horizon[size_t(h)][2])}};
        if (!s.calibrated_coverage.empty()) e["calibrated"] = num(s.calibrated_coverage[size_t(h)]);
        by_h[horizon_name(h)] = e;
    }
    cov["by_horizon"] = by_h;
    nlohmann::ordered_json by_k = nlohmann::ordered_json::array();
    for (size_t i = 0; i < s.scales.size(); ++i) by_k.push_back({{"k", s.scales[i]}, {"coverage", num(s.coverage_by_scale[i])}});
    cov["by_scale"] = by_k;
    if (!run.calibration.empty()) cov["calibration"] = run.calibration;
    j["coverage"] = cov;
    return j.dump(1) + "\n";
}

} // namespace mdmp
