// The frame of the GL backend (render/renderer.h has the contract): the layer (renderer-layer.cpp), contact
// shadows, opaque instances (meshes or impostors), the translucent pass (renderer-translucent.cpp), FXAA,
// the overlays, then the caller's blit.
#include "render/renderer.h"

#include "engine/core/error.h"
#include "render/body-pass.h"
#include "render/gl-state.h"
#include "render/math.h"
#include "render/text-layer.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mdmp::render {

namespace {

constexpr size_t max_contact_shadows = 16; // shaders/shadow.frag: u_shadows[16]

void set(float * d, vec3 s) { d[0] = s[0], d[1] = s[1], d[2] = s[2]; }

// Two unit vectors orthogonal to the unit vector y.
void basis(vec3 y, vec3 & x, vec3 & z) {
    const vec3 ref = std::fabs(y[1]) < 0.9f ? vec3{0, 1, 0} : vec3{1, 0, 0};
    x = normalize(cross(ref, y));
    z = cross(x, y);
}

// The smallest rectangle holding both ({x, y, w, h}).
std::array<int, 4> bounding(const std::array<int, 4> & a, const std::array<int, 4> & b) {
    const int x0 = std::min(a[0], b[0]), y0 = std::min(a[1], b[1]);
    return {x0, y0, std::max(a[0] + a[2], b[0] + b[2]) - x0, std::max(a[1] + a[3], b[1] + b[3]) - y0};
}

} // namespace

renderer::instance renderer::sphere_instance(vec3 c, float r, const rgba & color) {
    instance i{};
    set(i.origin, c);
    set(i.ax, {r, 0, 0});
    set(i.ay, {0, r, 0});
    set(i.az, {0, 0, r});
    std::copy(color.begin(), color.end(), i.color);
    return i;
}

renderer::instance renderer::mesh_instance(const mesh_draw & d) {
    const auto & m = d.model;
    instance i{};
    set(i.origin, {m[12], m[13], m[14]});
    set(i.ax, {m[0], m[1], m[2]});
    set(i.ay, {m[4], m[5], m[6]});
    set(i.az, {m[8], m[9], m[10]});
    std::copy(d.color.begin(), d.color.end(), i.color);
    return i;
}

void renderer::check_scene(const scene & s) const {
    for (size_t i = 0; i < s.skeletons.size(); ++i) {
        const skeleton_draw & k = s.skeletons[i];
        const size_t n = k.joints.size();
        if (k.parents.size() != n) fail("scene.skeletons[%zu]: %zu parents for %zu joints", i, k.parents.size(), n);
        if (k.colors.size() != n) fail("scene.skeletons[%zu]: %zu colors for %zu joints", i, k.colors.size(), n);
        for (size_t j = 0; j < n; ++j)
            if (k.parents[j] < -1 || k.parents[j] >= int(n) || k.parents[j] == int(j))
                fail("scene.skeletons[%zu]: parents[%zu] = %d, expected -1 or another joint (0..%zu)", i, j, k.parents[j], n - 1);
        for (size_t c = 0; c < k.contact_joints.size(); ++c)
            if (k.contact_joints[c] < 0 || k.contact_joints[c] >= int(n))
                fail("scene.skeletons[%zu]: contact_joints[%zu] = %d is not a joint (0..%zu)", i, c, k.contact_joints[c], n - 1);
    }
    for (size_t i = 0; i < s.meshes.size(); ++i) {
        const uint32_t id = s.meshes[i].mesh.id;
        if (id == 0 || id > meshes_.size())
            fail("scene.meshes[%zu]: mesh handle %u was not uploaded to this renderer (%zu meshes)", i, id, meshes_.size());
    }
    if (bodies_) bodies_->check(s);
    else if (!s.bodies.empty()) fail("scene.bodies[0]: no body mesh was uploaded to this renderer");
}

