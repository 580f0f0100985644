// The windowed viewer's frame loop (see viewer-app.h).
#include "viewer/viewer-app.h"

#include "engine/body/rig-loader.h"
#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "engine/motion/skeleton.h"
#include "viewer/orbit-camera.h"
#include "viewer/timeline.h"
#include "viewer/view-scene.h"
#include "viewer/viewer.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

namespace mdmp::viewer {

namespace {

constexpr float denoise_steps_per_s = 15;
constexpr float pick_radius_px = 14;

bool is_results_file(const std::string & path) { return std::filesystem::path(path).extension() == ".npz"; }

window_options window_opts(const viewer_options & o, const viewer_settings & st) {
    window_options w;
    w.width = o.width > 0 ? o.width : st.width;
    w.height = o.height > 0 ? o.height : st.height;
    w.vsync = o.vsync;
    return w;
}

// On a software renderer (llvmpipe) the engine leaves one core to the window: with every core computing,
// llvmpipe's threads and the UI wait for them and frames stall (docs/benchmarks.md, "The viewer").
int engine_threads(const render::gl_caps & caps) {
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    return caps.software ? std::max(1, cores - 1) : 0;
}

} // namespace

viewer_app::viewer_app(const viewer_options & opt, viewer_state state, viewer_settings settings, std::optional<ui_script> script)
    : opt_(opt), s_(std::move(state)), settings_(std::move(settings)), config_(config_dir(true)), win_(window_opts(opt, settings_)), ui_(win_),
      gl_(render::load_gl_api(window::loader())), session_(engine_threads(render::query_gl_caps(gl_))) {
    win_.framebuffer_size(fb_w_, fb_h_);
    const render::gl_caps caps = render::query_gl_caps(gl_);
    const render::renderer_options ro{.width = std::max(fb_w_, 16), .height = std::max(fb_h_, 16), .msaa = msaa_};
    r_ = std::make_unique<render::renderer>(caps, window::loader(), ro);
    // llvmpipe's fill cost grows with the samples: 4x MSAA alone takes most of a 33 ms frame at 1280x720;
    // while a prediction runs the view draws 1 sample and FXAA (about a tenth of that).
    if (caps.software)
        r_predicting_ = std::make_unique<render::renderer>(caps, window::loader(), render::renderer_options{.width = ro.width, .height = ro.height, .msaa = 1, .fxaa = true});
    if (script) script_.emplace(std::move(*script));
    make_script_host();
    if (!s_.results_path.empty()) win_.set_title("MDMP Studio - " + s_.results_path);
}

viewer_app::~viewer_app() {
    win_.window_size(settings_.width, settings_.height);
    settings_.recent_files = s_.recent_files;
    save_settings(config_, settings_);
}

void viewer_app::make_script_host() {
    host_.take_screenshot = [this](const std::string & p) {
        pending_shot_ = p;
        pending_shot_view_ = false;
    };
    host_.start_prediction = [this] { start_prediction(); };
    host_.cancel_prediction = [this] { cancel_prediction(); };
    host_.prediction_running = [this] { return session_.running(); };
    host_.open = [this](const std::string & p) { open_file(p); };
    host_.quit = [this] { win_.request_close(); };
    host_.record_frame_times = [this](const std::string & p) {
        check_writable(p); // fail the script now, not after the run
        log_.path = p;
        log_.frames.clear();
        log_.predictions.clear();
    };
}

int viewer_app::run(bool predict_at_start) {
    if (predict_at_start) start_prediction();
    auto last = std::chrono::steady_clock::now();
    bool logged = false; // the frame just drawn was recorded from its start
    while (!win_.should_close()) {
        const auto now = std::chrono::steady_clock::now();
        const double wall = std::chrono::duration<double>(now - last).count();
        if (logged) log_frame(wall * 1000);
        const double dt = std::min(wall, 0.25); // a stall is not a jump
        last = now;
        fps_ui_ = fps_ui_ * 0.9f + 0.1f * float(1.0 / std::max(dt, 1e-4));
        logged = !log_.path.empty();
        const bool predicting = s_.predict.running;
        frame(dt);
        if (logged) log_.frames.push_back({0, predicting || s_.predict.running, view_.width, view_.height});
    }
    if (logged) log_frame(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - last).count());
    if (!log_.path.empty()) {
        try {
            write_frame_log();
        } catch (const std::exception & e) {
            std::fprintf(stderr, "mdmp view: error: %s\n", e.what());
            exit_code_ = 1;
        }
    }
    return exit_code_;
}

