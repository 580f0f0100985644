// Vertical gradient that prints well (light, low contrast).
// uniforms: u_top, u_bottom
in float v_t;
uniform vec4 u_top;
uniform vec4 u_bottom;
out vec4 o_color;
void main() { o_color = vec4(mix(u_bottom.rgb, u_top.rgb, v_t), 1.0); }
