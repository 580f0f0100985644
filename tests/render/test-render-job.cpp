// One render job (render/render-job.h): the command line and JSON fill the same job with the same checks,
// JSON errors name the pointer, and run_render_job writes the same still as `mdmp render --still`.
#include "render/render-job.h"
#include "tests/render/render-test-util.h"

#include <nlohmann/json.hpp>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;
using json = nlohmann::json;

namespace {

render_job from_cli(const std::vector<std::string> & args) { return job_from_options(parse_options(render_job_options(), args)); }
render_job from_json(const json & j) { return job_from_options(options_from_json(render_job_options(), j, "")); }

// Every field of the job, field by field (render_job has no operator==).
void expect_same_job(const render_job & a, const render_job & b) {
    EXPECT_EQ(a.input, b.input);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.msaa, b.msaa);
    EXPECT_EQ(a.fxaa, b.fxaa);
    EXPECT_EQ(a.fps, b.fps);
    EXPECT_EQ(a.png_dir, b.png_dir);
    EXPECT_EQ(a.video, b.video);
    EXPECT_EQ(a.still, b.still);
    EXPECT_EQ(a.strip, b.strip);
    EXPECT_EQ(a.image, b.image);
    EXPECT_EQ(a.egl.platform, b.egl.platform);
    EXPECT_EQ(a.egl.device, b.egl.device);
    EXPECT_EQ(a.egl.api, b.egl.api);
    EXPECT_EQ(a.egl.verbose, b.egl.verbose);
    const scene_options &s = a.scene, &t = b.scene;
    EXPECT_EQ(s.width, t.width);
    EXPECT_EQ(s.height, t.height);
    EXPECT_EQ(s.camera, t.camera);
    EXPECT_EQ(s.zones, t.zones);
    EXPECT_EQ(s.zone_scale, t.zone_scale);
    EXPECT_EQ(s.zone_joints, t.zone_joints);
    EXPECT_EQ(s.rep, t.rep);
    EXPECT_EQ(s.show_reps, t.show_reps);
    EXPECT_EQ(s.show_gt, t.show_gt);
    EXPECT_EQ(s.trails, t.trails);
    EXPECT_EQ(s.highlight_outside, t.highlight_outside);
    EXPECT_EQ(s.ghosts, t.ghosts);
    EXPECT_EQ(s.ghost_step, t.ghost_step);
    EXPECT_EQ(s.text, t.text);
}

template <typename Fn>
std::string usage_message(Fn && fn) {
    try {
        fn();
    } catch (const usage_error & e) {
        return e.what();
    } catch (const mdmp::error & e) {
        return std::string("(not a usage error) ") + e.what();
    }
    return "(no error)";
}

} // namespace

