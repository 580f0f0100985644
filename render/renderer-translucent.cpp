// The translucent pass: zone spheres and translucent meshes and bodies, by weighted blended OIT (McGuire &
// Bavoil 2013) into float accumulation and revealage targets composited over the frame, or sorted back to
// front and blended (render/renderer.h has the contract; docs/rendering.md the choice).
#include "render/renderer.h"

#include "render/body-pass.h"
#include "render/math.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace mdmp::render {

float oit_weight(float distance_m, float alpha) {
    const float z = distance_m;
    return alpha * std::clamp(10.0f / (1e-5f + std::pow(z / 5.0f, 2.0f) + std::pow(z / 200.0f, 6.0f)), 1e-2f, 3e3f);
}

// The corners of every translucent sphere's and mesh's bounding box, projected.
renderer::pixel_rect renderer::translucent_rect(const scene & s, const mat4 & vp) {
    std::vector<vec3> & pts = rect_points_;
    pts.clear();
    for (const sphere_draw & d : s.spheres)
        for (int k = 0; k < 8; ++k)
            pts.push_back(d.center + vec3{k & 1 ? d.radius_m : -d.radius_m, k & 2 ? d.radius_m : -d.radius_m, k & 4 ? d.radius_m : -d.radius_m});
    for (size_t i : translucent_meshes_) {
        const mesh & m = meshes_[s.meshes[i].mesh.id - 1];
        for (int k = 0; k < 8; ++k)
            pts.push_back(transform_point(s.meshes[i].model, {k & 1 ? m.hi[0] : m.lo[0], k & 2 ? m.hi[1] : m.lo[1], k & 4 ? m.hi[2] : m.lo[2]}));
    }
    body_pass::translucent_points(s, pts);
    return screen_rect(pts, vp, t_.width, t_.height);
}

