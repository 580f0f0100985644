#include "render/gl-state.h"

namespace mdmp::render {

namespace {

bool applies(GLenum cap, bool gles) { return !(gles && cap == GL_FRAMEBUFFER_SRGB); }

} // namespace

gl_state save_gl_state(const gl_api & gl, bool gles) {
    gl_state s;
    s.gles = gles;
    for (size_t i = 0; i < gl_state_enables.size(); ++i)
        s.enabled[i] = applies(gl_state_enables[i], gles) ? gl.IsEnabled(gl_state_enables[i]) : GL_FALSE;
    gl.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &s.draw_framebuffer);
    gl.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &s.read_framebuffer);
    gl.GetIntegerv(GL_RENDERBUFFER_BINDING, &s.renderbuffer);
    gl.GetIntegerv(GL_VIEWPORT, s.viewport);
    gl.GetIntegerv(GL_SCISSOR_BOX, s.scissor);
    gl.GetIntegerv(GL_BLEND_SRC_RGB, &s.blend_src_rgb);
    gl.GetIntegerv(GL_BLEND_DST_RGB, &s.blend_dst_rgb);
    gl.GetIntegerv(GL_BLEND_SRC_ALPHA, &s.blend_src_alpha);
    gl.GetIntegerv(GL_BLEND_DST_ALPHA, &s.blend_dst_alpha);
    gl.GetIntegerv(GL_BLEND_EQUATION_RGB, &s.blend_eq_rgb);
    gl.GetIntegerv(GL_BLEND_EQUATION_ALPHA, &s.blend_eq_alpha);
    gl.GetBooleanv(GL_DEPTH_WRITEMASK, &s.depth_mask);
    gl.GetBooleanv(GL_COLOR_WRITEMASK, s.color_mask);
    gl.GetIntegerv(GL_DEPTH_FUNC, &s.depth_func);
    gl.GetIntegerv(GL_CULL_FACE_MODE, &s.cull_face);
    gl.GetIntegerv(GL_FRONT_FACE, &s.front_face);
    gl.GetFloatv(GL_COLOR_CLEAR_VALUE, s.clear_color);
    gl.GetFloatv(GL_POLYGON_OFFSET_FACTOR, &s.polygon_offset_factor);
    gl.GetFloatv(GL_POLYGON_OFFSET_UNITS, &s.polygon_offset_units);
    gl.GetIntegerv(GL_CURRENT_PROGRAM, &s.program);
    gl.GetIntegerv(GL_VERTEX_ARRAY_BINDING, &s.vertex_array);
    gl.GetIntegerv(GL_ARRAY_BUFFER_BINDING, &s.array_buffer);
    gl.GetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &s.pixel_pack_buffer);
    gl.GetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, &s.pixel_unpack_buffer);
    gl.GetIntegerv(GL_ACTIVE_TEXTURE, &s.active_texture);
    for (GLenum u = 0; u < 2; ++u) {
        gl.ActiveTexture(GL_TEXTURE0 + u);
        gl.GetIntegerv(GL_TEXTURE_BINDING_2D, &s.texture_2d[u]);
    }
    gl.ActiveTexture(GLenum(s.active_texture));
    gl.GetIntegerv(GL_PACK_ALIGNMENT, &s.pack_alignment);
    gl.GetIntegerv(GL_UNPACK_ALIGNMENT, &s.unpack_alignment);
    return s;
}

void restore_gl_state(const gl_api & gl, const gl_state & s) {
    for (size_t i = 0; i < gl_state_enables.size(); ++i) {
        if (!applies(gl_state_enables[i], s.gles)) continue;
        if (s.enabled[i]) gl.Enable(gl_state_enables[i]);
        else gl.Disable(gl_state_enables[i]);
    }
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, GLuint(s.draw_framebuffer));
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, GLuint(s.read_framebuffer));
    gl.BindRenderbuffer(GL_RENDERBUFFER, GLuint(s.renderbuffer));
    gl.Viewport(s.viewport[0], s.viewport[1], s.viewport[2], s.viewport[3]);
    gl.Scissor(s.scissor[0], s.scissor[1], s.scissor[2], s.scissor[3]);
    gl.BlendFuncSeparate(GLenum(s.blend_src_rgb), GLenum(s.blend_dst_rgb), GLenum(s.blend_src_alpha), GLenum(s.blend_dst_alpha));
    gl.BlendEquationSeparate(GLenum(s.blend_eq_rgb), GLenum(s.blend_eq_alpha));
    gl.DepthMask(s.depth_mask);
    gl.ColorMask(s.color_mask[0], s.color_mask[1], s.color_mask[2], s.color_mask[3]);
    gl.DepthFunc(GLenum(s.depth_func));
    gl.CullFace(GLenum(s.cull_face));
    gl.FrontFace(GLenum(s.front_face));
    gl.ClearColor(s.clear_color[0], s.clear_color[1], s.clear_color[2], s.clear_color[3]);
    gl.PolygonOffset(s.polygon_offset_factor, s.polygon_offset_units);
    gl.UseProgram(GLuint(s.program));
    gl.BindVertexArray(GLuint(s.vertex_array)); // the element buffer binding is part of it
    gl.BindBuffer(GL_ARRAY_BUFFER, GLuint(s.array_buffer));
    gl.BindBuffer(GL_PIXEL_PACK_BUFFER, GLuint(s.pixel_pack_buffer));
    gl.BindBuffer(GL_PIXEL_UNPACK_BUFFER, GLuint(s.pixel_unpack_buffer));
    for (GLenum u = 0; u < 2; ++u) {
        gl.ActiveTexture(GL_TEXTURE0 + u);
        gl.BindTexture(GL_TEXTURE_2D, GLuint(s.texture_2d[u]));
    }
    gl.ActiveTexture(GLenum(s.active_texture));
    gl.PixelStorei(GL_PACK_ALIGNMENT, s.pack_alignment);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, s.unpack_alignment);
}

void reset_gl_state(const gl_api & gl, bool gles) {
    for (GLenum cap : gl_state_enables)
        if (applies(cap, gles)) gl.Disable(cap);
    gl.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    gl.DepthMask(GL_TRUE);
    gl.BlendEquationSeparate(GL_FUNC_ADD, GL_FUNC_ADD);
    gl.BindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    gl.BindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    gl.ActiveTexture(GL_TEXTURE0);
}

} // namespace mdmp::render
