// The renderer's resources: programs and meshes (size-independent, made once or by upload_mesh) and the
// size-dependent targets (made by the constructor and resize). The passes are in renderer.cpp.
#include "render/renderer.h"

#include "engine/core/error.h"
#include "render/body-pass.h"
#include "render/gl-state.h"
#include "render/shaders.h"
#include "render/text-layer.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace mdmp::render {

namespace {

constexpr float pi = std::numbers::pi_v<float>;
void check_size(int width, int height, const char * what) {
    if (width < 2 || height < 2 || width > max_target_size || height > max_target_size)
        fail("%s: image size %dx%d is out of range (2..%d)", what, width, height, max_target_size);
}

// Unit sphere: position = normal.
void sphere_mesh(int stacks, int slices, std::vector<float> & v, std::vector<uint32_t> & idx) {
    for (int i = 0; i <= stacks; ++i) {
        const float th = pi * float(i) / float(stacks);
        for (int j = 0; j <= slices; ++j) {
            const float ph = 2 * pi * float(j) / float(slices);
            const float x = std::sin(th) * std::cos(ph), y = std::cos(th), z = std::sin(th) * std::sin(ph);
            v.insert(v.end(), {x, y, z, x, y, z});
        }
    }
    for (int i = 0; i < stacks; ++i)
        for (int j = 0; j < slices; ++j) {
            const uint32_t a = uint32_t(i * (slices + 1) + j), b = a + uint32_t(slices + 1);
            idx.insert(idx.end(), {a, a + 1, b, a + 1, b + 1, b});
        }
}

// Open unit cylinder from y = 0 to y = 1, radius 1 (the joint spheres cap the ends).
void cylinder_mesh(int slices, std::vector<float> & v, std::vector<uint32_t> & idx) {
    for (int j = 0; j <= slices; ++j) {
        const float ph = 2 * pi * float(j) / float(slices);
        const float x = std::cos(ph), z = std::sin(ph);
        v.insert(v.end(), {x, 0, z, x, 0, z, x, 1, z, x, 0, z});
    }
    for (int j = 0; j < slices; ++j) {
        const uint32_t a = uint32_t(2 * j);
        idx.insert(idx.end(), {a, a + 1, a + 2, a + 1, a + 3, a + 2});
    }
}

} // namespace

renderer::renderer(const gl_caps & caps, gl_loader load, const renderer_options & opt) : caps_(caps), opt_(opt) {
    check_size(opt_.width, opt_.height, "renderer_options");
    gl_ = load_gl_api(load);
    const gl_state_guard guard(gl_, caps_.gles);
    samples_ = std::clamp(opt_.msaa, 1, std::max(1, caps_.max_samples));
    cache_layer_ = !(caps_.gles && samples_ > 1);
    impostors_ = opt_.impostors && samples_ == 1;
    make_programs(caps_.gles);
    oit_ = opt_.weighted_blended_oit;
    set_transparency("turned off (renderer_options::weighted_blended_oit)");
    make_targets(opt_.width, opt_.height);
    oit_one_pass_ = oit_ && opt_.oit_one_pass && gl_.BlendFunci && (caps_.gles ? caps_.major * 10 + caps_.minor >= 32 : caps_.major >= 4);
    if (oit_) set_transparency("");
    make_builtin_meshes();
}

// Out of line, where text_layer and body_pass are complete.
renderer::~renderer() = default;

void renderer::set_transparency(const std::string & why_not_oit) {
    transparency_ = oit_ ? mdmp::format("weighted blended OIT (RGBA16F accumulation + R16F revealage, %s%s)",
                                        oit_one_pass_ ? "one pass with glBlendFunci" : "two passes",
                                        samples_ > 1 ? ", resolved, composited once per pixel" : "")
                         : "sorted back-to-front blending: weighted blended OIT " + why_not_oit;
}