renderer::pixel_rect renderer::draw_translucent(const scene & s, const mat4 & vp) {
    std::vector<size_t> & tmeshes = translucent_meshes_;
    tmeshes.clear();
    for (size_t i = 0; i < s.meshes.size(); ++i)
        if (s.meshes[i].color[3] < 1.0f) tmeshes.push_back(i);
    const bool tbodies = body_pass::has_translucent(s);
    if (s.spheres.empty() && tmeshes.empty() && !tbodies) return {0, 0, 0, 0};
    // Sorted blending needs the spheres back to front (instances rasterise in order); OIT takes them as given.
    std::vector<std::pair<float, size_t>> order;
    const vec3 fwd = normalize(s.camera.target - s.camera.eye);
    for (size_t i = 0; i < s.spheres.size(); ++i) order.push_back({oit_ ? float(i) : -dot(s.spheres[i].center - s.camera.eye, fwd), i});
    std::stable_sort(order.begin(), order.end(), [](const auto & a, const auto & b) { return a.first < b.first; });
    auto & inst = scratch_[0];
    inst.clear();
    for (const auto & o : order) {
        const sphere_draw & d = s.spheres[o.second];
        inst.push_back(sphere_instance(d.center, d.radius_m, d.color));
    }
    // Translucent meshes after the spheres, back to front among themselves (with OIT the order is moot).
    std::stable_sort(tmeshes.begin(), tmeshes.end(), [&](size_t a, size_t b) {
        auto depth = [&](size_t i) { const auto & m = s.meshes[i].model; return oit_ ? 0.0f : -dot(vec3{m[12], m[13], m[14]} - s.camera.eye, fwd); };
        return depth(a) < depth(b);
    });
    auto draw_all = [&](float oit) {
        if (impostors_ && !inst.empty()) { // square impostors: no faces to cull
            use_mesh_program(impostor_translucent_prog_, impostor_translucent_u_, vp, s);
            gl_.Uniform1f(impostor_translucent_u_.oit, oit);
            gl_.Disable(GL_CULL_FACE);
            draw_instances(sphere_quad_, inst);
            gl_.Enable(GL_CULL_FACE);
        }
        use_mesh_program(mesh_translucent_prog_, mesh_translucent_u_, vp, s);
        gl_.Uniform1f(mesh_translucent_u_.oit, oit);
        if (!impostors_) draw_instances(sphere_zone_, inst);
        for (size_t i : tmeshes) {
            scratch_[1].assign(1, mesh_instance(s.meshes[i]));
            draw_instances(meshes_[s.meshes[i].mesh.id - 1], scratch_[1]);
        }
        if (tbodies) {
            bodies_->draw_translucent(s, {vp.data(), s.camera.eye, normalize(vec3{0.35f, 0.9f, 0.45f})}, oit_);
            gl_.UseProgram(mesh_translucent_prog_.id());
        }
    };
    // Front faces only, depth-tested against the opaque geometry, no depth writes.
    gl_.DepthMask(GL_FALSE);
    gl_.Enable(GL_CULL_FACE);
    gl_.CullFace(GL_BACK);
    gl_.Enable(GL_BLEND);
    pixel_rect rect{0, 0, 0, 0};
    if (!oit_) {
        gl_.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        draw_all(0.0f);
    } else if ((rect = translucent_rect(s, vp))[2] > 0) {
        // Accumulation: sum of (premultiplied colour, alpha) * w; revealage: product of (1 - alpha). Both are
        // sums and products, so the result does not depend on the order the fragments arrive in.
        gl_.BindFramebuffer(GL_FRAMEBUFFER, t_.fbo_oit.id());
        gl_.Enable(GL_SCISSOR_TEST);
        gl_.Scissor(rect[0], rect[1], rect[2], rect[3]);
        const float zero[4] = {0, 0, 0, 0}, one[4] = {1, 1, 1, 1};
        gl_.ClearBufferfv(GL_COLOR, 0, zero);
        gl_.ClearBufferfv(GL_COLOR, 1, one);
        if (oit_one_pass_) {
            gl_.BlendFunci(0, GL_ONE, GL_ONE);
            gl_.BlendFunci(1, GL_ZERO, GL_ONE_MINUS_SRC_COLOR);
            draw_all(1.0f);
        } else { // one blend function for all targets: each target in its own pass
            const GLenum first[2] = {GL_COLOR_ATTACHMENT0, GL_NONE}, second[2] = {GL_NONE, GL_COLOR_ATTACHMENT1}, both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
            gl_.DrawBuffers(2, first);
            gl_.BlendFunc(GL_ONE, GL_ONE);
            draw_all(1.0f);
            gl_.DrawBuffers(2, second);
            gl_.BlendFunc(GL_ZERO, GL_ONE_MINUS_SRC_COLOR);
            draw_all(1.0f);
            gl_.DrawBuffers(2, both);
        }
        gl_.Uniform1f(mesh_translucent_u_.oit, 0.0f);
        gl_.Disable(GL_SCISSOR_TEST);
    }
    gl_.DepthMask(GL_TRUE);
    gl_.Disable(GL_BLEND);
    gl_.Disable(GL_CULL_FACE);
    return rect;
}

void renderer::resolve_and_composite(const pixel_rect & r) {
    GLuint final_fbo = t_.fbo_ms.id();
    if (samples_ > 1) {
        gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, t_.fbo_ms.id());
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, t_.fbo_resolve.id());
        gl_.BlitFramebuffer(0, 0, t_.width, t_.height, 0, 0, t_.width, t_.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        final_fbo = t_.fbo_resolve.id();
    }
    if (r[2] <= 0) return;
    // MSAA: accumulation and revealage are resolved (averaged over the samples) and composited once per
    // pixel over the resolved opaque image. The composite is a linear blend, so this equals compositing every
    // sample with the pixel's averaged OIT terms; it works on GLES 3.0 (no per-sample shading or MS textures).
    const int x0 = r[0], y0 = r[1], x1 = r[0] + r[2], y1 = r[1] + r[3];
    if (samples_ > 1) {
        gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, t_.fbo_oit.id());
        gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, t_.fbo_accum.id());
        gl_.BlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        gl_.ReadBuffer(GL_COLOR_ATTACHMENT1);
        gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, t_.fbo_reveal.id());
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
    gl_.BindTexture(GL_TEXTURE_2D, t_.accum_tex.id());
    gl_.ActiveTexture(GL_TEXTURE1);
    gl_.BindTexture(GL_TEXTURE_2D, t_.reveal_tex.id());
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

} // namespace mdmp::render
