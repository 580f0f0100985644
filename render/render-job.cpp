#include "render/render-job.h"

#include "engine/core/atomic-file.h"
#include "engine/body/rig-loader.h"
#include "engine/core/error.h"
#include "engine/evaluation/calibration.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/results.h"
#include "render/frame-loop.h"
#include "render/frame-writer.h"
#include "render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <memory>
#include <thread>
#include <vector>

namespace mdmp::render {

namespace {

constexpr int max_msaa = 16;
constexpr int auto_msaa = 4, auto_msaa_software_sequence = 1;

bool ends_with(const std::string & s, const char * suffix) {
    const std::string x = suffix;
    return s.size() >= x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
}

option_table make_table() {
    using t = option_type;
    option_table tb;
    tb.command = "render";
    tb.args = "RESULTS.npz";
    tb.min_args = tb.max_args = 1;
    tb.json_args = {"input"};
    tb.summary = "renders a results file headlessly (EGL): a PNG sequence, an MP4, a still or a keyframe strip";
    tb.options = {
        {.name = "out", .type = t::string, .value_name = "DIR|FILE.png", .help = "PNG sequence DIR/frame_00000.png ... (or the PNG file of --still/--strip)"},
        {.name = "video", .type = t::string, .value_name = "FILE.mp4", .help = "MP4, H.264 (avc1; mp4v when no H.264 encoder), odd sizes padded to even"},
        {.name = "video-preset", .type = t::choice, .default_text = "ultrafast", .choices = "ultrafast|superfast|veryfast|faster|fast|medium|slow",
         .help = "x264's speed against file size: ultrafast encodes fastest, medium makes files about half as large"},
        {.name = "still", .type = t::integer, .min = 0, .value_name = "FRAME", .help = "one frame as a PNG (--out FILE.png, default RESULTS_frameFRAME.png)"},
        {.name = "strip", .type = t::integer, .min = 1, .max = 1000, .value_name = "N", .help = "N keyframes in one PNG (--out FILE.png, default RESULTS_strip.png)"},
        {.name = "width", .type = t::integer, .default_text = "1280", .min = min_image_size, .max = max_image_size, .value_name = "W", .help = "image width, pixels"},
        {.name = "height", .type = t::integer, .default_text = "720", .min = min_image_size, .max = max_image_size, .value_name = "H", .help = "image height, pixels"},
        {.name = "fps", .type = t::number, .min = 0, .min_exclusive = true, .value_name = "F", .help = "video frame rate", .default_help = "the results' rate"},
        {.name = "msaa", .type = t::string, .default_text = "auto", .value_name = "auto|N",
         .help = "samples per pixel (0, 1, 2, 4, 8, 16); auto: 4, but 1 + FXAA for sequences and videos on a software renderer"},
        {.name = "fxaa", .type = t::choice, .choices = "auto|on|off", .help = "post-process antialiasing of edges (FXAA), cheap on a software renderer",
         .default_help = "auto: with the auto MSAA's choice"},
        {.name = "camera", .type = t::string, .default_text = "three-quarter", .value_name = "front|side|top|three-quarter|follow|orbit", .help = "camera"},
        {.name = "zones", .type = t::string, .default_text = "mode_divergence", .value_name = "mode_divergence|denoising|predicted_variance|none",
         .help = "the uncertainty drawn as presence zones"},
        {.name = "zone-scale", .type = t::number, .default_text = "2", .min = 0, .min_exclusive = true, .value_name = "K", .help = "zone radius in standard deviations"},
        {.name = "calibration", .type = t::string, .value_name = "FILE.json", .help = "calibrated zones instead of K·σ (mdmp eval --calibrate, docs/evaluation.md)"},
        {.name = "zone-joints", .type = t::int_list, .min = 0, .max = skeleton::n_joints - 1, .value_name = "J,J,...", .help = "joints with zones",
         .default_help = "15,20,21,10,11,0: head, wrists, feet, pelvis"},
        {.name = "rep", .type = t::integer, .min = 0, .value_name = "R", .help = "highlight repetition R", .default_help = "the mean of the repetitions"},
        {.name = "ghosts", .type = t::integer, .default_text = "0", .min = 0, .max = max_ghosts, .value_name = "N", .help = "earlier poses drawn paler (stop-motion look)"},
        {.name = "body", .type = t::choice, .default_text = "skeleton", .choices = "skeleton|mesh|both",
         .help = "draw each track as a skeleton, a skinned body mesh or both"},
        {.name = "body-model", .type = t::string, .value_name = "PATH|procedural",
         .help = "the body: a rigged mesh with a skin (glTF, FBX, X, DAE, ...) or the procedural body",
         .default_help = "BCN_Epileptic.X of assimp-testmodels, else procedural"},
        {.name = "bone-map", .type = t::string, .value_name = "MAP.json", .help = "the rig's bones at the 22 joints (docs/bodies.md)",
         .default_help = "a built-in map that fits"},
        {.name = "body-alpha", .type = t::number, .min = 0, .max = 1, .value_name = "A", .help = "the bodies' opacity (< 1: translucent)",
         .default_help = "1 for mesh, 0.45 for both"},
        {.name = "body-reps", .type = t::choice, .default_text = "mean", .choices = "mean|all",
         .help = "a body for the highlighted track only, or a faint one for every repetition too"},
        {.name = "no-reps", .help = "hide the faint repetitions"},
        {.name = "no-gt", .help = "hide the ground truth"},
        {.name = "no-trails", .help = "hide the root trajectories on the floor"},
        {.name = "no-text", .help = "no overlays (title, time, phase, legend, MPJPE)"},
        {.name = "no-outside", .help = "do not turn a zone red when the ground truth leaves it"},
        {.name = "egl-platform", .type = t::choice, .choices = "device|surfaceless|gbm|default", .help = "EGL platform", .default_help = "auto, or $MDMP_EGL_PLATFORM"},
        {.name = "egl-device", .type = t::integer, .min = 0, .value_name = "I", .help = "EGL device index", .default_help = "auto, or $MDMP_EGL_DEVICE"},
        {.name = "gl-api", .type = t::choice, .choices = "gl|gles", .help = "OpenGL or OpenGL ES", .default_help = "GL core, then GLES"},
        {.name = "quiet", .help = "print nothing but errors"},
        {.name = "verbose", .help = "log every EGL attempt"},
    };
    return tb;
}

} // namespace

const option_table & render_job_options() {
    static const option_table table = make_table();
    return table;
}

render_job job_from_options(const option_values & v) {
    render_job j;
    j.input = v.args.at(0);
    j.width = int(v.integer("width"));
    j.height = int(v.integer("height"));
    if (v.given("fps")) j.fps = float(v.number("fps"));
    const std::string msaa = v.text("msaa");
    if (msaa != "auto") {
        const auto n = to_integer(msaa);
        if (!n || *n < 0 || *n > max_msaa || (*n > 1 && (*n & (*n - 1)) != 0))
            fail_usage("--msaa: '%s' is not auto, 0, 1, 2, 4, 8 or 16", msaa.c_str());
        j.msaa = int(*n);
    }
    if (v.given("fxaa")) j.fxaa = v.text("fxaa") == "on" ? 1 : v.text("fxaa") == "off" ? 0 : -1;
    scene_options & so = j.scene;
    so.width = j.width;
    so.height = j.height;
    // The library names the field ("camera 'x' is unknown"); the command line names the option.
    try {
        so.camera = parse_camera_mode(v.text("camera"));
        so.zones = parse_zone_stat(v.text("zones"));
    } catch (const usage_error &) {
        throw;
    } catch (const error & e) {
        fail("--%s", e.what());
    }
    so.zone_scale = float(v.number("zone-scale"));
    j.calibration = v.text("calibration");
    if (!j.calibration.empty() && v.given("zone-scale")) fail_usage("--calibration and --zone-scale: give one (the calibration sets the zones' scale)");
    if (!j.calibration.empty() && so.zones != zone_stat::mode_divergence) fail_usage("--calibration: calibrated zones are mode-divergence zones (not --zones %s)", name_of(so.zones));
    if (v.given("zone-joints")) so.zone_joints = v.ints("zone-joints");
    if (v.given("rep")) so.rep = int(v.integer("rep"));
    so.ghosts = int(v.integer("ghosts"));
    so.show_reps = !v.flag("no-reps");
    so.show_gt = !v.flag("no-gt");
    so.trails = !v.flag("no-trails");
    so.text = !v.flag("no-text");
    so.highlight_outside = !v.flag("no-outside");
    so.body.mode = parse_body_mode(v.text("body"));
    if (v.given("body-alpha")) so.body.alpha = float(v.number("body-alpha"));
    so.body.all_reps = v.text("body-reps") == "all";
    j.body_model = v.text("body-model");
    j.bone_map = v.text("bone-map");
    if (so.body.mode == body_mode::skeleton)
        for (const char * o : {"body-model", "bone-map", "body-alpha", "body-reps"})
            if (v.given(o)) fail_usage("--%s: draws bodies, which --body skeleton (the default) does not; add --body mesh or --body both", o);
    if (j.body_model == "procedural" && !j.bone_map.empty()) fail_usage("--bone-map: the procedural body has no bones to map");
    j.egl.platform = v.text("egl-platform");
    if (v.given("egl-device")) j.egl.device = int(v.integer("egl-device"));
    j.egl.api = v.text("gl-api");
    j.egl.verbose = v.flag("verbose");

    const std::string out = v.text("out");
    j.video = v.text("video");
    j.video_preset = v.text("video-preset");
    if (v.given("still")) j.still = int(v.integer("still"));
    if (v.given("strip")) j.strip = int(v.integer("strip"));
    if (out.empty() && j.video.empty() && j.still < 0 && j.strip <= 0)
        fail("nothing to render: give --out DIR, --video FILE.mp4, --still FRAME or --strip N");
    if (j.still >= 0 && j.strip > 0) fail_usage("--still and --strip each make one image; give one of them");
    if (!j.video.empty() && !ends_with(j.video, ".mp4")) fail_usage("--video %s: the file name must end in .mp4", j.video.c_str());
    if (j.still >= 0 || j.strip > 0) {
        // --out names the single image; the sequence is not written then.
        const std::string stem = (std::filesystem::path(j.input).parent_path() / std::filesystem::path(j.input).stem()).string();
        j.image = !out.empty() ? out : j.strip > 0 ? stem + "_strip.png" : format("%s_frame%03d.png", stem.c_str(), j.still);
        if (!ends_with(j.image, ".png")) fail_usage("--out %s: a still or a strip is one PNG; the name must end in .png", j.image.c_str());
    } else {
        j.png_dir = out;
    }
    return j;
}

render_summary run_render_job(const render_job & job, const render_callbacks & cb) {
    render_job calibrated;
    const render_job * use = &job;
    if (!job.calibration.empty()) {
        calibrated = job;
        calibrated.scene.calibration = std::make_shared<const zone_calibration>(read_zone_calibration(job.calibration));
        use = &calibrated;
    }
    const render_job & jb = *use;
    // Sequences on a software renderer draw with a helper on a second display (render/frame-loop.h). The
    // renderers then rasterise on their own threads rather than llvmpipe's, which would wait for each other
    // and for the frame's GL calls: LP_NUM_THREADS, read when a display is made (hardware drivers ignore it;
    // a value the user set stays), gives each renderer cores / 2 - 1 threads more (0 on 2 cores).
    const int cores = int(std::thread::hardware_concurrency());
    const bool sequence = !job.png_dir.empty() || !job.video.empty();
    const bool helped = sequence && cores >= 2;
    if (helped) setenv("LP_NUM_THREADS", std::to_string(cores / 2 - 1).c_str(), 0);
    // The display and context (loading the driver: about 0.1 s on llvmpipe) are made on a thread of their
    // own while this one reads the clip and opens the outputs. Bad input still fails first: std::async's
    // future waits for the context, and drops it, before the error leaves.
    std::future<egl_context> ctx_made = std::async(std::launch::async, [egl = job.egl] {
        egl_context made = egl_context::create(egl);
        made.release_current();
        return made;
    });
    const clip c = prepare_clip(read_results(jb.input), jb.input, jb.scene);
    // The body is read before the GL context exists, so a bad file fails fast.
    std::shared_ptr<const body::body_rig> rig;
    std::string body_note;
    if (jb.scene.body.mode != body_mode::skeleton)
        rig = std::make_shared<const body::body_rig>(body::open_body_rig(jb.body_model, jb.bone_map, body_note));
    if (job.still >= c.frames) fail("--still %d: the clip has frames 0..%d", job.still, c.frames - 1);
    render_summary sum;
    sum.video_fps = job.fps > 0 ? job.fps : c.r.fps;

    // Outputs are checked (and opened) before the GL context exists, so a bad path fails fast.
    const bool single = job.still >= 0 || job.strip > 0;
    std::unique_ptr<frame_writer> image_writer;
    std::vector<std::unique_ptr<frame_writer>> writers;
    if (single) {
        check_writable(job.image);
        image_writer = std::make_unique<frame_writer>(frame_output{frame_output::kind::png_file, job.image, 0, 0}, job.width, job.height);
    }
    // What a killed run left under temporary names (NAME.tmp-PID of a process gone) goes, so a rerun ends
    // with exactly the files of an uninterrupted one.
    if (!job.png_dir.empty()) remove_stale_temporaries(job.png_dir);
    if (!job.video.empty()) remove_stale_temporaries(std::filesystem::path(job.video).parent_path().empty() ? "." : std::filesystem::path(job.video).parent_path().string());
    // Two PNG encoders when there are cores for them: zlib is the slowest stage after rendering.
    const int png_workers = cores >= 2 ? 2 : 1;
    if (!job.png_dir.empty())
        writers.push_back(std::make_unique<frame_writer>(frame_output{frame_output::kind::png_sequence, job.png_dir, 0, 0, png_workers}, job.width, job.height));
    if (!job.video.empty())
        writers.push_back(std::make_unique<frame_writer>(frame_output{.what = frame_output::kind::video, .path = job.video, .fps = sum.video_fps, .video_preset = job.video_preset},
                                                         job.width, job.height));

    egl_context ctx = ctx_made.get();
    ctx.make_current();
    // On a software renderer (llvmpipe) the fill cost of MSAA grows faster than the samples (2 samples cost
    // about 3x one), so sequences and videos get 1 sample and FXAA (about 10 % of a frame); single images,
    // and hardware GPUs, keep 4.
    renderer_options ro;
    ro.width = job.width;
    ro.height = job.height;
    ro.msaa = job.msaa;
    render_setup setup;
    bool cheap = false;
    if (job.msaa < 0) {
        cheap = ctx.info().software && !writers.empty();
        ro.msaa = cheap ? auto_msaa_software_sequence : auto_msaa;
        setup.msaa_why = cheap ? " (auto: software renderer, many frames; --msaa 4 for smoother edges)" : " (auto)";
    }
    ro.fxaa = job.fxaa < 0 ? cheap : job.fxaa == 1;
    // The helper makes its display and renderer while this thread makes its own.
    body_mesh_data body_mesh;
    if (rig) body_mesh = body_mesh_of(*rig);
    body_mesh_handle body_handle;
    frame_helpers helpers;
    if (helped && ctx.info().software && !helper_platform(ctx.info()).empty()) {
        egl_options eo = job.egl;
        eo.platform = helper_platform(ctx.info());
        eo.device = -1;
        eo.api = ctx.info().gles ? "gles" : "gl";
        eo.verbose = false;
        setup.helpers = format("frames drawn by 2 renderers at once, the second on EGL %s (LP_NUM_THREADS=%s)", eo.platform.c_str(),
                               std::getenv("LP_NUM_THREADS") ? std::getenv("LP_NUM_THREADS") : "");
        helpers.start([eo] { return egl_context::create(eo); }, ro, [&](renderer & other) {
            if (rig && other.upload_body_mesh(body_mesh).id != body_handle.id) fail("render: the helper's body mesh has another handle");
        });
    }
    renderer rr(ctx.caps(), egl_context::loader(), ro);
    setup.context = ctx.describe();
    setup.width = job.width;
    setup.height = job.height;
    setup.msaa = std::min(std::max(ro.msaa, 1), ctx.info().max_samples);
    setup.fxaa = ro.fxaa;
    setup.transparency = rr.transparency();
    render_job with_body;
    if (rig) {
        with_body = jb;
        with_body.scene.body.rig = rig;
        with_body.scene.body.mesh = body_handle = rr.upload_body_mesh(body_mesh);
        setup.body = format("%s (%zu vertices), %s", rig->name.c_str(), rig->positions.size(), name_of(jb.scene.body.mode));
        if (!body_note.empty()) setup.body += "; " + body_note;
    }
    const render_job & jr = rig ? with_body : jb;
    if (cb.on_setup) cb.on_setup(setup);

    if (single) {
        frame_writer * const image[] = {image_writer.get()};
        draw_to_writers(rr, jr.strip > 0 ? strip_scene(c, jr.scene, jr.strip) : frame_scene(c, jr.scene, jr.still), image);
        image_writer->finish();
        sum.image = job.image;
        sum.image_what = job.strip > 0 ? format("%d keyframes", std::min(job.strip, c.frames)) : format("frame %d", job.still);
    }
    if (writers.empty()) return sum;

    const auto t0 = std::chrono::steady_clock::now();
    std::vector<frame_writer *> sinks;
    for (auto & w : writers) sinks.push_back(w.get());
    render_frames(rr, c.frames, [&](int f) { return frame_scene(c, jr.scene, f); }, sinks, cb.on_frame, &helpers);
    sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sum.frames = c.frames;
    sum.helper_frames = helpers.frames_drawn();
    if (!job.video.empty()) sum.codec = writers.back()->codec(), sum.video_backend = writers.back()->video_backend();
    return sum;
}

} // namespace mdmp::render
