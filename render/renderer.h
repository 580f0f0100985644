// The GL backend: draws a render::scene (plain data, render/scene.h) with OpenGL 3.3 core or GLES 3.0+.
//
// The contract, whole:
// - The caller owns the context, the window and the target. The renderer needs a current context, its
//   capabilities (gl_caps) and a function loader; it never creates, makes current or swaps anything, so the
//   same renderer runs in a headless EGL context (render/egl-context.h) and in a window's context.
// - Resources: programs and meshes (built-in and upload_mesh) do not depend on the image size; the
//   multisample colour/depth, resolve, cached-layer and OIT targets do, and resize() rebuilds only those.
//   Every GL object is the renderer's own and is deleted with it (the context must still be current then).
// - draw(scene) renders into the renderer's own targets; read_rgba() reads the frame back, top row first.
//   draw(scene, target) renders at the target's size (resizing the own targets if needed) and blits the
//   final image into the caller's framebuffer and viewport: a window's back buffer, a texture a UI shows,
//   one panel of a larger image. The target is single-sample on GLES and RGBA8-compatible; orientation is
//   set by draw_target::top_row_first and handled at that blit.
// - State: every call (constructor, resize, upload_mesh, both draws, read_rgba) saves the GL state it
//   touches and restores it before returning, also when it throws (render/gl-state.h lists it: framebuffer,
//   renderbuffer, program, VAO, buffer and texture bindings, viewport, scissor, enables, blend, depth, colour
//   mask, clear colour, pack/unpack alignment, ...). Nor does the caller's state change what is drawn.
// - Errors: mdmp::error with one line naming the field (scene.meshes[2]: ...) or the GL error and the step.
// Translucent spheres use weighted blended order-independent transparency (McGuire & Bavoil 2013) where
// the context renders to half-float targets, else back-to-front sorted blending; transparency() says which.
//
//   egl_context ctx = egl_context::create({});
//   renderer r(ctx.caps(), egl_context::loader(), {.width = 1280, .height = 720, .msaa = 4});
//   std::vector<uint8_t> rgba;  r.draw(s);  r.read_rgba(rgba);          // RGBA8, top row first
//   r.draw(s, {.framebuffer = 0, .width = win_w, .height = win_h});       // into a window's back buffer
#pragma once
#include "render/gl.h"
#include "render/math.h"
#include "render/scene.h"

#include <array>
#include <memory>
#include <cstdint>
#include <string>
#include <vector>

namespace mdmp::render {

class text_layer;
class body_pass;

inline constexpr int max_target_size = 8192; // pixels per side, for renderer_options, resize and draw_target

struct renderer_options {
    int width = 1280;  // pixels
    int height = 720;  // pixels
    int msaa = 4;      // samples; 1 (or 0) disables MSAA; clamped to GL_MAX_SAMPLES
    bool weighted_blended_oit = true; // false: translucent spheres sorted back to front (also the fallback)
    bool oit_one_pass = true;         // false: the two-pass OIT of contexts without glBlendFunci (GL 3.3, GLES 3.0)
    // Post-process antialiasing (FXAA) of the finished frame, before the overlays, over the screen rectangle of
    // the geometry: on a software renderer it smooths edges for a small fraction of what MSAA costs.
    bool fxaa = false;
    // Spheres (joints, zones) and bones (capsules) ray-cast on one square each instead of tessellated, where
    // the frame has one sample: exact silhouettes and depth for a fraction of a software renderer's cost.
    // MSAA keeps the meshes.
    bool impostors = true;
    std::string font_path = "";       // text overlays ("": render/text.h default_font_path()); loaded with the first text
};

// Where draw(scene, target) puts the frame: a viewport of the caller's framebuffer.
struct draw_target {
    GLuint framebuffer = 0;      // bound as GL_DRAW_FRAMEBUFFER for the final blit; 0: the default framebuffer
    int x = 0, y = 0;            // lower-left corner of the viewport, GL window coordinates
    int width = 0, height = 0;   // pixels (2..8192): the image is rendered at this size
    bool top_row_first = false;  // false: GL convention, the image's top at y + height - 1 (windows, textures
                                 // sampled with v up); true: its top row at y (glReadPixels gives image order)
};

// The weight of a translucent fragment at a distance from the eye in weighted blended OIT (McGuire & Bavoil
// 2013, eq. 10 with z in metres), as shaders/mesh.frag computes it; exposed for tests.
float oit_weight(float distance_m, float alpha);

class renderer {
public:
    renderer(const gl_caps & caps, gl_loader load, const renderer_options & opt);
    ~renderer();
    renderer(const renderer &) = delete;
    renderer & operator=(const renderer &) = delete;

