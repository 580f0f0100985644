// Text overlays drawn in GL: the layout of render/text.h (layout_text) as textured quads from an R8 glyph
// atlas, so the frame leaves the GPU finished (window, PNG, MP4 and grid panels get the same pixels).
// Glyphs are rasterised by FreeType exactly as for the CPU text_renderer and drawn one texel per pixel
// (nearest sampling on the integer pixel grid), so only the rounding of the blend can differ.
//
//   text_layer text(gl, info.gles, default_font_path());        // a current context; throws mdmp::error
//   gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo); gl.Viewport(0, 0, w, h);
//   text.draw(scene.texts, w, h, /*top_row_first=*/true);        // one draw call
//
// GL state draw() leaves changed (the caller saves/restores what it needs): the program, the vertex
// array, GL_ARRAY_BUFFER, GL_TEXTURE0 active with the atlas bound to GL_TEXTURE_2D, GL_UNPACK_ALIGNMENT 1,
// GL_BLEND on with glBlendFuncSeparate(SRC_ALPHA, ONE_MINUS_SRC_ALPHA, ZERO, ONE) (the blend equation is
// assumed GL_FUNC_ADD), GL_DEPTH_TEST and GL_CULL_FACE off. The viewport, the scissor test and the bound
// draw framebuffer are used as the caller set them. Assumed as render/gl-state.h reset_gl_state() leaves
// them: no GL_PIXEL_UNPACK_BUFFER bound, default unpack row length and skips, GL_FRAMEBUFFER_SRGB and
// GL_SAMPLE_ALPHA_TO_COVERAGE off, colour writes on.
#pragma once
#include "render/gl.h"
#include "render/scene.h"
#include "render/text.h"

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace mdmp::render {

class text_layer {
public:
    // Compiles shaders/text.{vert,frag} for GLSL 330 core or 300 es; leaves vertex array 0, its own buffer
    // on GL_ARRAY_BUFFER and the atlas on GL_TEXTURE_2D of the active unit. gl must outlive the layer.
    text_layer(const gl_api & gl, bool gles, const std::string & font_path);
    text_layer(const text_layer &) = delete;
    text_layer & operator=(const text_layer &) = delete;

    // Draws every overlay for an image of width x height pixels into the current viewport.
    // top_row_first: the image's row 0 lands on window row 0 (as the renderer draws, upside down, so
    // glReadPixels returns the top row first); false: the usual GL orientation (row 0 at the top).
    // covered, when given, gets the rectangles {x, y, w, h} (window pixels, clipped to the image) that
    // the overlays drew into: glyphs and boxes near each other merged, so a few per overlay.
    void draw(const std::vector<text_overlay> & texts, int width, int height, bool top_row_first,
              std::vector<std::array<int, 4>> * covered = nullptr);

    int atlas_width() const { return atlas_w_; }
    int atlas_height() const { return atlas_h_; }
    glyph_cache & glyphs() { return glyphs_; }

private:
    struct slot { int x = 0, y = 0; };
    slot place(const glyph_bitmap & g);
    void grow(int min_height);
    void upload();

    const gl_api & gl_;
    glyph_cache glyphs_;
    gl_program program_;
    GLint u_view_ = -1, u_atlas_ = -1;
    gl_vertex_array vao_;
    gl_buffer vbo_;
    gl_texture atlas_;
    int max_size_ = 0;
    // The atlas on the CPU (re-uploaded whole when it changed): a 2x2 opaque block at (0, 0) for boxes,
    // then glyphs on shelves, 1 texel apart.
    std::vector<uint8_t> pixels_;
    int atlas_w_ = 0, atlas_h_ = 0;
    int shelf_x_ = 0, shelf_y_ = 0, shelf_h_ = 0;
    bool dirty_ = true;
    std::unordered_map<const glyph_bitmap *, slot> slots_;
    std::vector<float> vertices_; // reused: 6 vertices per quad, {x, y, u, v, r, g, b, a}
};

} // namespace mdmp::render
