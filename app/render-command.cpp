// `mdmp render`: a results file to a PNG sequence, an MP4, a still or a keyframe strip, headless (EGL).
// Registered in app/main.cpp under MDMP_HAVE_RENDER; errors are thrown and printed once by main().
#include "app/cli-option.h"
#include "engine/core/error.h"
#include "engine/prediction/results.h"
#include "render/build-scene.h"
#include "render/egl-context.h"
#include "render/frame-writer.h"
#include "render/renderer.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

using namespace mdmp;
using namespace mdmp::render;

namespace {

const char * usage =
    "usage: mdmp render RESULTS.npz [--out DIR|FILE.png] [--video FILE.mp4] [--still FRAME] [--strip N]\n"
    "         [--width 1280] [--height 720] [--fps F] [--msaa auto|N]\n"
    "         [--camera front|side|top|three-quarter|follow|orbit] [--zones mode_divergence|denoising|predicted_variance|none]\n"
    "         [--zone-scale 2] [--zone-joints 15,20,21,10,11,0] [--rep R] [--ghosts N] [--no-reps] [--no-gt] [--no-trails]\n"
    "         [--no-text] [--no-outside] [--egl-platform device|surfaceless|default] [--egl-device I] [--gl-api gl|gles] [--quiet] [--verbose]\n"
    "  --out DIR        PNG sequence DIR/frame_00000.png ... (or the PNG file of --still/--strip)\n"
    "  --video FILE     MP4, H.264 (avc1; mp4v when no H.264 encoder), odd sizes padded to even\n"
    "  --still FRAME    one frame as a PNG (--out FILE.png, default RESULTS_frameFRAME.png)\n"
    "  --strip N        N keyframes in one PNG (--out FILE.png, default RESULTS_strip.png)\n"
    "  --msaa auto|N    samples per pixel; auto: 4, but 2 for sequences and videos on a software renderer\n";

int to_int(const std::string & flag, const std::string & v) {
    char * end = nullptr;
    errno = 0;
    const long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || errno != 0 || x < -1000000 || x > 1000000) fail("--%s '%s': expected an integer", flag.c_str(), v.c_str());
    return int(x);
}

float to_float(const std::string & flag, const std::string & v) {
    char * end = nullptr;
    const float x = std::strtof(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x)) fail("--%s '%s': expected a number", flag.c_str(), v.c_str());
    return x;
}

bool ends_with(const std::string & s, const char * suffix) {
    const size_t n = std::strlen(suffix);
    return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

struct progress_bar {
    bool on = false;
    void show(int done, int total) const {
        if (!on) return;
        const int w = 30, fill = total > 0 ? done * w / total : w;
        std::fprintf(stderr, "\rrender [%.*s%*s] %d/%d", fill, "##############################", w - fill, "", done, total);
        if (done == total) std::fprintf(stderr, "\n");
        std::fflush(stderr);
    }
};

} // namespace