void viewer_app::log_frame(double ms) {
    if (!log_.frames.empty()) log_.frames.back().ms = float(ms);
}

void viewer_app::write_frame_log() const {
    using nlohmann::json;
    json ms = json::array(), predicting = json::array(), views = json::array(), preds = json::array();
    for (const frame_log::frame & f : log_.frames) {
        ms.push_back(std::round(f.ms * 1000) / 1000);
        predicting.push_back(f.predicting);
        if (views.empty() || views.back()[1] != f.view_w || views.back()[2] != f.view_h) views.push_back({int(ms.size()) - 1, f.view_w, f.view_h});
    }
    for (const frame_log::prediction & p : log_.predictions)
        preds.push_back({{"start_frame", p.start_frame}, {"first_x0_ms", p.first_x0_ms}, {"first_x0_frame", p.first_x0_frame},
                         {"duration_ms", p.duration_ms}, {"outcome", p.outcome}});
    const json j = {{"framebuffer", {fb_w_, fb_h_}}, {"window", {int(win_w_), int(win_h_)}}, {"msaa", msaa_}, {"msaa_predicting", r_predicting_ ? 1 : msaa_}, {"vsync", opt_.vsync},
                    {"frame_ms", ms}, {"predicting", predicting}, {"views", views}, {"predictions", preds},
                    {"notes", "frame_ms[i]: wall time from the start of frame i to the start of frame i+1; views: [first frame, 3D view width, height]"}};
    write_file_atomically(log_.path, j.dump(1) + "\n");
}

void viewer_app::frame(double dt) {
    const bool idle = !s_.timeline.playing && !s_.predict.running && !video_.running() && !s_.denoise.playing && !script_ && pending_shot_.empty();
    if (idle) win_.wait(0.1); // nothing moves: redraw on input only (and ten times a second for the UI)
    else win_.poll();
    ui_.begin_frame();
    handle_events();
    run_script(dt);
    poll_prediction();
    advance(s_.timeline, dt);
    advance_denoise(dt);
    update_layout();
    ensure_clip();
    handle_mouse();
    draw_view();
    panel_context pc;
    pc.clip = clip_ ? &*clip_ : nullptr;
    pc.scene_opt = &clip_opt_;
    pc.video_running = video_.running();
    pc.video_done = video_.done();
    pc.video_total = video_.total();
    pc.video_status = video_.status();
    pc.fps_ui = fps_ui_;
    const panel_actions a = draw_panels(s_, edits_, pc, win_w_, win_h_);
    ui_.end_frame();
    take_pending_screenshot();
    do_actions(a);
    win_.swap();
    if (log_.x0_pending) { // the first x̂0 of the prediction is on screen now
        log_.x0_pending = false;
        frame_log::prediction & p = log_.predictions.back();
        p.first_x0_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - log_.predict_start).count();
        p.first_x0_frame = int(log_.frames.size());
    }
}

void viewer_app::handle_events() {
    window_events e = win_.take_events();
    if (!e.drops.empty()) open_file(e.drops.back());
    if (ui_.wants_keyboard()) return;
    for (const key_event & k : e.keys) {
        if (k.key == GLFW_KEY_ESCAPE) {
            if (s_.show_help) s_.show_help = false;
            else cancel_prediction();
            continue;
        }
        handle_shortcut(s_, k.key);
    }
}

