// Straight-alpha text: coverage from the R8 atlas (nearest texel) times the colour's alpha; the blend
// state (src alpha, 1 - src alpha on colour; destination alpha kept) does dst += (src - dst) * a.
// uniforms: u_atlas
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_atlas;
out vec4 o_color;
void main() { o_color = vec4(v_color.rgb, v_color.a * texture(u_atlas, v_uv).r); }