    // Rebuilds the size-dependent targets (programs and meshes stay); the next frame is as from a fresh renderer.
    void resize(int width, int height);
    // Uploads a triangle mesh for scene::meshes; throws naming the first bad index or size mismatch.
    mesh_handle upload_mesh(const mesh_data & m);
    // Uploads a skinned body for scene::bodies (render/body-pass.h); throws naming the first bad field.
    body_mesh_handle upload_body_mesh(const body_mesh_data & m);

    void draw(const scene & s); // opaque pass, translucent pass, MSAA resolve, OIT composite
    void draw(const scene & s, const draw_target & t); // the same, then blitted into the caller's viewport
    // Reads the last frame drawn by draw(scene) (or draw(scene, target)): width*height*4 bytes, top row
    // first (the frame is drawn upside down for that).
    void read_rgba(std::vector<uint8_t> & out);

    int width() const { return t_.width; }
    int height() const { return t_.height; }
    int samples() const { return samples_; }
    const gl_caps & caps() const { return caps_; }
    const gl_api & gl() const { return gl_; }
    // How translucent spheres are drawn: "weighted blended OIT (...)" or "sorted blending (reason)".
    const std::string & transparency() const { return transparency_; }

private:
    struct mesh {
        gl_vertex_array vao;
        gl_buffer vertices, indices, instances;
        GLsizei n_indices = 0;
        size_t instance_capacity = 0;
        vec3 lo{}, hi{}; // bounding box, model space
    };
    struct instance { float origin[3], ax[3], ay[3], az[3], color[4]; };

    // Everything that depends on the image size. Weighted blended OIT: accumulation (RGBA16F: sum of
    // premultiplied colour * w, alpha * w) and revealage (R16F: product of 1 - alpha) share the frame's depth;
    // with MSAA they are multisample renderbuffers resolved into the textures the composite pass reads, else
    // the textures themselves.
    struct targets {
        int width = 0, height = 0;
        gl_framebuffer fbo_ms, fbo_resolve, fbo_layer, fbo_oit, fbo_accum, fbo_reveal;
        gl_renderbuffer color_ms, depth_ms, color_resolve, color_layer, depth_layer, accum_ms, reveal_ms;
        gl_texture accum_tex, reveal_tex;
        // FXAA: the composited frame as a texture (the colour of fbo_ms, or of fbo_resolve with MSAA), filtered
        // into fbo_post, which is then the final frame.
        gl_texture color_tex;
        gl_framebuffer fbo_post;
        gl_renderbuffer color_post;
    };

    // renderer-resources.cpp: what the passes draw with.
    void make_programs(bool gles);
    void make_builtin_meshes();
    void make_mesh(mesh & m, const std::vector<float> & vertices, const std::vector<uint32_t> & indices);
    void make_targets(int width, int height);
    bool make_oit_targets(std::string & why);
    void set_transparency(const std::string & why_not_oit);

    // renderer.cpp: the passes.
    void check_scene(const scene & s) const;
    void render_frame(const scene & s); // into the own targets; ends in finish_frame
    void finish_frame(const scene & s);
    GLuint composited_fbo() const { return samples_ > 1 ? t_.fbo_resolve.id() : t_.fbo_ms.id(); }
    GLuint final_fbo() const { return opt_.fxaa ? t_.fbo_post.id() : composited_fbo(); }
    using pixel_rect = std::array<int, 4>; // {x, y, w, h} in the targets' pixels; w = 0: empty
    void apply_fxaa(const pixel_rect & r); // composited frame -> fbo_post
    void make_fxaa_targets();
    void draw_instances(mesh & m, const std::vector<instance> & inst);
    // renderer-layer.cpp: the background + floor layer, and the rectangles a frame changes.
    void draw_layer(const scene & s, const float * view_proj, GLuint fbo); // background + floor
    void prepare_layer(const scene & s, const mat4 & view_proj);          // fbo_ms holds the layer after it
    void restore_rects(GLuint fbo, const std::vector<pixel_rect> & rects, GLbitfield mask);
    void redraw_layer_depth(const scene & s, const mat4 & view_proj, const std::vector<pixel_rect> & rects);
    void set_floor_uniforms(GLint view_proj_loc, GLint floor_loc, const scene & s, const float * view_proj);
    pixel_rect geometry_rect(const scene & s, const mat4 & view_proj); // all that the passes may draw
    static pixel_rect screen_rect(const std::vector<vec3> & points, const mat4 & view_proj, int w, int h);
    bool contact_shadow_quad(const scene & s, float quad[4], std::vector<float> * shadows = nullptr) const;
    void draw_contact_shadows(const scene & s, const mat4 & view_proj);
    void draw_opaque(const scene & s, const mat4 & view_proj);
    // renderer-translucent.cpp: sorted blending into the frame, or OIT accumulation; returns the accumulated
    // rectangle (w = 0: none).
    pixel_rect draw_translucent(const scene & s, const mat4 & view_proj);
    void resolve_and_composite(const pixel_rect & oit_rect);
    pixel_rect translucent_rect(const scene & s, const mat4 & view_proj); // spheres and translucent meshes
    static instance mesh_instance(const mesh_draw & d);
    static instance sphere_instance(vec3 centre, float radius_m, const rgba & color);

