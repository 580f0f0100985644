#include "render/text-layer.h"

#include "engine/core/error.h"
#include "render/shaders.h"

#include <algorithm>

namespace mdmp::render {

namespace {

constexpr int atlas_width_px = 1024, atlas_first_height_px = 256;
constexpr int floats_per_vertex = 8, vertices_per_quad = 6;

GLint uniform(const gl_api & gl, const gl_program & p, const char * name) {
    const GLint l = gl.GetUniformLocation(p.id(), name);
    if (l < 0) fail("shaders/text.vert + text.frag: uniform %s is missing", name);
    return l;
}

// Quad rectangles merged while they overlap or lie within a few pixels of each other, clipped to the image.
void add_covered(const std::vector<text_quad> & quads, int width, int height, bool top_row_first, std::vector<std::array<int, 4>> & out) {
    constexpr int gap = 6;
    std::vector<std::array<int, 4>> boxes; // x0, y0, x1, y1
    auto near = [](const std::array<int, 4> & a, const std::array<int, 4> & b) {
        return a[0] <= b[2] + gap && b[0] <= a[2] + gap && a[1] <= b[3] + gap && b[1] <= a[3] + gap;
    };
    for (const text_quad & q : quads) {
        std::array<int, 4> b{std::max(q.x, 0), std::max(q.y, 0), std::min(q.x + q.w, width), std::min(q.y + q.h, height)};
        if (b[2] <= b[0] || b[3] <= b[1]) continue;
        // Absorb every box it touches (repeatedly: a grown box may reach others).
        for (bool merged = true; merged;) {
            merged = false;
            for (size_t i = 0; i < boxes.size(); ++i)
                if (near(boxes[i], b)) {
                    b = {std::min(b[0], boxes[i][0]), std::min(b[1], boxes[i][1]), std::max(b[2], boxes[i][2]), std::max(b[3], boxes[i][3])};
                    boxes.erase(boxes.begin() + std::ptrdiff_t(i));
                    merged = true;
                    break;
                }
        }
        boxes.push_back(b);
    }
    for (const auto & b : boxes) {
        const int y = top_row_first ? b[1] : height - b[3];
        out.push_back({b[0], y, b[2] - b[0], b[3] - b[1]});
    }
}

} // namespace

text_layer::text_layer(const gl_api & gl, bool gles, const std::string & font_path) : gl_(gl), glyphs_(font_path) {
    program_ = make_program(gl_, gles, "text.vert", "text.frag", {"a_pos", "a_uv", "a_color"});
    u_view_ = uniform(gl_, program_, "u_view");
    u_atlas_ = uniform(gl_, program_, "u_atlas");

    vao_ = make_vertex_array(gl_);
    vbo_ = make_buffer(gl_);
    gl_.BindVertexArray(vao_.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, vbo_.id());
    const GLsizei stride = GLsizei(floats_per_vertex * sizeof(float));
    for (GLuint a = 0; a < 3; ++a) gl_.EnableVertexAttribArray(a);
    gl_.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride, nullptr);
    gl_.VertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void *>(2 * sizeof(float)));
    gl_.VertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void *>(4 * sizeof(float)));
    gl_.BindVertexArray(0);

    gl_.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size_);
    atlas_w_ = std::min(atlas_width_px, max_size_);
    grow(atlas_first_height_px);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) pixels_[size_t(y) * size_t(atlas_w_) + size_t(x)] = 255;
    shelf_x_ = 3;
    atlas_ = make_texture(gl_);
    gl_.BindTexture(GL_TEXTURE_2D, atlas_.id());
    set_nearest_clamp(gl_);
    check_gl(gl_, "creating the text layer");
}

void text_layer::grow(int min_height) {
    int h = std::max(atlas_h_, 1);
    while (h < min_height) h *= 2;
    if (h > max_size_) fail("text layer: the glyph atlas would need %dx%d texels (GL_MAX_TEXTURE_SIZE %d)", atlas_w_, h, max_size_);
    pixels_.resize(size_t(atlas_w_) * size_t(h), 0); // rows are appended: placed glyphs keep their texels
    atlas_h_ = h;
    dirty_ = true;
}

