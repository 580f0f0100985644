// Weighted blended OIT composite (McGuire & Bavoil 2013), a full-screen triangle (background.vert) over the
// opaque image, blended with (SRC_ALPHA, ONE_MINUS_SRC_ALPHA): opaque * revealage + average colour * (1 -
// revealage), where the average colour is accumulated colour / accumulated alpha. Pixels no translucent
// fragment reached (revealage 1) are left as they are.
// uniforms: u_accum (RGBA16F), u_reveal (R16F)
uniform sampler2D u_accum;
uniform sampler2D u_reveal;
out vec4 o_color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    float reveal = texelFetch(u_reveal, p, 0).r;
    if (reveal >= 1.0) discard;
    vec4 accum = texelFetch(u_accum, p, 0);
    o_color = vec4(accum.rgb / max(accum.a, 1e-5), 1.0 - reveal);
}
