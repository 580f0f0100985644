// Blinn-Phong with a hemisphere ambient term. Two variants: opaque, and MDMP_TRANSLUCENT, where instances
// get a rim (Fresnel-like) boost so zone boundaries read on both light and dark backgrounds (separate
// programs, not a uniform branch: a software rasteriser pays for both sides of one). With u_oit set, a translucent fragment goes to the
// weighted blended OIT targets (McGuire & Bavoil 2013): o_color = (premultiplied colour, alpha) * w into the
// RGBA16F accumulation, o_reveal = alpha into the revealage (blended to the product of 1 - alpha). The
// weight is eq. 10 of the paper with z = distance from the eye in metres (render::oit_weight on the CPU).
// uniforms: u_eye, u_light_dir; u_oit (translucent only)
in vec3 v_world;
in vec3 v_normal;
in vec4 v_color;
uniform vec3 u_eye;
uniform vec3 u_light_dir;
layout(location = 0) out vec4 o_color;
#ifdef MDMP_TRANSLUCENT
uniform float u_oit;
layout(location = 1) out vec4 o_reveal;
#endif
void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(u_eye - v_world);
    if (dot(n, v) < 0.0) n = -n;
    vec3 l = normalize(u_light_dir);
    float diff = max(dot(n, l), 0.0);
    float spec = pow(max(dot(n, normalize(l + v)), 0.0), 48.0);
    float hemi = 0.5 + 0.5 * n.y;
    vec3 ambient = mix(vec3(0.30, 0.29, 0.28), vec3(0.52, 0.54, 0.58), hemi);
    vec3 c = v_color.rgb * (ambient + 0.62 * diff) + vec3(0.22 * spec);
#ifndef MDMP_TRANSLUCENT
    o_color = vec4(c, v_color.a);
#else
    float rim = 1.0 - abs(dot(n, v));
    float a = clamp(v_color.a * (0.55 + 1.6 * rim * rim), 0.0, 0.85);
    c = v_color.rgb * (0.75 + 0.35 * diff) + vec3(0.15 * spec);
    if (u_oit > 0.5) {
        float z = length(u_eye - v_world);
        float w = a * clamp(10.0 / (1e-5 + pow(z / 5.0, 2.0) + pow(z / 200.0, 6.0)), 1e-2, 3e3);
        o_color = vec4(c * a, a) * w;
        o_reveal = vec4(a);
    } else {
        o_color = vec4(c, a);
        o_reveal = vec4(0.0);
    }
#endif
}
