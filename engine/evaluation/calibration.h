// Calibrated presence zones (docs/evaluation.md): split-conformal prediction fits, per horizon and joint
// group, the zone scale k whose sphere k·σ̄ holds the target fraction of ground-truth joints on a
// calibration split. The result is a small JSON file that mdmp predict and mdmp render read; zones then
// read "90 % zone (calibrated on cmu22:val)" instead of "2·σ".
#pragma once
#include <span>
#include <string>
#include <vector>

namespace mdmp {

// Split-conformal quantile: the ⌈(n + 1)·target⌉-th smallest score (the largest when that exceeds n),
// so that a new exchangeable score is ≤ it with probability ≥ target. target in (0, 1), n ≥ 1.
double conformal_quantile(std::vector<float> scores, double target);

struct joint_group {
    std::string name;
    std::vector<int> joints;
};
// pelvis; spine and head; arms; legs (every one of the 22 joints in exactly one group).
const std::vector<joint_group> & default_joint_groups();

struct zone_calibration {
    double target = 0.9;
    std::string calibrated_on;            // e.g. "cmu22:val"
    int items = 0;                        // calibration items
    std::string model;                    // the model's name and config hash it was fitted for
    std::string config_hash;
    std::vector<float> horizons_s;        // seconds after the prefix
    std::vector<joint_group> groups;
    std::vector<std::vector<double>> scale; // [group][horizon]

    // The scale for a joint t seconds after the prefix: the nearest horizons linearly interpolated,
    // held before the first and after the last. Throws for a joint in no group.
    double scale_at(double t_s, int joint) const;
    // "90 % zone (calibrated on cmu22:val)"
    std::string label() const;
};

// scores[h][j]: the zone scores (coverage.h) of joint j at horizon h over the calibration items.
zone_calibration fit_zone_calibration(const std::vector<std::vector<std::vector<float>>> & scores, std::span<const float> horizons_s, double target,
                                      const std::vector<joint_group> & groups = default_joint_groups());

std::string encode_zone_calibration(const zone_calibration & c); // JSON
zone_calibration read_zone_calibration(const std::string & path); // throws naming the file and the field

// Zone radius per frame and joint [N, 22] = scale_at((f − P)/fps, j) · σ̄[f, j] (frames before the prefix
// use the first horizon's scale).
std::vector<float> calibrated_radii(const zone_calibration & c, std::span<const float> sigma, int frames, int prefix, float fps);

} // namespace mdmp
