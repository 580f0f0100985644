// Dear ImGui on the viewer's window: the context, the GLFW and OpenGL3 backends (compiled from Debian's
// libimgui-dev sources), a style, and imgui.ini in the user's config dir ($XDG_CONFIG_HOME/mdmp or
// ~/.config/mdmp, created on demand). One per window; the window's context must be current.
//
//   imgui_layer ui(win);
//   ui.begin_frame();  ...ImGui calls...;  ui.end_frame();   // draws into the bound framebuffer
#pragma once
#include <string>

namespace mdmp::viewer {

class window;

// The viewer's config directory ("" when neither $XDG_CONFIG_HOME nor $HOME is set); created when
// `create` is true (errors ignored: settings are a convenience).
std::string config_dir(bool create);

class imgui_layer {
public:
    // ini_path "": config_dir()/imgui.ini; "-": no ini file (scripts and tests get the default layout).
    imgui_layer(window & w, const std::string & ini_path = "");
    ~imgui_layer();
    imgui_layer(const imgui_layer &) = delete;
    imgui_layer & operator=(const imgui_layer &) = delete;

    void begin_frame();
    void end_frame();          // ImGui::Render and the OpenGL3 backend's draw
    bool wants_mouse() const;  // the pointer is over a panel: the 3D view ignores it
    bool wants_keyboard() const;
    const std::string & ini_path() const { return ini_; }

private:
    std::string ini_;
};

} // namespace mdmp::viewer
