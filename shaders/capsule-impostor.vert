// Bones and trails as capsule impostors: one square per instance in the plane through the capsule's middle
// that faces the eye, just large enough to hold the capsule's box as seen from the eye; mesh.frag
// (MDMP_CAPSULE) ray-casts the capsule in it. Two triangles instead of a tube's 12 to 20 thin ones, and
// round ends where no joint sphere covers them. Where the box reaches behind the eye (the camera among the
// bones), the square is the whole viewport instead.
// attributes: a_position (x, y in {-1, 1}: the corner); a_origin (one end), a_axis_y (to the other end),
// a_axis_x / a_axis_z (orthogonal to it, length = radius), a_color (per instance)
// uniforms: u_view_proj, u_inv_view_proj, u_eye
in vec3 a_position;
in vec3 a_normal;
in vec3 a_origin;
in vec3 a_axis_x;
in vec3 a_axis_y;
in vec3 a_axis_z;
in vec4 a_color;
uniform mat4 u_view_proj;
uniform mat4 u_inv_view_proj;
uniform vec3 u_eye;
out vec3 v_world;
out vec3 v_normal;
out vec4 v_color;
flat out vec4 v_cap_a; // end a, radius
flat out vec4 v_cap_b; // end b, radius
void main() {
    float r = length(a_axis_x);
    vec3 pa = a_origin, pb = a_origin + a_axis_y;
    vec3 e = a_axis_y / max(length(a_axis_y), 1e-9);
    v_cap_a = vec4(pa, r);
    v_cap_b = vec4(pb, r);
    v_color = a_color;
    v_normal = vec3(0.0);
    vec3 m = 0.5 * (pa + pb) - u_eye; // relative to the eye
    float t = length(m);
    bool ok = t > 1e-6;
    vec3 v = m / max(t, 1e-6);
    vec3 u = e - v * dot(e, v);
    if (dot(u, u) < 1e-8) u = cross(v, abs(v.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0));
    u = normalize(u);
    vec3 w = cross(v, u);
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    for (int i = 0; i < 8 && ok; ++i) {
        vec3 p = ((i & 1) != 0 ? pb + e * r : pa - e * r) + a_axis_x * ((i & 2) != 0 ? 1.0 : -1.0) + a_axis_z * ((i & 4) != 0 ? 1.0 : -1.0) - u_eye;
        float s = dot(p, v);
        if (s < 1e-3 * t) ok = false;
        vec3 q = p * (t / max(s, 1e-9)) - m; // seen from the eye, on the plane
        vec2 c = vec2(dot(q, u), dot(q, w));
        lo = min(lo, c);
        hi = max(hi, c);
    }
    if (ok) {
        vec2 c = mix(lo, hi, a_position.xy * 0.5 + 0.5);
        v_world = u_eye + m + u * c.x + w * c.y;
        gl_Position = u_view_proj * vec4(v_world, 1.0);
    } else {
        gl_Position = vec4(a_position.xy, 0.0, 1.0);
        vec4 p = u_inv_view_proj * gl_Position;
        v_world = p.xyz / p.w;
    }
}
