#include "render/renderer.h"

#include "engine/core/error.h"
#include "engine/motion/skeleton.h"
#include "render/math.h"
#include "render/shaders.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mdmp::render {

namespace {

constexpr float pi = 3.14159265358979f;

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

std::array<int, skeleton::n_joints> joint_chain_table() {
    std::array<int, skeleton::n_joints> t{};
    t.fill(2);
    for (int c = 0; c < int(skeleton::chains.size()); ++c)
        for (int k = 1; k < skeleton::chains[size_t(c)].n; ++k) t[size_t(skeleton::chains[size_t(c)].joints[size_t(k)])] = c;
    return t;
}

void set(float * d, vec3 s) { d[0] = s[0], d[1] = s[1], d[2] = s[2]; }

// Two unit vectors orthogonal to the unit vector y.
void basis(vec3 y, vec3 & x, vec3 & z) {
    const vec3 ref = std::fabs(y[1]) < 0.9f ? vec3{0, 1, 0} : vec3{1, 0, 0};
    x = normalize(cross(ref, y));
    z = cross(x, y);
}

// Pixel rectangle {x, y, w, h} (GL window coordinates, bottom-up) covering every sphere, from the projected
// corners of their bounding boxes; the whole image when a corner is behind the eye.
std::array<int, 4> sphere_rect(const std::vector<sphere_draw> & spheres, const mat4 & vp, int w, int h) {
    float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
    for (const sphere_draw & d : spheres)
        for (int k = 0; k < 8; ++k) {
            const vec3 p = d.center + vec3{k & 1 ? d.radius_m : -d.radius_m, k & 2 ? d.radius_m : -d.radius_m, k & 4 ? d.radius_m : -d.radius_m};
            const float cx = vp[0] * p[0] + vp[4] * p[1] + vp[8] * p[2] + vp[12];
            const float cy = vp[1] * p[0] + vp[5] * p[1] + vp[9] * p[2] + vp[13];
            const float cw = vp[3] * p[0] + vp[7] * p[1] + vp[11] * p[2] + vp[15];
            if (cw <= 1e-4f) return {0, 0, w, h};
            const float px = (cx / cw * 0.5f + 0.5f) * float(w), py = (cy / cw * 0.5f + 0.5f) * float(h);
            lo[0] = std::min(lo[0], px), hi[0] = std::max(hi[0], px);
            lo[1] = std::min(lo[1], py), hi[1] = std::max(hi[1], py);
        }
    const int x0 = std::clamp(int(std::floor(lo[0])) - 2, 0, w), x1 = std::clamp(int(std::ceil(hi[0])) + 2, 0, w);
    const int y0 = std::clamp(int(std::floor(lo[1])) - 2, 0, h), y1 = std::clamp(int(std::ceil(hi[1])) + 2, 0, h);
    if (x1 <= x0 || y1 <= y0) return {0, 0, 0, 0};
    return {x0, y0, x1 - x0, y1 - y0};
}

} // namespace

float oit_weight(float distance_m, float alpha) {
    const float z = distance_m;
    return alpha * std::clamp(10.0f / (1e-5f + std::pow(z / 5.0f, 2.0f) + std::pow(z / 200.0f, 6.0f)), 1e-2f, 3e3f);
}

