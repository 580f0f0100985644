// Headless OpenGL context through EGL that never touches X: no window, no DISPLAY needed.
//
//   mdmp::render::egl_context ctx = mdmp::render::egl_context::create({});   // throws mdmp::error
//   std::fprintf(stderr, "%s\n", ctx.describe().c_str());                    // renderer, version, platform
//   ... GL calls (through render/gl.h, loaded with eglGetProcAddress) ...
//
// Platform order: MDMP_EGL_PLATFORM / MDMP_EGL_DEVICE (or the options), then EGL_EXT_platform_device
// (hardware devices first), then EGL_MESA_platform_surfaceless, then GBM on /dev/dri/renderD*, and
// eglGetDisplay(EGL_DEFAULT_DISPLAY) only as a last resort and only when explicitly allowed.
// APIs: desktop GL core 4.5, 4.3, 3.3, then GLES 3.2, 3.0. The only file that includes <EGL/egl.h>.
#pragma once
#include "render/gl.h"

#include <memory>
#include <string>

namespace mdmp::render {

struct egl_options {
    std::string platform;      // "" (auto, or $MDMP_EGL_PLATFORM) | device | surfaceless | gbm | default
    int device = -1;           // EGL device index for the device platform (-1: auto, or $MDMP_EGL_DEVICE)
    std::string api;           // "" (auto, or $MDMP_GL_API): GL core then GLES | gl | gles
    bool verbose = false;      // log every attempt to stderr
};

struct egl_context_info {
    std::string platform;      // the platform that worked ("device 0", "surfaceless", ...)
    std::string renderer, vendor, version, glsl_version;
    bool gles = false;         // true: OpenGL ES context (shaders use "#version 300 es")
    int major = 0, minor = 0;
    bool software = false;     // llvmpipe, softpipe, swrast or EGL_MESA_device_software
    int max_samples = 1;       // GL_MAX_SAMPLES
};

// The part of the context info the GL backend needs (render/gl.h).
inline gl_caps caps_of(const egl_context_info & i) {
    return {i.gles, i.major, i.minor, i.software, i.max_samples, i.renderer, i.version};
}

class egl_context {
public:
    // Creates the display and a context and makes it current on this thread; throws mdmp::error naming
    // every platform tried and why it failed.
    static egl_context create(const egl_options & opt);

    egl_context();
    egl_context(egl_context &&) noexcept;
    egl_context & operator=(egl_context &&) noexcept;
    egl_context(const egl_context &) = delete;
    egl_context & operator=(const egl_context &) = delete;
    ~egl_context(); // releases current, destroys the context, terminates the display

    const egl_context_info & info() const { return info_; }
    gl_caps caps() const { return caps_of(info_); }
    // The loader for load_gl_api and the renderer: proc_address.
    static gl_loader loader() { return &proc_address; }
    std::string describe() const; // one line: "GL 4.5 core on llvmpipe (...) via surfaceless [software]"
    void make_current() const;
    // Lets go of the context on this thread, so that another one can make it current (made on a thread of
    // its own while the caller reads its input).
    void release_current() const;
    explicit operator bool() const { return state_ != nullptr; }

    // Resolves a GL entry point (eglGetProcAddress); nullptr when absent.
    static void * proc_address(const char * name);

private:
    struct state;
    std::unique_ptr<state> state_;
    egl_context_info info_;
};

} // namespace mdmp::render
