// The metrics of one item as named values of its per_item.csv row (docs/evaluation.md lists them):
//   COND.mpjpe.H, COND.best.H, COND.mean_pose.H, COND.root_relative.H       millimetres, H = 0.5s … 5.5s
//   COND.npss.RANGE.wemd, COND.npss.RANGE.power                           RANGE = 0-1s, 1-2s, 2-4s
//   sparsification.INDEX.sum.I, sparsification.INDEX.mean.I                INDEX = mode_divergence,
//                                         denoising, predicted_variance, oracle; I = 0 … 9 (tenths removed)
//   zone_score.H.J                                                        J = joint 0 … 21
// COND is text (motion + text), motion (motion only) or a baseline (zero_velocity, constant_velocity;
// mpjpe, root_relative and npss only). Sparsification and zone scores are of the first condition.
// Then `mdmp eval` runs an item: evaluate_item.
#pragma once
#include "engine/core/thread-pool.h"
#include "engine/evaluation/eval-items.h"
#include "engine/evaluation/item-record.h"
#include "engine/prediction/prefix-join.h"
#include "engine/prediction/results.h"
#include "engine/prediction/text-encoder.h"

#include <functional>
#include <string>

namespace mdmp {

std::string horizon_name(int k);                           // "0.5s"
inline constexpr const char * npss_ranges[] = {"0-1s", "1-2s", "2-4s"};
inline constexpr double npss_range_s[][2] = {{0, 1}, {1, 2}, {2, 4}};
inline constexpr const char * uncertainty_indices[] = {"mode_divergence", "denoising", "predicted_variance", "oracle"};

// MPJPE variants and NPSS of a prediction against its ground truth (r.gt_xyz); with `full` also the
// sparsification curves and zone scores.
void add_prediction_metrics(item_record & rec, const std::string & cond, const prediction_results & r, bool full);
// The zero- and constant-velocity baselines on the same ground truth [G, 22, 3].
void add_baseline_metrics(item_record & rec, std::span<const float> gt_xyz, int gt_frames, int prefix, int frames, float fps);

struct eval_options {
    int reps = 10;
    uint64_t seed = 10;              // item i uses seed + i (as tools/train/evaluate.py)
    bool ablation = true;            // also motion only (text masked, guidance 1)
    bool observed_prefix = true;     // as mdmp predict
    int prefix_fade_frames = default_prefix_fade_frames; // as mdmp predict --prefix-fade
    float guidance = -1;             // < 0: the model's
};

// The conditions run: "text" (the model's text conditioning when it has one), then "motion" when ablating.
std::vector<std::string> eval_conditions(const mdmp_model & model, const eval_options & o);

// Runs every condition on the item; on_step(done, total) after every sampler step of all conditions.
// Throws mdmp::error naming the item when it cannot be evaluated.
item_record evaluate_item(const mdmp_model & model, thread_pool & pool, const glove_encoder * text_encoder, const eval_item & item, size_t index,
                          const eval_options & o, const std::function<void(int, int)> & on_step = {});

} // namespace mdmp
