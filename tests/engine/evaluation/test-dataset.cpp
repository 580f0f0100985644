#include "engine/evaluation/dataset.h"
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "engine/formats/npy.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

TEST(Dataset, HumanML3DFolder) {
    temp_dir d;
    namespace fs = std::filesystem;
    fs::create_directories(d.path / "new_joint_vecs");
    fs::create_directories(d.path / "new_joints");
    fs::create_directories(d.path / "texts");
    std::vector<float> f(10 * 263, 0.5f), j(11 * 66, 0.25f), m(263, 0.1f), s(263, 2.0f);
    write_npy((d.path / "new_joint_vecs" / "000021.npy").string(), {10, 263}, f.data());
    write_npy((d.path / "new_joints" / "000021.npy").string(), {11, 22, 3}, j.data());
    write_npy((d.path / "Mean.npy").string(), {263}, m.data());
    write_npy((d.path / "Std.npy").string(), {263}, s.data());
    write_bytes((d.path / "texts" / "000021.txt").string(),
                "a person walks forward.#a/DET person/NOUN walk/VERB forward/ADV#0.0#0.0\r\nthen turns#then/ADV turn/VERB#1.5#4.0\n");
    write_bytes((d.path / "train.txt").string(), "000021\n000022\n");
    humanml3d_folder h(d.path.string());
    EXPECT_EQ(h.split("train"), (std::vector<std::string>{"000021", "000022"}));
    EXPECT_TRUE(h.split("test").empty());
    int T = 0;
    EXPECT_EQ(h.features("000021", T).size(), 10u * 263);
    EXPECT_EQ(T, 10);
    EXPECT_EQ(h.joints("000021", T).size(), 11u * 66);
    EXPECT_EQ(h.mean()[5], 0.1f);
    auto c = h.captions("000021");
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c[0].text, "a person walks forward.");
    EXPECT_EQ(c[0].tokens.size(), 4u);
    EXPECT_EQ(c[1].tokens[1], "turn/VERB");
    EXPECT_FLOAT_EQ(c[1].from, 1.5f);
    EXPECT_FLOAT_EQ(c[1].to, 4.0f);
    expect_error([&] { h.features("000022", T); }, {"000022.npy", "cannot open"});
    expect_error([&] { parse_captions("only#two\n", "t.txt"); }, {"t.txt:1:", "found 2 fields"});
    expect_error([&] { humanml3d_folder x((d.path / "texts").string()); }, {"not a HumanML3D folder"});
}

// Dataset test: needs the CMU corpus beside the repository (../shared/data/cmu22).
TEST(Dataset, Cmu22Corpus) {
    const std::string dir = MDMP_CMU22_DIR;
    if (!std::filesystem::exists(dir + "/cmu22.npz")) GTEST_SKIP() << "dataset test: no CMU corpus at " << dir;
    cmu22_corpus c(dir);
    EXPECT_EQ(c.clips().size(), 1828u);
    EXPECT_EQ(c.fps(), 20);
    const int k = c.find("02_01");
    ASSERT_GE(k, 0);
    EXPECT_EQ(c.clips()[size_t(k)].text, "walk");
    EXPECT_EQ(c.clips()[size_t(k)].frames, 56);
    auto p = c.positions(k);
    ASSERT_EQ(p.size(), 56u * 66);
    float min_foot = 1e9f;
    for (int t = 0; t < 56; ++t)
        for (int jt : {7, 8, 10, 11}) min_foot = std::min(min_foot, p[(size_t(t) * 22 + jt) * 3 + 1]);
    EXPECT_NEAR(min_foot, 0.0f, 0.0011f); // the floor is the lowest foot, rounded to mm
    int test = 0;
    for (const auto & cl : c.clips()) test += cl.split == "test";
    EXPECT_EQ(test, 274);
    EXPECT_EQ(c.windows(k, 20, 10).size(), 4u); // starts 0, 10, 20, 30
    // Real motion through the project's feature extraction and back.
    humanml::extracted_features e = humanml::features_from_positions(p, 56);
    auto ric = humanml::recover_from_ric(e.features, e.frames);
    EXPECT_LE(max_abs_diff(ric.data(), e.canonical.data(), ric.size()), 1e-4f);
}