void renderer::make_builtin_meshes() {
    std::vector<float> v;
    std::vector<uint32_t> idx;
    sphere_mesh(16, 28, v, idx); // zones: large on screen, few instances
    make_mesh(sphere_zone_, v, idx);
    v.clear(), idx.clear();
    sphere_mesh(8, 14, v, idx);
    make_mesh(sphere_fine_, v, idx);
    v.clear(), idx.clear();
    sphere_mesh(5, 8, v, idx);
    make_mesh(sphere_coarse_, v, idx);
    v.clear(), idx.clear();
    cylinder_mesh(10, v, idx);
    make_mesh(cylinder_fine_, v, idx);
    v.clear(), idx.clear();
    cylinder_mesh(6, v, idx);
    make_mesh(cylinder_coarse_, v, idx);
    v = {-1, 0, -1, 0, 1, 0, 1, 0, -1, 0, 1, 0, 1, 0, 1, 0, 1, 0, -1, 0, 1, 0, 1, 0};
    idx = {0, 2, 1, 0, 3, 2};
    make_mesh(floor_quad_, v, idx);
    v = {-1, -1, 0, 0, 0, 1, 1, -1, 0, 0, 0, 1, 1, 1, 0, 0, 0, 1, -1, 1, 0, 0, 0, 1};
    make_mesh(sphere_quad_, v, idx);
    empty_vao_ = make_vertex_array(gl_);
    check_gl(gl_, "creating the meshes");
}

void renderer::make_programs(bool gles) {
    auto uniform = [&](const gl_program & p, const char * name, const char * prog) {
        const GLint l = gl_.GetUniformLocation(p.id(), name);
        if (l < 0) fail("shaders/%s: uniform %s is missing (declared in the interface, unused by the GLSL?)", prog, name);
        return l;
    };
    const std::initializer_list<const char *> mesh_attribs = {"a_position", "a_normal", "a_origin", "a_axis_x", "a_axis_y", "a_axis_z", "a_color"};
    mesh_prog_ = make_program(gl_, gles, "mesh.vert", "mesh.frag", mesh_attribs);
    mesh_u_ = {uniform(mesh_prog_, "u_view_proj", "mesh.vert"), uniform(mesh_prog_, "u_eye", "mesh.frag"), uniform(mesh_prog_, "u_light_dir", "mesh.frag")};
    mesh_translucent_prog_ = make_program(gl_, gles, "mesh.vert", "mesh.frag", mesh_attribs, "#define MDMP_TRANSLUCENT\n");
    const gl_program & mt = mesh_translucent_prog_;
    mesh_translucent_u_ = {uniform(mt, "u_view_proj", "mesh.vert"), uniform(mt, "u_eye", "mesh.frag"), uniform(mt, "u_light_dir", "mesh.frag"),
                           uniform(mt, "u_oit", "mesh.frag")};
    if (impostors_) {
        impostor_prog_ = make_program(gl_, gles, "sphere-impostor.vert", "mesh.frag", mesh_attribs, "#define MDMP_IMPOSTOR\n");
        const gl_program & ip = impostor_prog_;
        impostor_u_ = {uniform(ip, "u_view_proj", "sphere-impostor.vert"), uniform(ip, "u_eye", "mesh.frag"), uniform(ip, "u_light_dir", "mesh.frag")};
        impostor_translucent_prog_ =
            make_program(gl_, gles, "sphere-impostor.vert", "mesh.frag", mesh_attribs, "#define MDMP_IMPOSTOR\n#define MDMP_TRANSLUCENT\n");
        const gl_program & it = impostor_translucent_prog_;
        impostor_translucent_u_ = {uniform(it, "u_view_proj", "sphere-impostor.vert"), uniform(it, "u_eye", "mesh.frag"),
                                   uniform(it, "u_light_dir", "mesh.frag"), uniform(it, "u_oit", "mesh.frag")};
        capsule_prog_ = make_program(gl_, gles, "capsule-impostor.vert", "mesh.frag", mesh_attribs, "#define MDMP_CAPSULE\n");
        const gl_program & cp = capsule_prog_;
        capsule_u_ = {uniform(cp, "u_view_proj", "capsule-impostor.vert"), uniform(cp, "u_eye", "mesh.frag"), uniform(cp, "u_light_dir", "mesh.frag")};
        capsule_inv_view_proj_ = uniform(cp, "u_inv_view_proj", "capsule-impostor.vert");
    }
    floor_prog_ = make_program(gl_, gles, "floor.vert", "floor.frag", {"a_position"});
    floor_u_ = {uniform(floor_prog_, "u_view_proj", "floor.vert"), uniform(floor_prog_, "u_floor", "floor.vert"),
                uniform(floor_prog_, "u_cell", "floor.frag"),      uniform(floor_prog_, "u_color_a", "floor.frag"),
                uniform(floor_prog_, "u_color_b", "floor.frag"),   uniform(floor_prog_, "u_background", "floor.frag")};
    floor_depth_prog_ = make_program(gl_, gles, "floor.vert", "depth-only.frag", {"a_position"});
    floor_depth_u_ = {uniform(floor_depth_prog_, "u_view_proj", "floor.vert"), uniform(floor_depth_prog_, "u_floor", "floor.vert")};
    shadow_prog_ = make_program(gl_, gles, "floor.vert", "shadow.frag", {"a_position"});
    shadow_u_ = {uniform(shadow_prog_, "u_view_proj", "floor.vert"), uniform(shadow_prog_, "u_floor", "floor.vert"),
                 uniform(shadow_prog_, "u_shadows", "shadow.frag"), uniform(shadow_prog_, "u_n_shadows", "shadow.frag")};
    background_prog_ = make_program(gl_, gles, "background.vert", "background.frag", {});
    bg_top_ = uniform(background_prog_, "u_top", "background.frag");
    bg_bottom_ = uniform(background_prog_, "u_bottom", "background.frag");
    composite_prog_ = make_program(gl_, gles, "background.vert", "oit-composite.frag", {});
    composite_accum_ = uniform(composite_prog_, "u_accum", "oit-composite.frag");
    composite_reveal_ = uniform(composite_prog_, "u_reveal", "oit-composite.frag");
    if (opt_.fxaa) {
        fxaa_prog_ = make_program(gl_, gles, "background.vert", "fxaa.frag", {});
        fxaa_frame_ = uniform(fxaa_prog_, "u_frame", "fxaa.frag");
        fxaa_texel_ = uniform(fxaa_prog_, "u_texel", "fxaa.frag");
    }
}

