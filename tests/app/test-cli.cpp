// The mdmp command line end to end: a prediction on the small HumanML3D fixture model, and bad inputs
// that must give one clear line, a non-zero exit and no output file.
#include "engine/formats/npy.h"
#include "engine/prediction/results.h"
#include "tests/app/cli-run.h"
#include "tests/test-util.h"

#include <algorithm>
#include <sstream>
#include <sys/wait.h>

using namespace mdmp;
using namespace mdmp::test;

namespace {


std::vector<float> input_features(int frames) {
    safetensors_file g(fixture("tiny_hml.golden.safetensors"));
    auto in = g.f32("input_features");
    return std::vector<float>(in.begin(), in.begin() + size_t(frames) * 263);
}

void expect_clean_failure(const temp_dir & d, const run_result & r, const std::vector<std::string> & fragments, const std::string & out_file,
                          int code = 1) {
    EXPECT_EQ(r.code, code) << r.err;
    for (const auto & f : fragments) EXPECT_NE(r.err.find(f), std::string::npos) << "stderr: " << r.err << "\nmissing: " << f;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(out_file)) << "partial output left: " << out_file;
    for (auto & e : std::filesystem::directory_iterator(d.path))
        EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << "temporary left: " << e.path();
}

} // namespace

TEST(Cli, PredictEndToEnd) {
    temp_dir d;
    auto f = input_features(80);
    write_npy(d.file("in.npy"), {80, 263}, f.data());
    const std::string model = fixture("tiny_hml.model.safetensors");
    run_result r = run(d, "predict --model " + model + " " + d.file("in.npy") + " --reps 3 --seed 4 --text 'a person walks' --keep-steps --out " +
                              d.file("r.npz"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("MPJPE"), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("no 'none' text encoder"), std::string::npos) << r.err;
    prediction_results res = read_results(d.file("r.npz"));
    EXPECT_EQ(res.reps, 3);
    EXPECT_EQ(res.frames, 196);
    EXPECT_EQ(res.prefix_frames, 50);
    EXPECT_EQ(res.gt_frames, 80);
    EXPECT_EQ(res.text, "a person walks");
    EXPECT_EQ(res.seed, 4);
    EXPECT_EQ(res.unc_md.size(), size_t(196 * 22));
    EXPECT_EQ(res.unc_denoising.size(), size_t(3 * 196 * 22));
    EXPECT_EQ(res.unc_predicted_variance.size(), size_t(3 * 196 * 22));
    EXPECT_EQ(res.mpjpe_mm.size(), 2u); // 30 frames of continuation: 0.5 s and 1.0 s
    EXPECT_EQ(res.steps, 50);
    // The same seed gives the same file contents.
    r = run(d, "predict --model " + model + " " + d.file("in.npy") + " --reps 3 --seed 4 --out " + d.file("r2.npz"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(read_results(d.file("r2.npz")).pred_xyz, res.pred_xyz);

    // By default every future starts from the observed prefix; --reconstructed-prefix keeps the
    // model's own first P frames (upstream) and leaves the rest of the sample unchanged.
    EXPECT_EQ(res.prefix_source, "observed");
    const size_t PF = size_t(50) * 263, NF = size_t(196) * 263;
    for (int k = 0; k < 3; ++k)
        EXPECT_TRUE(std::equal(f.begin(), f.begin() + PF, res.pred_features.begin() + k * NF)) << "rep " << k;
    EXPECT_EQ(max_abs(res.unc_md.data(), size_t(50) * 22), 0.0f) << "no spread over observed frames";
    r = run(d, "predict --model " + model + " " + d.file("in.npy") + " --reps 3 --seed 4 --text 'a person walks' --reconstructed-prefix --out " + d.file("r3.npz"));
    ASSERT_EQ(r.code, 0) << r.err;
    prediction_results rec = read_results(d.file("r3.npz"));
    EXPECT_EQ(rec.prefix_source, "reconstructed");
    EXPECT_GT(max_abs_diff(rec.pred_features.data(), f.data(), PF), 1e-3f) << "the model's reconstruction is not the input";
    // The joined future is shifted over its first 40 frames (--prefix-fade) and is the sample's own after them.
    const size_t FADED = size_t(50 + 40) * 263;
    EXPECT_TRUE(std::equal(rec.pred_features.begin() + FADED, rec.pred_features.begin() + NF, res.pred_features.begin() + FADED));
    EXPECT_FALSE(std::equal(rec.pred_features.begin() + PF, rec.pred_features.begin() + FADED, res.pred_features.begin() + PF));
    r = run(d, "predict --model " + model + " " + d.file("in.npy") + " --reps 3 --seed 4 --text 'a person walks' --prefix-fade 0 --out " + d.file("r4.npz"));
    ASSERT_EQ(r.code, 0) << r.err;
    const prediction_results unshifted = read_results(d.file("r4.npz"));
    EXPECT_EQ(unshifted.prefix_fade_frames, 0);
    EXPECT_EQ(res.prefix_fade_frames, 40);
    for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(std::equal(rec.pred_features.begin() + k * NF + PF, rec.pred_features.begin() + (k + 1) * NF,
                               unshifted.pred_features.begin() + k * NF + PF)) << "--prefix-fade 0: the future as sampled, rep " << k;
        EXPECT_TRUE(std::equal(f.begin(), f.begin() + PF, unshifted.pred_features.begin() + k * NF)) << "rep " << k;
    }
    r = run(d, "predict --model " + model + " " + d.file("in.npy") + " --reconstructed-prefix --prefix-fade 10 --out " + d.file("r5.npz"));
    EXPECT_EQ(r.code, 2) << "--prefix-fade joins the observed prefix, which --reconstructed-prefix drops";
    r = run(d, "info " + model);
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("learned"), std::string::npos) << r.out;
}

TEST(Cli, PredictBadInputs) {
    temp_dir d;
    const std::string model = fixture("tiny_hml.model.safetensors");
    const std::string out = d.file("r.npz");
    auto f = input_features(80);

    write_npy(d.file("shape.npy"), {80, 131}, f.data());
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("shape.npy") + " --out " + out), {"shape.npy", "[80, 131]", "263"}, out);

    write_npy(d.file("short.npy"), {30, 263}, f.data());
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("short.npy") + " --out " + out), {"short.npy", "30 frames", "50-frame prefix"},
                         out);

    auto nan = f;
    nan[size_t(12) * 263 + 7] = std::nanf("");
    write_npy(d.file("nan.npy"), {80, 263}, nan.data());
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("nan.npy") + " --out " + out), {"nan.npy", "NaN", "frame 12", "feature 7"}, out);

    write_bytes(d.file("motion.txt"), "1 2 3\n");
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("motion.txt") + " --out " + out), {"motion.txt", "unknown input type"}, out);

    write_npy(d.file("in.npy"), {80, 263}, f.data());
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("in.npy") + " --out /nonexistent-dir/r.npz"), {"/nonexistent-dir/r.npz", "cannot write"},
                         out);

    expect_clean_failure(d, run(d, "predict --model " + d.file("missing.safetensors") + " " + d.file("in.npy") + " --out " + out), {"missing.safetensors"}, out);

    const std::string bytes = read_bytes(model);
    write_bytes(d.file("cut.safetensors"), bytes.substr(0, bytes.size() / 3));
    expect_clean_failure(d, run(d, "predict --model " + d.file("cut.safetensors") + " " + d.file("in.npy") + " --out " + out), {"cut.safetensors"}, out);

    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("in.npy") + " --reps zero --out " + out), {"--reps", "not an integer"}, out, 2);

    write_bytes(d.file("junk.npy"), "garbage");
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("junk.npy") + " --out " + out), {"junk.npy"}, out);

    // A mistyped option is refused, never ignored.
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("in.npy") + " --rep 3 --out " + out), {"unknown option --rep", "mdmp predict --help"}, out, 2);
}

