// Blinn-Phong with a hemisphere ambient term; translucent instances get a rim (Fresnel-like) boost so
// zone boundaries read on both light and dark backgrounds.
// uniforms: u_eye, u_light_dir, u_translucent
in vec3 v_world;
in vec3 v_normal;
in vec4 v_color;
uniform vec3 u_eye;
uniform vec3 u_light_dir;
uniform float u_translucent;
out vec4 o_color;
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
    float a = v_color.a;
    if (u_translucent > 0.5) {
        float rim = 1.0 - abs(dot(n, v));
        a = clamp(a * (0.55 + 1.6 * rim * rim), 0.0, 0.85);
        c = v_color.rgb * (0.75 + 0.35 * diff) + vec3(0.15 * spec);
    }
    o_color = vec4(c, a);
}