renderer::renderer(const egl_context_info & info, const renderer_options & opt) : opt_(opt) {
    if (opt_.width < 2 || opt_.height < 2 || opt_.width > 8192 || opt_.height > 8192)
        fail("image size %dx%d is out of range (2..8192)", opt_.width, opt_.height);
    gl_ = load_gl_api();
    samples_ = std::clamp(opt_.msaa, 1, std::max(1, info.max_samples));
    cache_layer_ = !(info.gles && samples_ > 1);
    make_programs(info.gles);

    // Offscreen targets: multisample colour+depth, resolved into a single-sample colour buffer; and the
    // cached layer (background + floor) of the same size and samples, blitted in when the camera is unchanged.
    auto make_target = [&](auto & fbo, auto & color, auto & depth, const char * what) {
        fbo = make_framebuffer(gl_);
        color = make_renderbuffer(gl_);
        depth = make_renderbuffer(gl_);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, color.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_ > 1 ? samples_ : 0, GL_RGBA8, opt_.width, opt_.height);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, depth.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_ > 1 ? samples_ : 0, GL_DEPTH24_STENCIL8, opt_.width, opt_.height);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color.id());
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, depth.id());
        if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            fail("the %dx%d %s framebuffer with %d samples is incomplete", opt_.width, opt_.height, what, samples_);
    };
    make_target(fbo_ms_, color_ms_, depth_ms_, "frame");
    make_target(fbo_layer_, color_layer_, depth_layer_, "layer");
    if (samples_ > 1) {
        fbo_resolve_ = make_framebuffer(gl_);
        color_resolve_ = make_renderbuffer(gl_);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, color_resolve_.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, opt_.width, opt_.height);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_resolve_.id());
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_resolve_.id());
        if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("the resolve framebuffer is incomplete");
    }
    check_gl(gl_, "creating the framebuffers");
    std::string why = "turned off (renderer_options::weighted_blended_oit)";
    oit_ = opt_.weighted_blended_oit && make_oit_targets(info.gles, why);
    oit_one_pass_ = oit_ && opt_.oit_one_pass && gl_.BlendFunci && (info.gles ? info.major * 10 + info.minor >= 32 : info.major >= 4);
    transparency_ = oit_ ? mdmp::format("weighted blended OIT (RGBA16F accumulation + R16F revealage, %s%s)",
                                        oit_one_pass_ ? "one pass with glBlendFunci" : "two passes",
                                        samples_ > 1 ? ", resolved, composited once per pixel" : "")
                         : "sorted back-to-front blending: weighted blended OIT " + why;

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
    empty_vao_ = make_vertex_array(gl_);
    check_gl(gl_, "creating the meshes");
}

void renderer::make_programs(bool gles) {
    const std::string prefix = gles ? "#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp sampler2D;\n" : "#version 330 core\n";
    auto compile = [&](const char * name, GLenum type) {
        const char * body = shader_source(name);
        if (!body) fail("shader %s is not embedded", name);
        const std::string src = prefix + "#line 1\n" + body;
        gl_shader sh(&gl_, gl_.CreateShader(type));
        const char * p = src.c_str();
        gl_.ShaderSource(sh.id(), 1, &p, nullptr);
        gl_.CompileShader(sh.id());
        GLint ok = 0;
        gl_.GetShaderiv(sh.id(), GL_COMPILE_STATUS, &ok);
        if (!ok) {
            char log[2048] = {};
            gl_.GetShaderInfoLog(sh.id(), sizeof log, nullptr, log);
            for (char & c : log) if (c == '\n') c = ' ';
            fail("shaders/%s: compile failed: %s", name, log);
        }
        return sh;
    };
    auto link = [&](const char * vs_name, const char * fs_name, std::initializer_list<const char *> attribs) {
        gl_shader vs = compile(vs_name, GL_VERTEX_SHADER), fs = compile(fs_name, GL_FRAGMENT_SHADER);
        gl_program p(&gl_, gl_.CreateProgram());
        gl_.AttachShader(p.id(), vs.id());
        gl_.AttachShader(p.id(), fs.id());
        GLuint loc = 0;
        for (const char * a : attribs) gl_.BindAttribLocation(p.id(), loc++, a);
        gl_.LinkProgram(p.id());
        GLint ok = 0;
        gl_.GetProgramiv(p.id(), GL_LINK_STATUS, &ok);
        if (!ok) {
            char log[2048] = {};
            gl_.GetProgramInfoLog(p.id(), sizeof log, nullptr, log);
            for (char & c : log) if (c == '\n') c = ' ';
            fail("shaders/%s + %s: link failed: %s", vs_name, fs_name, log);
        }
        return p;
    };
    auto uniform = [&](const gl_program & p, const char * name, const char * prog) {
        const GLint l = gl_.GetUniformLocation(p.id(), name);
        if (l < 0) fail("shaders/%s: uniform %s is missing (declared in the interface, unused by the GLSL?)", prog, name);
        return l;
    };
    mesh_prog_ = link("mesh.vert", "mesh.frag", {"a_position", "a_normal", "a_origin", "a_axis_x", "a_axis_y", "a_axis_z", "a_color"});
    mesh_u_ = {uniform(mesh_prog_, "u_view_proj", "mesh.vert"), uniform(mesh_prog_, "u_eye", "mesh.frag"),
               uniform(mesh_prog_, "u_light_dir", "mesh.frag"), uniform(mesh_prog_, "u_translucent", "mesh.frag"),
               uniform(mesh_prog_, "u_oit", "mesh.frag")};
    floor_prog_ = link("floor.vert", "floor.frag", {"a_position"});
    floor_u_ = {uniform(floor_prog_, "u_view_proj", "floor.vert"), uniform(floor_prog_, "u_floor", "floor.vert"),
                uniform(floor_prog_, "u_cell", "floor.frag"),      uniform(floor_prog_, "u_color_a", "floor.frag"),
                uniform(floor_prog_, "u_color_b", "floor.frag"),   uniform(floor_prog_, "u_background", "floor.frag")};
    shadow_prog_ = link("floor.vert", "shadow.frag", {"a_position"});
    shadow_u_ = {uniform(shadow_prog_, "u_view_proj", "floor.vert"), uniform(shadow_prog_, "u_floor", "floor.vert"),
                 uniform(shadow_prog_, "u_shadows", "shadow.frag"), uniform(shadow_prog_, "u_n_shadows", "shadow.frag")};
    background_prog_ = link("background.vert", "background.frag", {});
    bg_top_ = uniform(background_prog_, "u_top", "background.frag");
    bg_bottom_ = uniform(background_prog_, "u_bottom", "background.frag");
    composite_prog_ = link("background.vert", "oit-composite.frag", {});
    composite_accum_ = uniform(composite_prog_, "u_accum", "oit-composite.frag");
    composite_reveal_ = uniform(composite_prog_, "u_reveal", "oit-composite.frag");
}

