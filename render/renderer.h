// The GL backend: draws a render::scene into an offscreen framebuffer (MSAA resolved by a blit) and reads
// the pixels back. Needs a current context (render/egl-context.h); owns every GL object it makes.
//
//   egl_context ctx = egl_context::create({});
//   renderer r(ctx.info(), {.width = 1280, .height = 720, .msaa = 4});
//   std::vector<uint8_t> rgba;  r.draw(s);  r.read_rgba(rgba);  // bottom-up rows, RGBA8
#pragma once
#include "render/egl-context.h"
#include "render/gl.h"
#include "render/scene.h"

#include <cstdint>
#include <vector>

namespace mdmp::render {

struct renderer_options {
    int width = 1280;  // pixels
    int height = 720;  // pixels
    int msaa = 4;      // samples; 1 (or 0) disables MSAA; clamped to GL_MAX_SAMPLES
};

class renderer {
public:
    renderer(const egl_context_info & info, const renderer_options & opt);
    renderer(const renderer &) = delete;
    renderer & operator=(const renderer &) = delete;

    void draw(const scene & s);
    // Resolves and reads the last drawn frame: width*height*4 bytes, bottom row first.
    void read_rgba(std::vector<uint8_t> & out);

    int width() const { return opt_.width; }
    int height() const { return opt_.height; }
    int samples() const { return samples_; }

private:
    struct mesh {
        gl_vertex_array vao;
        gl_buffer vertices, indices, instances;
        GLsizei n_indices = 0;
        size_t instance_capacity = 0;
    };
    struct instance { float origin[3], ax[3], ay[3], az[3], color[4]; };

    void make_programs(bool gles);
    void make_mesh(mesh & m, const std::vector<float> & vertices, const std::vector<uint32_t> & indices);
    void draw_instances(mesh & m, const std::vector<instance> & inst);

    gl_api gl_;
    renderer_options opt_;
    int samples_ = 1;
    bool cache_layer_ = true; // GLES cannot blit into a multisample framebuffer: draws the layer every frame
    void draw_layer(const scene & s, const float * view_proj, GLuint fbo); // background + floor

    gl_framebuffer fbo_ms_, fbo_resolve_, fbo_layer_;
    gl_renderbuffer color_ms_, depth_ms_, color_resolve_, color_layer_, depth_layer_;
    gl_program mesh_prog_, floor_prog_, background_prog_, shadow_prog_;
    std::vector<float> layer_key_; // camera, floor and background the cached layer was drawn for
    gl_vertex_array empty_vao_;
    mesh sphere_zone_, sphere_fine_, sphere_coarse_, cylinder_fine_, cylinder_coarse_, floor_quad_;
    struct {
        GLint view_proj, eye, light_dir, translucent;
    } mesh_u_{};
    struct {
        GLint view_proj, floor, cell, color_a, color_b, background;
    } floor_u_{};
    struct {
        GLint view_proj, floor, shadows, n_shadows;
    } shadow_u_{};
    GLint bg_top_ = -1, bg_bottom_ = -1;
    std::vector<instance> scratch_[4];
};

} // namespace mdmp::render
