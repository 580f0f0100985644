#include "render/body-pass.h"

#include "engine/core/error.h"
#include "render/gl-state.h"
#include "render/renderer.h"
#include "render/shaders.h"

#include <cmath>

namespace mdmp::render {

body_pass::program body_pass::make(bool gles, bool translucent) {
    program p;
    p.prog = make_program(gl_, gles, "skinned.vert", "mesh.frag", {"a_position", "a_normal", "a_joints", "a_weights"},
                          translucent ? "#define MDMP_TRANSLUCENT\n" : "");
    auto uniform = [&](const char * name, const char * file) {
        const GLint l = gl_.GetUniformLocation(p.prog.id(), name);
        if (l < 0) fail("shaders/%s: uniform %s is missing", file, name);
        return l;
    };
    p.view_proj = uniform("u_view_proj", "skinned.vert");
    p.palette = uniform("u_palette", "skinned.vert");
    p.color = uniform("u_color", "skinned.vert");
    p.eye = uniform("u_eye", "mesh.frag");
    p.light_dir = uniform("u_light_dir", "mesh.frag");
    if (translucent) p.oit = uniform("u_oit", "mesh.frag");
    return p;
}

body_pass::body_pass(const gl_api & gl, bool gles) : gl_(gl) {
    opaque_ = make(gles, false);
    translucent_ = make(gles, true);
}

body_mesh_handle body_pass::upload(const body_mesh_data & d) {
    const size_t n = d.positions.size();
    if (n == 0 || d.indices.empty()) fail("upload_body_mesh: the mesh is empty (%zu positions, %zu indices)", n, d.indices.size());
    if (d.normals.size() != n || d.joints.size() != n || d.weights.size() != n)
        fail("upload_body_mesh: %zu positions but %zu normals, %zu joint sets, %zu weight sets", n, d.normals.size(), d.joints.size(), d.weights.size());
    if (d.indices.size() % 3 != 0) fail("upload_body_mesh: %zu indices is not a whole number of triangles", d.indices.size());
    for (size_t i = 0; i < d.indices.size(); ++i)
        if (d.indices[i] >= n) fail("upload_body_mesh: indices[%zu] = %u is outside the %zu positions", i, d.indices[i], n);
    for (size_t v = 0; v < n; ++v)
        for (int k = 0; k < 4; ++k) {
            if (d.joints[v][size_t(k)] >= max_body_joints) fail("upload_body_mesh: joints[%zu] names joint %u (at most %d)", v, unsigned(d.joints[v][size_t(k)]), max_body_joints);
            if (!(d.weights[v][size_t(k)] >= 0) || !std::isfinite(d.weights[v][size_t(k)])) fail("upload_body_mesh: weights[%zu] is negative or NaN", v);
        }
    std::vector<float> v;
    v.reserve(n * 10);
    for (size_t i = 0; i < n; ++i) {
        v.insert(v.end(), d.positions[i].begin(), d.positions[i].end());
        v.insert(v.end(), d.normals[i].begin(), d.normals[i].end());
        v.insert(v.end(), d.weights[i].begin(), d.weights[i].end());
    }
    mesh m;
    m.vao = make_vertex_array(gl_);
    m.vertices = make_buffer(gl_);
    m.joints = make_buffer(gl_);
    m.indices = make_buffer(gl_);
    m.n_indices = GLsizei(d.indices.size());
    gl_.BindVertexArray(m.vao.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, m.vertices.id());
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
    const GLsizei stride = 10 * sizeof(float);
    gl_.EnableVertexAttribArray(0);
    gl_.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
    gl_.EnableVertexAttribArray(1);
    gl_.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void *>(3 * sizeof(float)));
    gl_.EnableVertexAttribArray(3);
    gl_.VertexAttribPointer(3, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void *>(6 * sizeof(float)));
    gl_.BindBuffer(GL_ARRAY_BUFFER, m.joints.id());
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(n * 4), d.joints.data(), GL_STATIC_DRAW);
    gl_.EnableVertexAttribArray(2);
    gl_.VertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_FALSE, 4, nullptr);
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.indices.id());
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(d.indices.size() * sizeof(uint32_t)), d.indices.data(), GL_STATIC_DRAW);
    gl_.BindVertexArray(0);
    check_gl(gl_, "uploading a body mesh");
    meshes_.push_back(std::move(m));
    return {uint32_t(meshes_.size())};
}

void body_pass::check(const scene & s) const {
    for (size_t i = 0; i < s.bodies.size(); ++i) {
        const body_draw & b = s.bodies[i];
        if (b.mesh.id == 0 || b.mesh.id > meshes_.size())
            fail("scene.bodies[%zu]: body mesh handle %u was not uploaded to this renderer (%zu body meshes)", i, b.mesh.id, meshes_.size());
        if (b.palette.empty() || b.palette.size() > size_t(max_body_joints))
            fail("scene.bodies[%zu]: %zu skinning matrices (1..%d)", i, b.palette.size(), max_body_joints);
    }
}

bool body_pass::has_translucent(const scene & s) {
    for (const body_draw & b : s.bodies)
        if (b.color[3] < 1.0f) return true;
    return false;
}

void body_pass::translucent_points(const scene & s, std::vector<vec3> & out) {
    for (const body_draw & b : s.bodies)
        if (b.color[3] < 1.0f)
            for (int k = 0; k < 8; ++k) out.push_back({k & 1 ? b.hi[0] : b.lo[0], k & 2 ? b.hi[1] : b.lo[1], k & 4 ? b.hi[2] : b.lo[2]});
}

void body_pass::use(const program & p, const frame & f) {
    gl_.UseProgram(p.prog.id());
    gl_.UniformMatrix4fv(p.view_proj, 1, GL_FALSE, f.view_proj);
    gl_.Uniform3fv(p.eye, 1, f.eye.data());
    gl_.Uniform3fv(p.light_dir, 1, f.light_dir.data());
}

void body_pass::draw(const program & p, const body_draw & b) {
    const mesh & m = meshes_[b.mesh.id - 1];
    scratch_.clear();
    for (const auto & row : b.palette) scratch_.insert(scratch_.end(), row.begin(), row.end());
    gl_.Uniform4fv(p.palette, GLsizei(b.palette.size() * 3), scratch_.data());
    gl_.Uniform4fv(p.color, 1, b.color.data());
    gl_.BindVertexArray(m.vao.id());
    gl_.DrawElementsInstanced(GL_TRIANGLES, m.n_indices, GL_UNSIGNED_INT, nullptr, 1);
}

void body_pass::draw_opaque(const scene & s, const frame & f) {
    use(opaque_, f);
    // Back faces culled: bodies are closed surfaces seen from outside, and on a software renderer the
    // triangles are the cost (the renderer's state guard restores the culling).
    gl_.Enable(GL_CULL_FACE);
    gl_.CullFace(GL_BACK);
    for (const body_draw & b : s.bodies)
        if (b.color[3] >= 1.0f) draw(opaque_, b);
    gl_.Disable(GL_CULL_FACE);
}

void body_pass::draw_translucent(const scene & s, const frame & f, bool oit) {
    use(translucent_, f);
    gl_.Uniform1f(translucent_.oit, oit ? 1.0f : 0.0f);
    for (const body_draw & b : s.bodies)
        if (b.color[3] < 1.0f) draw(translucent_, b);
}

body_mesh_handle renderer::upload_body_mesh(const body_mesh_data & m) {
    const gl_state_guard guard(gl_, caps_.gles);
    if (!bodies_) bodies_ = std::make_unique<body_pass>(gl_, caps_.gles);
    return bodies_->upload(m);
}

} // namespace mdmp::render