bool renderer::make_oit_targets(bool gles, std::string & why) {
    if (gles) {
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
    auto texture = [&](gl_texture & t, GLenum internal, GLenum format) {
        t = make_texture(gl_);
        gl_.BindTexture(GL_TEXTURE_2D, t.id());
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        gl_.TexImage2D(GL_TEXTURE_2D, 0, GLint(internal), opt_.width, opt_.height, 0, format, GL_HALF_FLOAT, nullptr);
        gl_.BindTexture(GL_TEXTURE_2D, 0);
    };
    auto complete = [&](const gl_framebuffer & f) {
        gl_.BindFramebuffer(GL_FRAMEBUFFER, f.id());
        return gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
    };
    texture(accum_tex_, GL_RGBA16F, GL_RGBA);
    texture(reveal_tex_, GL_R16F, GL_RED);
    fbo_oit_ = make_framebuffer(gl_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_oit_.id());
    if (samples_ > 1) {
        accum_ms_ = make_renderbuffer(gl_);
        reveal_ms_ = make_renderbuffer(gl_);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, accum_ms_.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_RGBA16F, opt_.width, opt_.height);
        gl_.BindRenderbuffer(GL_RENDERBUFFER, reveal_ms_.id());
        gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_R16F, opt_.width, opt_.height);
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, accum_ms_.id());
        gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, reveal_ms_.id());
    } else {
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, accum_tex_.id(), 0);
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, reveal_tex_.id(), 0);
    }
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, depth_ms_.id());
    const GLenum both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl_.DrawBuffers(2, both);
    bool ok = complete(fbo_oit_);
    if (ok && samples_ > 1) {
        fbo_accum_ = make_framebuffer(gl_);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_accum_.id());
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, accum_tex_.id(), 0);
        fbo_reveal_ = make_framebuffer(gl_);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_reveal_.id());
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, reveal_tex_.id(), 0);
        ok = complete(fbo_accum_) && complete(fbo_reveal_);
    }
    gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
    const GLenum err = gl_.GetError(); // e.g. more samples than the float formats allow: fall back, do not fail
    if (ok && err == GL_NO_ERROR) return true;
    why = mdmp::format("is unavailable: the half-float targets with %d sample(s) %s", samples_,
                       err != GL_NO_ERROR ? mdmp::format("raised GL error 0x%04x", unsigned(err)).c_str() : "are incomplete");
    fbo_oit_.reset(), fbo_accum_.reset(), fbo_reveal_.reset();
    accum_ms_.reset(), reveal_ms_.reset(), accum_tex_.reset(), reveal_tex_.reset();
    return false;
}