TEST(RenderJob, CommandLineAndJsonGiveTheSameJob) {
    // Every kind of option, none at its default.
    const render_job cli = from_cli({"runs/r.npz", "--out", "frames", "--video", "v.mp4", "--width", "320", "--height", "200", "--fps", "12.5",
                                     "--msaa", "8", "--fxaa", "on", "--camera", "side", "--zones", "denoising", "--zone-scale", "1.5", "--zone-joints", "0,15,21",
                                     "--rep", "2", "--ghosts", "3", "--no-reps", "--no-gt", "--no-trails", "--no-text", "--no-outside",
                                     "--egl-platform", "surfaceless", "--egl-device", "1", "--gl-api", "gles", "--verbose"});
    const render_job js = from_json(json::parse(R"({"input": "runs/r.npz", "out": "frames", "video": "v.mp4", "width": 320, "height": 200,
        "fps": 12.5, "msaa": "8", "fxaa": "on", "camera": "side", "zones": "denoising", "zone-scale": 1.5, "zone-joints": [0, 15, 21], "rep": 2,
        "ghosts": 3, "no-reps": true, "no-gt": true, "no-trails": true, "no-text": true, "no-outside": true,
        "egl-platform": "surfaceless", "egl-device": 1, "gl-api": "gles", "verbose": true})"));
    expect_same_job(cli, js);
    // The values themselves, so two equally wrong parsers cannot pass.
    EXPECT_EQ(cli.input, "runs/r.npz");
    EXPECT_EQ(cli.png_dir, "frames");
    EXPECT_EQ(cli.width, 320);
    EXPECT_EQ(cli.scene.width, 320);
    EXPECT_EQ(cli.scene.height, 200);
    EXPECT_EQ(cli.msaa, 8);
    EXPECT_EQ(cli.fxaa, 1);
    EXPECT_FLOAT_EQ(cli.fps, 12.5f);
    EXPECT_EQ(cli.scene.camera, camera_mode::side);
    EXPECT_EQ(cli.scene.zones, zone_stat::denoising);
    EXPECT_FLOAT_EQ(cli.scene.zone_scale, 1.5f);
    EXPECT_EQ(cli.scene.zone_joints, (std::vector<int>{0, 15, 21}));
    EXPECT_EQ(cli.scene.rep, 2);
    EXPECT_FALSE(cli.scene.show_reps || cli.scene.show_gt || cli.scene.trails || cli.scene.text || cli.scene.highlight_outside);
    EXPECT_EQ(cli.egl.device, 1);
    EXPECT_TRUE(cli.egl.verbose);
    EXPECT_EQ(cli.still, -1);
    EXPECT_TRUE(cli.image.empty());

    // Defaults: the same from both, and those of render_job and scene_options.
    const render_job dc = from_cli({"r.npz", "--still", "6"}), dj = from_json({{"input", "r.npz"}, {"still", 6}});
    expect_same_job(dc, dj);
    const render_job plain;
    const scene_options so;
    EXPECT_EQ(dc.width, plain.width);
    EXPECT_EQ(dc.height, plain.height);
    EXPECT_EQ(dc.msaa, -1) << "auto";
    EXPECT_EQ(dc.fxaa, -1) << "auto";
    EXPECT_EQ(from_cli({"r.npz", "--still", "1", "--fxaa", "off"}).fxaa, 0);
    EXPECT_EQ(dc.fps, 0.0f) << "the results' rate";
    EXPECT_EQ(dc.scene.camera, so.camera);
    EXPECT_EQ(dc.scene.zones, so.zones);
    EXPECT_EQ(dc.scene.zone_scale, so.zone_scale);
    EXPECT_TRUE(dc.scene.zone_joints.empty());
    EXPECT_EQ(dc.scene.rep, -1);
    EXPECT_EQ(dc.image, "r_frame006.png") << "a still is named after the results by default";
    // JSON false flags are as if absent.
    expect_same_job(from_json({{"input", "r.npz"}, {"still", 6}, {"no-gt", false}}), dc);
    // A strip's default name, beside the results.
    EXPECT_EQ(from_json({{"input", "a/b/r.npz"}, {"strip", 8}}).image, "a/b/r_strip.png");
}

TEST(RenderJob, JsonErrorsNameThePointer) {
    auto msg = [](const json & j) { return usage_message([&] { options_from_json(render_job_options(), j, ""); }); };
    EXPECT_EQ(msg({{"input", "r.npz"}, {"zone-scale", 0}}).rfind("/zone-scale: must be > 0", 0), 0u) << msg({{"input", "r.npz"}, {"zone-scale", 0}});
    EXPECT_NE(msg({{"input", "r.npz"}, {"width", 8}}).find("/width: must be in 16..8192 (got 8)"), std::string::npos) << msg({{"input", "r.npz"}, {"width", 8}});
    EXPECT_NE(msg({{"input", "r.npz"}, {"width", 320.5}}).find("/width: must be an integer"), std::string::npos);
    EXPECT_NE(msg({{"input", "r.npz"}, {"zone-joints", {0, 22}}}).find("/zone-joints"), std::string::npos);
    EXPECT_NE(msg({{"input", "r.npz"}, {"no-gt", 1}}).find("/no-gt: must be true or false"), std::string::npos);
    EXPECT_NE(msg({{"input", "r.npz"}, {"gl-api", "vulkan"}}).find("/gl-api"), std::string::npos);
    EXPECT_NE(msg({{"input", "r.npz"}, {"zoom", 2}}).find("/zoom: unknown key"), std::string::npos);
    EXPECT_NE(msg({{"still", 1}}).find("missing key \"input\""), std::string::npos) << msg({{"still", 1}});
    // Under a pointer of the caller's (a job inside a larger script).
    const std::string nested = usage_message([] { options_from_json(render_job_options(), {{"input", "r.npz"}, {"zone-scale", -1}}, "/jobs/2"); });
    EXPECT_EQ(nested.rfind("/jobs/2/zone-scale: must be > 0", 0), 0u) << nested;
    // The command line names the option instead.
    const std::string cli = usage_message([] { from_cli({"r.npz", "--zone-scale", "0", "--still", "0"}); });
    EXPECT_NE(cli.find("--zone-scale: must be > 0"), std::string::npos) << cli;
}

