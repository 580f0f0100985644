// The mdmp command line end to end: a prediction on the small HumanML3D fixture model, and bad inputs
// that must give one clear line, a non-zero exit and no output file.
#include "engine/formats/npy.h"
#include "engine/prediction/results.h"
#include "test-util.h"

#include <sys/wait.h>

using namespace mdmp;
using namespace mdmp::test;

namespace {

struct run_result {
    int code;
    std::string out, err;
};

run_result run(const temp_dir & d, const std::string & args) {
    const std::string cmd = std::string(MDMP_BINARY) + " " + args + " >" + d.file("stdout") + " 2>" + d.file("stderr") + " </dev/null";
    const int st = std::system(cmd.c_str());
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, read_bytes(d.file("stdout")), read_bytes(d.file("stderr"))};
}

std::vector<float> input_features(int frames) {
    safetensors_file g(fixture("tiny_hml.golden.safetensors"));
    auto in = g.f32("input_features");
    return std::vector<float>(in.begin(), in.begin() + size_t(frames) * 263);
}

void expect_clean_failure(const temp_dir & d, const run_result & r, const std::vector<std::string> & fragments, const std::string & out_file) {
    EXPECT_EQ(r.code, 1) << r.err;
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
    EXPECT_TRUE(std::equal(rec.pred_features.begin() + PF, rec.pred_features.begin() + NF, res.pred_features.begin() + PF));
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

    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("in.npy") + " --reps zero --out " + out), {"--reps", "not an integer"}, out);

    write_bytes(d.file("junk.npy"), "garbage");
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("junk.npy") + " --out " + out), {"junk.npy"}, out);

    // A mistyped option is refused, never ignored.
    expect_clean_failure(d, run(d, "predict --model " + model + " " + d.file("in.npy") + " --rep 3 --out " + out), {"unknown option --rep", "mdmp predict --help"}, out);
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
