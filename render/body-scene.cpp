#include "render/body-scene.h"

#include "engine/body/body-pose.h"
#include "engine/core/error.h"

#include <algorithm>

namespace mdmp::render {

body_mode parse_body_mode(const std::string & s) {
    if (s == "skeleton") return body_mode::skeleton;
    if (s == "mesh") return body_mode::mesh;
    if (s == "both") return body_mode::both;
    fail("body '%s' is unknown; known: skeleton, mesh, both", s.c_str());
}

const char * name_of(body_mode m) {
    static const char * n[] = {"skeleton", "mesh", "both"};
    return n[int(m)];
}

body_mesh_data body_mesh_of(const body::body_rig & rig) {
    body_mesh_data d;
    d.positions.assign(rig.positions.begin(), rig.positions.end());
    d.normals.assign(rig.normals.begin(), rig.normals.end());
    d.joints = rig.joints;
    d.weights = rig.weights;
    d.indices = rig.indices;
    return d;
}

body_draw posed_body(const body::body_rig & rig, body_mesh_handle mesh, const std::array<vec3, skeleton::n_joints> & joints, rgba color) {
    std::array<float, skeleton::n_joints * 3> xyz;
    for (int j = 0; j < skeleton::n_joints; ++j)
        for (int k = 0; k < 3; ++k) xyz[size_t(j * 3 + k)] = joints[size_t(j)][size_t(k)];
    const body::body_pose p = body::pose_body(rig, xyz);
    body_draw b;
    b.mesh = mesh;
    b.palette.assign(p.skin.begin(), p.skin.end());
    b.color = color;
    // Bounds: the joints with a margin for the flesh, the hands and the top of the head (the scissor rectangle).
    const float margin = 0.15f * p.scale * rig.height() + 0.05f;
    b.lo = b.hi = joints[0];
    for (const vec3 & q : joints)
        for (size_t k = 0; k < 3; ++k) b.lo[k] = std::min(b.lo[k], q[k] - margin), b.hi[k] = std::max(b.hi[k], q[k] + margin);
    return b;
}

} // namespace mdmp::render
