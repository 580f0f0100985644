// Blinn-Phong with a hemisphere ambient term. Two variants: opaque, and MDMP_TRANSLUCENT, where instances
// get a rim (Fresnel-like) boost so zone boundaries read on both light and dark backgrounds (separate
// programs, not a uniform branch: a software rasteriser pays for both sides of one). With u_oit set, a translucent fragment goes to the
// weighted blended OIT targets (McGuire & Bavoil 2013): o_color = (premultiplied colour, alpha) * w into the
// RGBA16F accumulation, o_reveal = alpha into the revealage (blended to the product of 1 - alpha). The
// weight is eq. 10 of the paper with z = distance from the eye in metres (render::oit_weight on the CPU).
// MDMP_IMPOSTOR (with sphere-impostor.vert) and MDMP_CAPSULE (capsule-impostor.vert): v_world is a point on
// the primitive's square; the ray from the eye through it gives the surface point, its normal and its depth,
// or the fragment is discarded.
// uniforms: u_eye, u_light_dir; u_oit (translucent only); u_view_proj (impostors only)
in vec3 v_world;
in vec3 v_normal;
in vec4 v_color;
uniform vec3 u_eye;
uniform vec3 u_light_dir;
#ifdef MDMP_IMPOSTOR
flat in vec4 v_sphere;
uniform mat4 u_view_proj;
#endif
#ifdef MDMP_CAPSULE
flat in vec4 v_cap_a;
flat in vec4 v_cap_b;
uniform mat4 u_view_proj;

// The first hit of the ray ro + t rd (|rd| = 1) with the capsule: the side of the cylinder between the ends,
// else the nearer end sphere (Quilez's capsule intersection). ro lies near the capsule, so the quadratics
// do not cancel.
bool hit_capsule(vec3 ro, vec3 rd, vec3 pa, vec3 pb, float r, out float t) {
    vec3 ba = pb - pa, oa = ro - pa;
    float baba = dot(ba, ba), bard = dot(ba, rd), baoa = dot(ba, oa);
    float qa = baba - bard * bard, qb = baba * dot(rd, oa) - baoa * bard, qc = baba * dot(oa, oa) - baoa * baoa - r * r * baba;
    float h = qb * qb - qa * qc;
    if (h < 0.0) return false; // outside the infinite cylinder, which holds both ends
    if (qa > 1e-9 * baba) {
        t = (-qb - sqrt(h)) / qa;
        float y = baoa + t * bard;
        if (y > 0.0 && y < baba) return true;
    }
    bool hit = false;
    t = 1e30;
    for (int k = 0; k < 2; ++k) {
        vec3 oc = ro - (k == 0 ? pa : pb);
        float b = dot(rd, oc), hh = b * b - (dot(oc, oc) - r * r);
        if (hh >= 0.0) {
            t = min(t, -b - sqrt(hh));
            hit = true;
        }
    }
    return hit;
}
#endif
layout(location = 0) out vec4 o_color;
#ifdef MDMP_TRANSLUCENT
uniform float u_oit;
layout(location = 1) out vec4 o_reveal;
#endif
void main() {
#ifdef MDMP_IMPOSTOR
    // The nearer intersection, computed from the ray's closest approach to the centre (no cancellation
    // between two large squares when the sphere is small and far).
    vec3 rd = normalize(v_world - u_eye);
    vec3 oc = v_sphere.xyz - u_eye;
    float tc = dot(oc, rd);
    vec3 q = oc - rd * tc;
    float h = v_sphere.w * v_sphere.w - dot(q, q);
    if (h < 0.0) discard;
    vec3 world = u_eye + rd * (tc - sqrt(h));
    vec3 n = (world - v_sphere.xyz) / v_sphere.w;
    vec4 clip = u_view_proj * vec4(world, 1.0);
    gl_FragDepth = 0.5 + 0.5 * clip.z / clip.w;
    vec3 v = -rd;
#elif defined(MDMP_CAPSULE)
    vec3 rd = normalize(v_world - u_eye);
    float t;
    if (!hit_capsule(v_world, rd, v_cap_a.xyz, v_cap_b.xyz, v_cap_a.w, t)) discard;
    vec3 world = v_world + rd * t;
    if (dot(world - u_eye, rd) <= 0.0) discard; // behind the eye (the whole-viewport square)
    vec3 ba = v_cap_b.xyz - v_cap_a.xyz;
    vec3 n = (world - v_cap_a.xyz - ba * clamp(dot(world - v_cap_a.xyz, ba) / dot(ba, ba), 0.0, 1.0)) / v_cap_a.w;
    vec4 clip = u_view_proj * vec4(world, 1.0);
    gl_FragDepth = 0.5 + 0.5 * clip.z / clip.w;
    vec3 v = -rd;
#else
    vec3 world = v_world;
    vec3 n = normalize(v_normal);
    vec3 v = normalize(u_eye - world);
    if (dot(n, v) < 0.0) n = -n;
#endif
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
        float z = length(u_eye - world);
        float w = a * clamp(10.0 / (1e-5 + pow(z / 5.0, 2.0) + pow(z / 200.0, 6.0)), 1e-2, 3e3);
        o_color = vec4(c * a, a) * w;
        o_reveal = vec4(a);
    } else {
        o_color = vec4(c, a);
        o_reveal = vec4(0.0);
    }
#endif
}
