// GLSL sources from shaders/, embedded at build time (render/CMakeLists.txt generates embedded-shaders.cpp).
#pragma once

namespace mdmp::render {
// The body of shaders/NAME (e.g. "mesh.vert") without a #version line; nullptr when unknown.
const char * shader_source(const char * name);
} // namespace mdmp::render