TEST(Cli, HelpPerCommand) {
    temp_dir d;
    for (const char * cmd : {"predict", "sample", "convert", "info"}) {
        run_result r = run(d, std::string(cmd) + " --help");
        EXPECT_EQ(r.code, 0) << cmd << ": " << r.err;
        EXPECT_EQ(r.out.rfind(std::string("usage: mdmp ") + cmd, 0), 0u) << r.out;
    }
    run_result r = run(d, "predict -h");
    EXPECT_NE(r.out.find("--model"), std::string::npos);
    EXPECT_NE(r.out.find("built-in model"), std::string::npos);
}

namespace {

npy_array read_back(const std::string & path) { return read_npy(path); }

std::vector<std::string> command_names(const temp_dir & d) {
    // The commands as `mdmp help` lists them (render only in builds with the renderer).
    const run_result r = run(d, "help");
    std::vector<std::string> names;
    std::istringstream in(r.out.substr(r.out.find("commands:\n") + 10));
    for (std::string line; std::getline(in, line) && line.rfind("  ", 0) == 0;) names.push_back(line.substr(2, line.find(' ', 2) - 2));
    return names;
}

} // namespace

// features -> positions -> BVH -> positions -> features: frame counts and shapes survive, and the
// positions come back from the BVH.
TEST(Cli, ConvertMeshWritesGltfAndObjFrames) {
    temp_dir d;
    auto f = input_features(30);
    write_npy(d.file("f.npy"), {30, 263}, f.data());
    run_result r = run(d, "convert " + d.file("f.npy") + " " + d.file("b.glb") + " --mesh --body-model procedural");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("skinned to 22 joints, 30 frames at 20 fps (glTF 2.0)"), std::string::npos) << r.out;
    EXPECT_EQ(read_bytes(d.file("b.glb")).substr(0, 4), "glTF");
    r = run(d, "convert " + d.file("f.npy") + " " + d.file("obj/b_%03d.obj") + " --mesh --body-model procedural");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(d.file("obj/b_029.obj")));
    EXPECT_FALSE(std::filesystem::exists(d.file("obj/b_030.obj")));
    r = run(d, "convert " + d.file("f.npy") + " " + d.file("b.obj") + " --mesh");
    EXPECT_EQ(r.code, 2) << r.err;
    r = run(d, "convert " + d.file("f.npy") + " " + d.file("p.npy") + " --body-model procedural");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--body-model: applies to --mesh only"), std::string::npos) << r.err;
}

