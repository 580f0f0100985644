#include "render/gl.h"

#include "engine/core/error.h"

#include <cstdio>
#include <cstring>

namespace mdmp::render {

gl_api load_gl_api(gl_loader load) {
    if (!load) fail("load_gl_api: the GL function loader is null");
    gl_api g;
#define MDMP_GL_LOAD(type, name)                                                                                  \
    g.name = reinterpret_cast<type>(load("gl" #name));                                                           \
    if (!g.name) fail("the GL context lacks gl" #name);
    MDMP_GL_FUNCTIONS(MDMP_GL_LOAD)
#undef MDMP_GL_LOAD
#define MDMP_GL_LOAD_OPTIONAL(type, name) g.name = reinterpret_cast<type>(load("gl" #name));
    MDMP_GL_OPTIONAL_FUNCTIONS(MDMP_GL_LOAD_OPTIONAL)
#undef MDMP_GL_LOAD_OPTIONAL
    return g;
}

gl_caps query_gl_caps(const gl_api & gl) {
    auto str = [&](GLenum e) {
        const GLubyte * s = gl.GetString(e);
        return std::string(s ? reinterpret_cast<const char *>(s) : "");
    };
    gl_caps c;
    c.renderer = str(GL_RENDERER);
    c.version = str(GL_VERSION);
    // "OpenGL ES 3.2 Mesa ..." or "4.5 (Core Profile) Mesa ...".
    const char * es = "OpenGL ES ";
    c.gles = c.version.rfind(es, 0) == 0;
    if (std::sscanf(c.version.c_str() + (c.gles ? std::strlen(es) : 0), "%d.%d", &c.major, &c.minor) != 2)
        fail("GL_VERSION '%s' does not start with MAJOR.MINOR", c.version.c_str());
    gl.GetIntegerv(GL_MAX_SAMPLES, &c.max_samples);
    if (c.max_samples < 1) c.max_samples = 1;
    for (const char * sw : {"llvmpipe", "softpipe", "swrast", "Software"})
        if (c.renderer.find(sw) != std::string::npos) c.software = true;
    return c;
}

void check_gl(const gl_api & gl, const char * what) {
    const GLenum e = gl.GetError();
    if (e == GL_NO_ERROR) return;
    const char * name = e == GL_INVALID_ENUM ? "GL_INVALID_ENUM" : e == GL_INVALID_VALUE ? "GL_INVALID_VALUE"
                      : e == GL_INVALID_OPERATION ? "GL_INVALID_OPERATION" : e == GL_OUT_OF_MEMORY ? "GL_OUT_OF_MEMORY"
                      : e == GL_INVALID_FRAMEBUFFER_OPERATION ? "GL_INVALID_FRAMEBUFFER_OPERATION" : "unknown";
    fail("GL error 0x%04x (%s) after %s", unsigned(e), name, what);
}

} // namespace mdmp::render
