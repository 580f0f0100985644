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
