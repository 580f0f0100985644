#include "script/script-render.h"

#include "engine/body/rig-loader.h"
#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "render/canvas.h"
#include "render/frame-writer.h"
#include "render/png-encoder.h"
#include "render/renderer.h"
#include "script/camera-track.h"
#include "script/frame-sinks.h"
#include "script/frame-cues.h"
#include "script/json-reader.h"
#include "script/panel-scene.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

namespace mdmp::script {

namespace fs = std::filesystem;

namespace {

constexpr render::rgba canvas_color = {0.82f, 0.83f, 0.85f, 1}; // the gaps between panels

using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t0) { return std::chrono::duration<double>(clock_type::now() - t0).count(); }





// Auto: 4 samples on a GPU; on a software renderer, where MSAA costs several times a frame, 1 sample and
// FXAA (about a tenth of a frame).
struct antialiasing {
    int msaa = 1;
    bool fxaa = false;
};
antialiasing resolve_antialiasing(const script & s, const render::gl_caps & caps, std::string & why) {
    antialiasing a;
    if (s.msaa >= 0) {
        a.msaa = std::max(1, std::min(s.msaa, caps.max_samples));
    } else {
        why = caps.software ? " (auto: software renderer)" : " (auto)";
        a.msaa = std::max(1, std::min(caps.software ? 1 : 4, caps.max_samples));
    }
    a.fxaa = s.fxaa < 0 ? s.msaa < 0 && caps.software : s.fxaa == 1;
    return a;
}

// Everything one frame needs: the panels' clips and cameras, a renderer per panel and bar, the canvas.
struct frame_painter {
    const script & s;
    std::vector<panel_clip> panels{};
    std::vector<framing> framings{};             // per camera
    int frames = 1;                              // of the longest clip
    float fps = 20;
    std::unique_ptr<render::canvas> canvas{};
    std::vector<std::unique_ptr<render::renderer>> panel_r{};
    std::unique_ptr<render::renderer> title_r{}, caption_r{};
    render::scene title_scene{};