void renderer::make_mesh(mesh & m, const std::vector<float> & vertices, const std::vector<uint32_t> & indices) {
    m.vao = make_vertex_array(gl_);
    m.vertices = make_buffer(gl_);
    m.indices = make_buffer(gl_);
    m.instances = make_buffer(gl_);
    m.n_indices = GLsizei(indices.size());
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

void renderer::draw_instances(mesh & m, const std::vector<instance> & inst) {
    if (inst.empty()) return;
    gl_.BindVertexArray(m.vao.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, m.instances.id());
    const size_t bytes = inst.size() * sizeof(instance);
    if (inst.size() > m.instance_capacity) {
        m.instance_capacity = std::max(inst.size(), m.instance_capacity * 2);
        gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(m.instance_capacity * sizeof(instance)), nullptr, GL_STREAM_DRAW);
    }
    gl_.BufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(bytes), inst.data());
    gl_.DrawElementsInstanced(GL_TRIANGLES, m.n_indices, GL_UNSIGNED_INT, nullptr, GLsizei(inst.size()));
}

void renderer::draw_layer(const scene & s, const float * view_proj, GLuint fbo) {
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl_.Viewport(0, 0, opt_.width, opt_.height);
    gl_.DepthMask(GL_TRUE);
    gl_.ClearColor(s.background_bottom[0], s.background_bottom[1], s.background_bottom[2], 1);
    gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Disable(GL_BLEND);
    gl_.Disable(GL_CULL_FACE);
    if (s.background_top != s.background_bottom) {
        gl_.UseProgram(background_prog_.id());
        gl_.Uniform4fv(bg_top_, 1, s.background_bottom.data()); // upside down: the top of clip space is the bottom
        gl_.Uniform4fv(bg_bottom_, 1, s.background_top.data());
        gl_.BindVertexArray(empty_vao_.id());
        gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    }
    if (s.floor.visible) {
        gl_.Enable(GL_DEPTH_TEST);
        gl_.DepthFunc(GL_LESS);
        gl_.UseProgram(floor_prog_.id());
        gl_.UniformMatrix4fv(floor_u_.view_proj, 1, GL_FALSE, view_proj);
        const float fl[4] = {s.floor.center[0], s.floor.height_m, s.floor.center[2], s.floor.half_size_m};
        gl_.Uniform4fv(floor_u_.floor, 1, fl);
        gl_.Uniform1f(floor_u_.cell, s.floor.cell_m);
        gl_.Uniform4fv(floor_u_.color_a, 1, s.floor.color_a.data());
        gl_.Uniform4fv(floor_u_.color_b, 1, s.floor.color_b.data());
        gl_.Uniform4fv(floor_u_.background, 1, s.background_bottom.data());
        // Pushed back a little in depth so trails and shadows lying on it never z-fight.
        gl_.Enable(GL_POLYGON_OFFSET_FILL);
        gl_.PolygonOffset(1.0f, 1.0f);
        gl_.BindVertexArray(floor_quad_.vao.id());
        gl_.DrawElementsInstanced(GL_TRIANGLES, floor_quad_.n_indices, GL_UNSIGNED_INT, nullptr, 1);
        gl_.Disable(GL_POLYGON_OFFSET_FILL);
    }
    check_gl(gl_, "drawing the floor layer");
}

