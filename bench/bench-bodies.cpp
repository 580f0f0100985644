// Body benchmark: the bench clip (GT + 10 predictions) drawn as 11 skinned bodies at 1280x720 headless,
// in process, against the same tracks as skeletons: frames/s (render + readback, after 3 warm-up frames)
// and the cost per body. Zones off, so the difference is the bodies (docs/benchmarks.md).
//
//   mdmp_bench_bodies [--frames 196] [--width 1280] [--height 720] [--msaa 4] [--fxaa 0|1] [--model PATH|procedural]
#include "engine/body/procedural-body.h"
#include "engine/body/rig-loader.h"
#include "engine/core/error.h"
#include "engine/core/option-table.h"
#include "render/build-scene.h"
#include "render/egl-context.h"
#include "render/renderer.h"
#include "tests/support/demo-clip.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <string>

using namespace mdmp;
using namespace mdmp::render;

namespace {

int int_arg(const std::string & name, const std::string & text) {
    const auto n = to_integer(text);
    if (!n || *n < 1 || *n > std::numeric_limits<int>::max()) fail("%s: '%s' is not a positive integer", name.c_str(), text.c_str());
    return int(*n);
}

} // namespace

int main(int argc, char ** argv) {
    try {
        demo_clip_options dc;
        dc.reps = 10;
        renderer_options ro;
        std::vector<std::string> models = {"procedural", ""};
        for (int i = 1; i + 1 < argc; i += 2) {
            const std::string k = argv[i], v = argv[i + 1];
            if (k == "--frames") dc.frames = int_arg(k, v);
            else if (k == "--width") ro.width = int_arg(k, v);
            else if (k == "--height") ro.height = int_arg(k, v);
            else if (k == "--msaa") ro.msaa = int_arg(k, v);
            else if (k == "--fxaa") ro.fxaa = v != "0";
            else if (k == "--model") models = {v};
            else fail("unknown option %s", k.c_str());
        }
        dc.prefix_frames = std::min(dc.prefix_frames, dc.frames / 4);
        scene_options so;
        so.width = ro.width, so.height = ro.height;
        so.zones = zone_stat::none;
        so.text = false;
        const clip c = prepare_clip(make_demo_results(dc), "bench clip", so);
        egl_context ctx = egl_context::create({});
        renderer rr(ctx.caps(), egl_context::loader(), ro);
        std::printf("renderer: %s\nclip: %d frames (timed: the predicted ones), GT + %d predictions, %dx%d, MSAA %d, zones off\n", ctx.describe().c_str(), c.frames, c.r.reps,
                    ro.width, ro.height, rr.samples());
        std::vector<uint8_t> rgba;
        // Seconds per frame of `opt`, scene building included, after a warm-up.
        double build_s = 0;
        auto time_frames = [&](const scene_options & opt, size_t & bodies) {
            for (int f = 0; f < 3; ++f) {
                rr.draw(frame_scene(c, opt, c.frames / 2));
                rr.read_rgba(rgba);
            }
            // The predicted frames only: the observed prefix has one body.
            const auto t0 = std::chrono::steady_clock::now();
            build_s = 0;
            for (int f = c.r.prefix_frames; f < c.frames; ++f) {
                const auto b0 = std::chrono::steady_clock::now();
                const scene s = frame_scene(c, opt, f);
                build_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - b0).count();
                bodies = std::max(bodies, s.bodies.size());
                rr.draw(s);
                rr.read_rgba(rgba);
            }
            return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / (c.frames - c.r.prefix_frames);
        };
        size_t none = 0;
        const double base = time_frames(so, none);
        std::printf("%-34s %6.1f frames/s  (%.2f ms/frame)\n", "skeletons (GT + 10 + mean)", 1 / base, 1000 * base);
        for (const std::string & m : models) {
            std::string note;
            const auto rig = std::make_shared<const body::body_rig>(body::open_body_rig(m, "", note));
            if (!note.empty()) std::printf("note: body: %s\n", note.c_str());
            scene_options b = so;
            b.body.mode = body_mode::mesh;
            b.body.all_reps = true;
            b.rep = 0; // the highlighted track is repetition 0: GT + 10 predictions = 11 bodies
            b.body.rig = rig;
            b.body.mesh = rr.upload_body_mesh(body_mesh_of(*rig));
            for (const float alpha : {1.0f, 0.5f}) {
                b.body.alpha = alpha;
                size_t n = 0;
                const double t = time_frames(b, n);
                const std::string what = format("%s bodies x%zu%s", rig->name.c_str(), n, alpha < 1 ? ", alpha 0.5" : "");
                std::printf("%-34s %6.1f frames/s  (%.2f ms/frame of which %.2f ms scene and IK, %+.2f ms per body against skeletons; %zu vertices)\n",
                            what.c_str(), 1 / t, 1000 * t, 1000 * build_s / (c.frames - c.r.prefix_frames), 1000 * (t - base) / double(std::max<size_t>(n, 1)),
                            rig->positions.size());
            }
        }
        return 0;
    } catch (const std::exception & e) {
        std::fprintf(stderr, "mdmp_bench_bodies: error: %s\n", e.what());
        return 1;
    }
}
