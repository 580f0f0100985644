// Skinned bodies: linear blend skinning of the bind-pose mesh by up to four of the body's joint matrices
// (row-major 3x4, three vec4 per joint), then the lit shading of mesh.frag.
// attributes: a_position, a_normal, a_joints (joint indices as floats), a_weights
// uniforms: u_view_proj, u_palette, u_color
in vec3 a_position;
in vec3 a_normal;
in vec4 a_joints;
in vec4 a_weights;
uniform mat4 u_view_proj;
uniform vec4 u_palette[96]; // render::max_body_joints * 3
uniform vec4 u_color;
out vec3 v_world;
out vec3 v_normal;
out vec4 v_color;
void main() {
    vec4 r0 = vec4(0.0), r1 = vec4(0.0), r2 = vec4(0.0);
    for (int k = 0; k < 4; ++k) {
        int j = int(a_joints[k] + 0.5) * 3;
        float w = a_weights[k];
        r0 += w * u_palette[j];
        r1 += w * u_palette[j + 1];
        r2 += w * u_palette[j + 2];
    }
    vec4 p = vec4(a_position, 1.0);
    vec3 world = vec3(dot(r0, p), dot(r1, p), dot(r2, p));
    // The blended matrix is a rotation times a scale and a stretch along the bone: close enough to
    // orthogonal that its own 3x3 turns the normals (renormalised in mesh.frag).
    v_normal = vec3(dot(r0.xyz, a_normal), dot(r1.xyz, a_normal), dot(r2.xyz, a_normal));
    v_world = world;
    v_color = u_color;
    gl_Position = u_view_proj * vec4(world, 1.0);
}
