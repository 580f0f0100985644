// The GL backend: draws a render::scene into an offscreen framebuffer (MSAA resolved by a blit) and reads
// the pixels back. Needs a current context (render/egl-context.h); owns every GL object it makes.
// Translucent spheres use weighted blended order-independent transparency (McGuire & Bavoil 2013) where
// the context renders to half-float targets, else back-to-front sorted blending; transparency() says which.
//
//   egl_context ctx = egl_context::create({});
//   renderer r(ctx.info(), {.width = 1280, .height = 720, .msaa = 4});
//   std::vector<uint8_t> rgba;  r.draw(s);  r.read_rgba(rgba);  // RGBA8, top row first
#pragma once
#include "render/egl-context.h"
#include "render/gl.h"
#include "render/math.h"
#include "render/scene.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mdmp::render {

struct renderer_options {
    int width = 1280;  // pixels
    int height = 720;  // pixels
    int msaa = 4;      // samples; 1 (or 0) disables MSAA; clamped to GL_MAX_SAMPLES
    bool weighted_blended_oit = true; // false: translucent spheres sorted back to front (also the fallback)
    bool oit_one_pass = true;         // false: the two-pass OIT of contexts without glBlendFunci (GL 3.3, GLES 3.0)
};

// The weight of a translucent fragment at a distance from the eye in weighted blended OIT (McGuire & Bavoil
// 2013, eq. 10 with z in metres), as shaders/mesh.frag computes it; exposed for tests.
float oit_weight(float distance_m, float alpha);

class renderer {
public:
    renderer(const egl_context_info & info, const renderer_options & opt);
    renderer(const renderer &) = delete;
    renderer & operator=(const renderer &) = delete;

    void draw(const scene & s); // opaque pass, translucent pass, MSAA resolve, OIT composite
    // Reads the last drawn frame (draw() resolved MSAA and composited the OIT): width*height*4 bytes, top row
    // first (the frame is drawn upside down for that).
    void read_rgba(std::vector<uint8_t> & out);

    int width() const { return opt_.width; }
    int height() const { return opt_.height; }
    int samples() const { return samples_; }
    // How translucent spheres are drawn: "weighted blended OIT (...)" or "sorted blending (reason)".
    const std::string & transparency() const { return transparency_; }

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
    bool make_oit_targets(bool gles, std::string & why);
    // Sorted blending into the frame, or OIT accumulation; returns the accumulated rectangle (w = 0: none).
    std::array<int, 4> draw_translucent(const scene & s, const mat4 & view_proj);
    void resolve_and_composite(const std::array<int, 4> & oit_rect);

    // Weighted blended OIT: accumulation (RGBA16F: sum of premultiplied colour * w, alpha * w) and revealage
    // (R16F: product of 1 - alpha) share the frame's depth; with MSAA they are multisample renderbuffers
    // resolved into the textures the composite pass reads, else the textures themselves.
    bool oit_ = false, oit_one_pass_ = false;
    std::string transparency_;
    gl_framebuffer fbo_oit_, fbo_accum_, fbo_reveal_;
    gl_renderbuffer accum_ms_, reveal_ms_;
    gl_texture accum_tex_, reveal_tex_;
    gl_program composite_prog_;
    GLint composite_accum_ = -1, composite_reveal_ = -1;

    gl_framebuffer fbo_ms_, fbo_resolve_, fbo_layer_;
    gl_renderbuffer color_ms_, depth_ms_, color_resolve_, color_layer_, depth_layer_;
    gl_program mesh_prog_, floor_prog_, background_prog_, shadow_prog_;
    std::vector<float> layer_key_; // camera, floor and background the cached layer was drawn for
    gl_vertex_array empty_vao_;
    mesh sphere_zone_, sphere_fine_, sphere_coarse_, cylinder_fine_, cylinder_coarse_, floor_quad_;
    struct {
        GLint view_proj, eye, light_dir, translucent, oit;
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
