#include "render/canvas.h"

#include "engine/core/error.h"
#include "render/gl-state.h"

namespace mdmp::render {

canvas::canvas(const gl_api & gl, bool gles, int width, int height) : gl_(&gl), gles_(gles), width_(width), height_(height) {
    if (width < 2 || height < 2 || width > max_target_size || height > max_target_size)
        fail("canvas %dx%d: each side must be 2..%d pixels", width, height, max_target_size);
    gl_state_guard keep(gl, gles);
    fbo_ = make_framebuffer(gl);
    color_ = make_renderbuffer(gl);
    gl.BindRenderbuffer(GL_RENDERBUFFER, color_.id());
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, width, height);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_.id());
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("canvas %dx%d: the framebuffer is incomplete", width, height);
    check_gl(gl, "creating the canvas");
}

void canvas::clear(const rgba & c) {
    gl_state_guard keep(*gl_, gles_);
    gl_->BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_.id());
    gl_->Disable(GL_SCISSOR_TEST);
    gl_->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    gl_->Viewport(0, 0, width_, height_);
    gl_->ClearColor(c[0], c[1], c[2], c[3]);
    gl_->Clear(GL_COLOR_BUFFER_BIT);
}

draw_target canvas::target(const pixel_rect & r) const {
    if (r.width < 2 || r.height < 2 || r.x < 0 || r.y < 0 || r.x + r.width > width_ || r.y + r.height > height_)
        fail("canvas rectangle %dx%d at (%d, %d) does not fit the %dx%d image", r.width, r.height, r.x, r.y, width_, height_);
    // read_rgba returns the framebuffer's rows bottom-up as image rows top-down, so an image row y is
    // framebuffer row y: the frame goes in top row first at the same y.
    return {.framebuffer = fbo_.id(), .x = r.x, .y = r.y, .width = r.width, .height = r.height, .top_row_first = true};
}

void canvas::read_rgba(std::vector<uint8_t> & out) const {
    gl_state_guard keep(*gl_, gles_);
    out.resize(size_t(width_) * size_t(height_) * 4);
    gl_->BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_.id());
    gl_->PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl_->ReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
    check_gl(*gl_, "reading the canvas");
}

} // namespace mdmp::render
