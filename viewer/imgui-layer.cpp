// Dear ImGui context and backends (see imgui-layer.h).
#include "viewer/imgui-layer.h"

#include "render/text.h"
#include "viewer/window.h"

#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <cstdlib>
#include <filesystem>

namespace mdmp::viewer {

std::string config_dir(bool create) {
    namespace fs = std::filesystem;
    fs::path dir;
    if (const char * x = std::getenv("XDG_CONFIG_HOME"); x && *x) dir = fs::path(x) / "mdmp";
    else if (const char * h = std::getenv("HOME"); h && *h) dir = fs::path(h) / ".config" / "mdmp";
    else return "";
    if (create) {
        std::error_code ec;
        fs::create_directories(dir, ec);
    }
    return dir.string();
}

namespace {

// A light theme matching the renderer's pale background, with rounded, slightly translucent panels.
void apply_style() {
    ImGui::StyleColorsLight();
    ImGuiStyle & s = ImGui::GetStyle();
    s.WindowRounding = 6;
    s.FrameRounding = 4;
    s.GrabRounding = 4;
    s.ScrollbarRounding = 6;
    s.WindowBorderSize = 1;
    s.FramePadding = {6, 3};
    s.ItemSpacing = {8, 5};
    s.Colors[ImGuiCol_WindowBg].w = 0.92f;
    s.Colors[ImGuiCol_TitleBgActive] = {0.86f, 0.55f, 0.25f, 1}; // the prediction's orange
    s.Colors[ImGuiCol_TitleBg] = {0.90f, 0.90f, 0.92f, 1};
    s.Colors[ImGuiCol_PlotLines] = {0.86f, 0.45f, 0.15f, 1};
}

// The renderer's font (DejaVu Sans) with Greek and the symbols the panels use (\u03c3, \u00b7, \u00b0);
// ImGui's built-in font when it cannot be read.
void load_font() {
    static const ImWchar ranges[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2000, 0x206F, 0x2190, 0x22FF, 0};
    ImGuiIO & io = ImGui::GetIO();
    std::string path;
    try {
        path = render::default_font_path();
    } catch (const std::exception &) {
        return;
    }
    if (!std::filesystem::exists(path) || !io.Fonts->AddFontFromFileTTF(path.c_str(), 15.0f, nullptr, ranges)) io.Fonts->AddFontDefault();
}

} // namespace

imgui_layer::imgui_layer(window & w, const std::string & ini_path) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO & io = ImGui::GetIO();
    if (ini_path == "-") {
        io.IniFilename = nullptr;
    } else {
        const std::string dir = ini_path.empty() ? config_dir(true) : "";
        ini_ = ini_path.empty() ? (dir.empty() ? "" : dir + "/imgui.ini") : ini_path;
        io.IniFilename = ini_.empty() ? nullptr : ini_.c_str();
    }
    apply_style();
    load_font();
    ImGui_ImplGlfw_InitForOpenGL(w.handle(), true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
}

imgui_layer::~imgui_layer() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
}

void imgui_layer::begin_frame() {
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
}

void imgui_layer::end_frame() {
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

bool imgui_layer::wants_mouse() const { return ImGui::GetIO().WantCaptureMouse; }
bool imgui_layer::wants_keyboard() const { return ImGui::GetIO().WantCaptureKeyboard; }

} // namespace mdmp::viewer