void renderer::draw(const scene & s) {
    static const std::array<int, skeleton::n_joints> chain_of = joint_chain_table();
    const float aspect = float(opt_.width) / float(opt_.height);
    // Drawn upside down (clip-space y negated), so read_rgba() gets the top row first and no one flips the
    // image; the mirror reverses the winding, hence front faces are clockwise.
    mat4 vp = view_projection(s.camera, aspect);
    for (int c = 0; c < 4; ++c) vp[size_t(c * 4 + 1)] = -vp[size_t(c * 4 + 1)];
    gl_.FrontFace(GL_CW);

    // Background and floor depend only on the camera, the floor and the background colours: drawn once
    // into a layer and blitted in (colour and depth) while those stay the same; on llvmpipe the floor
    // is the largest fill cost of a frame.
    std::vector<float> key(vp.begin(), vp.end());
    const floor_desc & fd = s.floor;
    key.insert(key.end(), {float(fd.visible), fd.height_m, fd.center[0], fd.center[1], fd.center[2], fd.half_size_m, fd.cell_m});
    for (const rgba * c : {&fd.color_a, &fd.color_b, &s.background_top, &s.background_bottom}) key.insert(key.end(), c->begin(), c->end());
    if (!cache_layer_) {
        draw_layer(s, vp.data(), fbo_ms_.id());
    } else {
        if (key != layer_key_) {
            draw_layer(s, vp.data(), fbo_layer_.id());
            layer_key_ = key;
        }
        gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_layer_.id());
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_ms_.id());
        gl_.BlitFramebuffer(0, 0, opt_.width, opt_.height, 0, 0, opt_.width, opt_.height, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    }
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_ms_.id());
    gl_.Viewport(0, 0, opt_.width, opt_.height);
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_LESS);

    // Contact shadows under the detailed skeletons' pelvis, ankles and feet: a blended quad around them.
    if (s.floor.visible && s.floor.contact_shadows) {
        std::vector<float> shadows;
        for (const skeleton_draw & k : s.skeletons) {
            if (!k.detailed) continue;
            for (int j : {int(skeleton::pelvis), int(skeleton::l_ankle), int(skeleton::r_ankle), int(skeleton::l_foot), int(skeleton::r_foot)}) {
                if (shadows.size() / 4 >= 16) break;
                const vec3 & p = k.joints[size_t(j)];
                shadows.insert(shadows.end(), {p[0], p[1], p[2], 0.9f});
            }
        }
        if (!shadows.empty()) {
            float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f}, reach = 0.1f;
            for (size_t i = 0; i < shadows.size(); i += 4) {
                lo[0] = std::min(lo[0], shadows[i]), hi[0] = std::max(hi[0], shadows[i]);
                lo[1] = std::min(lo[1], shadows[i + 2]), hi[1] = std::max(hi[1], shadows[i + 2]);
                reach = std::max(reach, 0.07f + 0.35f * std::max(shadows[i + 1] - s.floor.height_m, 0.0f));
            }
            const float quad[4] = {0.5f * (lo[0] + hi[0]), s.floor.height_m, 0.5f * (lo[1] + hi[1]),
                                   0.5f * std::max(hi[0] - lo[0], hi[1] - lo[1]) + reach};
            gl_.UseProgram(shadow_prog_.id());
            gl_.UniformMatrix4fv(shadow_u_.view_proj, 1, GL_FALSE, vp.data());
            gl_.Uniform4fv(shadow_u_.floor, 1, quad);
            gl_.Uniform4fv(shadow_u_.shadows, GLsizei(shadows.size() / 4), shadows.data());
            gl_.Uniform1i(shadow_u_.n_shadows, GLint(shadows.size() / 4));
            gl_.Enable(GL_BLEND);
            gl_.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
            gl_.DepthMask(GL_FALSE);
            gl_.DepthFunc(GL_LEQUAL);
            gl_.BindVertexArray(floor_quad_.vao.id());
            gl_.DrawElementsInstanced(GL_TRIANGLES, floor_quad_.n_indices, GL_UNSIGNED_INT, nullptr, 1);
            gl_.DepthFunc(GL_LESS);
            gl_.DepthMask(GL_TRUE);
            gl_.Disable(GL_BLEND);
        }
    }

    // Opaque instances: joints, bones, segments.
    for (auto & v : scratch_) v.clear();
    auto sphere = [](vec3 c, float r, const rgba & col) {
        instance i{};
        set(i.origin, c);
        set(i.ax, {r, 0, 0});
        set(i.ay, {0, r, 0});
        set(i.az, {0, 0, r});
        std::copy(col.begin(), col.end(), i.color);
        return i;
    };
    auto tube = [](vec3 a, vec3 b, float r, const rgba & col, instance & out) {
        const vec3 d = b - a;
        const float len = length(d);
        if (len < 1e-6f) return false;
        vec3 x, z;
        basis(d * (1.0f / len), x, z);
        set(out.origin, a);
        set(out.ax, x * r);
        set(out.ay, d);
        set(out.az, z * r);
        std::copy(col.begin(), col.end(), out.color);
        return true;
    };
    for (const skeleton_draw & k : s.skeletons) {
        auto & spheres = scratch_[k.detailed ? 0 : 1];
        auto & tubes = scratch_[k.detailed ? 2 : 3];
        for (int j = 0; j < skeleton::n_joints; ++j) {
            const rgba & col = k.chain_colors[size_t(chain_of[size_t(j)])];
            if (k.joint_radius_m > 0) spheres.push_back(sphere(k.joints[size_t(j)], k.joint_radius_m, col));
            const int p = skeleton::parents[size_t(j)];
            instance t{};
            if (p >= 0 && tube(k.joints[size_t(p)], k.joints[size_t(j)], k.bone_radius_m, col, t)) tubes.push_back(t);
        }
    }
    for (const segment_draw & g : s.segments) {
        instance t{};
        if (tube(g.a, g.b, g.radius_m, g.color, t)) scratch_[3].push_back(t);
    }
    const vec3 light = normalize(vec3{0.35f, 0.9f, 0.45f});
    gl_.UseProgram(mesh_prog_.id());
    gl_.UniformMatrix4fv(mesh_u_.view_proj, 1, GL_FALSE, vp.data());
    gl_.Uniform3fv(mesh_u_.eye, 1, s.camera.eye.data());
    gl_.Uniform3fv(mesh_u_.light_dir, 1, light.data());
    gl_.Uniform1f(mesh_u_.translucent, 0.0f);
    gl_.Enable(GL_CULL_FACE);
    gl_.CullFace(GL_BACK);
    draw_instances(sphere_fine_, scratch_[0]);
    draw_instances(sphere_coarse_, scratch_[1]);
    gl_.Disable(GL_CULL_FACE); // open tubes: both sides
    draw_instances(cylinder_fine_, scratch_[2]);
    draw_instances(cylinder_coarse_, scratch_[3]);

    const std::array<int, 4> oit_rect = draw_translucent(s, vp);
    resolve_and_composite(oit_rect);
    gl_.BindVertexArray(0);
    check_gl(gl_, "drawing the scene");
}