void renderer::resize(int width, int height) {
    check_size(width, height, "renderer::resize");
    const gl_state_guard guard(gl_, caps_.gles);
    make_targets(width, height);
}

// Offscreen targets: multisample colour+depth, resolved into a single-sample colour buffer; the cached layer
// (background + floor) of the same size and samples, blitted in when the camera is unchanged; the OIT targets.
void renderer::make_targets(int width, int height) {
    t_ = targets{}; // the old targets go first
    t_.width = width, t_.height = height;
    layer_key_.clear(), last_key_.clear();
    ms_dirty_.clear(), ms_dirty_colour_.clear(), post_dirty_.clear();
    ms_synced_ = post_synced_ = false;
    // with_color false: the colour attachment comes later (FXAA's input texture).
    auto make_target = [&](gl_framebuffer & fbo, gl_renderbuffer & color, gl_renderbuffer & depth, const char * what, bool with_color) {
        fbo = make_framebuffer(gl_);
        depth = make_renderbuffer(gl_);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, depth.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_ > 1 ? samples_ : 0, GL_DEPTH24_STENCIL8, width, height);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, depth.id());
        if (!with_color) return;
        color = make_renderbuffer(gl_);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, color.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_ > 1 ? samples_ : 0, GL_RGBA8, width, height);
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color.id());
        if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            fail("the %dx%d %s framebuffer with %d samples is incomplete", width, height, what, samples_);
    };
    // With one sample and FXAA the frame is drawn straight into the texture FXAA reads (make_fxaa_targets):
    // a colour buffer of its own would never be used, and a new 1280x720 buffer costs about 8 ms to touch.
    make_target(t_.fbo_ms, t_.color_ms, t_.depth_ms, "frame", !(opt_.fxaa && samples_ <= 1));
    make_target(t_.fbo_layer, t_.color_layer, t_.depth_layer, "layer", true);
    if (samples_ > 1) {
        t_.fbo_resolve = make_framebuffer(gl_);
        t_.color_resolve = make_renderbuffer(gl_);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, t_.color_resolve.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, width, height);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, t_.fbo_resolve.id());
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t_.color_resolve.id());
        if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("the resolve framebuffer is incomplete");
    }
    if (opt_.fxaa) make_fxaa_targets();
    check_gl(gl_, "creating the framebuffers");
    std::string why;
    if (oit_ && !make_oit_targets(why)) { // kept from here on: a later resize does not bring OIT back
        oit_ = oit_one_pass_ = false;
        set_transparency(why);
    }
}

