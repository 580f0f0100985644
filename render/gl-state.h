// The GL state the renderer touches, saved before a draw and restored after it, so a caller's context
// (a window's, a UI's) sees no change; and the state the renderer's passes assume, set once per call.
//
//   const gl_state saved = save_gl_state(gl, caps.gles);
//   reset_gl_state(gl, caps.gles);   // defaults the passes rely on: no blend, masks open, no scissor, ...
//   ... draw ...
//   restore_gl_state(gl, saved);
#pragma once
#include "render/gl.h"

#include <array>

namespace mdmp::render {

// Capabilities the renderer enables or that would change its output; GL_FRAMEBUFFER_SRGB only on desktop GL.
inline constexpr std::array<GLenum, 9> gl_state_enables = {
    GL_DEPTH_TEST, GL_BLEND, GL_CULL_FACE, GL_SCISSOR_TEST, GL_POLYGON_OFFSET_FILL, GL_STENCIL_TEST,
    GL_SAMPLE_ALPHA_TO_COVERAGE, GL_RASTERIZER_DISCARD, GL_FRAMEBUFFER_SRGB,
};

struct gl_state {
    bool gles = false;
    std::array<GLboolean, gl_state_enables.size()> enabled{};
    GLint draw_framebuffer = 0, read_framebuffer = 0, renderbuffer = 0;
    GLint viewport[4] = {}, scissor[4] = {};
    GLint blend_src_rgb = 0, blend_dst_rgb = 0, blend_src_alpha = 0, blend_dst_alpha = 0;
    GLint blend_eq_rgb = 0, blend_eq_alpha = 0;
    GLboolean depth_mask = GL_TRUE, color_mask[4] = {};
    GLint depth_func = 0, cull_face = 0, front_face = 0;
    GLfloat clear_color[4] = {}, polygon_offset_factor = 0, polygon_offset_units = 0;
    GLint program = 0, vertex_array = 0, array_buffer = 0, pixel_pack_buffer = 0, pixel_unpack_buffer = 0;
    GLint active_texture = 0, texture_2d[2] = {}; // units 0 and 1 (the OIT composite samples both)
    GLint pack_alignment = 4, unpack_alignment = 4;
};

gl_state save_gl_state(const gl_api & gl, bool gles);
void restore_gl_state(const gl_api & gl, const gl_state & s);
// Sets what the passes assume and do not set themselves: every capability above off, colour and depth
// writes on, additive blend equations, no pixel buffers bound.
void reset_gl_state(const gl_api & gl, bool gles);

// Saves in the constructor, restores in the destructor (also when a draw throws).
class gl_state_guard {
public:
    gl_state_guard(const gl_api & gl, bool gles) : gl_(gl), saved_(save_gl_state(gl, gles)) { reset_gl_state(gl, gles); }
    ~gl_state_guard() { restore_gl_state(gl_, saved_); }
    gl_state_guard(const gl_state_guard &) = delete;
    gl_state_guard & operator=(const gl_state_guard &) = delete;

private:
    const gl_api & gl_;
    gl_state saved_;
};

} // namespace mdmp::render
