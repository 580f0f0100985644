// The floor: one quad in world space at height u_floor.y, centred at u_floor.xz with half size u_floor.w.
// uniforms: u_view_proj, u_floor
in vec3 a_position;
uniform mat4 u_view_proj;
uniform vec4 u_floor;
out vec3 v_world;
void main() {
    vec3 p = vec3(u_floor.x + a_position.x * u_floor.w, u_floor.y, u_floor.z + a_position.z * u_floor.w);
    v_world = p;
    gl_Position = u_view_proj * vec4(p, 1.0);
}