TEST(RenderJob, ChecksThatNeedNoFileComeFirst) {
    auto msg = [](const std::vector<std::string> & a) { return usage_message([&] { from_cli(a); }); };
    EXPECT_NE(msg({"r.npz"}).find("nothing to render"), std::string::npos) << msg({"r.npz"});
    EXPECT_NE(msg({"r.npz", "--still", "1", "--strip", "4"}).find("--still and --strip"), std::string::npos);
    EXPECT_NE(msg({"r.npz", "--video", "v.avi"}).find("--video v.avi: the file name must end in .mp4"), std::string::npos);
    EXPECT_NE(msg({"r.npz", "--still", "1", "--out", "x.jpg"}).find("--out x.jpg"), std::string::npos);
    for (const char * bad : {"3", "32", "-1", "four"})
        EXPECT_NE(msg({"r.npz", "--still", "1", "--msaa", bad}).find("--msaa"), std::string::npos) << bad;
    for (const char * ok : {"0", "1", "2", "16"}) EXPECT_EQ(from_cli({"r.npz", "--still", "1", "--msaa", ok}).msaa, std::stoi(ok));
    EXPECT_NE(msg({"r.npz", "--still", "1", "--camera", "fish-eye"}).find("known cameras"), std::string::npos);
    EXPECT_NE(msg({"r.npz", "--still", "1", "--fxaa", "yes"}).find("--fxaa"), std::string::npos) << msg({"r.npz", "--still", "1", "--fxaa", "yes"});
}

TEST_F(Render, SequencesOnASoftwareRendererGetFxaaInsteadOfMultisampling) {
    const std::string npz = out_dir() + "/auto-aa.npz", dir = out_dir() + "/auto-aa";
    fs::remove_all(dir);
    write_results(npz, small_results(6, 2, 2));
    for (const char * fxaa : {"auto", "off"}) {
        render_setup setup;
        run_render_job(from_cli({npz, "--out", dir, "--width", "160", "--height", "90", "--fxaa", fxaa}), {.on_setup = [&](const render_setup & r) { setup = r; }, .on_frame = {}});
        if (ctx_.info().software) {
            EXPECT_EQ(setup.msaa, 1) << fxaa;
            EXPECT_EQ(setup.fxaa, std::string(fxaa) == "auto") << fxaa;
        } else {
            EXPECT_EQ(setup.msaa, std::min(4, ctx_.info().max_samples)) << "a GPU keeps 4 samples";
            EXPECT_FALSE(setup.fxaa);
        }
    }
    render_setup setup;
    run_render_job(from_cli({npz, "--out", dir, "--width", "160", "--height", "90", "--msaa", "2"}), {.on_setup = [&](const render_setup & r) { setup = r; }, .on_frame = {}});
    EXPECT_FALSE(setup.fxaa) << "an explicit --msaa turns the automatic FXAA off";
}

TEST_F(Render, RenderJobStillEqualsTheCliStill) {
    ctx_ = egl_context(); // the job and the CLI make their own contexts
    const std::string npz = out_dir() + "/job.npz", via_job = out_dir() + "/job-still.png", via_cli = out_dir() + "/job-cli-still.png";
    write_results(npz, small_results(10, 3, 4));
    fs::remove(via_job);
    fs::remove(via_cli);
    const std::vector<std::string> args{npz, "--still", "6", "--width", "160", "--height", "90", "--camera", "follow", "--ghosts", "2"};
    std::vector<std::string> job_args = args;
    job_args.insert(job_args.end(), {"--out", via_job});
    int frames_seen = 0;
    render_setup setup;
    const render_summary s = run_render_job(from_cli(job_args), {.on_setup = [&](const render_setup & r) { setup = r; },
                                                                 .on_frame = [&](int, int) { ++frames_seen; }});
    EXPECT_EQ(s.image, via_job);
    EXPECT_EQ(s.image_what, "frame 6");
    EXPECT_EQ(s.frames, 0) << "a still renders no sequence";
    EXPECT_EQ(frames_seen, 0);
    EXPECT_EQ(setup.width, 160);
    EXPECT_EQ(setup.msaa, 4) << "single images keep 4 samples";
    EXPECT_FALSE(setup.fxaa);
    int rc = 0;
    std::string cli_args;
    for (const auto & a : args) cli_args += a + " ";
    const std::string log = run_cli(cli_args + "--out " + via_cli, rc);
    ASSERT_EQ(rc, 0) << log;
    std::ifstream a(via_job, std::ios::binary), b(via_cli, std::ios::binary);
    const std::string ba((std::istreambuf_iterator<char>(a)), {}), bb((std::istreambuf_iterator<char>(b)), {});
    EXPECT_GT(ba.size(), 1000u);
    EXPECT_EQ(ba, bb) << "run_render_job and `mdmp render` wrote different PNGs";
    // A still past the clip fails before any GL work, naming the range.
    std::vector<std::string> late = job_args;
    late[2] = "10";
    try {
        run_render_job(from_cli(late));
        ADD_FAILURE() << "--still 10 of a 10-frame clip was accepted";
    } catch (const mdmp::error & e) {
        EXPECT_NE(std::string(e.what()).find("--still 10: the clip has frames 0..9"), std::string::npos) << e.what();
    }
}
