#include "script/script-render.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "render/canvas.h"
#include "render/frame-writer.h"
#include "render/png-encoder.h"
#include "render/renderer.h"
#include "script/camera-track.h"
#include "script/frame-cues.h"
#include "script/json-reader.h"
#include "script/panel-scene.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>

namespace mdmp::script {

namespace fs = std::filesystem;

namespace {

constexpr render::rgba canvas_color = {0.82f, 0.83f, 0.85f, 1}; // the gaps between panels

using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t0) { return std::chrono::duration<double>(clock_type::now() - t0).count(); }

std::string png_name(const output_spec & o, int index) {
    char name[256];
    std::snprintf(name, sizeof name, o.pattern.c_str(), index);
    return name;
}

// Where a video keeps its finished frames until it is complete.
std::string frame_cache_dir(const std::string & video) {
    const fs::path p(video);
    return ((p.has_parent_path() ? p.parent_path() : fs::path(".")) / mdmp::format(".%s.frames", p.filename().string().c_str())).string();
}

std::vector<uint8_t> read_png_rgba(const std::string & path, int w, int h) {
    const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
    if (bgr.empty() || bgr.cols != w || bgr.rows != h) return {};
    cv::Mat rgba;
    cv::cvtColor(bgr, rgba, cv::COLOR_BGR2RGBA);
    return std::vector<uint8_t>(rgba.data, rgba.data + size_t(w) * size_t(h) * 4);
}

void write_png(const std::string & path, const cv::Mat & bgr) {
    render::png_encoder enc;
    std::string bytes;
    enc.encode(bgr, bytes);
    write_file_atomically(path, bytes);
}

// Auto: 4 samples on a GPU; on a software renderer, whose cost grows with the samples, 2, and 1 from
// about 1600x900 on, where a pixel is small enough that the edges hardly show it.
int resolve_msaa(const script & s, const render::gl_caps & caps, std::string & why) {
    if (s.msaa >= 0) return std::max(1, std::min(s.msaa, caps.max_samples));
    const bool large = double(s.width) * s.height >= 1600.0 * 900.0;
    why = caps.software ? (large ? " (auto: software renderer, large image)" : " (auto: software renderer)") : " (auto)";
    return std::max(1, std::min(caps.software ? (large ? 1 : 2) : 4, caps.max_samples));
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

std::vector<int> sheet_frames(int count, int frames) {
    std::vector<int> idx;
    count = std::min(count, frames);
    for (int k = 0; k < count; ++k) idx.push_back(count == 1 ? 0 : int(std::lround(double(k) * (frames - 1) / double(count - 1))));
    return idx;
}

struct sheet {
    const output_spec * spec = nullptr;
    std::string path;
    std::vector<int> frames;
    cv::Mat image;
    int cell_w = 0, cell_h = 0;
    bool skip = false;
    void add(int index, const std::vector<uint8_t> & rgba, int w, int h) {
        const auto it = std::find(frames.begin(), frames.end(), index);
        if (it == frames.end()) return;
        const int k = int(it - frames.begin());
        const cv::Mat src(h, w, CV_8UC4, const_cast<uint8_t *>(rgba.data()));
        cv::Mat small, bgr;
        cv::resize(src, small, cv::Size(cell_w, cell_h), 0, 0, cv::INTER_AREA);
        cv::cvtColor(small, bgr, cv::COLOR_RGBA2BGR);
        bgr.copyTo(image(cv::Rect((k % spec->columns) * cell_w, (k / spec->columns) * cell_h, cell_w, cell_h)));
    }
};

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

    frame_painter fp{.s = s};
    std::vector<int> steps_of_panel;
    for (size_t i = 0; i < s.panels.size(); ++i) {
        const panel_spec & p = s.panels[i];
        size_t in = 0;
        while (s.inputs[in].name != p.input) ++in;
        const std::string where = s.file + ": /panels/" + std::to_string(i) + " (input '" + p.input + "')";
        fp.panels.push_back(make_panel_clip(p, int(i), results[in], where, s.rects[i].width, s.rects[i].height));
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
    const std::vector<frame_cue> cues = expand_timeline(s, fp.frames, steps_of_panel);
    rep.frames = int(cues.size());

    // The outputs of the frame loop.
    std::vector<const output_spec *> pngs, videos;
    std::vector<sheet> sheets;
    for (const output_spec & out : s.outputs) {
        if (out.what == output_spec::kind::png) pngs.push_back(&out);
        if (out.what == output_spec::kind::video) videos.push_back(&out);
        if (out.what == output_spec::kind::contact_sheet) {
            sheet sh;
            sh.spec = &out;
            sh.path = output_path(o, out.path);
            sh.frames = sheet_frames(out.count, rep.frames);
            const int w = out.width > 0 ? out.width : s.width;
            sh.cell_w = std::max(2, w / out.columns);
            sh.cell_h = std::max(2, int(std::lround(double(sh.cell_w) * s.height / s.width)));
            const int rows = (int(sh.frames.size()) + out.columns - 1) / out.columns;
            sh.image = cv::Mat(rows * sh.cell_h, out.columns * sh.cell_w, CV_8UC3, cv::Scalar(255, 255, 255));
            sh.skip = o.resume && fs::exists(sh.path);
            sheets.push_back(std::move(sh));
        }
    }
    // A video's frames are kept until it is complete: in the script's PNG sequence when it has one,
    // else in a folder beside the video.
    std::string cache_dir;
    if (!videos.empty() && pngs.empty()) {
        cache_dir = frame_cache_dir(output_path(o, videos[0]->path));
        if (!o.resume) fs::remove_all(cache_dir);
    }
    const output_spec cache_spec{.what = output_spec::kind::png, .path = cache_dir};
    auto png_path_of = [&](const output_spec & out, int i) { return (fs::path(output_path(o, out.path)) / png_name(out, i)).string(); };

    // What a killed run left under temporary names goes; its complete frames stay for --resume.
    std::vector<std::string> folders;
    for (const output_spec & out : s.outputs) {
        const fs::path p(output_path(o, out.path));
        folders.push_back(out.what == output_spec::kind::png ? p.string() : (p.has_parent_path() ? p.parent_path().string() : "."));
    }
    if (!cache_dir.empty()) folders.push_back(cache_dir);
    for (const std::string & f : folders) remove_stale_temporaries(f);

    if (cb.on_stage) cb.on_stage("rendering");
    render::egl_context ctx = render::egl_context::create(o.egl);
    const render::gl_caps caps = ctx.caps();
    std::string msaa_why;
    const int msaa = resolve_msaa(s, caps, msaa_why);
    const render::gl_api gl = render::load_gl_api(render::egl_context::loader());
    fp.canvas = std::make_unique<render::canvas>(gl, caps.gles, s.width, s.height);
    for (const render::pixel_rect & r : s.rects)
        fp.panel_r.push_back(std::make_unique<render::renderer>(caps, render::egl_context::loader(), render::renderer_options{.width = r.width, .height = r.height, .msaa = msaa}));
    if (s.title_bar > 0) {
        fp.title_r = std::make_unique<render::renderer>(caps, render::egl_context::loader(), render::renderer_options{.width = s.width, .height = s.title_bar, .msaa = 1});
        fp.title_scene = title_bar_scene(s);
    }
    if (s.caption_bar > 0)
        fp.caption_r = std::make_unique<render::renderer>(caps, render::egl_context::loader(), render::renderer_options{.width = s.width, .height = s.caption_bar, .msaa = 1});
    if (cb.on_setup)
        cb.on_setup(mdmp::format("%s, %dx%d, %zu panel%s, MSAA %d%s, %d frames", ctx.describe().c_str(), s.width, s.height, s.panels.size(),
                                 s.panels.size() == 1 ? "" : "s", msaa, msaa_why.c_str(), rep.frames));

    std::vector<std::unique_ptr<render::frame_writer>> png_w, video_w;
    for (const output_spec * out : pngs)
        png_w.push_back(std::make_unique<render::frame_writer>(render::frame_output{.what = render::frame_output::kind::png_sequence, .path = output_path(o, out->path), .workers = 2, .pattern = out->pattern}, s.width, s.height));
    std::unique_ptr<render::frame_writer> cache_w;
    if (!cache_dir.empty())
        cache_w = std::make_unique<render::frame_writer>(render::frame_output{.what = render::frame_output::kind::png_sequence, .path = cache_dir, .workers = 2}, s.width, s.height);
    for (const output_spec * out : videos)
        video_w.push_back(std::make_unique<render::frame_writer>(render::frame_output{.what = render::frame_output::kind::video, .path = output_path(o, out->path), .fps = out->fps > 0 ? out->fps : s.fps}, s.width, s.height));

    std::vector<uint8_t> rgba;
    for (int i = 0; i < rep.frames; ++i) {
        std::vector<bool> png_missing(pngs.size(), true);
        bool need = !video_w.empty();
        for (size_t k = 0; k < pngs.size(); ++k) {
            png_missing[k] = !o.resume || !fs::exists(png_path_of(*pngs[k], i));
            need = need || png_missing[k];
        }
        const bool cache_missing = cache_w && (!o.resume || !fs::exists(png_path_of(cache_spec, i)));
        for (const sheet & sh : sheets) need = need || (!sh.skip && std::count(sh.frames.begin(), sh.frames.end(), i));
        if (!need) {
            if (cb.on_frame) cb.on_frame(i + 1, rep.frames);
            continue;
        }
        // The pixels: from a complete PNG of a previous run where one exists, else drawn.
        rgba.clear();
        if (o.resume) {
            for (size_t k = 0; k < pngs.size() && rgba.empty(); ++k)
                if (!png_missing[k]) rgba = read_png_rgba(png_path_of(*pngs[k], i), s.width, s.height);
            if (rgba.empty() && cache_w && !cache_missing) rgba = read_png_rgba(png_path_of(cache_spec, i), s.width, s.height);
        }
        const bool drawn = rgba.empty();
        if (drawn) {
            fp.paint(cues[size_t(i)], i, rgba);
            ++rep.drawn;
        }
        for (sheet & sh : sheets)
            if (!sh.skip) sh.add(i, rgba, s.width, s.height);
        std::vector<render::frame_writer *> to;
        for (size_t k = 0; k < pngs.size(); ++k)
            if (png_missing[k] || (drawn && !o.resume)) to.push_back(png_w[k].get());
        if (cache_w && (cache_missing || drawn)) to.push_back(cache_w.get());
        for (auto & w : video_w) to.push_back(w.get());
        for (size_t k = 0; k < to.size(); ++k) {
            std::vector<uint8_t> copy = k + 1 < to.size() ? rgba : std::move(rgba);
            to[k]->submit(std::move(copy), i);
        }
        if (cb.on_frame) cb.on_frame(i + 1, rep.frames);
    }
    for (auto & w : png_w) w->finish();
    if (cache_w) cache_w->finish();
    for (auto & w : video_w) w->finish();
    if (!cache_dir.empty()) fs::remove_all(cache_dir);
    for (sheet & sh : sheets)
        if (!sh.skip) write_png(sh.path, sh.image);

    // Strips: every keyframe of one panel's clip in one image, framed around everything they show.
    for (const output_spec & out : s.outputs) {
        if (out.what != output_spec::kind::strip) continue;
        const std::string path = output_path(o, out.path);
        if (o.resume && fs::exists(path)) continue;
        const int w = out.width > 0 ? out.width : s.width, h = out.height > 0 ? out.height : s.height / 2;
        render::renderer r(caps, render::egl_context::loader(), {.width = w, .height = h, .msaa = std::max(msaa, std::min(4, caps.max_samples))});
        const panel_clip & pc = fp.panels[size_t(out.panel)];
        render::scene_options so = pc.opt;
        so.width = w, so.height = h, so.text = true;
        so.camera = s.cameras[size_t(s.panels[size_t(out.panel)].camera)].preset;
        render::scene strip = render::strip_scene(pc.clip, so, out.keyframes);
        if (!s.panels[size_t(out.panel)].title.empty() && !strip.texts.empty()) strip.texts[0].text = s.panels[size_t(out.panel)].title;
        r.draw(strip);
        std::vector<uint8_t> px;
        r.read_rgba(px);
        const cv::Mat img(h, w, CV_8UC4, px.data());
        cv::Mat bgr;
        cv::cvtColor(img, bgr, cv::COLOR_RGBA2BGR);
        write_png(path, bgr);
    }
    for (const output_spec & out : s.outputs) rep.written.push_back(output_path(o, out.path));
    rep.seconds = since(t0);
    return rep;
}

} // namespace mdmp::script
