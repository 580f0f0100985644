#include "engine/body/body-rig.h"

#include "engine/core/error.h"

#include <algorithm>
#include <cmath>

namespace mdmp::body {

float body_rig::height() const {
    float lo = 1e30f, hi = -1e30f;
    const vec3f a = rest_joints[skeleton::pelvis], b = rest_joints[skeleton::head];
    vec3f up{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const float n = std::sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
    if (n <= 0) return 0;
    for (float & c : up) c /= n;
    for (const vec3f & p : positions) {
        const float h = p[0] * up[0] + p[1] * up[1] + p[2] * up[2];
        lo = std::min(lo, h), hi = std::max(hi, h);
    }
    return positions.empty() ? 0 : hi - lo;
}

void check_rig(const body_rig & r) {
    const char * w = r.source.c_str();
    const size_t n = r.positions.size();
    if (n == 0 || r.indices.empty()) fail("%s: the body mesh is empty (%zu vertices, %zu indices)", w, n, r.indices.size());
    if (r.normals.size() != n || r.joints.size() != n || r.weights.size() != n)
        fail("%s: the body mesh has %zu positions but %zu normals, %zu joint sets, %zu weight sets", w, n, r.normals.size(), r.joints.size(), r.weights.size());
    if (r.indices.size() % 3 != 0) fail("%s: %zu indices is not a whole number of triangles", w, r.indices.size());
    for (size_t i = 0; i < r.indices.size(); ++i)
        if (r.indices[i] >= n) fail("%s: indices[%zu] = %u is outside the %zu vertices", w, i, r.indices[i], n);
    for (size_t v = 0; v < n; ++v) {
        float sum = 0;
        for (int k = 0; k < 4; ++k) {
            if (r.joints[v][size_t(k)] >= skeleton::n_joints) fail("%s: vertex %zu: joint %u is not one of the 22", w, v, unsigned(r.joints[v][size_t(k)]));
            const float x = r.weights[v][size_t(k)];
            if (!(x >= 0) || !std::isfinite(x)) fail("%s: vertex %zu: weight %g is negative or NaN", w, v, double(x));
            sum += x;
        }
        if (std::fabs(sum - 1) > 1e-3f) fail("%s: vertex %zu: weights sum to %g, not 1", w, v, double(sum));
    }
    for (const vec3f & p : r.positions)
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) fail("%s: a vertex position is NaN or Inf", w);
}

} // namespace mdmp::body