int cmd_render(int argc, char ** argv) {
    std::string input, out, video, egl_platform, gl_api;
    int still = -1, strip = 0, egl_device = -1;
    float fps = 0;
    bool quiet = false, verbose = false, msaa_auto = true;
    scene_options so;
    renderer_options ro;
    const std::vector<std::string> flags = {"no-reps", "no-gt", "no-trails", "no-text", "no-outside", "quiet", "verbose", "help"};
    for (int i = 2; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "-h" || a == "--help") {
            std::printf("%s", usage);
            return 0;
        }
        if (a.rfind("--", 0) != 0) {
            if (!input.empty()) fail("unexpected argument '%s' (one results file only)", a.c_str());
            input = a;
            continue;
        }
        std::string key, val;
        split_option(argc, argv, i, flags, key, val);
        if (key == "out") out = val;
        else if (key == "video") video = val;
        else if (key == "still") still = to_int(key, val);
        else if (key == "strip") strip = to_int(key, val);
        else if (key == "width") ro.width = to_int(key, val);
        else if (key == "height") ro.height = to_int(key, val);
        else if (key == "fps") fps = to_float(key, val);
        else if (key == "msaa") {
            msaa_auto = val == "auto";
            if (!msaa_auto) ro.msaa = to_int(key, val);
        }
        else if (key == "camera") so.camera = parse_camera_mode(val);
        else if (key == "zones") so.zones = parse_zone_stat(val);
        else if (key == "zone-scale") so.zone_scale = to_float(key, val);
        else if (key == "zone-joints") {
            so.zone_joints.clear();
            size_t p = 0;
            while (p <= val.size()) {
                const size_t q = std::min(val.find(',', p), val.size());
                so.zone_joints.push_back(to_int(key, val.substr(p, q - p)));
                p = q + 1;
            }
        } else if (key == "rep") so.rep = to_int(key, val);
        else if (key == "ghosts") so.ghosts = to_int(key, val);
        else if (key == "no-reps") so.show_reps = false;
        else if (key == "no-gt") so.show_gt = false;
        else if (key == "no-trails") so.trails = false;
        else if (key == "no-text") so.text = false;
        else if (key == "no-outside") so.highlight_outside = false;
        else if (key == "egl-platform") egl_platform = val;
        else if (key == "egl-device") egl_device = to_int(key, val);
        else if (key == "gl-api") gl_api = val;
        else if (key == "quiet") quiet = true;
        else if (key == "verbose") verbose = true;
        else fail("unknown option --%s (see 'mdmp render --help')", key.c_str());
    }
    if (input.empty()) {
        std::fprintf(stderr, "%s", usage);
        return 2;
    }
    if (out.empty() && video.empty() && still < 0 && strip <= 0)
        fail("nothing to render: give --out DIR, --video FILE.mp4, --still FRAME or --strip N");
    if (still >= 0 && strip > 0) fail("--still and --strip each make one image; give one of them");
    if (ro.width < 16 || ro.height < 16 || ro.width > 8192 || ro.height > 8192)
        fail("--width/--height %dx%d: expected 16..8192 pixels", ro.width, ro.height);
    if (!msaa_auto && (ro.msaa < 0 || ro.msaa > 16)) fail("--msaa %d: expected auto, 0, 1, 2, 4, 8 or 16", ro.msaa);
    if (so.ghosts < 0 || so.ghosts > 50) fail("--ghosts %d: expected 0..50", so.ghosts);
    if (!video.empty() && !ends_with(video, ".mp4")) fail("--video %s: the file name must end in .mp4", video.c_str());
    if (fps < 0) fail("--fps %g: expected a positive number", double(fps));
    so.width = ro.width;
    so.height = ro.height;

    const clip c = prepare_clip(read_results(input), input, so);
    const std::string stem = (std::filesystem::path(input).parent_path() / std::filesystem::path(input).stem()).string();
    if (still >= c.frames) fail("--still %d: the clip has frames 0..%d", still, c.frames - 1);

    // Outputs are checked (and opened) before the GL context exists, so a bad path fails fast.
    std::string still_path;
    std::unique_ptr<frame_writer> still_writer;
    if (still >= 0 || strip > 0) {
        still_path = !out.empty() ? out : strip > 0 ? stem + "_strip.png" : mdmp::format("%s_frame%03d.png", stem.c_str(), still);
        if (!ends_with(still_path, ".png")) fail("--out %s: a still or a strip is one PNG; the name must end in .png", still_path.c_str());
        const std::filesystem::path dir = std::filesystem::path(still_path).has_parent_path() ? std::filesystem::path(still_path).parent_path() : ".";
        if (access(dir.c_str(), W_OK) != 0) fail("%s: cannot open for writing: %s", still_path.c_str(), std::strerror(errno));
        still_writer = std::make_unique<frame_writer>(frame_output{frame_output::kind::png_file, still_path, 0, 0}, ro.width, ro.height);
        out.clear();
    }
    std::vector<std::unique_ptr<frame_writer>> writers;
    // Two PNG encoders when there are cores for them: zlib is the slowest stage after rendering.
    const int png_workers = std::thread::hardware_concurrency() >= 2 ? 2 : 1;
    if (!out.empty()) writers.push_back(std::make_unique<frame_writer>(frame_output{frame_output::kind::png_sequence, out, 0, 0, png_workers}, ro.width, ro.height));
    if (!video.empty()) writers.push_back(std::make_unique<frame_writer>(frame_output{frame_output::kind::video, video, fps > 0 ? fps : c.r.fps, 0}, ro.width, ro.height));

    egl_options eo;
    eo.platform = egl_platform;
    eo.device = egl_device;
    eo.api = gl_api;
    eo.verbose = verbose;
    egl_context ctx = egl_context::create(eo);
    // On a software renderer (llvmpipe) the fill cost grows about linearly with the samples, so sequences and
    // videos get 2 (most of the smoothing of 4); single images, and hardware GPUs, keep 4.
    const bool many_frames = !writers.empty();
    const char * msaa_why = "";
    if (msaa_auto) {
        ro.msaa = ctx.info().software && many_frames ? 2 : 4;
        msaa_why = ctx.info().software && many_frames ? " (auto: software renderer, many frames; --msaa 4 for smoother edges)" : " (auto)";
    }
    if (!quiet) std::fprintf(stderr, "render: %s, %dx%d, MSAA %d%s\n", ctx.describe().c_str(), ro.width, ro.height, std::min(std::max(ro.msaa, 1), ctx.info().max_samples), msaa_why);
    renderer rr(ctx.info(), ro);
    if (!quiet) std::fprintf(stderr, "render: zones: %s\n", rr.transparency().c_str());
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<uint8_t> rgba;

    if (still >= 0 || strip > 0) {
        const scene s = strip > 0 ? strip_scene(c, so, strip) : frame_scene(c, so, still);
        frame_writer & w = *still_writer;
        rr.draw(s);
        rr.read_rgba(rgba);
        w.submit(std::move(rgba), s.texts);
        w.finish();
        if (!quiet) std::printf("%s: %s\n", still_path.c_str(), strip > 0 ? mdmp::format("%d keyframes", std::min(strip, c.frames)).c_str() : mdmp::format("frame %d", still).c_str());
        if (video.empty()) return 0;
    }

    const progress_bar bar{!quiet && isatty(2)};
    for (int f = 0; f < c.frames; ++f) {
        const scene s = frame_scene(c, so, f);
        rr.draw(s);
        rr.read_rgba(rgba);
        for (size_t k = 0; k < writers.size(); ++k) {
            std::vector<uint8_t> copy = k + 1 < writers.size() ? rgba : std::move(rgba);
            writers[k]->submit(std::move(copy), s.texts);
        }
        bar.show(f + 1, c.frames);
    }
    for (auto & w : writers) w->finish();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!quiet) {
        if (!out.empty()) std::printf("%s: %d PNG frames\n", out.c_str(), c.frames);
        if (!video.empty()) std::printf("%s: %d frames at %g fps (%s)\n", video.c_str(), c.frames, double(fps > 0 ? fps : c.r.fps), writers.back()->codec().c_str());
        std::printf("rendered %d frames in %.2f s (%.1f frames/s)\n", c.frames, secs, c.frames / secs);
    }
    return 0;
}