    gl_api gl_;
    gl_caps caps_;
    renderer_options opt_;
    int samples_ = 1;
    bool cache_layer_ = true; // GLES cannot blit into a multisample framebuffer: draws the layer every frame
    bool oit_ = false, oit_one_pass_ = false;
    std::string transparency_;
    targets t_;

    gl_program mesh_prog_, mesh_translucent_prog_, floor_prog_, background_prog_, shadow_prog_, composite_prog_;
    GLint composite_accum_ = -1, composite_reveal_ = -1;
    gl_program fxaa_prog_; // only with renderer_options::fxaa
    GLint fxaa_frame_ = -1, fxaa_texel_ = -1;
    std::vector<float> layer_key_; // camera, floor and background the cached layer was drawn for
    std::vector<float> last_key_, key_scratch_; // the previous frame's key
    // fbo_ms (and fbo_post, with FXAA) equal the layer except in their dirty rectangles (what the last
    // frame drew) while synced; otherwise they are copied whole or drawn straight.
    std::vector<pixel_rect> ms_dirty_, ms_dirty_colour_, post_dirty_; // colour: what wrote no depth (text, OIT composite)
    bool ms_synced_ = false, post_synced_ = false;
    std::vector<float> shadow_scratch_;
    gl_vertex_array empty_vao_;
    mesh sphere_zone_, sphere_fine_, sphere_coarse_, cylinder_fine_, cylinder_coarse_, floor_quad_;
    // Spheres (joints and zones) and tubes (bones, trails) as ray-cast squares, with one sample per pixel
    // (their coverage is per pixel, so MSAA would not smooth them): shaders/sphere-impostor.vert and
    // capsule-impostor.vert, mesh.frag's MDMP_IMPOSTOR and MDMP_CAPSULE.
    bool impostors_ = false;
    mesh sphere_quad_;
    gl_program impostor_prog_, impostor_translucent_prog_, capsule_prog_;
    GLint capsule_inv_view_proj_ = -1;
    std::vector<mesh> meshes_; // uploaded; mesh_handle::id - 1
    struct mesh_uniforms {
        GLint view_proj = -1, eye = -1, light_dir = -1, oit = -1; // oit: translucent program only
    } mesh_u_{}, mesh_translucent_u_{}, impostor_u_{}, impostor_translucent_u_{}, capsule_u_{};
    void use_mesh_program(const gl_program & p, const mesh_uniforms & u, const mat4 & view_proj, const scene & s);
    struct {
        GLint view_proj, floor, cell, color_a, color_b, background;
    } floor_u_{};
    gl_program floor_depth_prog_; // floor.vert + depth-only.frag
    struct {
        GLint view_proj, floor;
    } floor_depth_u_{};
    struct {
        GLint view_proj, floor, shadows, n_shadows;
    } shadow_u_{};
    GLint bg_top_ = -1, bg_bottom_ = -1;
    std::vector<instance> scratch_[4];
    std::unique_ptr<text_layer> text_; // made with the first frame that has overlays
    std::unique_ptr<body_pass> bodies_; // made with the first body mesh uploaded
    std::vector<std::vector<instance>> mesh_scratch_; // opaque instances per uploaded mesh
    std::vector<size_t> translucent_meshes_;           // scene::meshes indices with alpha < 1
    std::vector<vec3> rect_points_;
};

} // namespace mdmp::render
