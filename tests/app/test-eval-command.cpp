// `mdmp eval` end to end on a small HumanML3D-layout folder and the fixture model: the outputs, resuming,
// --shard merged against one run, a bad item reported and skipped, calibration written and read back.
#include "engine/evaluation/calibration.h"
#include "engine/evaluation/item-record.h"
#include "engine/formats/npy.h"
#include "tests/app/cli-run.h"
#include "tests/test-util.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <sys/wait.h>

using namespace mdmp;
using namespace mdmp::test;

namespace {


// Four items from the fixture's input motion at different lengths; "c" is listed but has no file.
std::string make_folder(const temp_dir & d) {
    namespace fs = std::filesystem;
    const fs::path h = d.path / "hml";
    fs::create_directories(h / "new_joint_vecs");
    fs::create_directories(h / "texts");
    safetensors_file g(fixture("tiny_hml.golden.safetensors"));
    const auto in = g.f32("input_features");
    const int frames[] = {120, 75, 0, 196};
    const char * names[] = {"a", "b", "c", "d"};
    for (int i = 0; i < 4; ++i) {
        write_bytes((h / "texts" / (std::string(names[i]) + ".txt")).string(), "a person walks#a/DET#0#0\n");
        if (frames[i] == 0) continue;
        std::vector<float> f(size_t(frames[i]) * 263);
        for (size_t k = 0; k < f.size(); ++k) f[k] = in[k % in.size()];
        write_npy((h / "new_joint_vecs" / (std::string(names[i]) + ".npy")).string(), {frames[i], 263}, f.data());
    }
    write_bytes((h / "test.txt").string(), "a\nb\nc\nd\n");
    return h.string();
}

nlohmann::json metrics(const std::string & dir) { return nlohmann::json::parse(read_bytes(dir + "/metrics.json")); }

} // namespace

TEST(EvalCommand, OutputsResumeShardsAndABadItem) {
    temp_dir d;
    const std::string data = make_folder(d), model = fixture("tiny_hml.model.safetensors");
    const std::string common = "eval --model " + model + " --data " + data + " --reps 2 --no-ablation --threads 1 --quiet";
    const std::string one = d.file("one"), sharded = d.file("sharded");
    run_result r = run(d, common + " --out " + one);
    ASSERT_EQ(r.code, 3) << r.err; // partial: c has no motion
    EXPECT_NE(r.err.find("skipped c: "), std::string::npos) << r.err; // reported, then skipped
    EXPECT_NE(r.err.find("1 of 4 items skipped"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("c.npy"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("MPJPE (mm) by horizon"), std::string::npos) << r.out;
    const nlohmann::json m = metrics(one);
    EXPECT_EQ(m["items"], 3);
    EXPECT_EQ(m["skipped"], 1);
    EXPECT_EQ(m["mpjpe"]["text"]["items"]["0.5s"], 3);
    EXPECT_EQ(m["mpjpe"]["text"]["items"]["1.5s"], 2); // b has 75 frames: only 0.5 and 1.0 s
    EXPECT_TRUE(m["mpjpe"]["zero_velocity"]["mm"]["0.5s"].is_number());
    EXPECT_TRUE(m["sparsification"]["mode_divergence"]["ause_mean_error_mm"].is_number());
    EXPECT_TRUE(m["npss"]["text"]["0-1s"].is_number());
    const auto rows = read_records_csv(one + "/per_item.csv");
    ASSERT_EQ(rows.size(), 4u);
    EXPECT_FALSE(rows[2].ok());
    EXPECT_EQ(rows[2].id, "c");
    // Resumed: nothing is recomputed and the result is the same.
    const std::string before = read_bytes(one + "/metrics.json");
    r = run(d, common + " --upstream-compat --out " + one);
    ASSERT_EQ(r.code, 3) << r.err;
    EXPECT_NE(r.err.find("4 done before, 0 to run"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("upstream's zero-padded batch mean"), std::string::npos) << r.out;
    EXPECT_TRUE(read_bytes(one + "/metrics.json") == before) << "metrics.json changed on resuming";
    // Shards, then the merge: the same rows and metrics as one run.
    r = run(d, common + " --shard 2/2 --out " + sharded);
    ASSERT_EQ(r.code, 0) << r.err; // b and d
    EXPECT_NE(r.out.find("2 of 4 items done"), std::string::npos) << r.out;
    EXPECT_FALSE(std::filesystem::exists(sharded + "/metrics.json"));
    r = run(d, common + " --shard 1/2 --out " + sharded);
    ASSERT_EQ(r.code, 3) << r.err; // a and c
    r = run(d, common + " --out " + sharded);
    ASSERT_EQ(r.code, 3) << r.err;
    EXPECT_NE(r.err.find("0 to run"), std::string::npos) << r.err;
    EXPECT_TRUE(read_bytes(sharded + "/metrics.json") == before) << "the merged shards differ from one run";
    EXPECT_TRUE(read_bytes(sharded + "/per_item.csv") == read_bytes(one + "/per_item.csv")) << "per_item.csv differs";
    // Other settings into the same folder are refused, naming the setting.
    r = run(d, common + " --seed 3 --out " + one);
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("run.json: seed"), std::string::npos) << r.err;
    r = run(d, common + " --shard 3/2 --out " + one);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--shard"), std::string::npos) << r.err;
}

TEST(EvalCommand, CalibrateThenReport) {
    temp_dir d;
    const std::string data = make_folder(d), model = fixture("tiny_hml.model.safetensors");
    const std::string common = "eval --model " + model + " --data " + data + " --reps 2 --no-ablation --threads 1 --quiet --no-plots";
    run_result r = run(d, common + " --calibrate --target 0.8 --out " + d.file("cal"));
    ASSERT_EQ(r.code, 3) << r.err; // partial: c has no motion
    const zone_calibration c = read_zone_calibration(d.file("cal") + "/zone-calibration.json");
    EXPECT_EQ(c.label(), "80 % zone (calibrated on " + data + ")");
    EXPECT_EQ(c.items, 3);
    r = run(d, common + " --calibration " + d.file("cal") + "/zone-calibration.json --out " + d.file("cal"));
    ASSERT_EQ(r.code, 3) << r.err;
    const nlohmann::json m = metrics(d.file("cal"));
    // On the data it was fitted on, the calibrated zones hold at least the target at every horizon.
    for (const char * h : {"0.5s", "1.0s"}) EXPECT_GE(m["coverage"]["by_horizon"][h]["calibrated"].get<double>(), 0.8) << h;
    EXPECT_EQ(m["coverage"]["calibration"], c.label());
    // mdmp predict prints the calibrated zones of its prediction.
    r = run(d, "predict --model " + model + " " + data + "/new_joint_vecs/a.npy --reps 2 --threads 1 --quiet --out " + d.file("r.npz") +
                   " --calibration " + d.file("cal") + "/zone-calibration.json");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("80 % zone (calibrated on " + data + "): radius"), std::string::npos) << r.out;
    write_bytes(d.file("bad.json"), "{}");
    r = run(d, "predict --model " + model + " " + data + "/new_joint_vecs/a.npy --quiet --out " + d.file("r2.npz") + " --calibration " + d.file("bad.json"));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("bad.json: format"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(d.file("r2.npz")));
}
