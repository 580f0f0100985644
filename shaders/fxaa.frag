// Fast approximate antialiasing (after Lottes, FXAA 3.11's "console" variant): a full-screen triangle
// (background.vert) over the finished opaque + translucent frame, before the overlays. Where the local luma
// contrast is low the pixel is kept; elsewhere it is blended along the edge, estimated from the luma
// gradient of the four diagonal neighbours (the pixels, where the original reads 2x2 averages). Costs 5
// unfiltered texture reads on flat pixels, and 4 filtered ones more on edges.
// uniforms: u_frame (RGBA8, linear filtering), u_texel (1 / size in pixels)
uniform sampler2D u_frame;
uniform vec2 u_texel;
out vec4 o_color;

const float edge_threshold = 1.0 / 8.0;     // contrast, relative to the local maximum, that makes an edge
const float edge_threshold_min = 1.0 / 24.0; // absolute: darks below this are never smoothed
const float reduce_min = 1.0 / 128.0;
const float reduce_mul = 1.0 / 8.0;
const float span_max = 8.0;                  // pixels, longest blend along an edge

float luma(vec3 c) { return dot(c, vec3(0.299, 0.587, 0.114)); }

void main() {
    vec2 uv = gl_FragCoord.xy * u_texel;
    // The diagonal neighbours themselves (unfiltered reads, clamped to the image): on a software renderer
    // a filtered read costs several unfiltered ones, and these four are made by every pixel.
    ivec2 px = ivec2(gl_FragCoord.xy), last = textureSize(u_frame, 0) - 1;
    vec4 m = texelFetch(u_frame, px, 0);
    float l_nw = luma(texelFetch(u_frame, clamp(px + ivec2(-1, -1), ivec2(0), last), 0).rgb);
    float l_ne = luma(texelFetch(u_frame, clamp(px + ivec2(1, -1), ivec2(0), last), 0).rgb);
    float l_sw = luma(texelFetch(u_frame, clamp(px + ivec2(-1, 1), ivec2(0), last), 0).rgb);
    float l_se = luma(texelFetch(u_frame, clamp(px + ivec2(1, 1), ivec2(0), last), 0).rgb);
    float l_m = luma(m.rgb);
    float l_min = min(l_m, min(min(l_nw, l_ne), min(l_sw, l_se)));
    float l_max = max(l_m, max(max(l_nw, l_ne), max(l_sw, l_se)));
    if (l_max - l_min < max(edge_threshold_min, l_max * edge_threshold)) {
        o_color = m;
        return;
    }
    vec2 dir = vec2(-((l_nw + l_ne) - (l_sw + l_se)), (l_nw + l_sw) - (l_ne + l_se));
    float reduce = max((l_nw + l_ne + l_sw + l_se) * 0.25 * reduce_mul, reduce_min);
    float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2(-span_max), vec2(span_max)) * u_texel;
    vec3 a = 0.5 * (texture(u_frame, uv + dir * (1.0 / 3.0 - 0.5)).rgb + texture(u_frame, uv + dir * (2.0 / 3.0 - 0.5)).rgb);
    vec3 b = 0.5 * a + 0.25 * (texture(u_frame, uv - 0.5 * dir).rgb + texture(u_frame, uv + 0.5 * dir).rgb);
    float l_b = luma(b);
    o_color = vec4((l_b < l_min || l_b > l_max) ? a : b, m.a);
}
