// Instanced lit meshes: joints (unit spheres), bones and trails (unit cylinders along +y), zones.
// Each instance is an origin plus three scaled, orthogonal axes and a colour.
// attributes: a_position, a_normal (mesh); a_origin, a_axis_x, a_axis_y, a_axis_z, a_color (per instance)
// uniforms: u_view_proj
in vec3 a_position;
in vec3 a_normal;
in vec3 a_origin;
in vec3 a_axis_x;
in vec3 a_axis_y;
in vec3 a_axis_z;
in vec4 a_color;
uniform mat4 u_view_proj;
out vec3 v_world;
out vec3 v_normal;
out vec4 v_color;
void main() {
    vec3 p = a_origin + a_axis_x * a_position.x + a_axis_y * a_position.y + a_axis_z * a_position.z;
    // inverse transpose of [ax ay az] for orthogonal axes: each axis divided by its squared length
    v_normal = a_axis_x * (a_normal.x / dot(a_axis_x, a_axis_x)) + a_axis_y * (a_normal.y / dot(a_axis_y, a_axis_y)) +
               a_axis_z * (a_normal.z / dot(a_axis_z, a_axis_z));
    v_world = p;
    v_color = a_color;
    gl_Position = u_view_proj * vec4(p, 1.0);
}