void viewer_app::run_script(double dt) {
    if (!script_ || script_over_) return;
    if (script_->step(s_, host_, dt)) return;
    script_over_ = true;
    if (script_->failed()) {
        std::fprintf(stderr, "mdmp view: error: %s\n", script_->error().c_str());
        exit_code_ = 1;
        win_.request_close();
    }
}

void viewer_app::open_file(const std::string & path) {
    try {
        if (is_results_file(path)) {
            s_.results = read_results(path);
            s_.results_path = path;
            s_.live.reset();
            s_.denoise = {};
            s_.camera.framed = false;
            ++results_gen_;
            s_.status = format("opened %s (%d repetitions, %d frames)", path.c_str(), s_.results->reps, s_.results->pred_frames);
            win_.set_title("MDMP Studio - " + path);
        } else {
            if (!std::filesystem::exists(path)) fail("%s: no such file", path.c_str());
            s_.predict.input_path = path;
            s_.predict.prefix_start = 0;
            s_.camera.framed = false;
            start_prediction();
        }
        add_recent(s_.recent_files, path);
    } catch (const std::exception & e) {
        s_.status = e.what();
    }
}

void viewer_app::start_prediction() {
    s_.predict.error.clear();
    session_.start(s_.predict, s_.results ? &*s_.results : nullptr);
    s_.predict.running = true;
    s_.predict.step = s_.predict.steps = 0;
    if (!log_.path.empty()) {
        if (!log_.predictions.empty() && log_.predictions.back().outcome.empty()) log_.predictions.back().outcome = "replaced";
        log_.predictions.emplace_back();
        log_.predictions.back().start_frame = int(log_.frames.size());
        log_.predict_start = std::chrono::steady_clock::now();
        log_.x0_pending = false;
    }
    s_.status = "predicting " + (s_.predict.input_path.empty() ? std::string("from the loaded clip") : s_.predict.input_path);
}

void viewer_app::cancel_prediction() {
    if (session_.running()) session_.cancel();
}

void viewer_app::poll_prediction() {
    predict_poll p = session_.poll();
    s_.predict.running = p.running;
    if (p.running) {
        s_.predict.step = p.step;
        s_.predict.steps = p.steps;
    }
    if (p.live && s_.predict.live_x0) {
        s_.live = std::move(*p.live);
        ++results_gen_;
        if (!log_.predictions.empty() && log_.predictions.back().first_x0_frame < 0) log_.x0_pending = true;
    }
    std::optional<predict_outcome> o = session_.finished();
    if (!o) return;
    if (!log_.predictions.empty() && log_.predictions.back().outcome.empty()) {
        frame_log::prediction & lp = log_.predictions.back();
        lp.duration_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - log_.predict_start).count();
        lp.outcome = o->results ? "done" : o->cancelled ? "cancelled" : o->error;
    }
    s_.live.reset();
    ++results_gen_;
    if (o->results) {
        s_.results = std::move(*o->results);
        s_.results_path.clear();
        s_.denoise = {};
        s_.status = format("predicted %d repetitions of %d frames", s_.results->reps, s_.results->pred_frames);
        win_.set_title("MDMP Studio - prediction of " + (s_.predict.input_path.empty() ? std::string("the loaded clip") : s_.predict.input_path));
    } else if (o->cancelled) {
        s_.status = "prediction cancelled";
    } else {
        s_.predict.error = o->error;
        s_.status = o->error;
    }
}

void viewer_app::advance_denoise(double dt) {
    denoise_state & d = s_.denoise;
    const int T = s_.results ? s_.results->steps : 0;
    if (!d.playing || T <= 0) return;
    denoise_carry_ += dt * denoise_steps_per_s;
    while (denoise_carry_ >= 1) {
        denoise_carry_ -= 1;
        if (++d.step >= T - 1) {
            d.step = T - 1;
            d.playing = false;
            break;
        }
    }
}