void renderer::draw(const scene & s) {
    check_scene(s);
    const gl_state_guard guard(gl_, caps_.gles);
    render_frame(s);
    check_gl(gl_, "drawing the scene");
}

void renderer::draw(const scene & s, const draw_target & t) {
    if (t.width < 2 || t.height < 2 || t.width > max_target_size || t.height > max_target_size)
        fail("draw_target: viewport size %dx%d is out of range (2..%d)", t.width, t.height, max_target_size);
    check_scene(s);
    const gl_state_guard guard(gl_, caps_.gles);
    if (t.width != t_.width || t.height != t_.height) make_targets(t.width, t.height);
    render_frame(s);
    // The frame has its top row at y = 0; a GL-convention target wants it at the top, so the blit mirrors.
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, final_fbo());
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, t.framebuffer);
    const int y0 = t.top_row_first ? t.y : t.y + t.height, y1 = t.top_row_first ? t.y + t.height : t.y;
    gl_.BlitFramebuffer(0, 0, t_.width, t_.height, t.x, y0, t.x + t.width, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    check_gl(gl_, "drawing the scene into the caller's framebuffer");
}

void renderer::read_rgba(std::vector<uint8_t> & out) {
    const gl_state_guard guard(gl_, caps_.gles);
    out.resize(size_t(t_.width) * size_t(t_.height) * 4);
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, final_fbo());
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl_.ReadPixels(0, 0, t_.width, t_.height, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
    check_gl(gl_, "reading the frame back");
}

void renderer::finish_frame(const scene & s) {
    // The one place where the frame is final: resolved, OIT composited, in final_fbo() with its top row at
    // y = 0, before read_rgba() reads it or draw(scene, target) blits it. Overlays drawn here appear in both.
    gl_.BindFramebuffer(GL_FRAMEBUFFER, final_fbo());
    gl_.Viewport(0, 0, t_.width, t_.height);
    // Text last, one texel per pixel on the resolved frame, so every target gets the same glyphs; the
    // gl_state_guard of draw() restores whatever the layer changes.
    if (s.texts.empty()) return;
    if (!text_) text_ = std::make_unique<text_layer>(gl_, caps_.gles, opt_.font_path.empty() ? default_font_path() : opt_.font_path);
    // What the text covers is restored from the layer next frame, where this frame is kept between frames.
    std::vector<pixel_rect> * dirty = opt_.fxaa ? &post_dirty_ : samples_ == 1 ? &ms_dirty_colour_ : nullptr;
    text_->draw(s.texts, t_.width, t_.height, true, dirty);
}

void renderer::render_frame(const scene & s) {
    const float aspect = float(t_.width) / float(t_.height);
    // Drawn upside down (clip-space y negated), so read_rgba() gets the top row first and no one flips the
    // image; the mirror reverses the winding, hence front faces are clockwise.
    mat4 vp = view_projection(s.camera, aspect);
    for (int c = 0; c < 4; ++c) vp[size_t(c * 4 + 1)] = -vp[size_t(c * 4 + 1)];
    gl_.FrontFace(GL_CW);

    prepare_layer(s, vp); // renderer-layer.cpp
    // Everything below draws inside this rectangle (scissored to it), so the next frame restores only it.
    const pixel_rect geo = geometry_rect(s, vp);
    ms_dirty_.assign(1, geo);
    ms_dirty_colour_.clear();
    gl_.BindFramebuffer(GL_FRAMEBUFFER, t_.fbo_ms.id());
    gl_.Viewport(0, 0, t_.width, t_.height);
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_LESS);
    gl_.Enable(GL_SCISSOR_TEST);
    gl_.Scissor(geo[0], geo[1], geo[2], geo[3]);

    draw_contact_shadows(s, vp);
    draw_opaque(s, vp);
    if (!s.bodies.empty()) { // skinned bodies: render/body-pass.h
        bodies_->draw_opaque(s, {vp.data(), s.camera.eye, normalize(vec3{0.35f, 0.9f, 0.45f})});
        gl_.UseProgram(mesh_prog_.id());
    }

    const pixel_rect oit_rect = draw_translucent(s, vp);
    gl_.Disable(GL_SCISSOR_TEST);
    resolve_and_composite(oit_rect);
    if (oit_rect[2] > 0) ms_dirty_colour_.push_back(oit_rect); // within geo by construction; restored either way
    if (opt_.fxaa) apply_fxaa(oit_rect[2] > 0 ? bounding(geo, oit_rect) : geo);
    finish_frame(s);
    gl_.BindVertexArray(0);
}

