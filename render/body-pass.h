// The skinned bodies of a scene (scene::bodies): their uploaded meshes, the program (shaders/skinned.vert
// with the lit mesh.frag) and their draws, opaque with the opaque instances and translucent with the
// translucent spheres. Owned by the renderer (renderer::upload_body_mesh makes it); no state of its own
// survives a draw beyond what the renderer's gl_state_guard restores.
#pragma once
#include "render/gl.h"
#include "render/scene.h"

#include <vector>

namespace mdmp::render {

class body_pass {
public:
    body_pass(const gl_api & gl, bool gles);

    // Throws naming the first bad size, index, joint or weight.
    body_mesh_handle upload(const body_mesh_data & m);
    // scene.bodies[i]: a handle this pass did not make, or a palette of the wrong size.
    void check(const scene & s) const;

    struct frame {
        const float * view_proj; // column-major, as the renderer's passes use it (drawn upside down)
        vec3 eye, light_dir;
    };
    // The opaque bodies, front faces; depth test as the caller set it. Leaves this pass's program bound.
    void draw_opaque(const scene & s, const frame & f);
    // The translucent bodies (alpha < 1), front faces, blend state as the caller set it; oit: into the
    // weighted blended OIT targets. Leaves this pass's program bound.
    void draw_translucent(const scene & s, const frame & f, bool oit);
    static bool has_translucent(const scene & s);
    // The corners of the translucent bodies' bounds, for the renderer's scissor rectangle.
    static void translucent_points(const scene & s, std::vector<vec3> & out);

private:
    struct mesh {
        gl_vertex_array vao;
        gl_buffer vertices, joints, indices;
        GLsizei n_indices = 0;
    };
    // The opaque and the translucent variant of mesh.frag (shaders/mesh.frag: MDMP_TRANSLUCENT).
    struct program {
        gl_program prog;
        GLint view_proj = -1, palette = -1, color = -1, eye = -1, light_dir = -1, oit = -1;
    };
    program make(bool gles, bool translucent);
    void use(const program & p, const frame & f);
    void draw(const program & p, const body_draw & b);

    const gl_api & gl_;
    program opaque_, translucent_;
    std::vector<mesh> meshes_;
    std::vector<float> scratch_;
};

} // namespace mdmp::render
