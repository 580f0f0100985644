#include "engine/evaluation/report.h"
#include "engine/evaluation/item-metrics.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

using namespace mdmp;

namespace {
constexpr double no_value = std::numeric_limits<double>::quiet_NaN();

item_record row(size_t index, int frames, double mpjpe_05, double mpjpe_10, double score) {
    item_record r;
    r.index = index;
    r.id = "i" + std::to_string(index);
    r.set("frames", frames);
    for (int k = 0; k < n_horizons; ++k) {
        const double v = k == 0 ? mpjpe_05 : k == 1 ? mpjpe_10 : no_value;
        for (const char * c : {"text.mpjpe.", "text.best.", "text.mean_pose.", "text.root_relative.", "zero_velocity.mpjpe.", "zero_velocity.root_relative."})
            r.set(c + horizon_name(k), v);
        for (int j = 0; j < 22; ++j) r.set("zone_score." + horizon_name(k) + "." + std::to_string(j), k < 2 ? score : no_value);
    }
    r.set("text.npss.0-1s.wemd", 2.0 * double(index + 1));
    r.set("text.npss.0-1s.power", double(index + 1));
    for (int i = 0; i < 10; ++i) {
        r.set("sparsification.mode_divergence.sum." + std::to_string(i), 1.0 - 0.05 * i);
        r.set("sparsification.mode_divergence.mean." + std::to_string(i), 100.0);
        r.set("sparsification.oracle.sum." + std::to_string(i), 1.0 - 0.1 * i);
        r.set("sparsification.oracle.mean." + std::to_string(i), 100.0 - 10 * i);
    }
    return r;
}
} // namespace

TEST(Report, AggregatesRows) {
    std::vector<item_record> rows = {row(0, 196, 100, 200, 0.5), row(1, 65, 300, no_value, 3.0)};
    item_record bad;
    bad.index = 2, bad.status = "bad item";
    rows.push_back(bad);
    const eval_summary s = summarize(rows, 50, 20.0f);
    EXPECT_EQ(s.items, 2);
    EXPECT_EQ(s.skipped, 1);
    EXPECT_EQ(s.conditions, (std::vector<std::string>{"text", "zero_velocity"}));
    EXPECT_DOUBLE_EQ(s.mpjpe.at("text").value[0], 200);
    EXPECT_DOUBLE_EQ(s.mpjpe.at("text").value[1], 200); // only the item that has 1.0 s
    EXPECT_EQ(s.mpjpe.at("text").count[1], 1);
    EXPECT_DOUBLE_EQ(s.upstream_mpjpe.at("text")[1], 100); // the short item enters as 0
    // NPSS: (2·1 + 4·1 ... ) the power-weighted mean: (2 + 4) / (1 + 2).
    EXPECT_DOUBLE_EQ(s.npss.at("text")[0], 2.0);
    EXPECT_TRUE(std::isnan(s.npss.at("text")[1]));
    // AUSE: the mean-error gap is 10·i at x = i/10: ∫_0^0.9 100x dx = 40.5; the sums' gap 0.05·i: 0.2025.
    EXPECT_NEAR(s.sparsification.at("mode_divergence").ause_mean, 40.5, 1e-9);
    EXPECT_NEAR(s.sparsification.at("mode_divergence").ause_sum, 0.2025, 1e-9);
    // Coverage: half the scores are 0.5, half 3.0.
    EXPECT_DOUBLE_EQ(s.coverage_by_horizon[0][1], 0.5);
    EXPECT_DOUBLE_EQ(s.coverage_by_horizon[0][2], 1.0);
    EXPECT_TRUE(std::isnan(s.coverage_by_horizon[5][1]));
    // Row order does not matter (shards are read back in any order).
    const eval_summary t = summarize({rows[2], rows[1], rows[0]}, 50, 20.0f);
    eval_run_info info;
    EXPECT_EQ(encode_metrics_json(s, info), encode_metrics_json(t, info));
    const auto j = nlohmann::json::parse(encode_metrics_json(s, info));
    EXPECT_EQ(j["mpjpe"]["text"]["mm"]["0.5s"].get<double>(), 200);
    EXPECT_TRUE(j["mpjpe"]["text"]["mm"]["5.5s"].is_null());
    // With a calibration that puts k = 3 everywhere, the calibrated coverage is 1.
    zone_calibration c;
    c.horizons_s = {0.5f};
    c.groups = default_joint_groups();
    c.scale.assign(c.groups.size(), {3.0});
    EXPECT_DOUBLE_EQ(summarize(rows, 50, 20.0f, &c).calibrated_coverage[0], 1.0);
}