void renderer::use_mesh_program(const gl_program & p, const mesh_uniforms & u, const mat4 & vp, const scene & s) {
    const vec3 light = normalize(vec3{0.35f, 0.9f, 0.45f});
    gl_.UseProgram(p.id());
    gl_.UniformMatrix4fv(u.view_proj, 1, GL_FALSE, vp.data());
    gl_.Uniform3fv(u.eye, 1, s.camera.eye.data());
    gl_.Uniform3fv(u.light_dir, 1, light.data());
}

// The contact shadows of the detailed skeletons' contact joints (x, y, z, strength each) and the floor quad
// {centre x, floor height, centre z, half size} that holds them; false when there are none.
bool renderer::contact_shadow_quad(const scene & s, float quad[4], std::vector<float> * shadows_out) const {
    if (!s.floor.visible || !s.floor.contact_shadows) return false;
    std::vector<float> local;
    std::vector<float> & shadows = shadows_out ? *shadows_out : local;
    shadows.clear();
    for (const skeleton_draw & k : s.skeletons) {
        if (!k.detailed) continue;
        for (int j : k.contact_joints) {
            if (shadows.size() / 4 >= max_contact_shadows) break;
            const vec3 & p = k.joints[size_t(j)];
            shadows.insert(shadows.end(), {p[0], p[1], p[2], 0.9f});
        }
    }
    if (shadows.empty()) return false;
    float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f}, reach = 0.1f;
    for (size_t i = 0; i < shadows.size(); i += 4) {
        lo[0] = std::min(lo[0], shadows[i]), hi[0] = std::max(hi[0], shadows[i]);
        lo[1] = std::min(lo[1], shadows[i + 2]), hi[1] = std::max(hi[1], shadows[i + 2]);
        reach = std::max(reach, 0.07f + 0.35f * std::max(shadows[i + 1] - s.floor.height_m, 0.0f));
    }
    quad[0] = 0.5f * (lo[0] + hi[0]), quad[1] = s.floor.height_m, quad[2] = 0.5f * (lo[1] + hi[1]);
    quad[3] = 0.5f * std::max(hi[0] - lo[0], hi[1] - lo[1]) + reach;
    return true;
}

