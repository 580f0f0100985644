#include "viewer/offline-view.h"

#include "engine/body/rig-loader.h"
#include "engine/core/error.h"
#include "render/frame-loop.h"
#include "render/frame-writer.h"
#include "render/render-job.h"
#include "render/renderer.h"
#include "viewer/orbit-camera.h"
#include "viewer/view-scene.h"

#include <filesystem>
#include <memory>

namespace mdmp::viewer {

namespace {

using render::frame_output;
using render::frame_writer;

std::string outputs_list(const offline_result & r) {
    std::string s;
    auto add = [&](const std::string & path, const char * name) {
        if (!path.empty()) s += (s.empty() ? "" : ", ") + std::string(name);
    };
    add(r.video, "view.mp4");
    add(r.frames_dir, "frames/");
    add(r.still, "still.png");
    return s;
}

} // namespace

offline_result render_offline(const viewer_state & in, const std::string & out_dir, const offline_options & opt) {
    if (!in.results && !in.live) fail("no display: nothing to render (no results are open)");
    viewer_state s = in;
    s.show_ui = false;
    const std::string where = s.results_path.empty() ? "the prediction" : s.results_path;
    const render::clip c = render::prepare_clip(results_to_show(s), where, scene_options_of(s, opt.width, opt.height));
    const float aspect = float(opt.width) / float(opt.height);
    if (!s.camera.framed || s.camera.reframe) update_camera(s.camera, c, aspect, {}, 0);

    offline_result res;
    res.dir = out_dir;
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec) fail("%s: cannot create the folder (%s)", out_dir.c_str(), ec.message().c_str());
    const std::filesystem::path dir(out_dir);
    std::vector<std::unique_ptr<frame_writer>> seq;
    if (opt.video) {
        res.video = (dir / "view.mp4").string();
        seq.push_back(std::make_unique<frame_writer>(frame_output{frame_output::kind::video, res.video, c.r.fps, 0}, opt.width, opt.height));
    }
    if (opt.frames) {
        res.frames_dir = (dir / "frames").string();
        seq.push_back(std::make_unique<frame_writer>(frame_output{frame_output::kind::png_sequence, res.frames_dir, 0, 0, 2}, opt.width, opt.height));
    }

    render::egl_context ctx = render::egl_context::create(opt.egl);
    render::renderer r(ctx.caps(), render::egl_context::loader(), {.width = opt.width, .height = opt.height, .msaa = opt.msaa, .fxaa = opt.fxaa});
    render::body_mesh_handle body;
    if (s.layers.body != render::body_mode::skeleton) {
        std::string note;
        if (!s.layers.body_rig) s.layers.body_rig = std::make_shared<const body::body_rig>(body::open_body_rig("", "", note));
        body = r.upload_body_mesh(render::body_mesh_of(*s.layers.body_rig));
    }
    if (opt.still) {
        res.still = (dir / "still.png").string();
        frame_writer w(frame_output{frame_output::kind::png_file, res.still, 0, 0}, opt.width, opt.height);
        frame_writer * const still[] = {&w};
        render::draw_to_writers(r, view_scene(s, c, opt.width, opt.height, body), still);
        w.finish();
    }
    if (!seq.empty()) {
        std::vector<frame_writer *> ws;
        for (auto & w : seq) ws.push_back(w.get());
        auto scene_at = [&](int f) {
            s.timeline.frame = f;
            return view_scene(s, c, opt.width, opt.height, body);
        };
        render::render_frames(r, c.frames, scene_at, ws, opt.on_frame);
        res.frames = c.frames;
    }
    res.message = format("no display: rendered the view headlessly into %s (%s)", out_dir.c_str(), outputs_list(res).c_str());
    return res;
}

} // namespace mdmp::viewer
