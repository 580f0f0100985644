#include "render/shaders.h"

#include "engine/core/error.h"

#include <string>

namespace mdmp::render {

namespace {

constexpr int log_chars = 2048;

gl_shader compile(const gl_api & gl, bool gles, const char * name, GLenum type, const char * defines) {
    const char * body = shader_source(name);
    if (!body) fail("shader %s is not embedded", name);
    const std::string prefix = gles ? "#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp sampler2D;\n" : "#version 330 core\n";
    const std::string src = prefix + defines + "#line 1\n" + body;
    gl_shader sh(&gl, gl.CreateShader(type));
    const char * p = src.c_str();
    gl.ShaderSource(sh.id(), 1, &p, nullptr);
    gl.CompileShader(sh.id());
    GLint ok = 0;
    gl.GetShaderiv(sh.id(), GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[log_chars] = {};
        gl.GetShaderInfoLog(sh.id(), sizeof log, nullptr, log);
        for (char & c : log) if (c == '\n') c = ' ';
        fail("shaders/%s: compile failed: %s", name, log);
    }
    return sh;
}

} // namespace

gl_program make_program(const gl_api & gl, bool gles, const char * vs_name, const char * fs_name, std::initializer_list<const char *> attribs,
                        const char * defines) {
    const gl_shader vs = compile(gl, gles, vs_name, GL_VERTEX_SHADER, defines), fs = compile(gl, gles, fs_name, GL_FRAGMENT_SHADER, defines);
    gl_program p(&gl, gl.CreateProgram());
    gl.AttachShader(p.id(), vs.id());
    gl.AttachShader(p.id(), fs.id());
    GLuint loc = 0;
    for (const char * a : attribs) gl.BindAttribLocation(p.id(), loc++, a);
    gl.LinkProgram(p.id());
    GLint ok = 0;
    gl.GetProgramiv(p.id(), GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[log_chars] = {};
        gl.GetProgramInfoLog(p.id(), sizeof log, nullptr, log);
        for (char & c : log) if (c == '\n') c = ' ';
        fail("shaders/%s + %s: link failed: %s", vs_name, fs_name, log);
    }
    return p;
}

} // namespace mdmp::render