std::array<int, 4> renderer::draw_translucent(const scene & s, const mat4 & vp) {
    if (s.spheres.empty()) return {0, 0, 0, 0};
    // Sorted blending needs the spheres back to front (instances rasterise in order); OIT takes them as given.
    std::vector<std::pair<float, size_t>> order;
    const vec3 fwd = normalize(s.camera.target - s.camera.eye);
    for (size_t i = 0; i < s.spheres.size(); ++i) order.push_back({oit_ ? float(i) : -dot(s.spheres[i].center - s.camera.eye, fwd), i});
    std::stable_sort(order.begin(), order.end(), [](const auto & a, const auto & b) { return a.first < b.first; });
    auto & inst = scratch_[0];
    inst.clear();
    for (const auto & o : order) {
        const sphere_draw & d = s.spheres[o.second];
        instance i{};
        set(i.origin, d.center);
        set(i.ax, {d.radius_m, 0, 0});
        set(i.ay, {0, d.radius_m, 0});
        set(i.az, {0, 0, d.radius_m});
        std::copy(d.color.begin(), d.color.end(), i.color);
        inst.push_back(i);
    }
    // Front faces only, depth-tested against the opaque geometry, no depth writes.
    gl_.DepthMask(GL_FALSE);
    gl_.Enable(GL_CULL_FACE);
    gl_.CullFace(GL_BACK);
    gl_.Enable(GL_BLEND);
    gl_.Uniform1f(mesh_u_.translucent, 1.0f);
    std::array<int, 4> rect{0, 0, 0, 0};
    if (!oit_) {
        gl_.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        draw_instances(sphere_zone_, inst);
    } else if ((rect = sphere_rect(s.spheres, vp, opt_.width, opt_.height))[2] > 0) {
        // Accumulation: sum of (premultiplied colour, alpha) * w; revealage: product of (1 - alpha). Both are
        // sums and products, so the result does not depend on the order the fragments arrive in.
        gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_oit_.id());
        gl_.Enable(GL_SCISSOR_TEST);
        gl_.Scissor(rect[0], rect[1], rect[2], rect[3]);
        const float zero[4] = {0, 0, 0, 0}, one[4] = {1, 1, 1, 1};
        gl_.ClearBufferfv(GL_COLOR, 0, zero);
        gl_.ClearBufferfv(GL_COLOR, 1, one);
        gl_.Uniform1f(mesh_u_.oit, 1.0f);
        if (oit_one_pass_) {
            gl_.BlendFunci(0, GL_ONE, GL_ONE);
            gl_.BlendFunci(1, GL_ZERO, GL_ONE_MINUS_SRC_COLOR);
            draw_instances(sphere_zone_, inst);
        } else { // one blend function for all targets: each target in its own pass
            const GLenum first[2] = {GL_COLOR_ATTACHMENT0, GL_NONE}, second[2] = {GL_NONE, GL_COLOR_ATTACHMENT1}, both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
            gl_.DrawBuffers(2, first);
            gl_.BlendFunc(GL_ONE, GL_ONE);
            draw_instances(sphere_zone_, inst);
            gl_.DrawBuffers(2, second);
            gl_.BlendFunc(GL_ZERO, GL_ONE_MINUS_SRC_COLOR);
            draw_instances(sphere_zone_, inst);
            gl_.DrawBuffers(2, both);
        }
        gl_.Uniform1f(mesh_u_.oit, 0.0f);
        gl_.Disable(GL_SCISSOR_TEST);
    }
    gl_.DepthMask(GL_TRUE);
    gl_.Disable(GL_BLEND);
    gl_.Disable(GL_CULL_FACE);
    return rect;
}

