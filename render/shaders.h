// GLSL sources from shaders/, embedded at build time (render/CMakeLists.txt generates embedded-shaders.cpp),
// and the one place they are compiled and linked (the renderer's passes and the text layer).
#pragma once
#include "render/gl.h"

#include <initializer_list>

namespace mdmp::render {

// The body of shaders/NAME (e.g. "mesh.vert") without a #version line; nullptr when unknown.
const char * shader_source(const char * name);

// Compiles shaders/VS and shaders/FS for GL 3.3 core or GLES 3.0 and links them, binding the attributes
// to locations 0, 1, ... in order. Throws mdmp::error naming the shader file and the GL log on one line.
// `defines` ("#define X\n" lines) go after the #version line of both stages: variants of one source.
gl_program make_program(const gl_api & gl, bool gles, const char * vs_name, const char * fs_name, std::initializer_list<const char *> attribs,
                        const char * defines = "");

} // namespace mdmp::render
