// GLFW window and context (see window.h). Callbacks are installed before ImGui's backend, which chains
// to them, so both the UI and the viewer see every event.
#include "viewer/window.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cmath>
#include <string>

namespace mdmp::viewer {

namespace {

std::string g_last_glfw_error; // GLFW reports errors through a callback; the constructor quotes the last one

void on_glfw_error(int code, const char * text) { g_last_glfw_error = format("%s (GLFW error 0x%x)", text ? text : "?", code); }

[[noreturn]] void fail_display(const char * what) {
    std::string why = g_last_glfw_error.empty() ? std::string("unknown reason") : g_last_glfw_error;
    throw no_display_error(format("no display: %s: %s", what, why.c_str()));
}

window * self(GLFWwindow * w) { return static_cast<window *>(glfwGetWindowUserPointer(w)); }

constexpr double double_click_s = 0.3, double_click_px = 4;

} // namespace

window::window(const window_options & opt) {
    g_last_glfw_error.clear();
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit()) fail_display("glfwInit failed");
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_DEPTH_BITS, 24);
    glfwWindowHint(GLFW_STENCIL_BITS, 8);
    glfwWindowHint(GLFW_VISIBLE, opt.visible ? GLFW_TRUE : GLFW_FALSE);
    w_ = glfwCreateWindow(opt.width, opt.height, opt.title.c_str(), nullptr, nullptr);
    if (!w_) {
        glfwTerminate();
        fail_display("cannot create a window with an OpenGL 3.3 core context");
    }
    if (opt.x >= 0 && opt.y >= 0) glfwSetWindowPos(w_, opt.x, opt.y);
    glfwMakeContextCurrent(w_);
    glfwSwapInterval(opt.vsync ? 1 : 0);
    glfwSetWindowUserPointer(w_, this);
    glfwSetDropCallback(w_, on_drop);
    glfwSetScrollCallback(w_, on_scroll);
    glfwSetKeyCallback(w_, on_key);
    glfwSetMouseButtonCallback(w_, on_mouse_button);
}

window::~window() {
    if (w_) glfwDestroyWindow(w_);
    glfwTerminate();
}

render::gl_loader window::loader() {
    return [](const char * name) -> void * { return reinterpret_cast<void *>(glfwGetProcAddress(name)); };
}

void window::poll() { glfwPollEvents(); }
void window::wait(double timeout_s) { glfwWaitEventsTimeout(timeout_s); }
void window::swap() { glfwSwapBuffers(w_); }
bool window::should_close() const { return glfwWindowShouldClose(w_); }
void window::request_close() { glfwSetWindowShouldClose(w_, GLFW_TRUE); }

window_events window::take_events() {
    window_events e = std::move(pending_);
    pending_ = {};
    return e;
}

void window::framebuffer_size(int & w, int & h) const { glfwGetFramebufferSize(w_, &w, &h); }
void window::window_size(int & w, int & h) const { glfwGetWindowSize(w_, &w, &h); }
void window::position(int & x, int & y) const { glfwGetWindowPos(w_, &x, &y); }
void window::cursor(double & x, double & y) const { glfwGetCursorPos(w_, &x, &y); }
bool window::mouse_down(int button) const { return glfwGetMouseButton(w_, button) == GLFW_PRESS; }
bool window::key_down(int key) const { return glfwGetKey(w_, key) == GLFW_PRESS; }
void window::set_title(const std::string & title) { glfwSetWindowTitle(w_, title.c_str()); }
void window::set_size(int w, int h) { glfwSetWindowSize(w_, w, h); }

void window::on_drop(GLFWwindow * w, int n, const char ** paths) {
    for (int i = 0; i < n; ++i) self(w)->pending_.drops.emplace_back(paths[i]);
}

void window::on_scroll(GLFWwindow * w, double, double dy) { self(w)->pending_.scroll_y += dy; }

void window::on_key(GLFWwindow * w, int key, int, int action, int mods) {
    if (action == GLFW_RELEASE) return;
    self(w)->pending_.keys.push_back({key, mods, action == GLFW_REPEAT});
}

void window::on_mouse_button(GLFWwindow * w, int button, int action, int) {
    if (button != GLFW_MOUSE_BUTTON_LEFT || action != GLFW_PRESS) return;
    window * me = self(w);
    double x = 0, y = 0;
    glfwGetCursorPos(w, &x, &y);
    const double t = glfwGetTime();
    if (me->last_click_s_ >= 0 && t - me->last_click_s_ < double_click_s && std::hypot(x - me->last_click_x_, y - me->last_click_y_) < double_click_px) {
        ++me->pending_.double_clicks;
        me->last_click_s_ = -1;
        return;
    }
    me->last_click_s_ = t;
    me->last_click_x_ = x;
    me->last_click_y_ = y;
}

} // namespace mdmp::viewer
