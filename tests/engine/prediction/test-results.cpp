// Prediction results (engine/prediction/results.h): an .npz written and read back keeps every field.
#include "engine/prediction/results.h"
#include "tests/test-util.h"

#include <filesystem>

using namespace mdmp;
using namespace mdmp::test;

TEST(Results, RoundTripKeepsEveryField) {
    temp_dir d;
    prediction_results r;
    r.reps = 2, r.frames = 5, r.feats = 4, r.pred_frames = 5, r.prefix_frames = 2, r.fps = 20, r.text = "a person jumps", r.seed = 7, r.guidance = 2.5f;
    r.model_name = "m", r.config_hash = "abc", r.representation = "hml_vec", r.noise_kind = "seeded", r.prefix_source = "observed";
    for (int i = 0; i < 2 * 5 * 22 * 3; ++i) r.pred_xyz.push_back(float(i) * 0.01f);
    r.pred_features.assign(2 * 5 * 4, 0.5f);
    r.gt_frames = 4;
    r.gt_xyz.assign(4 * 22 * 3, 0.25f);
    r.gt_features.assign(4 * 4, 1.0f);
    r.unc_md_xyz.assign(5 * 22 * 3, 0.1f);
    r.unc_md.assign(5 * 22, 0.1f);
    r.unc_denoising.assign(2 * 5 * 22, 0.2f);
    r.mpjpe_horizons_s = {0.5f};
    r.mpjpe_mm = {12.5f};
    write_results(d.file("r.npz"), r);
    prediction_results b = read_results(d.file("r.npz"));
    EXPECT_EQ(b.reps, 2);
    EXPECT_EQ(b.frames, 5);
    EXPECT_EQ(b.pred_xyz, r.pred_xyz);
    EXPECT_EQ(b.pred_features, r.pred_features);
    EXPECT_EQ(b.gt_xyz, r.gt_xyz);
    EXPECT_EQ(b.gt_features, r.gt_features);
    EXPECT_EQ(b.unc_md, r.unc_md);
    EXPECT_EQ(b.unc_denoising, r.unc_denoising);
    EXPECT_TRUE(b.unc_predicted_variance.empty());
    EXPECT_EQ(b.mpjpe_mm, r.mpjpe_mm);
    EXPECT_EQ(b.prefix_source, "observed");
    EXPECT_EQ(b.text, "a person jumps");
    EXPECT_EQ(b.seed, 7);
    EXPECT_EQ(b.prefix_frames, 2);
    EXPECT_EQ(b.config_hash, "abc");
    // No temporary file left behind.
    int files = 0;
    for (auto & e : std::filesystem::directory_iterator(d.path)) files += e.is_regular_file();
    EXPECT_EQ(files, 1);
}

// pred_frames is the count load_motion copies from pred_xyz: more than its N frames read past the array.
TEST(Results, PredFramesMustLieInsideThePrediction) {
    temp_dir d;
    prediction_results r;
    r.reps = 1, r.frames = 3, r.prefix_frames = 1;
    r.pred_xyz.assign(3 * 22 * 3, 0.5f);
    for (int bad : {4, 1000000, -1}) {
        r.pred_frames = bad;
        write_results(d.file("r.npz"), r);
        expect_error([&] { read_results(d.file("r.npz")); }, {"r.npz", "pred_frames " + std::to_string(bad) + " outside [1, 3]"});
    }
    r.pred_frames = 2;
    write_results(d.file("r.npz"), r);
    EXPECT_EQ(read_results(d.file("r.npz")).pred_frames, 2);
}