void viewer_app::update_layout() {
    int ww = 1, wh = 1;
    win_.framebuffer_size(fb_w_, fb_h_);
    win_.window_size(ww, wh);
    win_w_ = float(std::max(ww, 1));
    win_h_ = float(std::max(wh, 1));
    const float scale = float(fb_w_) / win_w_;
    view_rect v;
    v.sx = s_.show_ui ? sidebar_width : 0;
    v.sy = 0;
    v.sw = std::max(win_w_ - v.sx, 16.0f);
    v.sh = std::max(win_h_ - (s_.show_ui ? timeline_height : 0), 16.0f);
    v.x = int(v.sx * scale + 0.5f);
    v.y = fb_h_ - int(v.sh * scale + 0.5f);
    v.width = std::max(fb_w_ - v.x, 16);
    v.height = std::max(int(v.sh * scale + 0.5f), 16);
    view_ = v;
}

void viewer_app::ensure_clip() {
    if (!s_.results && !s_.live) {
        clip_.reset();
        return;
    }
    clip_opt_ = scene_options_of(s_, view_.width, view_.height);
    const layer_state & l = s_.layers;
    std::string key = format("%ld %d %d %d %d %d %g", results_gen_, int(s_.denoise.active), s_.denoise.step, int(clip_opt_.zones), clip_opt_.rep,
                             int(l.reps), double(l.zone_scale));
    for (int j : clip_opt_.zone_joints) key += format(",%d", j);
    if (key == clip_key_ && clip_) return;
    clip_key_ = key;
    try {
        clip_ = render::prepare_clip(results_to_show(s_), s_.results_path.empty() ? "prediction" : s_.results_path, clip_opt_);
    } catch (const std::exception & e) {
        clip_.reset();
        s_.status = e.what();
        return;
    }
    if (clip_gen_ != results_gen_) {
        set_clip(s_.timeline, clip_->frames, clip_->r.prefix_frames, clip_->r.fps);
        clip_gen_ = results_gen_;
    }
}

void viewer_app::handle_mouse() {
    const ImGuiIO & io = ImGui::GetIO();
    camera_state & c = s_.camera;
    const float aspect = float(view_.width) / float(view_.height);
    const int frame = std::clamp(s_.timeline.frame, 0, clip_ ? clip_->frames - 1 : 0);
    if (clip_) {
        const render::pose_22 root_pose = render::highlighted_joints(*clip_, clip_opt_, frame);
        update_camera(c, *clip_, aspect, root_pose[skeleton::pelvis], io.DeltaTime);
    }
    const float mx = io.MousePos.x - view_.sx, my = io.MousePos.y - view_.sy;
    const bool inside = mx >= 0 && my >= 0 && mx < view_.sw && my < view_.sh;
    if (io.WantCaptureMouse || !inside) {
        s_.inspect.hovered = -1;
        return;
    }
    if (io.MouseClicked[0]) dragged_ = false;
    if (ImGui::IsMouseDragging(0, 2)) {
        orbit(c, io.MouseDelta.x, io.MouseDelta.y);
        dragged_ = true;
    }
    if (ImGui::IsMouseDragging(1, 2) || ImGui::IsMouseDragging(2, 2)) pan(c, io.MouseDelta.x, io.MouseDelta.y, int(view_.sh));
    if (io.MouseWheel != 0) zoom(c, io.MouseWheel);
    if (!clip_) return;
    const render::pose_22 pose = render::highlighted_joints(*clip_, clip_opt_, frame);
    const std::vector<render::vec3> joints(pose.begin(), pose.end());
    const float nx = 2 * mx / view_.sw - 1, ny = 1 - 2 * my / view_.sh;
    s_.inspect.hovered = pick_joint(to_camera_desc(c), aspect, joints, nx, ny, pick_radius_px, int(view_.sh));
    if (io.MouseReleased[0] && !dragged_ && s_.inspect.hovered >= 0) s_.inspect.joint = s_.inspect.hovered;
    if (io.MouseDoubleClicked[0] && s_.inspect.hovered >= 0) {
        c.target = joints[size_t(s_.inspect.hovered)];
        c.follow_root = false;
    }
}

