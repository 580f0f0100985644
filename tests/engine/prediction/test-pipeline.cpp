// Input preparation as a library (engine/prediction/pipeline.h): every motion file kind, trimming,
// refused options, the request against one built by hand, the built-in model and vocabulary, notes.
#include "engine/prediction/pipeline.h"

#include "engine/core/error.h"
#include "engine/formats/npy.h"
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/results.h"
#include "tests/support/demo-clip.h"
#include "tests/test-util.h"

#include <filesystem>

using namespace mdmp;
using namespace mdmp::test;

namespace {

constexpr int J = skeleton::n_joints;
const std::string cmu_bvh = "/usr/share/assimp/models/BVH/01_01.bvh";

// A procedural walk, [frames, 22, 3] metres at 20 fps (the demo clip's ground truth without a BVH).
std::vector<float> walk(int frames) {
    render::demo_clip_options o;
    o.bvh_path = "";
    o.frames = frames;
    o.reps = 2;
    o.prefix_frames = std::min(10, frames - 1);
    return render::make_demo_results(o).gt_xyz;
}

std::string write_positions(const temp_dir & d, const std::string & name, const std::vector<float> & xyz) {
    write_npy(d.file(name), {int64_t(xyz.size() / (J * 3)), J, 3}, xyz.data());
    return d.file(name);
}

// The message of the mdmp::error that f throws ("" when it throws none).
template <class F> std::string error_of(F && f) {
    try {
        f();
    } catch (const mdmp::error & e) {
        return e.what();
    }
    return "";
}

bool has_note(const std::vector<std::string> & notes, const std::string & text) {
    for (const auto & n : notes)
        if (n.find(text) != std::string::npos) return true;
    return false;
}

} // namespace

TEST(Pipeline, LoadsPositionsNpy) {
    temp_dir d;
    const std::vector<float> xyz = walk(40);
    loaded_motion m = load_motion(write_positions(d, "walk.npy", xyz));
    EXPECT_EQ(m.kind, motion_file_kind::positions_npy);
    EXPECT_EQ(m.frames, 40);
    EXPECT_EQ(m.fps, 20.0);
    EXPECT_EQ(m.xyz, xyz);
    EXPECT_TRUE(m.features.empty());
    motion_load_options o;
    o.fps = 30;
    EXPECT_EQ(load_motion(d.file("walk.npy"), o).fps, 30.0) << "a positions file's rate is what it is told";
}

TEST(Pipeline, LoadsFeatureNpy) {
    temp_dir d;
    const humanml::extracted_features e = humanml::features_from_positions(walk(40), 40);
    write_npy(d.file("f.npy"), {e.frames, humanml::n_feats}, e.features.data());
    loaded_motion m = load_motion(d.file("f.npy"));
    EXPECT_EQ(m.kind, motion_file_kind::features_npy);
    EXPECT_EQ(m.frames, 39);
    EXPECT_EQ(m.feature_dim, humanml::n_feats);
    EXPECT_EQ(m.features, e.features);
    EXPECT_EQ(m.xyz, humanml::recover_from_ric(e.features, e.frames)) << "positions recovered from the features";
    // A model's own (non-HumanML3D) features load as they are, without positions.
    std::vector<float> small(5 * 12, 0.25f);
    write_npy(d.file("small.npy"), {5, 12}, small.data());
    loaded_motion s = load_motion(d.file("small.npy"));
    EXPECT_EQ(s.kind, motion_file_kind::features_npy);
    EXPECT_EQ(s.feature_dim, 12);
    EXPECT_EQ(s.features, small);
    EXPECT_TRUE(s.xyz.empty());
}

