#include "engine/evaluation/eval-items.h"
#include "engine/formats/npy.h"
#include "engine/network/model.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <filesystem>

using namespace mdmp;
using namespace mdmp::test;

TEST(EvalItems, HumanML3DFolderWindowsAndShards) {
    const mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    const int N = m.config.n_frames;
    temp_dir d;
    namespace fs = std::filesystem;
    fs::create_directories(d.path / "new_joint_vecs");
    fs::create_directories(d.path / "texts");
    for (const char * name : {"a", "b"}) {
        const int T = name[0] == 'a' ? N + 40 : 70;
        std::vector<float> f(size_t(T) * 263);
        for (int t = 0; t < T; ++t) f[size_t(t) * 263] = float(t);
        write_npy((d.path / "new_joint_vecs" / (std::string(name) + ".npy")).string(), {T, 263}, f.data());
        write_bytes((d.path / "texts" / (std::string(name) + ".txt")).string(), std::string("jump ") + name + "#x#0#0\nsecond#y#0#0\n");
    }
    write_bytes((d.path / "test.txt").string(), "a\nb\n");
    eval_data_options o;
    o.spec = d.path.string();
    eval_items items = list_eval_items(m, o);
    ASSERT_EQ(items.size(), 2u);
    eval_item a = items.load(0);
    EXPECT_EQ(a.frames, N);
    EXPECT_EQ(a.features[0], 0.0f); // the first window
    EXPECT_EQ(a.text, "jump a");
    EXPECT_EQ(items.load(1).frames, 70);
    o.windows = window_choice::random;
    o.spec = d.path.string() + ":test";
    items = list_eval_items(m, o);
    a = items.load(0);
    EXPECT_EQ(a.frames, N);
    EXPECT_GE(a.features[0], 0.0f);
    EXPECT_LE(a.features[0], 40.0f);
    EXPECT_EQ(items.load(0).features[0], a.features[0]); // drawn once per list
    o.spec = d.path.string() + ":train";
    expect_error([&] { list_eval_items(m, o); }, {"train"});
    EXPECT_EQ(shard_indices(7, 1, 3), (std::vector<size_t>{1, 4}));
    EXPECT_THROW(shard_indices(7, 3, 3), mdmp::error);
}

TEST(EvalItems, Cmu22TestSplitAsTheTrainerEvaluates) {
    const std::string dir = MDMP_CMU22_DIR;
    if (!std::filesystem::exists(dir + "/cmu22.npz")) GTEST_SKIP() << "dataset test: no CMU corpus at " << dir;
    const mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    eval_data_options o;
    o.spec = "cmu22:test";
    o.corpus_dir = dir;
    const eval_items items = list_eval_items(m, o);
    EXPECT_EQ(items.size(), 249u); // tools/train/evaluate.py: test clips with at least P + 10 feature frames
    const eval_item it = items.load(0);
    EXPECT_EQ(it.features.size(), size_t(it.frames) * 263);
    EXPECT_LE(it.frames, m.config.n_frames);
    EXPECT_FALSE(it.text.empty());
}

// Upstream's HumanML3D test protocol: clips of 40..199 frames, sorted by length, the last of them, a
// random caption, a length cut to a multiple of 4 (sometimes 4 shorter) at a random start.
TEST(EvalItems, HumanML3DUpstreamProtocol) {
    const mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    temp_dir d;
    namespace fs = std::filesystem;
    fs::create_directories(d.path / "new_joint_vecs");
    fs::create_directories(d.path / "texts");
    const std::vector<std::pair<std::string, int>> clips = {{"long", 150}, {"short", 39}, {"mid", 61}, {"huge", 200}, {"small", 45}, {"tie", 61}};
    std::string list;
    for (const auto & [name, T] : clips) {
        std::vector<float> f(size_t(T) * 263);
        for (int t = 0; t < T; ++t) f[size_t(t) * 263] = float(t);
        write_npy((d.path / "new_joint_vecs" / (name + ".npy")).string(), {T, 263}, f.data());
        write_bytes((d.path / "texts" / (name + ".txt")).string(), name + " one#x#0#0\n" + name + " two#y#0#0\n");
        list += name + "\n";
    }
    write_bytes((d.path / "test.txt").string(), list);
    eval_data_options o;
    o.spec = d.path.string();
    o.windows = window_choice::upstream;
    o.upstream_subset = 3;
    const eval_items items = list_eval_items(m, o);
    // 39 and 200 frames are dropped; by length: small 45, mid 61, tie 61, long 150; the last 3 stay.
    EXPECT_EQ(items.ids, (std::vector<std::string>{"mid", "tie", "long"}));
    for (size_t i = 0; i < items.size(); ++i) {
        const eval_item it = items.load(i);
        const int T = clips[i == 2 ? 0 : i == 0 ? 2 : 5].second;
        const int len = std::min(it.frames, m.config.n_frames);
        EXPECT_TRUE(it.frames == std::min(m.config.n_frames, (T / 4) * 4) || it.frames == std::min(m.config.n_frames, (T / 4 - 1) * 4)) << it.id << " " << it.frames;
        const int start = int(it.features[0]);
        EXPECT_GE(start, 0);
        EXPECT_LE(start + len, T) << it.id;
        EXPECT_TRUE(it.text == it.id + " one" || it.text == it.id + " two") << it.text;
        EXPECT_EQ(items.load(i).features[0], it.features[0]); // drawn once per list
    }
    o.spec = "cmu22:test";
    expect_error([&] { list_eval_items(m, o); }, {"upstream", "HumanML3D"});
}
