// Text quads in image pixels (row 0 at the top) -> clip space; one texel of the glyph atlas per pixel.
// uniforms: u_view (image width, height; z = 1: image row 0 at window row 0, as the renderer draws)
in vec2 a_pos;
in vec2 a_uv;
in vec4 a_color;
uniform vec4 u_view;
out vec2 v_uv;
out vec4 v_color;
void main() {
    vec2 ndc = a_pos / u_view.xy * 2.0 - 1.0;
    ndc.y = u_view.z > 0.5 ? ndc.y : -ndc.y;
    v_uv = a_uv;
    v_color = a_color;
    gl_Position = vec4(ndc, 0.0, 1.0);
}
