// The frame's background and floor, and what a frame changes: the layer (background + floor) is drawn once
// per camera into its own framebuffer and copied back only where the previous frame drew (its geometry's
// screen rectangle, the OIT composite, the overlays). On a software renderer a full-frame colour + depth
// copy costs more than the skeletons themselves; the rectangles are a few percent of the frame.
#include "render/renderer.h"

#include "render/math.h"

#include <algorithm>
#include <cmath>

namespace mdmp::render {

namespace {

void push_box(std::vector<vec3> & pts, vec3 c, float r) {
    for (int k = 0; k < 8; ++k) pts.push_back(c + vec3{k & 1 ? r : -r, k & 2 ? r : -r, k & 4 ? r : -r});
}

void push_box(std::vector<vec3> & pts, const std::array<float, 16> & model, vec3 lo, vec3 hi) {
    for (int k = 0; k < 8; ++k) pts.push_back(transform_point(model, {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]}));
}

} // namespace

renderer::pixel_rect renderer::screen_rect(const std::vector<vec3> & points, const mat4 & vp, int w, int h) {
    if (points.empty()) return {0, 0, 0, 0};
    float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
    for (const vec3 & p : points) {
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

renderer::pixel_rect renderer::geometry_rect(const scene & s, const mat4 & vp) {
    std::vector<vec3> & pts = rect_points_;
    pts.clear();
    for (const skeleton_draw & k : s.skeletons)
        for (const vec3 & j : k.joints) push_box(pts, j, std::max(k.joint_radius_m, k.bone_radius_m));
    for (const segment_draw & g : s.segments) push_box(pts, g.a, g.radius_m), push_box(pts, g.b, g.radius_m);
    for (const sphere_draw & d : s.spheres) push_box(pts, d.center, d.radius_m);
    for (const mesh_draw & d : s.meshes) {
        const mesh & m = meshes_[d.mesh.id - 1];
        push_box(pts, d.model, m.lo, m.hi);
    }
    for (const body_draw & b : s.bodies) // skinned bodies: their world-space bounds
        for (int k = 0; k < 8; ++k) pts.push_back({k & 1 ? b.hi[0] : b.lo[0], k & 2 ? b.hi[1] : b.lo[1], k & 4 ? b.hi[2] : b.lo[2]});
    float shadow[4];
    if (contact_shadow_quad(s, shadow))
        for (int k = 0; k < 4; ++k)
            pts.push_back({shadow[0] + (k & 1 ? shadow[3] : -shadow[3]), shadow[1], shadow[2] + (k & 2 ? shadow[3] : -shadow[3])});
    return screen_rect(pts, vp, t_.width, t_.height);
}

// The floor quad's uniforms (floor.vert) for the bound program, its vertex array, and the depth offset that
// pushes it back a little so trails and shadows lying on it never z-fight; the caller draws and turns the
// offset off.
void renderer::set_floor_uniforms(GLint view_proj_loc, GLint floor_loc, const scene & s, const float * view_proj) {
    gl_.UniformMatrix4fv(view_proj_loc, 1, GL_FALSE, view_proj);
    const float fl[4] = {s.floor.center[0], s.floor.height_m, s.floor.center[2], s.floor.half_size_m};
    gl_.Uniform4fv(floor_loc, 1, fl);
    gl_.Enable(GL_POLYGON_OFFSET_FILL);
    gl_.PolygonOffset(1.0f, 1.0f);
    gl_.BindVertexArray(floor_quad_.vao.id());
}

void renderer::draw_layer(const scene & s, const float * view_proj, GLuint fbo) {
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl_.Viewport(0, 0, t_.width, t_.height);
    gl_.DepthMask(GL_TRUE);
    gl_.ClearColor(s.background_bottom[0], s.background_bottom[1], s.background_bottom[2], 1);
    gl_.Clear(GL_COLOR_BUFFER_BIT);
    const float far_depth = 1.0f; // not glClearDepth: the caller's clear depth stays out of it
    gl_.ClearBufferfv(GL_DEPTH, 0, &far_depth);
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
        set_floor_uniforms(floor_u_.view_proj, floor_u_.floor, s, view_proj);
        gl_.Uniform1f(floor_u_.cell, s.floor.cell_m);
        gl_.Uniform4fv(floor_u_.color_a, 1, s.floor.color_a.data());
        gl_.Uniform4fv(floor_u_.color_b, 1, s.floor.color_b.data());
        gl_.Uniform4fv(floor_u_.background, 1, s.background_bottom.data());
        gl_.DrawElementsInstanced(GL_TRIANGLES, floor_quad_.n_indices, GL_UNSIGNED_INT, nullptr, 1);
        gl_.Disable(GL_POLYGON_OFFSET_FILL);
    }
    check_gl(gl_, "drawing the floor layer");
}

// Background and floor depend only on the camera, the floor and the background colours. While those stay
// the same the layer is drawn once and the frame gets it back where the last frame drew; while they change
// every frame (a following camera) the layer goes straight into the frame, with no copy at all.
void renderer::prepare_layer(const scene & s, const mat4 & vp) {
    std::vector<float> & key = key_scratch_;
    key.assign(vp.begin(), vp.end());
    const floor_desc & fd = s.floor;
    key.insert(key.end(), {float(fd.visible), fd.height_m, fd.center[0], fd.center[1], fd.center[2], fd.half_size_m, fd.cell_m});
    for (const rgba * c : {&fd.color_a, &fd.color_b, &s.background_top, &s.background_bottom}) key.insert(key.end(), c->begin(), c->end());
    const bool still = key == last_key_; // the second frame with this key: worth caching
    last_key_.swap(key);
    const std::vector<float> & now = last_key_;
    if (cache_layer_ && still && now != layer_key_) {
        draw_layer(s, vp.data(), t_.fbo_layer.id());
        layer_key_ = now;
        ms_synced_ = post_synced_ = false;
    }
    if (!cache_layer_ || now != layer_key_) {
        draw_layer(s, vp.data(), t_.fbo_ms.id());
        ms_synced_ = false;
        return;
    }
    if (ms_synced_) {
        restore_rects(t_.fbo_ms.id(), ms_dirty_, GL_COLOR_BUFFER_BIT);
        restore_rects(t_.fbo_ms.id(), ms_dirty_colour_, GL_COLOR_BUFFER_BIT);
        redraw_layer_depth(s, vp, ms_dirty_);
    } else {
        restore_rects(t_.fbo_ms.id(), {{0, 0, t_.width, t_.height}}, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        ms_synced_ = true;
    }
}

// The layer's depth in the rectangles of fbo_ms, drawn again rather than copied: a software renderer copies
// depth through a shader that writes it per pixel, dearer than clearing it and drawing the floor's depth
// (the same vertices and offset as draw_layer, so the same values).
void renderer::redraw_layer_depth(const scene & s, const mat4 & vp, const std::vector<pixel_rect> & rects) {
    gl_.BindFramebuffer(GL_FRAMEBUFFER, t_.fbo_ms.id());
    gl_.Viewport(0, 0, t_.width, t_.height);
    gl_.Enable(GL_SCISSOR_TEST);
    gl_.DepthMask(GL_TRUE);
    gl_.Disable(GL_BLEND);
    gl_.Disable(GL_CULL_FACE);
    const float far_depth = 1.0f;
    for (const pixel_rect & r : rects) {
        if (r[2] <= 0 || r[3] <= 0) continue;
        gl_.Scissor(r[0], r[1], r[2], r[3]);
        gl_.ClearBufferfv(GL_DEPTH, 0, &far_depth);
    }
    if (s.floor.visible) {
        gl_.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
        gl_.Enable(GL_DEPTH_TEST);
        gl_.DepthFunc(GL_LESS);
        gl_.UseProgram(floor_depth_prog_.id());
        set_floor_uniforms(floor_depth_u_.view_proj, floor_depth_u_.floor, s, vp.data());
        for (const pixel_rect & r : rects) {
            if (r[2] <= 0 || r[3] <= 0) continue;
            gl_.Scissor(r[0], r[1], r[2], r[3]);
            gl_.DrawElementsInstanced(GL_TRIANGLES, floor_quad_.n_indices, GL_UNSIGNED_INT, nullptr, 1);
        }
        gl_.Disable(GL_POLYGON_OFFSET_FILL);
        gl_.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    }
    gl_.Disable(GL_SCISSOR_TEST);
}

// Copies the layer into fbo where the rectangles are (the scissor test must be off: blits obey it).
void renderer::restore_rects(GLuint fbo, const std::vector<pixel_rect> & rects, GLbitfield mask) {
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, t_.fbo_layer.id());
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
    for (const pixel_rect & r : rects)
        if (r[2] > 0 && r[3] > 0) gl_.BlitFramebuffer(r[0], r[1], r[0] + r[2], r[1] + r[3], r[0], r[1], r[0] + r[2], r[1] + r[3], mask, GL_NEAREST);
}

} // namespace mdmp::render