void renderer::resolve_and_composite(const std::array<int, 4> & r) {
    GLuint final_fbo = fbo_ms_.id();
    if (samples_ > 1) {
        gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_ms_.id());
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_resolve_.id());
        gl_.BlitFramebuffer(0, 0, opt_.width, opt_.height, 0, 0, opt_.width, opt_.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        final_fbo = fbo_resolve_.id();
    }
    if (r[2] <= 0) return;
    // MSAA: accumulation and revealage are resolved (averaged over the samples) and composited once per
    // pixel over the resolved opaque image. The composite is a linear blend, so this equals compositing every
    // sample with the pixel's averaged OIT terms; it works on GLES 3.0 (no per-sample shading or MS textures).
    const int x0 = r[0], y0 = r[1], x1 = r[0] + r[2], y1 = r[1] + r[3];
    if (samples_ > 1) {
        gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_oit_.id());
        gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_accum_.id());
        gl_.BlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        gl_.ReadBuffer(GL_COLOR_ATTACHMENT1);
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_reveal_.id());
        gl_.BlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
    }
    gl_.BindFramebuffer(GL_FRAMEBUFFER, final_fbo);
    gl_.Enable(GL_SCISSOR_TEST);
    gl_.Scissor(x0, y0, r[2], r[3]);
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Enable(GL_BLEND);
    // colour = average colour * (1 - revealage) + opaque * revealage; the destination alpha is kept.
    gl_.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
    gl_.UseProgram(composite_prog_.id());
    gl_.ActiveTexture(GL_TEXTURE0);
    gl_.BindTexture(GL_TEXTURE_2D, accum_tex_.id());
    gl_.ActiveTexture(GL_TEXTURE1);
    gl_.BindTexture(GL_TEXTURE_2D, reveal_tex_.id());
    gl_.Uniform1i(composite_accum_, 0);
    gl_.Uniform1i(composite_reveal_, 1);
    gl_.BindVertexArray(empty_vao_.id());
    gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    gl_.BindTexture(GL_TEXTURE_2D, 0);
    gl_.ActiveTexture(GL_TEXTURE0);
    gl_.BindTexture(GL_TEXTURE_2D, 0);
    gl_.Disable(GL_BLEND);
    gl_.Disable(GL_SCISSOR_TEST);
    gl_.Enable(GL_DEPTH_TEST);
}

void renderer::read_rgba(std::vector<uint8_t> & out) {
    out.resize(size_t(opt_.width) * size_t(opt_.height) * 4);
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, samples_ > 1 ? fbo_resolve_.id() : fbo_ms_.id());
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl_.ReadPixels(0, 0, opt_.width, opt_.height, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
    check_gl(gl_, "reading the frame back");
}

} // namespace mdmp::render