// FXAA reads the composited frame as a (linearly filtered) texture and writes the final frame.
void renderer::make_fxaa_targets() {
    t_.color_tex = make_texture(gl_);
    gl_.BindTexture(GL_TEXTURE_2D, t_.color_tex.id());
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, t_.width, t_.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    gl_.BindTexture(GL_TEXTURE_2D, 0);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, composited_fbo());
    gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t_.color_tex.id(), 0);
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("the framebuffer FXAA reads is incomplete");
    t_.fbo_post = make_framebuffer(gl_);
    t_.color_post = make_renderbuffer(gl_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, t_.color_post.id());
    gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, t_.width, t_.height);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, t_.fbo_post.id());
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t_.color_post.id());
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("the framebuffer FXAA writes is incomplete");
}

bool renderer::make_oit_targets(std::string & why) {
    targets & t = t_;
    if (caps_.gles) {
        // GLES 3 renders to half floats only with one of these.
        GLint n = 0;
        gl_.GetIntegerv(GL_NUM_EXTENSIONS, &n);
        bool half_float = false;
        for (GLint i = 0; i < n; ++i) {
            const char * e = reinterpret_cast<const char *>(gl_.GetStringi(GL_EXTENSIONS, GLuint(i)));
            if (e && (std::string(e) == "GL_EXT_color_buffer_float" || std::string(e) == "GL_EXT_color_buffer_half_float")) half_float = true;
        }
        if (!half_float) {
            why = "needs GL_EXT_color_buffer_float or GL_EXT_color_buffer_half_float, which this GLES context lacks";
            return false;
        }
    }
    auto texture = [&](gl_texture & tex, GLenum internal, GLenum format) {
        tex = make_texture(gl_);
        gl_.BindTexture(GL_TEXTURE_2D, tex.id());
        set_nearest_clamp(gl_);
        gl_.TexImage2D(GL_TEXTURE_2D, 0, GLint(internal), t.width, t.height, 0, format, GL_HALF_FLOAT, nullptr);
        gl_.BindTexture(GL_TEXTURE_2D, 0);
    };
    auto complete = [&](const gl_framebuffer & f) {
        gl_.BindFramebuffer(GL_FRAMEBUFFER, f.id());
        return gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
    };
    texture(t.accum_tex, GL_RGBA16F, GL_RGBA);
    texture(t.reveal_tex, GL_R16F, GL_RED);
    t.fbo_oit = make_framebuffer(gl_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, t.fbo_oit.id());
    if (samples_ > 1) {
        t.accum_ms = make_renderbuffer(gl_);
        t.reveal_ms = make_renderbuffer(gl_);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, t.accum_ms.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_RGBA16F, t.width, t.height);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, t.reveal_ms.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_R16F, t.width, t.height);
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.accum_ms.id());
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, t.reveal_ms.id());
    } else {
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.accum_tex.id(), 0);
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, t.reveal_tex.id(), 0);
    }
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, t.depth_ms.id());
    const GLenum both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl_.DrawBuffers(2, both);
    bool ok = complete(t.fbo_oit);
    if (ok && samples_ > 1) {
        t.fbo_accum = make_framebuffer(gl_);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, t.fbo_accum.id());
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.accum_tex.id(), 0);
        t.fbo_reveal = make_framebuffer(gl_);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, t.fbo_reveal.id());
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.reveal_tex.id(), 0);
        ok = complete(t.fbo_accum) && complete(t.fbo_reveal);
    }
    gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
    const GLenum err = gl_.GetError(); // e.g. more samples than the float formats allow: fall back, do not fail
    if (ok && err == GL_NO_ERROR) return true;
    why = mdmp::format("is unavailable: the half-float targets with %d sample(s) %s", samples_,
                       err != GL_NO_ERROR ? mdmp::format("raised GL error 0x%04x", unsigned(err)).c_str() : "are incomplete");
    t.fbo_oit.reset(), t.fbo_accum.reset(), t.fbo_reveal.reset();
    t.accum_ms.reset(), t.reveal_ms.reset(), t.accum_tex.reset(), t.reveal_tex.reset();
    return false;
}

