// Checker grid with thin lines, faded into the background towards the edge. Drawn once per camera into
// a cached layer (render/renderer.cpp); the contact shadows are a separate pass (shadow.frag).
// uniforms: u_floor, u_cell, u_color_a, u_color_b, u_background
in vec3 v_world;
uniform vec4 u_floor;
uniform float u_cell;
uniform vec4 u_color_a;
uniform vec4 u_color_b;
uniform vec4 u_background;
out vec4 o_color;
void main() {
    vec2 q = v_world.xz / u_cell;
    vec2 cell = floor(q);
    float checker = mod(cell.x + cell.y, 2.0);
    vec3 c = mix(u_color_a.rgb, u_color_b.rgb, checker);
    vec2 f = abs(fract(q) - 0.5);
    float line = smoothstep(0.47, 0.5, max(f.x, f.y));
    c = mix(c, c * 0.82, line);
    float edge = length(v_world.xz - u_floor.xz) / u_floor.w;
    c = mix(c, u_background.rgb, smoothstep(0.6, 1.0, edge));
    o_color = vec4(c, 1.0);
}
