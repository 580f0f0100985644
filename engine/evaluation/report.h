// metrics.json from per_item.csv rows (docs/evaluation.md): every number is an aggregate of the rows,
// so a resumed run, shards merged and an uninterrupted run give the same file.
#pragma once
#include "engine/evaluation/calibration.h"
#include "engine/evaluation/horizon-metrics.h"
#include "engine/evaluation/item-record.h"

#include <map>
#include <string>
#include <vector>

namespace mdmp {

struct curve_summary {
    std::vector<double> removed, sum_share, mean_error; // mean over items
    double ause_sum = 0, ause_mean = 0;                 // area to the oracle's curve in each form
    int items = 0;
};

struct eval_summary {
    int items = 0, skipped = 0;
    std::vector<std::string> conditions;                          // text, motion, zero_velocity, constant_velocity (those present)
    std::map<std::string, masked_mean> mpjpe;                     // "COND" (mean of reps), "COND.best", "COND.mean_pose", "COND.root_relative"
    std::map<std::string, per_horizon> upstream_mpjpe;            // "COND": zero-padded batch mean
    std::map<std::string, std::vector<double>> npss;              // "COND": per range (NaN: no item long enough)
    std::map<std::string, curve_summary> sparsification;          // per index, and "oracle"
    std::vector<double> scales;                                   // coverage grid k
    std::vector<double> coverage_by_scale;                        // all horizons pooled, per k
    std::vector<std::array<double, 3>> coverage_by_horizon;       // [H] at k = 1, 2, 3
    std::vector<double> calibrated_coverage;                      // [H] with the calibration (empty: none)
    std::vector<std::vector<std::vector<float>>> zone_scores;     // [H][22] pooled over items
};

// prefix and fps: the model's (the upstream-compatible mean needs the horizon frames).
eval_summary summarize(const std::vector<item_record> & rows, int prefix, float fps, const zone_calibration * calibration = nullptr);

struct eval_run_info {
    std::string data, model, config_hash, windows;
    int reps = 0;
    uint64_t seed = 0;
    std::string calibration; // the calibration file's label, when one was applied
};
std::string encode_metrics_json(const eval_summary & s, const eval_run_info & run);

} // namespace mdmp