mesh_handle renderer::upload_mesh(const mesh_data & d) {
    const size_t n = d.positions.size();
    if (n == 0 || d.indices.empty()) fail("upload_mesh: the mesh is empty (%zu positions, %zu indices)", n, d.indices.size());
    if (d.normals.size() != n) fail("upload_mesh: %zu normals for %zu positions", d.normals.size(), n);
    if (d.indices.size() % 3 != 0) fail("upload_mesh: %zu indices is not a whole number of triangles", d.indices.size());
    for (size_t i = 0; i < d.indices.size(); ++i)
        if (d.indices[i] >= n) fail("upload_mesh: indices[%zu] = %u is outside the %zu positions", i, d.indices[i], n);
    const gl_state_guard guard(gl_, caps_.gles);
    std::vector<float> v;
    v.reserve(n * 6);
    mesh m;
    m.lo = m.hi = d.positions[0];
    for (size_t i = 0; i < n; ++i) {
        v.insert(v.end(), d.positions[i].begin(), d.positions[i].end());
        v.insert(v.end(), d.normals[i].begin(), d.normals[i].end());
        for (size_t k = 0; k < 3; ++k) m.lo[k] = std::min(m.lo[k], d.positions[i][k]), m.hi[k] = std::max(m.hi[k], d.positions[i][k]);
    }
    make_mesh(m, v, d.indices);
    check_gl(gl_, "uploading a mesh");
    meshes_.push_back(std::move(m));
    return {uint32_t(meshes_.size())};
}

void renderer::make_mesh(mesh & m, const std::vector<float> & vertices, const std::vector<uint32_t> & indices) {
    m.vao = make_vertex_array(gl_);
    m.vertices = make_buffer(gl_);
    m.indices = make_buffer(gl_);
    m.instances = make_buffer(gl_);
    m.n_indices = GLsizei(indices.size());
    m.instance_capacity = 0;
    gl_.BindVertexArray(m.vao.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, m.vertices.id());
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(float)), vertices.data(), GL_STATIC_DRAW);
    gl_.EnableVertexAttribArray(0);
    gl_.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    gl_.EnableVertexAttribArray(1);
    gl_.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void *>(3 * sizeof(float)));
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.indices.id());
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(uint32_t)), indices.data(), GL_STATIC_DRAW);
    gl_.BindBuffer(GL_ARRAY_BUFFER, m.instances.id());
    const GLsizei stride = sizeof(instance);
    const int sizes[5] = {3, 3, 3, 3, 4};
    size_t off = 0;
    for (GLuint a = 0; a < 5; ++a) {
        gl_.EnableVertexAttribArray(2 + a);
        gl_.VertexAttribPointer(2 + a, sizes[a], GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void *>(off));
        gl_.VertexAttribDivisor(2 + a, 1);
        off += size_t(sizes[a]) * sizeof(float);
    }
    gl_.BindVertexArray(0);
}

} // namespace mdmp::render