TEST(Pipeline, LoadsResultsNpz) {
    temp_dir d;
    render::demo_clip_options o;
    o.bvh_path = "";
    o.frames = 60;
    o.reps = 3;
    o.prefix_frames = 20;
    const prediction_results r = render::make_demo_results(o);
    write_results(d.file("r.npz"), r);
    motion_load_options mo;
    mo.rep = 2;
    loaded_motion m = load_motion(d.file("r.npz"), mo);
    EXPECT_EQ(m.kind, motion_file_kind::results_npz);
    ASSERT_EQ(m.frames, r.pred_frames);
    const size_t per = size_t(r.frames) * J * 3;
    EXPECT_EQ(m.xyz, std::vector<float>(r.pred_xyz.begin() + 2 * per, r.pred_xyz.begin() + 2 * per + size_t(r.pred_frames) * J * 3));
    mo = {};
    mo.gt = true;
    m = load_motion(d.file("r.npz"), mo);
    EXPECT_EQ(m.frames, r.gt_frames);
    EXPECT_EQ(m.xyz, r.gt_xyz);
    mo = {};
    mo.rep = 3;
    EXPECT_EQ(error_of([&] { load_motion(d.file("r.npz"), mo); }), d.file("r.npz") + ": rep 3 outside [0, 3)");
}

TEST(Pipeline, LoadsBvhWithNotes) {
    if (!std::filesystem::exists(cmu_bvh)) GTEST_SKIP() << cmu_bvh << " missing (Debian package assimp-testmodels)";
    loaded_motion m = load_motion(cmu_bvh);
    EXPECT_EQ(m.kind, motion_file_kind::bvh);
    EXPECT_EQ(m.fps, 20.0);
    EXPECT_GT(m.frames, 100);
    EXPECT_EQ(m.xyz.size(), size_t(m.frames) * J * 3);
    EXPECT_TRUE(has_note(m.notes, "01_01.bvh: 31 joints at 120 fps -> 22 joints at 20 fps with map 'cmu-cgspeed' (x 0.056444 to metres)"))
        << (m.notes.empty() ? "no notes" : m.notes.back());
}

TEST(Pipeline, TrimsByStartAndDuration) {
    temp_dir d;
    const std::vector<float> xyz = walk(40);
    const std::string path = write_positions(d, "walk.npy", xyz);
    motion_load_options o;
    o.start_s = 0.5;
    o.duration_s = 1.0;
    loaded_motion m = load_motion(path, o);
    ASSERT_EQ(m.frames, 20);
    EXPECT_EQ(m.xyz, std::vector<float>(xyz.begin() + 10 * J * 3, xyz.begin() + 30 * J * 3));
    EXPECT_TRUE(has_note(m.notes, "walk.npy: 20 frames from frame 10 of 40 (1.00 s from 0.50 s)")) << (m.notes.empty() ? "no notes" : m.notes.back());
    o.duration_s = 5.0; // past the end: to the end
    EXPECT_EQ(load_motion(path, o).frames, 30);
    o.duration_s.reset();
    o.start_s = 2.0;
    EXPECT_EQ(error_of([&] { load_motion(path, o); }), path + ": start_s 2 s is past the end (2.00 s)");
    o.start_s = -1;
    EXPECT_NE(error_of([&] { load_motion(path, o); }).find("start_s -1 must be >= 0"), std::string::npos);
    if (!std::filesystem::exists(cmu_bvh)) return;
    // A BVH is trimmed after resampling: the trimmed motion is a slice of the whole.
    const loaded_motion whole = load_motion(cmu_bvh);
    o = {};
    o.start_s = 1.0;
    o.duration_s = 2.5;
    const loaded_motion part = load_motion(cmu_bvh, o);
    ASSERT_EQ(part.frames, 50);
    EXPECT_EQ(part.xyz, std::vector<float>(whole.xyz.begin() + 20 * J * 3, whole.xyz.begin() + 70 * J * 3));
}

