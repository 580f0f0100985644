// The viewer's window: GLFW, an OpenGL 3.3+ core context with a depth buffer, made current on the
// creating thread. RAII: the destructor destroys the window and terminates GLFW. Input that arrives by
// callback (dropped files, the wheel, key presses, typed characters for ImGui) is queued in
// window_events until the main loop takes it; mouse position and buttons are polled.
//
//   window w({.width = 1280, .height = 800, .title = "MDMP Studio"});   // throws no_display_error
//   renderer r(query_gl_caps(load_gl_api(window::loader())), window::loader(), {...});
//   while (!w.should_close()) { w.poll(); window_events e = w.take_events(); ...; w.swap(); }
#pragma once
#include "engine/core/error.h"
#include "render/gl.h"

#include <string>
#include <vector>

struct GLFWwindow;

namespace mdmp::viewer {

// glfwInit or window/context creation failed (no DISPLAY, no GL 3.3): the viewer falls back to the
// offline view. The message starts with "no display: ".
struct no_display_error : error {
    using error::error;
};

struct window_options {
    int width = 1280, height = 800;   // logical size (screen coordinates)
    int x = -1, y = -1;               // position; -1: the window manager's choice
    std::string title = "MDMP Studio";
    bool vsync = true;                // false: swap without waiting (benchmarks, scripts under Xvfb)
    bool visible = true;
};

struct key_event {
    int key = 0;        // GLFW_KEY_*
    int mods = 0;       // GLFW_MOD_*
    bool repeat = false;
};

struct window_events {
    std::vector<std::string> drops;   // paths dropped on the window
    std::vector<key_event> keys;      // presses and repeats, in order
    double scroll_y = 0;              // wheel, summed (positive: away from the user)
    int double_clicks = 0;            // left-button double clicks (two presses within 0.3 s, 4 px)
};

class window {
public:
    explicit window(const window_options & opt);
    ~window();
    window(const window &) = delete;
    window & operator=(const window &) = delete;

    static render::gl_loader loader(); // glfwGetProcAddress, for load_gl_api and the renderer

    void poll();                       // glfwPollEvents
    void wait(double timeout_s);       // glfwWaitEventsTimeout: idle without spinning
    void swap();
    bool should_close() const;
    void request_close();
    window_events take_events();

    void framebuffer_size(int & w, int & h) const;  // pixels (the GL viewport)
    void window_size(int & w, int & h) const;       // screen coordinates
    void position(int & x, int & y) const;
    void cursor(double & x, double & y) const;      // screen coordinates, top-left origin
    bool mouse_down(int button) const;              // GLFW_MOUSE_BUTTON_*
    bool key_down(int key) const;
    void set_title(const std::string & title);
    void set_size(int w, int h);
    GLFWwindow * handle() const { return w_; }

private:
    static void on_drop(GLFWwindow * w, int n, const char ** paths);
    static void on_scroll(GLFWwindow * w, double dx, double dy);
    static void on_key(GLFWwindow * w, int key, int scancode, int action, int mods);
    static void on_mouse_button(GLFWwindow * w, int button, int action, int mods);

    GLFWwindow * w_ = nullptr;
    window_events pending_;
    double last_click_s_ = -1, last_click_x_ = 0, last_click_y_ = 0;
};

} // namespace mdmp::viewer
