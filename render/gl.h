// The GL entry points the renderer uses, loaded once per context through a caller's function loader
// (eglGetProcAddress, a window toolkit's GetProcAddress), so one code path serves desktop GL core and GLES 3
// contexts, headless or in a window, and nothing links libGL. Plus what the context can do (gl_caps) and
// move-only RAII handles. No EGL here: render/egl-context.h supplies a loader for headless contexts.
//
//   gl_api gl = load_gl_api(&egl_context::proc_address);   // any loader, with the context current
//   gl_caps caps = query_gl_caps(gl);                        // or egl_context::caps()
//   gl_buffer vbo = make_buffer(gl);                         // glDeleteBuffers in the destructor
#pragma once
#include <GL/glcorearb.h>

#include <string>
#include <utility>

namespace mdmp::render {

#define MDMP_GL_FUNCTIONS(X)                                                                                      \
    X(PFNGLGETSTRINGPROC, GetString) X(PFNGLGETINTEGERVPROC, GetIntegerv) X(PFNGLGETERRORPROC, GetError)           \
    X(PFNGLENABLEPROC, Enable) X(PFNGLDISABLEPROC, Disable) X(PFNGLVIEWPORTPROC, Viewport)                        \
    X(PFNGLCLEARCOLORPROC, ClearColor) X(PFNGLCLEARPROC, Clear)              \
    X(PFNGLDEPTHMASKPROC, DepthMask) X(PFNGLDEPTHFUNCPROC, DepthFunc) X(PFNGLBLENDFUNCPROC, BlendFunc)            \
    X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate) X(PFNGLCULLFACEPROC, CullFace)                               \
    X(PFNGLPIXELSTOREIPROC, PixelStorei) X(PFNGLREADPIXELSPROC, ReadPixels) X(PFNGLFINISHPROC, Finish)           \
    X(PFNGLREADBUFFERPROC, ReadBuffer) X(PFNGLPOLYGONOFFSETPROC, PolygonOffset)                                  \
    X(PFNGLGENBUFFERSPROC, GenBuffers) X(PFNGLDELETEBUFFERSPROC, DeleteBuffers) X(PFNGLBINDBUFFERPROC, BindBuffer) \
    X(PFNGLBUFFERDATAPROC, BufferData) X(PFNGLBUFFERSUBDATAPROC, BufferSubData)                                   \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays) X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray) X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)      \
    X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer) X(PFNGLVERTEXATTRIBDIVISORPROC, VertexAttribDivisor)      \
    X(PFNGLDRAWELEMENTSINSTANCEDPROC, DrawElementsInstanced) X(PFNGLDRAWARRAYSPROC, DrawArrays)                    \
    X(PFNGLCREATESHADERPROC, CreateShader) X(PFNGLDELETESHADERPROC, DeleteShader)                                 \
    X(PFNGLSHADERSOURCEPROC, ShaderSource) X(PFNGLCOMPILESHADERPROC, CompileShader)                               \
    X(PFNGLGETSHADERIVPROC, GetShaderiv) X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                           \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram) X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                             \
    X(PFNGLATTACHSHADERPROC, AttachShader) X(PFNGLLINKPROGRAMPROC, LinkProgram)                                   \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv) X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                       \
    X(PFNGLUSEPROGRAMPROC, UseProgram) X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                         \
    X(PFNGLBINDATTRIBLOCATIONPROC, BindAttribLocation) X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)              \
    X(PFNGLUNIFORM3FVPROC, Uniform3fv) X(PFNGLUNIFORM4FVPROC, Uniform4fv) X(PFNGLUNIFORM1FPROC, Uniform1f)         \
    X(PFNGLUNIFORM1IPROC, Uniform1i) X(PFNGLUNIFORM2FPROC, Uniform2f)                                              \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers) X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer) X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)      \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus) X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)        \
    X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers) X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)            \
    X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                                                                 \
    X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample)                                    \
    X(PFNGLGETSTRINGIPROC, GetStringi) X(PFNGLDRAWBUFFERSPROC, DrawBuffers) X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv) \
    X(PFNGLSCISSORPROC, Scissor) X(PFNGLFRONTFACEPROC, FrontFace) X(PFNGLGENTEXTURESPROC, GenTextures) X(PFNGLDELETETEXTURESPROC, DeleteTextures)    \
    X(PFNGLBINDTEXTUREPROC, BindTexture) X(PFNGLTEXIMAGE2DPROC, TexImage2D) X(PFNGLTEXPARAMETERIPROC, TexParameteri) \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture) X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)                \
    X(PFNGLISENABLEDPROC, IsEnabled) X(PFNGLGETFLOATVPROC, GetFloatv) X(PFNGLGETBOOLEANVPROC, GetBooleanv)         \
    X(PFNGLCOLORMASKPROC, ColorMask) X(PFNGLBLENDEQUATIONSEPARATEPROC, BlendEquationSeparate)