// The inspected joint (gold) and the one under the cursor (paler) as translucent spheres on the skeleton.
void viewer_app::mark_joints(render::scene & sc) const {
    const int frame = std::clamp(s_.timeline.frame, 0, clip_->frames - 1);
    const render::pose_22 pose = render::highlighted_joints(*clip_, clip_opt_, frame);
    if (s_.inspect.joint >= 0) sc.spheres.push_back({pose[size_t(s_.inspect.joint)], 0.07f, {1.0f, 0.78f, 0.1f, 0.6f}});
    if (s_.inspect.hovered >= 0 && s_.inspect.hovered != s_.inspect.joint)
        sc.spheres.push_back({pose[size_t(s_.inspect.hovered)], 0.06f, {1.0f, 0.9f, 0.4f, 0.4f}});
}

// The default body, loaded when a body is first shown and uploaded once to each renderer.
render::body_mesh_handle viewer_app::body_mesh_for(render::renderer & r) {
    if (s_.layers.body == render::body_mode::skeleton) return {};
    if (!s_.layers.body_rig) {
        std::string note;
        s_.layers.body_rig = std::make_shared<const body::body_rig>(body::open_body_rig("", "", note));
        if (!note.empty()) s_.status = "body: " + note;
    }
    auto & up = body_meshes_[&r];
    if (up.first != s_.layers.body_rig.get()) up = {s_.layers.body_rig.get(), r.upload_body_mesh(render::body_mesh_of(*s_.layers.body_rig))};
    return up.second;
}

void viewer_app::draw_view() {
    gl_.Viewport(0, 0, fb_w_, fb_h_);
    gl_.ClearColor(0.95f, 0.95f, 0.96f, 1);
    gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (!clip_) return;
    try {
        render::renderer & r = s_.predict.running && r_predicting_ ? *r_predicting_ : *r_;
        render::scene sc = view_scene(s_, *clip_, view_.width, view_.height, body_mesh_for(r));
        mark_joints(sc);
        r.draw(sc, {.framebuffer = 0, .x = view_.x, .y = view_.y, .width = view_.width, .height = view_.height});
    } catch (const std::exception & e) {
        s_.status = e.what();
    }
}

void viewer_app::take_pending_screenshot() {
    if (pending_shot_.empty()) return;
    const std::string path = std::move(pending_shot_);
    pending_shot_.clear();
    try {
        gl_.Finish();
        if (pending_shot_view_) save_screenshot(gl_, view_.x, view_.y, view_.width, view_.height, path);
        else save_screenshot(gl_, 0, 0, fb_w_, fb_h_, path);
        s_.status = "wrote " + path;
    } catch (const std::exception & e) {
        s_.status = e.what();
    }
}

void viewer_app::do_actions(const panel_actions & a) {
    if (!a.open.empty()) open_file(a.open);
    if (a.predict) start_prediction();
    if (a.cancel) cancel_prediction();
    if (!a.screenshot.empty()) { // taken at the end of the next frame (this one is already drawn with the click)
        pending_shot_ = a.screenshot;
        pending_shot_view_ = a.screenshot_view_only;
    }
    if (!a.video.empty() && s_.results) {
        if (video_.start(s_, a.video, view_.width, view_.height)) s_.status = "rendering " + a.video + " in the background";
    }
    if (!a.save.empty() && s_.results) {
        try {
            write_results(a.save, *s_.results);
            s_.status = "saved " + a.save;
            add_recent(s_.recent_files, a.save);
        } catch (const std::exception & e) {
            s_.status = e.what();
        }
    }
    if (a.preset) {
        s_.camera.preset = *a.preset;
        s_.camera.reframe = true;
    }
    if (a.reframe) s_.camera.reframe = true;
    if (a.quit) win_.request_close();
}

} // namespace mdmp::viewer
