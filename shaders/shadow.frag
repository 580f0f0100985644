// Soft contact shadows: dark discs under up to 16 joints (xyz = joint position, w = strength), on a quad
// around them at floor height (floor.vert with u_floor = centre and half size of that quad); blended.
// uniforms: u_floor, u_shadows, u_n_shadows
in vec3 v_world;
uniform vec4 u_floor;
uniform vec4 u_shadows[16];
uniform int u_n_shadows;
out vec4 o_color;
void main() {
    float shadow = 0.0;
    for (int i = 0; i < u_n_shadows; ++i) {
        vec4 s = u_shadows[i];
        float h = max(s.y - u_floor.y, 0.0);
        float r = 0.07 + 0.35 * h;
        float d = length(v_world.xz - s.xz) / r;
        shadow = max(shadow, s.w * (1.0 - smoothstep(0.0, 1.0, d)) / (1.0 + 6.0 * h));
    }
    o_color = vec4(0.0, 0.0, 0.0, 0.45 * shadow);
}
