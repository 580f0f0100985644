#include "render/egl-context.h"

#include "engine/core/error.h"
#include "engine/core/option-table.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#ifndef EGL_PLATFORM_SURFACELESS_MESA
#define EGL_PLATFORM_SURFACELESS_MESA 0x31DD
#endif
#ifndef EGL_PLATFORM_GBM_MESA
#define EGL_PLATFORM_GBM_MESA 0x31D7
#endif

namespace mdmp::render {

namespace {

const char * egl_error_name(EGLint e) {
    switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    default: return "unknown EGL error";
    }
}

std::string last_egl_error() {
    const EGLint e = eglGetError();
    return mdmp::format("%s (0x%04x)", egl_error_name(e), unsigned(e));
}

bool has_ext(const char * list, const char * name) {
    if (!list) return false;
    const size_t n = std::strlen(name);
    for (const char * p = list; (p = std::strstr(p, name)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::string env(const char * name) {
    const char * v = std::getenv(name);
    return v ? v : "";
}

struct candidate {
    std::string name;
    EGLDisplay display = EGL_NO_DISPLAY;
};

// GL entry points needed before the loader exists (strings and limits).
using get_string_fn = const unsigned char * (*)(unsigned);
using get_integer_fn = void (*)(unsigned, int *);
constexpr unsigned gl_vendor = 0x1F00, gl_renderer = 0x1F01, gl_version = 0x1F02, gl_glsl = 0x8B8C,
                   gl_max_samples = 0x8D57;

} // namespace

struct egl_context::state {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    EGLSurface surface = EGL_NO_SURFACE; // 1x1 pbuffer only when surfaceless make-current is missing
    ~state() {
        if (display == EGL_NO_DISPLAY) return;
        eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
        if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
        eglTerminate(display);
        eglReleaseThread();
    }
};

egl_context::egl_context() = default;
egl_context::egl_context(egl_context &&) noexcept = default;
egl_context & egl_context::operator=(egl_context &&) noexcept = default;
egl_context::~egl_context() = default;

void * egl_context::proc_address(const char * name) { return reinterpret_cast<void *>(eglGetProcAddress(name)); }

gl_api load_gl_api() { return load_gl_api(&egl_context::proc_address); }

void egl_context::release_current() const {
    if (state_ && !eglMakeCurrent(state_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT))
        fail("eglMakeCurrent (release) failed: %s", last_egl_error().c_str());
}

void egl_context::make_current() const {
    if (!state_) fail("EGL: make_current on an empty context");
    if (!eglMakeCurrent(state_->display, state_->surface, state_->surface, state_->context))
        fail("eglMakeCurrent failed: %s", last_egl_error().c_str());
}

std::string egl_context::describe() const {
    return mdmp::format("%s %d.%d%s on %s (%s) via EGL %s%s", info_.gles ? "OpenGL ES" : "OpenGL", info_.major,
                        info_.minor, info_.gles ? "" : " core", info_.renderer.c_str(), info_.version.c_str(),
                        info_.platform.c_str(), info_.software ? " [software renderer]" : "");
}

namespace {

// The options with the environment filled in ($MDMP_EGL_PLATFORM, $MDMP_EGL_DEVICE, $MDMP_GL_API), checked.
egl_options resolved(const egl_options & opt_in) {
    egl_options opt = opt_in;
    if (opt.platform.empty()) opt.platform = env("MDMP_EGL_PLATFORM");
    if (opt.device < 0 && !env("MDMP_EGL_DEVICE").empty()) {
        const std::string v = env("MDMP_EGL_DEVICE");
        const auto d = to_integer(v);
        if (!d || *d < 0 || *d > std::numeric_limits<int>::max()) fail("MDMP_EGL_DEVICE='%s': expected a device index (0, 1, ...)", v.c_str());
        opt.device = int(*d);
        if (opt.platform.empty()) opt.platform = "device";
    }
    if (opt.api.empty()) opt.api = env("MDMP_GL_API");
    if (!opt.api.empty() && opt.api != "gl" && opt.api != "gles") fail("GL API '%s' is unknown; known APIs: gl, gles", opt.api.c_str());
    const std::string & forced = opt.platform;
    if (!forced.empty() && forced != "device" && forced != "surfaceless" && forced != "gbm" && forced != "default")
        fail("EGL platform '%s' is unknown; known platforms: device, surfaceless, gbm, default", forced.c_str());
    return opt;
}

// What the current context is: the GL strings, the MSAA limit, whether it is a software renderer.
void read_context_info(egl_context_info & in, bool software_device) {
    auto gs = reinterpret_cast<get_string_fn>(eglGetProcAddress("glGetString"));
    auto gi = reinterpret_cast<get_integer_fn>(eglGetProcAddress("glGetIntegerv"));
    auto str = [&](unsigned e) {
        const unsigned char * s = gs ? gs(e) : nullptr;
        return std::string(s ? reinterpret_cast<const char *>(s) : "?");
    };
    in.vendor = str(gl_vendor);
    in.renderer = str(gl_renderer);
    in.version = str(gl_version);
    in.glsl_version = str(gl_glsl);
    if (gi) gi(gl_max_samples, &in.max_samples);
    if (in.max_samples < 1) in.max_samples = 1;
    const std::string & r = in.renderer;
    in.software = software_device || r.find("llvmpipe") != std::string::npos ||
                  r.find("softpipe") != std::string::npos || r.find("swrast") != std::string::npos ||
                  r.find("Software") != std::string::npos;
}

} // namespace

egl_context egl_context::create(const egl_options & opt_in) {
    const egl_options opt = resolved(opt_in);
    const std::string & forced = opt.platform;

    const char * client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    std::vector<std::string> tried;
    auto log = [&](const std::string & s) {
        tried.push_back(s);
        if (opt.verbose) std::fprintf(stderr, "egl: %s\n", s.c_str());
    };

    // Each attempt yields a display or a reason; the first display on which a context can be made wins.
    auto try_display = [&](const std::string & name, EGLDisplay dpy, bool software_device, egl_context & out) -> bool {
        if (dpy == EGL_NO_DISPLAY) {
            log(name + ": no display (" + last_egl_error() + ")");
            return false;
        }
        EGLint maj = 0, min = 0;
        if (!eglInitialize(dpy, &maj, &min)) {
            log(name + ": eglInitialize failed (" + last_egl_error() + ")");
            return false;
        }
        const char * dext = eglQueryString(dpy, EGL_EXTENSIONS);
        const bool no_config = has_ext(dext, "EGL_KHR_no_config_context") || has_ext(dext, "EGL_MESA_configless_context");
        const bool surfaceless = has_ext(dext, "EGL_KHR_surfaceless_context");
        struct api_try { EGLenum api; int major, minor; bool gles; };
        std::vector<api_try> apis;
        if (opt.api != "gles") apis = {{EGL_OPENGL_API, 4, 5, false}, {EGL_OPENGL_API, 4, 3, false}, {EGL_OPENGL_API, 3, 3, false}};
        if (opt.api != "gl") {
            apis.push_back({EGL_OPENGL_ES_API, 3, 2, true});
            apis.push_back({EGL_OPENGL_ES_API, 3, 0, true});
        }
        for (const api_try & a : apis) {
            if (!eglBindAPI(a.api)) continue;
            EGLConfig config = nullptr;
            if (!no_config || !surfaceless) {
                const EGLint cfg_attr[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8,
                                           EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_RENDERABLE_TYPE,
                                           a.gles ? EGL_OPENGL_ES3_BIT : EGL_OPENGL_BIT, EGL_NONE};
                EGLint n = 0;
                if (!eglChooseConfig(dpy, cfg_attr, &config, 1, &n) || n < 1) continue;
            }
            std::vector<EGLint> attr = {EGL_CONTEXT_MAJOR_VERSION, a.major, EGL_CONTEXT_MINOR_VERSION, a.minor};
            if (!a.gles) {
                attr.push_back(EGL_CONTEXT_OPENGL_PROFILE_MASK);
                attr.push_back(EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT);
            }
            attr.push_back(EGL_NONE);
            EGLContext ctx = eglCreateContext(dpy, config, EGL_NO_CONTEXT, attr.data());
            if (ctx == EGL_NO_CONTEXT) {
                log(mdmp::format("%s: %s %d.%d context failed (%s)", name.c_str(), a.gles ? "GLES" : "GL core", a.major,
                                 a.minor, last_egl_error().c_str()));
                continue;
            }
            EGLSurface surf = EGL_NO_SURFACE;
            if (!surfaceless) {
                const EGLint pb[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
                surf = eglCreatePbufferSurface(dpy, config, pb);
            }
            if (!eglMakeCurrent(dpy, surf, surf, ctx)) {
                log(name + ": eglMakeCurrent failed (" + last_egl_error() + ")");
                if (surf != EGL_NO_SURFACE) eglDestroySurface(dpy, surf);
                eglDestroyContext(dpy, ctx);
                continue;
            }
            out.state_ = std::make_unique<state>();
            out.state_->display = dpy;
            out.state_->context = ctx;
            out.state_->surface = surf;
            egl_context_info & in = out.info_;
            in.platform = name;
            in.gles = a.gles;
            in.major = a.major;
            in.minor = a.minor;
            read_context_info(in, software_device);
            return true;
        }
        eglTerminate(dpy);
        return false;
    };

    egl_context out;
    const bool any = forced.empty();
    // 1+2. The device platform, hardware devices first (or the one asked for).
    if ((any || forced == "device") && get_platform_display && has_ext(client_ext, "EGL_EXT_platform_device")) {
        auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
        auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
        EGLint n = 0;
        std::vector<EGLDeviceEXT> devs(16);
        if (query_devices && query_devices(EGLint(devs.size()), devs.data(), &n)) {
            devs.resize(size_t(n));
            struct dev { int index; bool software; };
            std::vector<dev> order;
            for (int i = 0; i < n; ++i) {
                const char * de = query_device_string ? query_device_string(devs[size_t(i)], EGL_EXTENSIONS) : nullptr;
                const bool sw = has_ext(de, "EGL_MESA_device_software");
                const char * drm = has_ext(de, "EGL_EXT_device_drm") && query_device_string
                                       ? query_device_string(devs[size_t(i)], EGL_DRM_DEVICE_FILE_EXT) : nullptr;
                const bool hw = !sw && (drm != nullptr || has_ext(de, "EGL_NV_device_cuda"));
                order.push_back({i, !hw});
            }
            std::stable_sort(order.begin(), order.end(), [](const dev & a, const dev & b) { return a.software < b.software; });
            if (opt.device >= 0) {
                if (opt.device >= n) fail("EGL device %d asked for, but only %d device(s) exist", opt.device, int(n));
                order = {{opt.device, false}};
            }
            for (const dev & d : order) {
                const std::string name = mdmp::format("device %d", d.index);
                if (try_display(name, get_platform_display(EGL_PLATFORM_DEVICE_EXT, devs[size_t(d.index)], nullptr), d.software, out))
                    return out;
            }
        } else {
            log("device: eglQueryDevicesEXT failed");
        }
    } else if (any || forced == "device") {
        log("device: EGL_EXT_platform_device is not supported");
    }
    // 3. Mesa surfaceless.
    if ((any || forced == "surfaceless") && get_platform_display && has_ext(client_ext, "EGL_MESA_platform_surfaceless")) {
        if (try_display("surfaceless", get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), false, out))
            return out;
    } else if (any || forced == "surfaceless") {
        log("surfaceless: EGL_MESA_platform_surfaceless is not supported");
    }
    // 4. GBM needs a render node and libgbm; it is only reported here (not linked) to keep X and DRM out.
    if (any || forced == "gbm") {
        bool node = false;
        std::error_code ec;
        for (const auto & e : std::filesystem::directory_iterator("/dev/dri", ec))
            if (e.path().filename().string().rfind("renderD", 0) == 0) node = true;
        log(node ? "gbm: a render node exists but GBM is not built in; use MDMP_EGL_PLATFORM=device"
                 : "gbm: no /dev/dri/renderD* node");
    }
    // 5. eglGetDisplay(EGL_DEFAULT_DISPLAY) can become an X11 client when DISPLAY is set, so it runs only on request.
    if (forced == "default") {
        if (try_display("default display", eglGetDisplay(EGL_DEFAULT_DISPLAY), false, out)) return out;
    }
    std::string why;
    for (const auto & t : tried) why += (why.empty() ? "" : "; ") + t;
    fail("no headless EGL display could be created (tried: %s)", why.empty() ? "nothing" : why.c_str());
}

} // namespace mdmp::render