// Entry points of later versions (GL 4.0, GLES 3.2): loaded when present, null otherwise. Mesa resolves any
// name, so whether one may be called is decided by the context version (renderer.cpp), not by the pointer.
#define MDMP_GL_OPTIONAL_FUNCTIONS(X) X(PFNGLBLENDFUNCIPROC, BlendFunci)

struct gl_api {
#define MDMP_GL_MEMBER(type, name) type name = nullptr;
    MDMP_GL_FUNCTIONS(MDMP_GL_MEMBER)
    MDMP_GL_OPTIONAL_FUNCTIONS(MDMP_GL_MEMBER)
#undef MDMP_GL_MEMBER
};

// Resolves a GL entry point by name ("glDrawArrays"); nullptr when absent.
using gl_loader = void * (*)(const char * name);

// What the current context is and can do; the renderer needs nothing else from the platform.
struct gl_caps {
    bool gles = false;      // OpenGL ES (shaders get "#version 300 es")
    int major = 0, minor = 0;
    bool software = false;  // llvmpipe, softpipe, swrast
    int max_samples = 1;    // GL_MAX_SAMPLES
    std::string renderer, version; // GL_RENDERER, GL_VERSION
};

// Loads every entry point through `load`; throws mdmp::error naming the first missing one.
gl_api load_gl_api(gl_loader load);
// The same through eglGetProcAddress (defined in egl-context.cpp, so this file stays free of EGL).
gl_api load_gl_api();
// Reads the capabilities of the current context (GL_VERSION, GL_RENDERER, GL_MAX_SAMPLES): for contexts
// the caller made (a window's), where no egl_context_info exists.
gl_caps query_gl_caps(const gl_api & gl);
// Throws mdmp::error "GL error 0x0502 (GL_INVALID_OPERATION) after WHAT" when glGetError reports one.
void check_gl(const gl_api & gl, const char * what);

// A move-only GL name with its delete function; 0 means empty.
template <class Tag> class gl_handle {
public:
    gl_handle() = default;
    gl_handle(const gl_api * gl, GLuint id) : gl_(gl), id_(id) {}
    gl_handle(gl_handle && o) noexcept : gl_(o.gl_), id_(std::exchange(o.id_, 0)) {}
    gl_handle & operator=(gl_handle && o) noexcept {
        if (this != &o) {
            reset();
            gl_ = o.gl_;
            id_ = std::exchange(o.id_, 0);
        }
        return *this;
    }
    gl_handle(const gl_handle &) = delete;
    gl_handle & operator=(const gl_handle &) = delete;
    ~gl_handle() { reset(); }
    GLuint id() const { return id_; }
    void reset() {
        if (id_ != 0 && gl_) Tag::destroy(*gl_, id_);
        id_ = 0;
    }

private:
    const gl_api * gl_ = nullptr;
    GLuint id_ = 0;
};

struct buffer_tag { static void destroy(const gl_api & g, GLuint id) { g.DeleteBuffers(1, &id); } };
struct vertex_array_tag { static void destroy(const gl_api & g, GLuint id) { g.DeleteVertexArrays(1, &id); } };
struct program_tag { static void destroy(const gl_api & g, GLuint id) { g.DeleteProgram(id); } };
struct shader_tag { static void destroy(const gl_api & g, GLuint id) { g.DeleteShader(id); } };
struct framebuffer_tag { static void destroy(const gl_api & g, GLuint id) { g.DeleteFramebuffers(1, &id); } };
struct renderbuffer_tag { static void destroy(const gl_api & g, GLuint id) { g.DeleteRenderbuffers(1, &id); } };
struct texture_tag { static void destroy(const gl_api & g, GLuint id) { g.DeleteTextures(1, &id); } };
using gl_buffer = gl_handle<buffer_tag>;
using gl_vertex_array = gl_handle<vertex_array_tag>;
using gl_program = gl_handle<program_tag>;
using gl_shader = gl_handle<shader_tag>;
using gl_framebuffer = gl_handle<framebuffer_tag>;
using gl_renderbuffer = gl_handle<renderbuffer_tag>;
using gl_texture = gl_handle<texture_tag>;

inline gl_buffer make_buffer(const gl_api & g) { GLuint id = 0; g.GenBuffers(1, &id); return {&g, id}; }
inline gl_vertex_array make_vertex_array(const gl_api & g) { GLuint id = 0; g.GenVertexArrays(1, &id); return {&g, id}; }
inline gl_framebuffer make_framebuffer(const gl_api & g) { GLuint id = 0; g.GenFramebuffers(1, &id); return {&g, id}; }
inline gl_renderbuffer make_renderbuffer(const gl_api & g) { GLuint id = 0; g.GenRenderbuffers(1, &id); return {&g, id}; }
inline gl_texture make_texture(const gl_api & g) { GLuint id = 0; g.GenTextures(1, &id); return {&g, id}; }
// For the bound GL_TEXTURE_2D: one texel per pixel, no filtering, no wrapping (glyph atlas, OIT targets).
inline void set_nearest_clamp(const gl_api & g) {
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

} // namespace mdmp::render