// Contact shadows: a blended quad on the floor around them.
void renderer::draw_contact_shadows(const scene & s, const mat4 & vp) {
    std::vector<float> & shadows = shadow_scratch_;
    float quad[4];
    if (!contact_shadow_quad(s, quad, &shadows)) return;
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

// Opaque instances: joints, bones, segments, opaque meshes; leaves the mesh program bound.
void renderer::draw_opaque(const scene & s, const mat4 & vp) {
    for (auto & v : scratch_) v.clear();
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
        for (size_t j = 0; j < k.joints.size(); ++j) {
            const rgba & col = k.colors[j];
            if (k.joint_radius_m > 0) spheres.push_back(sphere_instance(k.joints[j], k.joint_radius_m, col));
            const int p = k.parents[j];
            instance t{};
            if (p >= 0 && tube(k.joints[size_t(p)], k.joints[j], k.bone_radius_m, col, t)) tubes.push_back(t);
        }
    }
    for (const segment_draw & g : s.segments) {
        instance t{};
        if (tube(g.a, g.b, g.radius_m, g.color, t)) scratch_[3].push_back(t);
    }
    if (impostors_ && (!scratch_[0].empty() || !scratch_[1].empty())) { // one square per joint, either detail
        use_mesh_program(impostor_prog_, impostor_u_, vp, s);
        draw_instances(sphere_quad_, scratch_[0]);
        draw_instances(sphere_quad_, scratch_[1]);
    }
    use_mesh_program(mesh_prog_, mesh_u_, vp, s);
    if (!impostors_) {
        gl_.Enable(GL_CULL_FACE);
        gl_.CullFace(GL_BACK);
        draw_instances(sphere_fine_, scratch_[0]);
        draw_instances(sphere_coarse_, scratch_[1]);
    }
    gl_.Disable(GL_CULL_FACE); // open tubes and uploaded meshes of any winding: both sides
    if (impostors_ && (!scratch_[2].empty() || !scratch_[3].empty())) {
        use_mesh_program(capsule_prog_, capsule_u_, vp, s);
        const mat4 inv = inverse(vp);
        gl_.UniformMatrix4fv(capsule_inv_view_proj_, 1, GL_FALSE, inv.data());
        draw_instances(sphere_quad_, scratch_[2]);
        draw_instances(sphere_quad_, scratch_[3]);
        use_mesh_program(mesh_prog_, mesh_u_, vp, s);
    } else {
        draw_instances(cylinder_fine_, scratch_[2]);
        draw_instances(cylinder_coarse_, scratch_[3]);
    }
    if (s.meshes.empty()) return;
    mesh_scratch_.resize(meshes_.size());
    for (auto & v : mesh_scratch_) v.clear();
    for (const mesh_draw & d : s.meshes)
        if (d.color[3] >= 1.0f) mesh_scratch_[d.mesh.id - 1].push_back(mesh_instance(d));
    for (size_t m = 0; m < meshes_.size(); ++m) draw_instances(meshes_[m], mesh_scratch_[m]);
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

// FXAA over r, the screen rectangle of everything with edges; the rest of the frame (background, the
// floor's grid, antialiased in its shader) is the layer's. fbo_post keeps it from earlier frames and gets the
// layer back only where the last frame filtered or wrote text; with MSAA, or after the layer changed, the
// whole composited frame is copied.
void renderer::apply_fxaa(const pixel_rect & r) {
    if (samples_ == 1 && ms_synced_ && post_synced_) {
        restore_rects(t_.fbo_post.id(), post_dirty_, GL_COLOR_BUFFER_BIT);
    } else {
        gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, composited_fbo());
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, t_.fbo_post.id());
        gl_.BlitFramebuffer(0, 0, t_.width, t_.height, 0, 0, t_.width, t_.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        post_synced_ = samples_ == 1 && ms_synced_; // outside r the frame is the layer
    }
    post_dirty_.assign(1, r);
    if (r[2] <= 0) return;
    gl_.BindFramebuffer(GL_FRAMEBUFFER, t_.fbo_post.id());
    gl_.Viewport(0, 0, t_.width, t_.height);
    gl_.Enable(GL_SCISSOR_TEST);
    gl_.Scissor(r[0], r[1], r[2], r[3]);
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Disable(GL_BLEND);
    gl_.UseProgram(fxaa_prog_.id());
    gl_.ActiveTexture(GL_TEXTURE0);
    gl_.BindTexture(GL_TEXTURE_2D, t_.color_tex.id());
    gl_.Uniform1i(fxaa_frame_, 0);
    gl_.Uniform2f(fxaa_texel_, 1.0f / float(t_.width), 1.0f / float(t_.height));
    gl_.BindVertexArray(empty_vao_.id());
    gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    gl_.BindTexture(GL_TEXTURE_2D, 0);
    gl_.Disable(GL_SCISSOR_TEST);
    gl_.Enable(GL_DEPTH_TEST);
}

} // namespace mdmp::render