text_layer::slot text_layer::place(const glyph_bitmap & g) {
    if (auto it = slots_.find(&g); it != slots_.end()) return it->second;
    if (g.w + 1 > atlas_w_) fail("text layer: a %dx%d glyph is wider than the %d-texel atlas", g.w, g.h, atlas_w_);
    if (shelf_x_ + g.w > atlas_w_) { // next shelf
        shelf_y_ += shelf_h_ + 1;
        shelf_x_ = 0;
        shelf_h_ = 0;
    }
    if (shelf_y_ == 0) shelf_h_ = std::max(shelf_h_, 2); // the first shelf holds the opaque block
    if (shelf_y_ + g.h > atlas_h_) grow(shelf_y_ + g.h);
    const slot s{shelf_x_, shelf_y_};
    for (int y = 0; y < g.h; ++y)
        std::copy_n(g.alpha.begin() + std::ptrdiff_t(y) * g.w, g.w, pixels_.begin() + std::ptrdiff_t(s.y + y) * atlas_w_ + s.x);
    shelf_x_ += g.w + 1;
    shelf_h_ = std::max(shelf_h_, g.h);
    dirty_ = true;
    return slots_.emplace(&g, s).first->second;
}

void text_layer::upload() {
    gl_.BindTexture(GL_TEXTURE_2D, atlas_.id());
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, atlas_w_, atlas_h_, 0, GL_RED, GL_UNSIGNED_BYTE, pixels_.data());
    check_gl(gl_, "uploading the glyph atlas");
    dirty_ = false;
}

void text_layer::draw(const std::vector<text_overlay> & texts, int width, int height, bool top_row_first,
                      std::vector<std::array<int, 4>> * covered) {
    if (width < 1 || height < 1) fail("text layer: image size %dx%d is empty", width, height);
    const std::vector<text_quad> quads = layout_text(texts, width, height, glyphs_);
    if (quads.empty()) return;
    if (covered) add_covered(quads, width, height, top_row_first, *covered);
    std::vector<slot> at(quads.size());
    for (size_t i = 0; i < quads.size(); ++i)
        if (quads[i].glyph) at[i] = place(*quads[i].glyph);
    // Texture coordinates after placing every glyph: the atlas may have grown.
    const float su = 1.0f / float(atlas_w_), sv = 1.0f / float(atlas_h_);
    vertices_.clear();
    for (size_t i = 0; i < quads.size(); ++i) {
        const text_quad & q = quads[i];
        const float x0 = float(q.x), y0 = float(q.y), x1 = float(q.x + q.w), y1 = float(q.y + q.h);
        float u0 = su, v0 = sv, u1 = su, v1 = sv; // boxes: the middle of the opaque block
        if (q.glyph) {
            u0 = float(at[i].x) * su, v0 = float(at[i].y) * sv;
            u1 = float(at[i].x + q.w) * su, v1 = float(at[i].y + q.h) * sv;
        }
        const float corner[4][4] = {{x0, y0, u0, v0}, {x1, y0, u1, v0}, {x1, y1, u1, v1}, {x0, y1, u0, v1}};
        for (int k : {0, 1, 2, 0, 2, 3}) {
            vertices_.insert(vertices_.end(), corner[k], corner[k] + 4);
            vertices_.insert(vertices_.end(), q.color.begin(), q.color.end());
        }
    }
    if (dirty_) upload();

    gl_.UseProgram(program_.id());
    const float view[4] = {float(width), float(height), top_row_first ? 1.0f : 0.0f, 0.0f};
    gl_.Uniform4fv(u_view_, 1, view);
    gl_.Uniform1i(u_atlas_, 0);
    gl_.ActiveTexture(GL_TEXTURE0);
    gl_.BindTexture(GL_TEXTURE_2D, atlas_.id());
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Disable(GL_CULL_FACE);
    gl_.Enable(GL_BLEND);
    gl_.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
    gl_.BindVertexArray(vao_.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, vbo_.id());
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices_.size() * sizeof(float)), vertices_.data(), GL_STREAM_DRAW);
    gl_.DrawArrays(GL_TRIANGLES, 0, GLsizei(quads.size() * vertices_per_quad));
    check_gl(gl_, "drawing the text overlays");
}

} // namespace mdmp::render