TEST(Pipeline, RefusesOptionsThatDoNotApply) {
    temp_dir d;
    const humanml::extracted_features e = humanml::features_from_positions(walk(30), 30);
    write_npy(d.file("walk.npy"), {e.frames, humanml::n_feats}, e.features.data());
    const std::string feats = d.file("walk.npy"), pos = write_positions(d, "pos.npy", walk(30));
    auto refused = [&](const std::string & path, auto set) {
        motion_load_options o;
        set(o);
        return error_of([&] { load_motion(path, o); });
    };
    EXPECT_EQ(refused(feats, [](auto & o) { o.start_s = 1.0; }), feats + ": start_s does not apply to a HumanML3D feature file");
    EXPECT_EQ(refused(feats, [](auto & o) { o.duration_s = 1.0; }), feats + ": duration_s does not apply to a HumanML3D feature file");
    EXPECT_EQ(refused(feats, [](auto & o) { o.fps = 20.0; }), feats + ": fps does not apply to a HumanML3D feature file");
    EXPECT_EQ(refused(pos, [](auto & o) { o.map_path = "m.json"; }), pos + ": map_path does not apply to a joint-position file");
    EXPECT_EQ(refused(pos, [](auto & o) { o.rep = 1; }), pos + ": rep does not apply to a joint-position file");
    EXPECT_EQ(refused(pos, [](auto & o) { o.gt = true; }), pos + ": gt does not apply to a joint-position file");
    if (std::filesystem::exists(cmu_bvh)) {
        EXPECT_EQ(refused(cmu_bvh, [](auto & o) { o.rep = 0; }), cmu_bvh + ": rep does not apply to a BVH file");
    }
    // No message names a command-line flag.
    EXPECT_EQ(refused(feats, [](auto & o) { o.start_s = 1.0; }).find("--"), std::string::npos);
    // uniform_skeleton means nothing for a feature file either.
    mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    input_request in;
    in.motion_path = feats;
    in.uniform_skeleton = true;
    EXPECT_EQ(error_of([&] { prepare_input(m, in); }), feats + ": uniform_skeleton does not apply to a feature file");
}

TEST(Pipeline, NaNInPositionsNamesFrameAndJoint) {
    temp_dir d;
    std::vector<float> xyz = walk(30);
    xyz[(size_t(12) * J + 5) * 3 + 1] = std::nanf("");
    const std::string path = write_positions(d, "nan.npy", xyz);
    EXPECT_EQ(error_of([&] { load_motion(path); }), path + ": NaN or Inf at frame 12, joint 5");
}

TEST(Pipeline, UnknownFileKindIsRefused) {
    temp_dir d;
    std::vector<float> bad(4 * 5 * 6, 0.0f);
    write_npy(d.file("cube.npy"), {4, 5, 6}, bad.data());
    EXPECT_NE(error_of([&] { load_motion(d.file("cube.npy")); }).find("[4, 5, 6]"), std::string::npos);
    EXPECT_NE(error_of([&] { load_motion(d.file("motion.txt")); }).find("unknown input type '.txt'"), std::string::npos);
}

// prepare_input on positions and on features gives the request one would build by hand.
TEST(Pipeline, PrepareInputMatchesHandBuiltRequest) {
    temp_dir d;
    mdmp_model m = load_model(fixture("tiny_hml.model.safetensors"));
    const std::vector<float> xyz = walk(81);
    input_request in;
    in.motion_path = write_positions(d, "walk.npy", xyz);
    in.text = "a person walks";
    prediction_request base;
    base.reps = 3;
    base.seed = 4;
    prepared_input p = prepare_input(m, in, base);

    const humanml::extracted_features e = humanml::features_from_positions(xyz, 81);
    prediction_request hand = base;
    hand.motion = e.features;
    hand.motion_frames = e.frames;
    hand.input_name = in.motion_path;
    hand.text = in.text;
    EXPECT_EQ(p.request.motion, hand.motion);
    EXPECT_EQ(p.request.motion_frames, 80);
    EXPECT_EQ(p.request.input_name, hand.input_name);
    EXPECT_EQ(p.request.text, hand.text);
    EXPECT_EQ(p.request.text_embed, hand.text_embed) << "the fixture's text encoder is 'none'";
    EXPECT_EQ(p.request.reps, 3);
    EXPECT_EQ(p.request.seed, 4u);
    EXPECT_EQ(p.request.prefix_frames, hand.prefix_frames);
    EXPECT_EQ(p.request.guidance, hand.guidance);
    EXPECT_TRUE(p.request.observed_prefix) << "the CLI's default";
    EXPECT_EQ(p.motion.xyz, xyz);
    EXPECT_TRUE(has_note(p.notes, "walk.npy: 81 frames of joint positions -> 80 frames of HumanML3D features"));
    EXPECT_TRUE(has_note(p.notes, "no 'none' text encoder in this build"));
    EXPECT_TRUE(has_note(p.notes, "guidance has no effect without a text")) << "the guidance note comes back as data";

    // The same motion as a feature file: used as it is.
    write_npy(d.file("f.npy"), {e.frames, humanml::n_feats}, e.features.data());
    in.motion_path = d.file("f.npy");
    prepared_input pf = prepare_input(m, in, base);
    EXPECT_EQ(pf.request.motion, hand.motion);
    EXPECT_EQ(pf.request.motion_frames, hand.motion_frames);

    // An embedding file replaces the text encoder.
    std::vector<float> te(size_t(m.config.text_embed_dim), 0.5f);
    write_npy(d.file("te.npy"), {int64_t(te.size())}, te.data());
    in.text_embed_path = d.file("te.npy");
    EXPECT_EQ(prepare_input(m, in, base).request.text_embed, te);
    write_npy(d.file("te3.npy"), {3}, te.data());
    in.text_embed_path = d.file("te3.npy");
    EXPECT_EQ(error_of([&] { prepare_input(m, in, base); }), d.file("te3.npy") + ": text embedding has 3 values, the model takes 16");
}

