// Spheres as impostors: one camera-facing square per instance, ray-cast per pixel in mesh.frag
// (MDMP_IMPOSTOR), so a sphere costs two triangles instead of hundreds and its silhouette and depth are
// exact. The square lies in the plane through the centre, facing the eye, and is as large as the cone of
// rays that touch the sphere is wide there: r * d / sqrt(d^2 - r^2) at distance d.
// attributes: a_position (x, y in {-1, 1}: the corner); a_origin (centre), a_axis_x (r, 0, 0), a_color (per instance)
// uniforms: u_view_proj, u_eye
in vec3 a_position;
in vec3 a_normal;
in vec3 a_origin;
in vec3 a_axis_x;
in vec3 a_axis_y;
in vec3 a_axis_z;
in vec4 a_color;
uniform mat4 u_view_proj;
uniform vec3 u_eye;
out vec3 v_world;
out vec3 v_normal;
out vec4 v_color;
flat out vec4 v_sphere;
void main() {
    float r = length(a_axis_x);
    vec3 d = a_origin - u_eye;
    float dist = length(d);
    v_sphere = vec4(a_origin, r);
    v_color = a_color;
    v_normal = vec3(0.0);
    if (dist <= r * 1.0001) { // the eye inside: nothing to see from the outside, as with the culled mesh
        v_world = a_origin;
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    vec3 f = d / dist;
    vec3 side = normalize(cross(f, abs(f.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0)));
    vec3 up = cross(side, f);
    float half_size = r * dist / sqrt(dist * dist - r * r);
    vec3 p = a_origin + (side * a_position.x + up * a_position.y) * half_size;
    v_world = p;
    gl_Position = u_view_proj * vec4(p, 1.0);
}