    void paint(const frame_cue & cue, int index, std::vector<uint8_t> & rgba) {
        canvas->clear(canvas_color);
        const double t = double(index) / double(s.fps);
        for (size_t i = 0; i < panels.size(); ++i) {
            const panel_spec & p = s.panels[i];
            const render::pixel_rect & r = s.rects[i];
            const int f = std::clamp(int(std::floor(cue.clip_frame)), 0, panels[i].clip.frames - 1);
            const render::camera_desc cam = camera_at(s.cameras[size_t(p.camera)], framings[size_t(p.camera)], t, f, float(r.width) / float(r.height));
            panel_r[i]->draw(panel_scene(panels[i], p, cue, cam), canvas->target(r));
        }
        if (title_r) title_r->draw(title_scene, canvas->target({0, 0, s.width, s.title_bar}));
        if (caption_r) caption_r->draw(caption_bar_scene(s, cue, frames, fps), canvas->target({0, s.height - s.caption_bar, s.width, s.caption_bar}));
        canvas->read_rgba(rgba);
    }
};

void check_outputs(const script & s, const render_options & o, issues & errs) {
    for (size_t i = 0; i < s.outputs.size(); ++i) {
        const output_spec & out = s.outputs[i];
        const std::string p = "/outputs/" + std::to_string(i);
        const std::string path = output_path(o, out.path);
        try {
            if (out.what == output_spec::kind::png) {
                std::error_code ec;
                fs::create_directories(path, ec);
                if (!fs::is_directory(path)) fail("%s: cannot create the folder: %s", path.c_str(), ec.message().c_str());
                check_writable((fs::path(path) / png_name(out, 0)).string());
            } else {
                if (const fs::path parent = fs::path(path).parent_path(); !parent.empty()) {
                    std::error_code ec;
                    fs::create_directories(parent, ec);
                }
                check_writable(path);
            }
        } catch (const mdmp::error & e) {
            errs.add(p, e.what());
        }
        for (size_t k = 0; k < i; ++k)
            if (output_path(o, s.outputs[k].path) == path) errs.add(p, mdmp::format("'%s' is also /outputs/%zu", out.path.c_str(), k));
    }
}



// The panels' clips (each input's results as the panel shows them) and the cameras' framings.
frame_painter make_painter(const script & s, const std::vector<prediction_results> & results, std::vector<int> & steps_of_panel) {
    frame_painter fp{.s = s};
    for (size_t i = 0; i < s.panels.size(); ++i) {
        const panel_spec & p = s.panels[i];
        size_t in = 0;
        while (s.inputs[in].name != p.input) ++in;
        const std::string where = s.file + ": /panels/" + std::to_string(i) + " (input '" + p.input + "')";
        std::shared_ptr<const zone_calibration> cal;
        if (!p.calibration.empty()) cal = std::make_shared<const zone_calibration>(read_zone_calibration(resolve_path(s, p.calibration)));
        fp.panels.push_back(make_panel_clip(p, int(i), results[in], where, s.rects[i].width, s.rects[i].height, cal));
        fp.frames = std::max(fp.frames, fp.panels.back().clip.frames);
        steps_of_panel.push_back(results[in].steps);
    }
    fp.fps = results.empty() ? s.fps : results[0].fps;
    for (size_t c = 0; c < s.cameras.size(); ++c) {
        std::vector<const render::clip *> clips;
        render::scene_options follow;
        for (size_t i = 0; i < s.panels.size(); ++i)
            if (s.panels[i].camera == int(c)) {
                if (clips.empty()) follow = fp.panels[i].opt;
                clips.push_back(&fp.panels[i].clip);
            }
        fp.framings.push_back(frame_clips(clips, follow));
    }
    return fp;
}

// One renderer per panel (each keeps its own cached floor layer and targets) and per bar, one canvas.
void open_renderers(frame_painter & fp, const render::gl_api & gl, const render::gl_caps & caps, antialiasing aa) {
    const script & s = fp.s;
    const render::gl_loader load = render::egl_context::loader();
    fp.canvas = std::make_unique<render::canvas>(gl, caps.gles, s.width, s.height);
    for (const render::pixel_rect & r : s.rects) fp.panel_r.push_back(std::make_unique<render::renderer>(caps, load, render::renderer_options{.width = r.width, .height = r.height, .msaa = aa.msaa, .fxaa = aa.fxaa}));
    if (s.title_bar > 0) {
        fp.title_r = std::make_unique<render::renderer>(caps, load, render::renderer_options{.width = s.width, .height = s.title_bar, .msaa = 1});
        fp.title_scene = title_bar_scene(s);
    }
    if (s.caption_bar > 0) fp.caption_r = std::make_unique<render::renderer>(caps, load, render::renderer_options{.width = s.width, .height = s.caption_bar, .msaa = 1});
}

// Strips: every keyframe of one panel's clip in one image (render/build-scene.h lays them out).
void write_strips(const script & s, const render_options & o, const frame_painter & fp, const render::gl_caps & caps, antialiasing aa) {
    for (const output_spec & out : s.outputs) {
        if (out.what != output_spec::kind::strip) continue;
        const std::string path = output_path(o, out.path);
        if (o.resume && fs::exists(path)) continue;
        const int w = out.width > 0 ? out.width : s.width, h = out.height > 0 ? out.height : s.height / 2;
        render::renderer r(caps, render::egl_context::loader(), {.width = w, .height = h, .msaa = std::max(aa.msaa, std::min(4, caps.max_samples))});
        const panel_spec & p = s.panels[size_t(out.panel)];
        render::scene_options so = fp.panels[size_t(out.panel)].opt;
        so.width = w, so.height = h, so.text = true;
        so.camera = s.cameras[size_t(p.camera)].preset;
        if (so.body.rig) so.body.mesh = r.upload_body_mesh(render::body_mesh_of(*so.body.rig));
        render::scene strip = render::strip_scene(fp.panels[size_t(out.panel)].clip, so, out.keyframes);
        if (!p.title.empty() && !strip.texts.empty()) strip.texts[0].text = p.title;
        r.draw(strip);
        std::vector<uint8_t> px;
        r.read_rgba(px);
        cv::Mat bgr;
        cv::cvtColor(cv::Mat(h, w, CV_8UC4, px.data()), bgr, cv::COLOR_RGBA2BGR);
        render::png_encoder enc;
        std::string bytes;
        enc.encode(bgr, bytes);
        write_file_atomically(path, bytes);
    }
}

} // namespace

