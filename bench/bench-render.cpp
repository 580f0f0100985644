// Renderer benchmark: a 196-frame clip at 1280x720 with ground truth, 10 predictions and presence zones,
// rendered headless to PNGs and to an MP4 (docs/rendering.md). Frames/s exclude the 3 warm-up frames
// (LLVM shader JIT) and include readback, text, encoding and writing, all finished.
//
//   mdmp_bench_render [--frames 196] [--reps 10] [--width 1280] [--height 720] [--msaa 4] [--fxaa 0|1] [--dir /tmp/x]
//   mdmp_bench_render --write-results clip.npz     # the same clip as a results file (for the baseline)
//   mdmp_bench_render --target 1                    # also: draw(scene, target) into a caller's framebuffer
#include "engine/core/error.h"
#include "engine/core/frame-rate.h"
#include "engine/core/option-table.h"
#include "render/build-scene.h"
#include "tests/support/demo-clip.h"
#include "render/egl-context.h"
#include "render/frame-writer.h"
#include "render/renderer.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <limits>
#include <string>
#include <unistd.h>

using namespace mdmp;
using namespace mdmp::render;

namespace {

int int_arg(const std::string & name, const std::string & text) {
    const auto n = to_integer(text);
    if (!n || *n < std::numeric_limits<int>::min() || *n > std::numeric_limits<int>::max()) fail("%s: '%s' is not an integer", name.c_str(), text.c_str());
    return int(*n);
}

double cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

} // namespace

int main(int argc, char ** argv) {
    try {
        demo_clip_options dc;
        renderer_options ro;
        scene_options so;
        bool no_floor = false, no_shadows = false, into_target = false;
        std::string dir = "/tmp/mdmp-bench-render-" + std::to_string(getpid()), write_results_to;
        for (int i = 1; i + 1 < argc; i += 2) {
            const std::string k = argv[i], v = argv[i + 1];
            if (k == "--frames") dc.frames = int_arg(k, v);
            else if (k == "--reps") dc.reps = int_arg(k, v);
            else if (k == "--width") ro.width = int_arg(k, v);
            else if (k == "--height") ro.height = int_arg(k, v);
            else if (k == "--msaa") ro.msaa = int_arg(k, v);
            else if (k == "--fxaa") ro.fxaa = v != "0";
            else if (k == "--dir") dir = v;
            else if (k == "--write-results") write_results_to = v;
            else if (k == "--floor") no_floor = v == "0";
            else if (k == "--shadows") no_shadows = v == "0";
            else if (k == "--zones") so.zones = parse_zone_stat(v);
            else if (k == "--reps-shown") so.show_reps = v != "0";
            else if (k == "--target") into_target = v != "0";
            else fail("unknown option %s", k.c_str());
        }
        prediction_results res = make_demo_results(dc);
        if (!write_results_to.empty()) {
            write_results(write_results_to, res);
            std::printf("%s: %d frames, %d repetitions, prefix %d\n", write_results_to.c_str(), res.frames, res.reps, res.prefix_frames);
            return 0;
        }
        so.width = ro.width;
        so.height = ro.height;
        const clip c = prepare_clip(res, "bench clip", so);
        egl_context ctx = egl_context::create({});
        renderer rr(ctx.caps(), egl_context::loader(), ro);
        std::printf("renderer: %s\nclip: %d frames, GT + %d predictions, %zu zones, %dx%d, MSAA %d%s\n", ctx.describe().c_str(), c.frames,
                    c.r.reps, so.zone_joints.empty() ? size_t(6) : so.zone_joints.size(), ro.width, ro.height, rr.samples(), ro.fxaa ? " + FXAA" : "");
        std::vector<uint8_t> rgba;
        for (int f = 0; f < 3; ++f) { // warm-up: shader JIT
            rr.draw(frame_scene(c, so, c.frames / 2));
            rr.read_rgba(rgba);
        }
        std::filesystem::create_directories(dir);
        auto run = [&](const char * what, frame_output * out) {
            const auto t0 = std::chrono::steady_clock::now();
            const double c0 = cpu_seconds();
            std::unique_ptr<frame_writer> w;
            if (out) w = std::make_unique<frame_writer>(*out, ro.width, ro.height);
            for (int f = 0; f < c.frames; ++f) {
                scene s = frame_scene(c, so, f);
                s.floor.visible = !no_floor;
                s.floor.contact_shadows = !no_shadows;
                rr.draw(s);
                if (w) rgba = w->take_buffer();
                rr.read_rgba(rgba);
                if (w) w->submit(std::move(rgba));
            }
            if (w) w->finish();
            const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double cpu = cpu_seconds() - c0;
            std::printf("%-28s %6.1f frames/s  (%.2f s wall, %.1f ms CPU/frame)\n", what, c.frames / secs, secs, 1000 * cpu / c.frames);
        };
        run("render + readback", nullptr);
        if (into_target) {
            // The window path: the frame blitted into a framebuffer the caller owns, read back from there.
            const gl_api & gl = rr.gl();
            gl_framebuffer fbo = make_framebuffer(gl);
            gl_renderbuffer color = make_renderbuffer(gl);
            gl.BindRenderbuffer(GL_RENDERBUFFER, color.id());
            gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, ro.width, ro.height);
            gl.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
            gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color.id());
            gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
            rgba.resize(size_t(ro.width) * size_t(ro.height) * 4);
            const auto t0 = std::chrono::steady_clock::now();
            const double c0 = cpu_seconds();
            for (int f = 0; f < c.frames; ++f) {
                rr.draw(frame_scene(c, so, f), {fbo.id(), 0, 0, ro.width, ro.height, true});
                gl.ReadPixels(0, 0, ro.width, ro.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
            }
            const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::printf("%-28s %6.1f frames/s  (%.2f s wall, %.1f ms CPU/frame)\n", "into a framebuffer + readback", c.frames / secs, secs,
                        1000 * (cpu_seconds() - c0) / c.frames);
            gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
        }
        frame_output png{frame_output::kind::png_sequence, dir + "/png", float(default_fps), 0, 2};
        run("to PNG sequence", &png);
        frame_output mp4{frame_output::kind::video, dir + "/clip.mp4", float(default_fps), 0};
        run("to MP4 (H.264)", &mp4);
        std::filesystem::remove_all(dir);
        return 0;
    } catch (const std::exception & e) {
        std::fprintf(stderr, "mdmp_bench_render: error: %s\n", e.what());
        return 1;
    }
}
