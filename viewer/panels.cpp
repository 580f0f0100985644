// The viewer's panels (see panels.h). Each panel is one function over the state; the sidebar stacks them
// as collapsing headers.
#include "viewer/panels.h"

#include "engine/motion/skeleton.h"
#include "engine/network/gemm-onednn.h"
#include "viewer/timeline.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mdmp::viewer {

namespace {

const ImVec4 orange{0.86f, 0.45f, 0.15f, 1}, grey{0.45f, 0.45f, 0.5f, 1}, red{0.8f, 0.15f, 0.15f, 1};

void help_marker(const char * text) {
    ImGui::SameLine();
    ImGui::TextDisabled("(?)");
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", text);
}

// A vertical line at frame f over the last item's rectangle (slider or plot) of `frames` frames.
void mark_frame(int f, int frames, ImU32 color, float thickness = 2) {
    if (frames <= 1) return;
    const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
    const float x = a.x + (b.x - a.x) * float(f) / float(frames - 1);
    ImGui::GetWindowDrawList()->AddLine({x, a.y}, {x, b.y}, color, thickness);
}

void files_panel(viewer_state & s, panel_edits & e, panel_actions & out) {
    if (!ImGui::CollapsingHeader("Files", ImGuiTreeNodeFlags_DefaultOpen)) return;
    ImGui::TextWrapped("%s", s.results_path.empty() ? (s.results ? "(predicted in this session)" : "(nothing open)") : s.results_path.c_str());
    ImGui::SetNextItemWidth(-60);
    const bool enter = ImGui::InputTextWithHint("##open", "results.npz, motion.bvh/.npy", &e.open_path, ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    if ((ImGui::Button("Open") || enter) && !e.open_path.empty()) out.open = e.open_path;
    if (!s.recent_files.empty() && ImGui::TreeNode("Recent files")) {
        for (const auto & f : s.recent_files)
            if (ImGui::Selectable(f.c_str())) out.open = f;
        ImGui::TreePop();
    }
    ImGui::TextDisabled("or drop a file on the window");
}

void predict_panel(viewer_state & s, panel_actions & out) {
    if (!ImGui::CollapsingHeader("Predict", ImGuiTreeNodeFlags_DefaultOpen)) return;
    predict_state & p = s.predict;
    ImGui::InputTextWithHint("model", "built-in mdmp-cmu22-small", &p.model_path);
    ImGui::InputTextWithHint("input", "the loaded clip", &p.input_path);
    ImGui::InputInt("prefix start", &p.prefix_start);
    p.prefix_start = std::max(0, p.prefix_start);
    help_marker("First observed frame on the input's timeline (the loaded clip's ground truth when no input is given).");
    if (ImGui::SmallButton("prefix from the timeline frame")) p.prefix_start = s.timeline.frame;
    ImGui::InputTextWithHint("text", "a text prompt", &p.text);
    bool own = p.guidance >= 0;
    if (ImGui::Checkbox("##g", &own)) p.guidance = own ? 2.5f : -1;
    ImGui::SameLine();
    if (own) ImGui::SliderFloat("guidance", &p.guidance, 0, 10, "%.1f");
    else ImGui::TextDisabled("guidance: the model's");
    ImGui::SliderInt("repetitions", &p.reps, 1, 50);
    int seed = int(p.seed);
    if (ImGui::InputInt("seed", &seed)) p.seed = uint64_t(std::max(0, seed));
    ImGui::Checkbox("show each step's x0 live", &p.live_x0);
    {
        const bool can = onednn_available();
        bool fast = p.precision == gemm_precision::bf16 && can;
        ImGui::BeginDisabled(!can);
        if (ImGui::Checkbox("bf16 (faster)", &fast)) p.precision = fast ? gemm_precision::bf16 : gemm_precision::fp32;
        ImGui::EndDisabled();
        help_marker(can ? "Matrix products in bfloat16 (f32 accumulation): about 1.6x faster on CPUs with AVX512-BF16. The futures "
                          "differ from fp32's by about 0.5 % of the feature scale; fp32 is the reference."
                        : "bf16 needs oneDNN, which this build does not have.");
    }
    if (!p.running) {
        if (ImGui::Button("Predict", {-1, 0})) out.predict = true;
    } else {
        const float f = p.steps > 0 ? float(p.step) / float(p.steps) : 0;
        char label[64];
        std::snprintf(label, sizeof label, p.steps > 0 ? "step %d/%d" : "preparing...", p.step, p.steps);
        ImGui::ProgressBar(f, {-70, 0}, label);
        ImGui::SameLine();
        if (ImGui::Button("Cancel", {-1, 0})) out.cancel = true;
    }
    if (!p.error.empty()) ImGui::TextColored(red, "%s", p.error.c_str());
}

void zone_joints_editor(layer_state & l) {
    if (!ImGui::TreeNode("zone joints")) return;
    if (l.zone_joints.empty()) l.zone_joints.assign(skeleton::default_zone_joints.begin(), skeleton::default_zone_joints.end());
    for (int j = 0; j < skeleton::n_joints; ++j) {
        auto it = std::find(l.zone_joints.begin(), l.zone_joints.end(), j);
        bool on = it != l.zone_joints.end();
        if (j % 2) ImGui::SameLine(160);
        if (ImGui::Checkbox(skeleton::names[size_t(j)], &on)) {
            if (on) l.zone_joints.push_back(j);
            else l.zone_joints.erase(it);
            std::sort(l.zone_joints.begin(), l.zone_joints.end());
        }
    }
    if (ImGui::SmallButton("default set")) l.zone_joints.clear();
    ImGui::TreePop();
}

void layers_panel(viewer_state & s) {
    if (!ImGui::CollapsingHeader("Layers", ImGuiTreeNodeFlags_DefaultOpen)) return;
    layer_state & l = s.layers;
    const int reps = s.results ? s.results->reps : 1;
    ImGui::Checkbox("ground truth", &l.gt);
    ImGui::SameLine();
    ImGui::Checkbox("faint repetitions", &l.faint_reps);
    int mode = int(l.reps);
    ImGui::Text("highlight");
    ImGui::SameLine();
    ImGui::RadioButton("mean", &mode, 0);
    ImGui::SameLine();
    ImGui::RadioButton("one", &mode, 1);
    ImGui::SameLine();
    ImGui::RadioButton("all", &mode, 2);
    l.reps = reps_shown(mode);
    if (l.reps == reps_shown::one) ImGui::SliderInt("repetition", &l.rep, 0, std::max(0, reps - 1));
    l.rep = std::clamp(l.rep, 0, std::max(0, reps - 1));
    const char * zones[] = {"mode divergence", "denoising", "predicted variance", "none"};
    int z = int(l.zones);
    if (ImGui::Combo("zones", &z, zones, 4)) l.zones = render::zone_stat(z);
    ImGui::SliderFloat("scale k", &l.zone_scale, 0.25f, 4, "%.2f");
    help_marker("A zone's radius is k\xc2\xb7\xcf\x83: \xcf\x83 is the index's standard deviation of the joint at that frame\n"
                "(mode divergence: spread of the repetitions; denoising, predicted variance: sqrt of the index).");
    if (l.calibration && l.zones == render::zone_stat::mode_divergence) ImGui::TextDisabled("%s (k is not used)", l.calibration->label().c_str());
    else ImGui::TextDisabled("radius = %.2g\xc2\xb7\xcf\x83 of %s", double(l.zone_scale), zones[z]);
    zone_joints_editor(l);
    ImGui::Checkbox("trails", &l.trails);
    ImGui::SameLine();
    ImGui::Checkbox("floor", &l.floor);
    ImGui::SameLine();
    ImGui::Checkbox("text", &l.text);
    ImGui::SliderInt("ghosts", &l.ghosts, 0, 20);
    const char * bodies[] = {"skeleton", "mesh", "both"};
    int b = int(l.body);
    if (ImGui::Combo("body", &b, bodies, 3)) l.body = render::body_mode(b);
    if (l.body != render::body_mode::skeleton) {
        float a = l.body_alpha < 0 ? (l.body == render::body_mode::both ? 0.45f : 1.0f) : l.body_alpha;
        if (ImGui::SliderFloat("body opacity", &a, 0.05f, 1, "%.2f")) l.body_alpha = a;
        ImGui::Checkbox("a body per repetition", &l.body_all_reps);
        help_marker("The default body is BCN_Epileptic.X of Debian's assimp-testmodels, else the procedural body\n"
                    "(docs/bodies.md); posed from the joints, skinned on the GPU.");
    }
}

void camera_panel(viewer_state & s, panel_actions & out) {
    if (!ImGui::CollapsingHeader("Camera")) return;
    camera_state & c = s.camera;
    const char * names[] = {"front", "side", "top", "3/4"};
    for (int i = 0; i < 4; ++i) {
        if (i) ImGui::SameLine();
        if (ImGui::Button(names[i])) out.preset = camera_preset(i);
    }
    ImGui::SameLine();
    if (ImGui::Button("auto-frame")) out.reframe = true;
    ImGui::Checkbox("follow root", &c.follow_root);
    ImGui::SliderFloat("yaw", &c.yaw_deg, -180, 180, "%.0f\xc2\xb0");
    ImGui::SliderFloat("pitch", &c.pitch_deg, -89, 89, "%.0f\xc2\xb0");
    ImGui::SliderFloat("distance", &c.distance_m, 0.3f, 50, "%.2f m", ImGuiSliderFlags_Logarithmic);
    ImGui::SliderFloat("fov", &c.fov_y_deg, 10, 100, "%.0f\xc2\xb0");
    ImGui::TextDisabled("left drag: orbit, right/middle: pan, wheel: zoom,\ndouble-click a joint: centre it");
}

void plot_with_frame(const char * label, const std::vector<float> & v, int frame, int prefix, float scale_max, const char * overlay) {
    if (v.empty()) return;
    ImGui::PlotLines(label, v.data(), int(v.size()), 0, overlay, 0, scale_max, {ImGui::GetContentRegionAvail().x, 60});
    mark_frame(prefix, int(v.size()), IM_COL32(120, 120, 130, 160), 1);
    mark_frame(frame, int(v.size()), IM_COL32(30, 30, 40, 255));
}

void inspect_panel(viewer_state & s, const panel_context & c) {
    if (!ImGui::CollapsingHeader("Inspect", ImGuiTreeNodeFlags_DefaultOpen)) return;
    inspect_state & in = s.inspect;
    if (in.hovered >= 0) ImGui::Text("hover: %s", skeleton::names[size_t(in.hovered)]);
    int j = in.joint;
    ImGui::SetNextItemWidth(-1);
    if (ImGui::BeginCombo("##joint", j >= 0 ? skeleton::names[size_t(j)] : "click a joint (or pick one)")) {
        for (int k = -1; k < skeleton::n_joints; ++k)
            if (ImGui::Selectable(k < 0 ? "(none)" : skeleton::names[size_t(k)], k == j)) in.joint = k;
        ImGui::EndCombo();
    }
    if (in.joint < 0 || !c.clip || !c.scene_opt) return;
    const int f = std::clamp(s.timeline.frame, 0, c.clip->frames - 1);
    const std::vector<float> sig = joint_sigma_series(*c.clip, *c.scene_opt, in.joint);
    const std::vector<float> err = joint_error_series(*c.clip, *c.scene_opt, in.joint);
    char buf[96];
    std::snprintf(buf, sizeof buf, "\xcf\x83 %.0f mm", double(sig.empty() ? 0 : sig[size_t(f)] * 1000));
    const float smax = sig.empty() ? 1 : *std::max_element(sig.begin(), sig.end()) * 1.1f + 1e-4f;
    plot_with_frame("##sigma", sig, f, s.timeline.prefix, smax, buf);
    if (!err.empty() && err[size_t(f)] >= 0) ImGui::Text("error against GT: %.0f mm", double(err[size_t(f)] * 1000));
    else ImGui::TextDisabled("no ground truth at this frame");
}

void denoise_panel(viewer_state & s) {
    if (!ImGui::CollapsingHeader("Denoising", ImGuiTreeNodeFlags_DefaultOpen)) return;
    const int T = s.results ? s.results->steps : 0;
    if (T <= 0) {
        ImGui::TextDisabled("no recorded steps (predict here, or mdmp predict --keep-steps)");
        s.denoise.active = false;
        return;
    }
    denoise_state & d = s.denoise;
    ImGui::Checkbox("show step", &d.active);
    ImGui::SameLine();
    ImGui::Checkbox("play", &d.playing);
    if (d.playing) d.active = true;
    int t = T - 1 - std::clamp(d.step, 0, T - 1); // the slider runs t = T-1 .. 0 (noise to the sample)
    if (ImGui::SliderInt("t", &t, T - 1, 0, "t = %d")) {
        d.step = T - 1 - t;
        d.active = true;
    }
    ImGui::TextDisabled("the x0 predicted at step t (t = 0: the sample)");
}

void export_panel(viewer_state & s, panel_edits & e, const panel_context & c, panel_actions & out) {
    if (!ImGui::CollapsingHeader("Export")) return;
    ImGui::InputText("##shot", &e.screenshot_path);
    ImGui::SameLine();
    if (ImGui::Button("Screenshot")) {
        out.screenshot = e.screenshot_path;
        out.screenshot_view_only = e.screenshot_view_only;
    }
    ImGui::Checkbox("3D view only (else the window)", &e.screenshot_view_only);
    ImGui::InputText("##video", &e.video_path);
    ImGui::SameLine();
    ImGui::BeginDisabled(c.video_running || !c.clip);
    if (ImGui::Button("Video")) out.video = e.video_path;
    ImGui::EndDisabled();
    if (c.video_running) ImGui::ProgressBar(c.video_total ? float(c.video_done) / float(c.video_total) : 0, {-1, 0}, "rendering video of this view");
    else if (!c.video_status.empty()) ImGui::TextWrapped("%s", c.video_status.c_str());
    ImGui::InputText("##save", &e.save_path);
    ImGui::SameLine();
    ImGui::BeginDisabled(!s.results);
    if (ImGui::Button("Save results")) out.save = e.save_path;
    ImGui::EndDisabled();
}

void sidebar(viewer_state & s, panel_edits & e, const panel_context & c, float height, panel_actions & out) {
    ImGui::SetNextWindowPos({0, 0}, ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize({sidebar_width, height - timeline_height}, ImGuiCond_FirstUseEver);
    ImGui::Begin("MDMP Studio", nullptr, ImGuiWindowFlags_NoCollapse);
    ImGui::PushItemWidth(-112); // room for the labels on the right
    files_panel(s, e, out);
    predict_panel(s, out);
    layers_panel(s);
    camera_panel(s, out);
    inspect_panel(s, c);
    denoise_panel(s);
    export_panel(s, e, c, out);
    ImGui::PopItemWidth();
    ImGui::End();
}

void transport(viewer_state & s) {
    timeline_state & t = s.timeline;
    if (ImGui::Button(t.playing ? "Pause" : "Play", {60, 0})) toggle_play(t);
    ImGui::SameLine();
    if (ImGui::ArrowButton("back", ImGuiDir_Left)) step(t, -1);
    ImGui::SameLine();
    if (ImGui::ArrowButton("fwd", ImGuiDir_Right)) step(t, +1);
    ImGui::SameLine();
    ImGui::Checkbox("loop", &t.loop);
    ImGui::SameLine();
    if (ImGui::SmallButton("[")) set_loop_begin(t);
    ImGui::SameLine();
    if (ImGui::SmallButton("]")) set_loop_end(t);
    ImGui::SameLine();
    ImGui::Text("%d..%d", loop_first(t), loop_last(t));
    ImGui::SameLine();
    ImGui::SetNextItemWidth(140);
    float sp = t.speed;
    if (ImGui::SliderFloat("speed", &sp, min_speed, max_speed, "%.2fx", ImGuiSliderFlags_Logarithmic)) set_speed(t, sp);
    ImGui::SameLine();
    const bool observed = t.frame < t.prefix;
    ImGui::TextColored(observed ? grey : orange, "%s", observed ? "observed" : "predicted");
    ImGui::SameLine();
    ImGui::TextDisabled("%.2f s", double(t.frame) / double(std::max(t.fps, 1.0f)));
}

void timeline_bar(viewer_state & s, const panel_context & c, float width, float height) {
    ImGui::SetNextWindowPos({0, height - timeline_height}, ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize({width, timeline_height}, ImGuiCond_FirstUseEver);
    ImGui::Begin("Timeline", nullptr, ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoScrollbar);
    timeline_state & t = s.timeline;
    transport(s);
    ImGui::SetNextItemWidth(-1);
    int f = t.frame;
    if (ImGui::SliderInt("##frame", &f, 0, last_frame(t), "frame %d")) scrub(t, f);
    mark_frame(t.prefix, t.frames, IM_COL32(220, 110, 30, 255), 3);
    if (c.clip && c.scene_opt && c.scene_opt->zones != render::zone_stat::none) {
        const std::vector<float> z = zone_size_series(*c.clip, *c.scene_opt);
        const float zmax = z.empty() ? 1 : *std::max_element(z.begin(), z.end()) * 1.1f + 1e-4f;
        char buf[96];
        std::snprintf(buf, sizeof buf, "zone size: mean \xcf\x83 of the zone joints, %.0f mm", double(z.empty() ? 0 : z[size_t(std::clamp(t.frame, 0, int(z.size()) - 1))] * 1000));
        ImGui::PlotLines("##zones", z.data(), int(z.size()), 0, buf, 0, zmax, {ImGui::GetContentRegionAvail().x, std::max(ImGui::GetContentRegionAvail().y - 24, 20.0f)});
        mark_frame(t.prefix, int(z.size()), IM_COL32(220, 110, 30, 200), 2);
        mark_frame(t.frame, int(z.size()), IM_COL32(30, 30, 40, 255));
    } else {
        ImGui::TextDisabled(c.clip ? "zone size: no zones in this view (choose an index the results hold)" : "zone size: nothing loaded");
        ImGui::Dummy({1, std::max(ImGui::GetContentRegionAvail().y - 24, 1.0f)});
    }
    ImGui::TextDisabled("%s   |   %.0f fps   |   H: help", s.status.empty() ? "ready" : s.status.c_str(), double(c.fps_ui));
    ImGui::End();
}

void help_overlay(viewer_state & s, float width, float height) {
    if (!s.show_help) return;
    const float x0 = s.show_ui ? sidebar_width : 0, h = s.show_ui ? height - timeline_height : height;
    ImGui::SetNextWindowPos({x0 + (width - x0) * 0.5f, h * 0.5f}, ImGuiCond_Always, {0.5f, 0.5f}); // centred on the 3D view
    ImGui::Begin("Keyboard shortcuts", &s.show_help, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
    const char * rows[][2] = {{"space", "play / pause"}, {"left / right", "step one frame"}, {"Home / End", "first / last frame"},
                              {"[ / ]", "loop from / to this frame"}, {"\\", "clear the loop marks"}, {"1 2 3 4", "camera: front, side, top, 3/4"},
                              {"F", "follow the root"}, {"U", "hide / show the panels"}, {"H or F1", "this help"}, {"Esc", "cancel the prediction"}};
    for (auto & r : rows) {
        ImGui::TextColored(orange, "%-14s", r[0]);
        ImGui::SameLine(130);
        ImGui::TextUnformatted(r[1]);
    }
    ImGui::Separator();
    ImGui::TextDisabled("mouse: left drag orbit, right/middle drag pan, wheel zoom, double-click a joint to centre it");
    ImGui::End();
}

} // namespace

panel_actions draw_panels(viewer_state & s, panel_edits & e, const panel_context & c, float width, float height) {
    panel_actions out;
    if (s.show_ui) {
        sidebar(s, e, c, height, out);
        timeline_bar(s, c, width, height);
    }
    help_overlay(s, width, height);
    return out;
}

bool handle_shortcut(viewer_state & s, int key) {
    timeline_state & t = s.timeline;
    switch (key) {
    case GLFW_KEY_SPACE: toggle_play(t); return true;
    case GLFW_KEY_LEFT: step(t, -1); return true;
    case GLFW_KEY_RIGHT: step(t, +1); return true;
    case GLFW_KEY_HOME: home(t); return true;
    case GLFW_KEY_END: end(t); return true;
    case GLFW_KEY_LEFT_BRACKET: set_loop_begin(t); return true;
    case GLFW_KEY_RIGHT_BRACKET: set_loop_end(t); return true;
    case GLFW_KEY_BACKSLASH: clear_loop_marks(t); return true;
    case GLFW_KEY_H:
    case GLFW_KEY_F1: s.show_help = !s.show_help; return true;
    case GLFW_KEY_U: s.show_ui = !s.show_ui; return true;
    case GLFW_KEY_F: s.camera.follow_root = !s.camera.follow_root; return true;
    case GLFW_KEY_1: case GLFW_KEY_2: case GLFW_KEY_3: case GLFW_KEY_4:
        s.camera.preset = camera_preset(key - GLFW_KEY_1);
        s.camera.reframe = true;
        return true;
    default: return false;
    }
}

std::vector<float> zone_size_series(const render::clip & c, const render::scene_options & o) {
    std::vector<int> joints = o.zone_joints;
    if (joints.empty()) joints.assign(skeleton::default_zone_joints.begin(), skeleton::default_zone_joints.end());
    std::vector<float> v(size_t(c.frames), 0.0f);
    if (o.zones == render::zone_stat::none || joints.empty() || o.zone_scale <= 0) return v;
    for (int f = 0; f < c.frames; ++f) {
        float sum = 0;
        for (int j : joints) sum += render::zone_radius(c, o, f, j);
        v[size_t(f)] = sum / (float(joints.size()) * o.zone_scale);
    }
    return v;
}

std::vector<float> joint_sigma_series(const render::clip & c, const render::scene_options & o, int joint) {
    std::vector<float> v(size_t(c.frames), 0.0f);
    if (o.zones == render::zone_stat::none || o.zone_scale <= 0) return v;
    for (int f = 0; f < c.frames; ++f) v[size_t(f)] = render::zone_radius(c, o, f, joint) / o.zone_scale;
    return v;
}

std::vector<float> joint_error_series(const render::clip & c, const render::scene_options & o, int joint) {
    std::vector<float> v(size_t(c.frames), -1.0f);
    for (int f = 0; f < std::min(c.frames, c.r.gt_frames); ++f) {
        const render::vec3 p = render::highlighted_joints(c, o, f)[size_t(joint)];
        const float * g = &c.r.gt_xyz[(size_t(f) * skeleton::n_joints + size_t(joint)) * 3];
        v[size_t(f)] = std::sqrt((p[0] - g[0]) * (p[0] - g[0]) + (p[1] - g[1]) * (p[1] - g[1]) + (p[2] - g[2]) * (p[2] - g[2]));
    }
    return v;
}

} // namespace mdmp::viewer