std::string output_path(const render_options & o, const std::string & path) {
    if (o.out_dir.empty() || fs::path(path).is_absolute()) return path;
    return (fs::path(o.out_dir) / path).string();
}

void check_script(script & s, const render_options & o) {
    issues errs;
    std::string input_errors;
    try {
        check_inputs(s);
    } catch (const mdmp::error & e) {
        input_errors = e.what();
    }
    check_outputs(s, o, errs);
    if (input_errors.empty() && errs.empty()) return;
    std::string msg = input_errors;
    for (const std::string & l : errs.lines) msg += (msg.empty() ? "" : "\n") + s.file + ": " + l;
    throw mdmp::error(msg);
}

render_report render_script(script s, const render_options & o, const render_callbacks & cb) {
    const auto t0 = clock_type::now();
    render_report rep;
    if (cb.on_stage) cb.on_stage("checking");
    check_script(s, o);

    input_options io = o.inputs;
    io.on_progress = cb.on_predict;
    if (!io.on_note) io.on_note = cb.on_note;
    const auto tp = clock_type::now();
    const std::vector<prediction_results> results = resolve_inputs(s, io);
    rep.predict_seconds = since(tp);

    std::vector<int> steps_of_panel;
    frame_painter fp = make_painter(s, results, steps_of_panel);
    // The panels' bodies, read before the GL context exists (one rig per file and map, shared).
    std::map<std::string, std::shared_ptr<const body::body_rig>> rigs;
    for (size_t i = 0; i < s.panels.size(); ++i) {
        const panel_spec & p = s.panels[i];
        if (p.body == render::body_mode::skeleton) continue;
        const std::string model = p.body_model.empty() || p.body_model == "procedural" ? p.body_model : resolve_path(s, p.body_model);
        const std::string map = p.bone_map.empty() ? "" : resolve_path(s, p.bone_map);
        auto & rig = rigs[model + "\n" + map];
        if (!rig) {
            std::string note;
            rig = std::make_shared<const body::body_rig>(body::open_body_rig(model, map, note));
            if (!note.empty() && io.on_note) io.on_note("body: " + note);
        }
        fp.panels[i].opt.body.rig = rig;
    }
    const std::vector<frame_cue> cues = expand_timeline(s, fp.frames, steps_of_panel);
    rep.frames = int(cues.size());
    frame_sinks sinks(s, o, rep.frames);

    if (cb.on_stage) cb.on_stage("rendering");
    render::egl_context ctx = render::egl_context::create(o.egl);
    const render::gl_caps caps = ctx.caps();
    std::string msaa_why;
    const antialiasing aa = resolve_antialiasing(s, caps, msaa_why);
    const render::gl_api gl = render::load_gl_api(render::egl_context::loader());
    open_renderers(fp, gl, caps, aa);
    for (size_t i = 0; i < fp.panels.size(); ++i)
        if (fp.panels[i].opt.body.rig) fp.panels[i].opt.body.mesh = fp.panel_r[i]->upload_body_mesh(render::body_mesh_of(*fp.panels[i].opt.body.rig));
    if (cb.on_setup)
        cb.on_setup(mdmp::format("%s, %dx%d, %zu panel%s, MSAA %d%s%s, %d frames", ctx.describe().c_str(), s.width, s.height, s.panels.size(),
                                 s.panels.size() == 1 ? "" : "s", aa.msaa, aa.fxaa ? " + FXAA" : "", msaa_why.c_str(), rep.frames));

    std::vector<uint8_t> rgba;
    for (int i = 0; i < rep.frames; ++i) {
        if (sinks.needed(i)) {
            rgba = sinks.take_buffer();
            if (!sinks.reuse(i, rgba)) {
                fp.paint(cues[size_t(i)], i, rgba);
                ++rep.drawn;
            }
            sinks.deliver(i, std::move(rgba));
        }
        if (cb.on_frame) cb.on_frame(i + 1, rep.frames);
    }
    sinks.finish();
    write_strips(s, o, fp, caps, aa);
    for (const output_spec & out : s.outputs) rep.written.push_back(output_path(o, out.path));
    rep.seconds = since(t0);
    return rep;
}

} // namespace mdmp::script
