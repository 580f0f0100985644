#include "render/gl.h"

#include "engine/core/error.h"
#include "render/egl-context.h"

namespace mdmp::render {

gl_api load_gl_api() {
    gl_api g;
#define MDMP_GL_LOAD(type, name)                                                                                  \
    g.name = reinterpret_cast<type>(egl_context::proc_address("gl" #name));                                      \
    if (!g.name) fail("the GL context lacks gl" #name);
    MDMP_GL_FUNCTIONS(MDMP_GL_LOAD)
#undef MDMP_GL_LOAD
#define MDMP_GL_LOAD_OPTIONAL(type, name) g.name = reinterpret_cast<type>(egl_context::proc_address("gl" #name));
    MDMP_GL_OPTIONAL_FUNCTIONS(MDMP_GL_LOAD_OPTIONAL)
#undef MDMP_GL_LOAD_OPTIONAL
    return g;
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