TEST(Pipeline, PrepareInputChecksTheModel) {
    temp_dir d;
    mdmp_model hml = load_model(fixture("tiny_hml.model.safetensors"));
    std::vector<float> wide(size_t(80) * 131, 0.0f);
    write_npy(d.file("shape.npy"), {80, 131}, wide.data());
    input_request in;
    in.motion_path = d.file("shape.npy");
    const std::string msg = error_of([&] { prepare_input(hml, in); });
    EXPECT_NE(msg.find("shape.npy: motion has shape [80, 131], expected [T, 263] features"), std::string::npos) << msg;
    // Too short for the 50-frame prefix.
    in.motion_path = write_positions(d, "short.npy", walk(31));
    EXPECT_NE(error_of([&] { prepare_input(hml, in); }).find("30 frames is shorter than the 50-frame prefix"), std::string::npos);
    // Positions at another rate than the model's.
    in.motion_path = write_positions(d, "walk.npy", walk(81));
    in.motion.fps = 30;
    EXPECT_EQ(error_of([&] { prepare_input(hml, in); }), d.file("walk.npy") + ": motion is at 30 fps, the model expects 20 (fps)");
    // A 12-feature xyz model takes its own features, not 22-joint positions.
    mdmp_model lv = load_model(fixture("tiny_lv.model.safetensors"));
    in.motion.fps.reset();
    EXPECT_NE(error_of([&] { prepare_input(lv, in); }).find("the model takes 12 features per frame"), std::string::npos);
    std::vector<float> own(size_t(20) * 12, 0.1f);
    write_npy(d.file("own.npy"), {20, 12}, own.data());
    in.motion_path = d.file("own.npy");
    EXPECT_EQ(prepare_input(lv, in).request.motion, own);
}

// The built-in model and vocabulary are in mdmp_engine: this test binary has them, not only `mdmp`.
TEST(Pipeline, BuiltinModelAndTextInEveryTarget) {
    const glove_encoder enc = load_text_encoder();
    EXPECT_GT(enc.index.size(), 1000u);
    if (!have_builtin_model()) GTEST_SKIP() << "built without assets/models/mdmp-cmu22-small.safetensors";
    mdmp_model m = load_model_or_builtin("");
    EXPECT_EQ(m.config.name, "mdmp-cmu22-small");
    EXPECT_EQ(m.config.text_encoder, glove_encoder_name);
    if (!std::filesystem::exists(cmu_bvh)) GTEST_SKIP() << cmu_bvh << " missing (Debian package assimp-testmodels)";
    input_request in;
    in.motion_path = cmu_bvh;
    in.text = "JumpTwist";
    in.motion.start_s = 0.05;
    prepared_input p = prepare_input(m, in);
    EXPECT_TRUE(has_note(p.notes, "text encoded from: jump twist"));
    EXPECT_TRUE(has_note(p.notes, "with map 'cmu-cgspeed' (x 0.056444 to metres)"));
    EXPECT_TRUE(has_note(p.notes, "frames of joint positions -> "));
    EXPECT_EQ(p.request.text_embed, enc.encode("JumpTwist"));
    EXPECT_EQ(p.request.text, "JumpTwist");
    EXPECT_EQ(p.request.motion_frames, p.motion.frames - 1);
}