TEST(Cli, ConvertRoundTrip) {
    temp_dir d;
    auto f = input_features(80);
    write_npy(d.file("f.npy"), {80, 263}, f.data());
    run_result r = run(d, "convert " + d.file("f.npy") + " " + d.file("p.npy"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("80 frames of 22-joint positions at 20 fps"), std::string::npos) << r.out;
    const npy_array p = read_back(d.file("p.npy"));
    EXPECT_EQ(p.shape, (std::vector<int64_t>{80, 22, 3}));

    r = run(d, "convert " + d.file("p.npy") + " " + d.file("m.bvh"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("80 frames of the 22-joint SMPL skeleton at 20 fps"), std::string::npos) << r.out;
    r = run(d, "info " + d.file("m.bvh"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("frames       80 at 20 fps (4.00 s)"), std::string::npos) << r.out;

    r = run(d, "convert " + d.file("m.bvh") + " " + d.file("p2.npy"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("note: "), std::string::npos) << "the joint map used is reported: " << r.err;
    const npy_array p2 = read_back(d.file("p2.npy"));
    ASSERT_EQ(p2.shape, p.shape);
    EXPECT_LT(max_abs_diff(p.data.data(), p2.data.data(), p.data.size()), 0.05f) << "metres";

    r = run(d, "convert " + d.file("m.bvh") + " " + d.file("f2.npy") + " --to features");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(read_back(d.file("f2.npy")).shape, (std::vector<int64_t>{79, 263})) << "features lose one frame (velocities)";

    r = run(d, "convert " + d.file("m.bvh") + " " + d.file("cut.npy") + " --start 1 --duration 2");
    ASSERT_EQ(r.code, 0) << r.err;
    const npy_array cut = read_back(d.file("cut.npy"));
    ASSERT_EQ(cut.shape, (std::vector<int64_t>{40, 22, 3}));
    EXPECT_EQ(std::vector<float>(p2.data.begin() + 20 * 66, p2.data.begin() + 60 * 66), cut.data) << "frames 20..59";
}

TEST(Cli, InfoDescribesEveryKind) {
    temp_dir d;
    const std::string model = fixture("tiny_hml.model.safetensors");
    auto f = input_features(80);
    write_npy(d.file("f.npy"), {80, 263}, f.data());
    run_result r = run(d, "info " + model);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("motion       hml_vec, 263 features x 196 frames at 20 fps, prefix 50 frames (2.50 s)"), std::string::npos) << r.out;
    r = run(d, "info builtin");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("model        builtin  mdmp-cmu22-small"), std::string::npos) << r.out;
    r = run(d, "info " + d.file("f.npy"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("HumanML3D features [80, 263] (<f4), 4.00 s at 20 fps"), std::string::npos) << r.out;
    ASSERT_EQ(run(d, "convert " + d.file("f.npy") + " " + d.file("m.bvh")).code, 0);
    r = run(d, "info " + d.file("m.bvh"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("BVH, 22 joints"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("joint map    smpl22"), std::string::npos) << r.out;
    r = run(d, "predict --model " + model + " " + d.file("f.npy") + " --reps 2 --seed 5 --quiet --out " + d.file("r.npz"));
    ASSERT_EQ(r.code, 0) << r.err;
    r = run(d, "info " + d.file("r.npz"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("predictions  2 repetitions x 196 frames at 20 fps (9.8 s), observed prefix 50 frames"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("ground truth 80 frames"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(seed 5)"), std::string::npos) << r.out;
    // A missing or damaged input: one line naming the file, exit 1.
    write_bytes(d.file("junk.npy"), "garbage");
    for (const std::string & bad : {d.file("missing.safetensors"), d.file("junk.npy"), d.file("missing.npz")}) {
        r = run(d, "info " + bad);
        EXPECT_EQ(r.code, 1) << bad;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_NE(r.err.find("mdmp info: error: " + bad), std::string::npos) << r.err;
    }
}

TEST(Cli, SampleOnFixtureModel) {
    temp_dir d;
    const std::string model = fixture("tiny_hml.model.safetensors");
    auto f = input_features(80);
    write_npy(d.file("f.npy"), {80, 263}, f.data());
    const std::string base = "sample --model " + model + " --motion " + d.file("f.npy") + " --reps 2 --quiet";
    run_result r = run(d, base + " --seed 3 --out " + d.file("a.npy"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("sampled 2 repetitions x 50 steps"), std::string::npos) << r.err;
    const npy_array a = read_back(d.file("a.npy"));
    ASSERT_EQ(a.shape, (std::vector<int64_t>{2, 196, 263}));
    for (float x : a.data) ASSERT_TRUE(std::isfinite(x));
    ASSERT_EQ(run(d, base + " --seed 3 --out " + d.file("b.npy")).code, 0);
    EXPECT_EQ(read_back(d.file("b.npy")).data, a.data) << "same seed, same samples";
    ASSERT_EQ(run(d, base + " --seed 4 --out " + d.file("c.npy")).code, 0);
    EXPECT_GT(max_abs_diff(read_back(d.file("c.npy")).data.data(), a.data.data(), a.data.size()), 1e-3f) << "another seed, other samples";
    expect_clean_failure(d, run(d, "sample --model " + model + " --out " + d.file("x.npy")), {"--motion FEATURES.npy is required"}, d.file("x.npy"), 2);
}

TEST(Cli, UsageErrorsExitWithTwo) {
    temp_dir d;
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"bogus", "unknown command 'bogus'"},
        {"help bogus", "unknown command 'bogus'"},
        {"info --bogus x.npz", "unknown option --bogus (see 'mdmp info --help')"},
        {"info", "missing MODEL.safetensors"},
        {"info a.npz b.npz", "unexpected argument 'b.npz'"},
        {"predict x.npy --reps", "--reps: needs a value"},
        {"predict x.npy --reps many", "--reps: 'many' is not an integer"},
        {"predict x.npy --reps 0", "--reps: must be in 1..1000 (got 0)"},
        {"predict x.npy --guidance -1", "--guidance: must be >= 0 (got -1)"},
        {"predict x.npy --guidance 2.5x", "--guidance: '2.5x' is not a number"},
        {"predict", "give the input once"},
        {"convert a.npy b.npy --to mesh", "--to: 'mesh' is not one of positions, features, bvh"},
        {"convert a.npy", "missing IN.{bvh,npy,npz} OUT.{npy,bvh,glb}"},
        {"convert a.npy b.png", "does not match --to positions"},
        {"sample --quiet=1", "--quiet: takes no value"},
    };
    for (const auto & [args, fragment] : cases) {
        const run_result r = run(d, args);
        EXPECT_EQ(r.code, 2) << args << ": " << r.err;
        EXPECT_NE(r.err.find(fragment), std::string::npos) << args << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
        EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
    }
    const run_result none = run(d, "");
    EXPECT_EQ(none.code, 2);
    EXPECT_EQ(none.err.rfind("usage: mdmp COMMAND", 0), 0u) << none.err;
}

TEST(Cli, Version) {
    temp_dir d;
    const run_result r = run(d, "--version");
    EXPECT_EQ(r.code, 0);
    EXPECT_EQ(r.out.rfind(std::string("mdmp ") + MDMP_VERSION + " (OpenBLAS core ", 0), 0u) << r.out;
    EXPECT_EQ(r.out.substr(r.out.size() - 2), ")\n") << r.out;
}

// `mdmp help COMMAND` is `mdmp COMMAND --help`, and docs/cli.md holds every command's usage text verbatim,
// so the document and the binary agree.
TEST(Cli, HelpCommandMatchesDocs) {
    temp_dir d;
    const std::string doc = read_bytes(std::string(MDMP_ASSETS_DIR) + "/../docs/cli.md");
    ASSERT_FALSE(doc.empty());
    const std::vector<std::string> names = command_names(d);
    for (const char * must : {"info", "convert", "predict", "sample", "help"})
        EXPECT_NE(std::find(names.begin(), names.end(), must), names.end()) << must;
    for (const auto & name : names) {
        const run_result a = run(d, "help " + name), b = run(d, name + " --help");
        EXPECT_EQ(a.code, 0) << name;
        EXPECT_EQ(b.code, 0) << name;
        EXPECT_EQ(a.out, b.out) << name;
        EXPECT_EQ(a.out.rfind("usage: mdmp " + name, 0), 0u) << a.out;
        EXPECT_NE(doc.find(a.out), std::string::npos) << "docs/cli.md lacks the current usage text of " << name << ":\n" << a.out;
    }
}

// An option that does not apply to the input is refused (not ignored), naming it; no output is left.
TEST(Cli, OptionThatDoesNotApplyIsRefused) {
    temp_dir d;
    const std::string model = fixture("tiny_hml.model.safetensors");
    auto f = input_features(80);
    write_npy(d.file("f.npy"), {80, 263}, f.data());
    ASSERT_EQ(run(d, "convert " + d.file("f.npy") + " " + d.file("p.npy")).code, 0);
    ASSERT_EQ(run(d, "convert " + d.file("f.npy") + " " + d.file("m.bvh")).code, 0);
    write_bytes(d.file("m.json"), "{}");
    struct refusal {
        std::string args, option, out;
    };
    const std::vector<refusal> cases = {
        {"predict --model " + model + " " + d.file("f.npy") + " --start 1 --out " + d.file("r.npz"), "start", d.file("r.npz")},
        {"convert " + d.file("p.npy") + " " + d.file("y.npy") + " --map " + d.file("m.json"), "map", d.file("y.npy")},
        {"convert " + d.file("m.bvh") + " " + d.file("y.npy") + " --rep 1", "rep", d.file("y.npy")},
        {"convert " + d.file("m.bvh") + " " + d.file("y.npy") + " --gt", "gt", d.file("y.npy")},
        {"convert " + d.file("f.npy") + " " + d.file("y.npy") + " --start 0.5", "start", d.file("y.npy")},
    };
    for (const auto & c : cases) {
        const run_result r = run(d, c.args);
        EXPECT_NE(r.code, 0) << c.args;
        EXPECT_NE(r.err.find(c.option), std::string::npos) << c.args << ": " << r.err;
        EXPECT_NE(r.err.find("does not apply"), std::string::npos) << c.args << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_FALSE(std::filesystem::exists(c.out)) << c.out;
    }
    // Refused by the command line itself: --uniform-skeleton only makes features.
    expect_clean_failure(d, run(d, "convert " + d.file("p.npy") + " " + d.file("z.npy") + " --uniform-skeleton"), {"--uniform-skeleton", "--to features"},
                         d.file("z.npy"), 2);
}
