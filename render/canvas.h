// An offscreen RGBA8 image larger than one renderer's frame: the composite of a multi-panel render.
// Renderers draw into its viewports (renderer::draw(scene, canvas.target(rect))); read_rgba reads the
// whole image back, top row first. Owns one framebuffer and one colour renderbuffer; the context must
// be current while it lives. Leaves the GL state it touches as it found it.
//
//   canvas c(gl, caps.gles, 1920, 1080);
//   c.clear({1, 1, 1, 1});
//   r.draw(panel_scene, c.target({0, 40, 640, 1000}));    // rect in image pixels, top-left origin
//   std::vector<uint8_t> rgba;  c.read_rgba(rgba);
#pragma once
#include "render/gl.h"
#include "render/renderer.h"
#include "render/scene.h"

#include <cstdint>
#include <vector>

namespace mdmp::render {

// A rectangle of an image, pixels, origin at the top-left corner.
struct pixel_rect {
    int x = 0, y = 0, width = 0, height = 0;
    bool operator==(const pixel_rect &) const = default;
};

class canvas {
public:
    canvas(const gl_api & gl, bool gles, int width, int height); // throws mdmp::error for a size outside 2..max_target_size
    canvas(const canvas &) = delete;
    canvas & operator=(const canvas &) = delete;

    int width() const { return width_; }
    int height() const { return height_; }
    void clear(const rgba & color);
    // The draw_target of a rectangle (image coordinates, top-left origin), so that the frame lands
    // there top row first and read_rgba gives it upright. Throws naming the rectangle when it leaves the image.
    draw_target target(const pixel_rect & r) const;
    void read_rgba(std::vector<uint8_t> & out) const; // width*height*4 bytes, top row first

private:
    const gl_api * gl_;
    bool gles_;
    int width_, height_;
    gl_framebuffer fbo_;
    gl_renderbuffer color_;
};

} // namespace mdmp::render
