#include "engine/body/mesh-export.h"

#include "engine/body/body-pose.h"
#include "engine/core/atomic-file.h"
#include "engine/core/error.h"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>

namespace mdmp::body {

namespace {

constexpr int J = skeleton::n_joints;
constexpr int gl_float = 5126, gl_ubyte = 5121, gl_uint = 5125, gl_array_buffer = 34962, gl_element_buffer = 34963;

void check_track(const std::string & path, std::span<const float> xyz, int frames) {
    if (frames < 1 || xyz.size() != size_t(frames) * J * 3)
        fail("%s: expected [frames, 22, 3] joint positions for %d frames, got %zu values", path.c_str(), frames, xyz.size());
}

// The binary chunk and the accessors over it, one buffer view each.
struct glb_builder {
    std::string bin;
    nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();

    int add(const void * data, size_t bytes, int component, int count, const char * type, int target = 0) {
        while (bin.size() % 4) bin.push_back('\0');
        nlohmann::json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
        if (target) v["target"] = target;
        bin.append(static_cast<const char *>(data), bytes);
        views.push_back(v);
        accessors.push_back({{"bufferView", views.size() - 1}, {"componentType", component}, {"count", count}, {"type", type}});
        return int(accessors.size() - 1);
    }
    int add_floats(const std::vector<float> & v, int width, const char * type, int target = 0, bool bounds = false) {
        const int count = int(v.size()) / width;
        const int a = add(v.data(), v.size() * sizeof(float), gl_float, count, type, target);
        if (bounds) {
            std::vector<float> lo(size_t(width), 1e30f), hi(size_t(width), -1e30f);
            for (size_t i = 0; i < v.size(); ++i) lo[i % size_t(width)] = std::min(lo[i % size_t(width)], v[i]), hi[i % size_t(width)] = std::max(hi[i % size_t(width)], v[i]);
            accessors[size_t(a)]["min"] = lo;
            accessors[size_t(a)]["max"] = hi;
        }
        return a;
    }
};

Eigen::Matrix3d mat(const std::array<float, 9> & m) {
    Eigen::Matrix3d r;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) r(a, b) = m[size_t(a * 3 + b)];
    return r;
}

void append_u32(std::string & s, uint32_t v) { s.append(reinterpret_cast<const char *>(&v), 4); }

} // namespace

void write_gltf_track(const std::string & path, const body_rig & rig, std::span<const float> xyz, int frames, double fps, const std::string & name) {
    check_track(path, xyz, frames);
    if (!(fps > 0)) fail("%s: frame rate %g must be positive", path.c_str(), fps);
    check_rig(rig);
    glb_builder b;
    const size_t n = rig.positions.size();
    std::vector<float> pos, nrm, wts;
    std::vector<uint8_t> jts;
    for (size_t v = 0; v < n; ++v) {
        pos.insert(pos.end(), rig.positions[v].begin(), rig.positions[v].end());
        nrm.insert(nrm.end(), rig.normals[v].begin(), rig.normals[v].end());
        jts.insert(jts.end(), rig.joints[v].begin(), rig.joints[v].end());
        wts.insert(wts.end(), rig.weights[v].begin(), rig.weights[v].end());
    }
    const int a_pos = b.add_floats(pos, 3, "VEC3", gl_array_buffer, true);
    const int a_nrm = b.add_floats(nrm, 3, "VEC3", gl_array_buffer);
    const int a_jts = b.add(jts.data(), jts.size(), gl_ubyte, int(n), "VEC4", gl_array_buffer);
    const int a_wts = b.add_floats(wts, 4, "VEC4", gl_array_buffer);
    const int a_idx = b.add(rig.indices.data(), rig.indices.size() * 4, gl_uint, int(rig.indices.size()), "SCALAR", gl_element_buffer);
    // Inverse bind matrices (column-major): (T(rest) B)^-1 = B^T T(-rest).
    std::vector<float> ibm;
    std::array<Eigen::Matrix3d, J> frame;
    for (int j = 0; j < J; ++j) {
        frame[size_t(j)] = mat(bone_frame(rig, j));
        const Eigen::Matrix3d bt = frame[size_t(j)].transpose();
        const auto & o = rig.rest_joints[size_t(j)];
        const Eigen::Vector3d t = -bt * Eigen::Vector3d(o[0], o[1], o[2]);
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) ibm.push_back(r == 3 ? (c == 3 ? 1.0f : 0.0f) : c == 3 ? float(t[r]) : float(bt(r, c)));
    }
    const int a_ibm = b.add_floats(ibm, 16, "MAT4");
    std::vector<float> times;
    for (int f = 0; f < frames; ++f) times.push_back(float(f / fps));
    const int a_time = b.add_floats(times, 1, "SCALAR", 0, true);
    // Per joint and frame: translation, rotation (x, y, z, w), scale of a node right under the root.
    std::array<std::vector<float>, J> tr, ro, sc;
    for (int f = 0; f < frames; ++f) {
        const std::span<const float> p = xyz.subspan(size_t(f) * J * 3, size_t(J) * 3);
        const body_pose bp = pose_body(rig, p);
        for (int j = 0; j < J; ++j) {
            Eigen::Quaterniond q(mat(bp.rotation[size_t(j)]) * frame[size_t(j)]);
            q.normalize();
            tr[size_t(j)].insert(tr[size_t(j)].end(), {p[size_t(j) * 3], p[size_t(j) * 3 + 1], p[size_t(j) * 3 + 2]});
            ro[size_t(j)].insert(ro[size_t(j)].end(), {float(q.x()), float(q.y()), float(q.z()), float(q.w())});
            sc[size_t(j)].insert(sc[size_t(j)].end(), {bp.scale, bp.scale * bp.stretch[size_t(j)], bp.scale});
        }
    }
    nlohmann::json nodes = nlohmann::json::array(), samplers = nlohmann::json::array(), channels = nlohmann::json::array(), joints = nlohmann::json::array();
    nodes.push_back({{"name", name}, {"mesh", 0}, {"skin", 0}});
    nlohmann::json root = {{"name", "skeleton"}, {"children", nlohmann::json::array()}};
    for (int j = 0; j < J; ++j) root["children"].push_back(2 + j), joints.push_back(2 + j);
    nodes.push_back(root);
    for (int j = 0; j < J; ++j) {
        const size_t k = size_t(j);
        nodes.push_back({{"name", skeleton::names[k]},
                         {"translation", {tr[k][0], tr[k][1], tr[k][2]}},
                         {"rotation", {ro[k][0], ro[k][1], ro[k][2], ro[k][3]}},
                         {"scale", {sc[k][0], sc[k][1], sc[k][2]}}});
        const std::pair<const char *, const std::vector<float> *> paths[] = {{"translation", &tr[k]}, {"rotation", &ro[k]}, {"scale", &sc[k]}};
        for (const auto & [what, values] : paths) {
            const int w = std::strcmp(what, "rotation") == 0 ? 4 : 3;
            const int a = b.add_floats(*values, w, w == 4 ? "VEC4" : "VEC3");
            samplers.push_back({{"input", a_time}, {"output", a}, {"interpolation", "LINEAR"}});
            channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", 2 + j}, {"path", what}}}});
        }
    }
    nlohmann::json g;
    g["asset"] = {{"version", "2.0"}, {"generator", "MDMP Studio"}};
    g["scene"] = 0;
    g["scenes"] = {{{"nodes", {0, 1}}}};
    g["nodes"] = nodes;
    g["meshes"] = {{{"name", name},
                    {"primitives", {{{"attributes", {{"POSITION", a_pos}, {"NORMAL", a_nrm}, {"JOINTS_0", a_jts}, {"WEIGHTS_0", a_wts}}},
                                     {"indices", a_idx}, {"material", 0}}}}}};
    g["materials"] = {{{"name", name}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.8, 0.8, 1.0}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}}}};
    g["skins"] = {{{"inverseBindMatrices", a_ibm}, {"joints", joints}, {"skeleton", 1}}};
    g["animations"] = {{{"name", name}, {"samplers", samplers}, {"channels", channels}}};
    while (b.bin.size() % 4) b.bin.push_back('\0');
    g["buffers"] = {{{"byteLength", b.bin.size()}}};
    g["bufferViews"] = b.views;
    g["accessors"] = b.accessors;
    std::string js = g.dump();
    while (js.size() % 4) js.push_back(' ');
    std::string out = "glTF";
    append_u32(out, 2);
    append_u32(out, uint32_t(12 + 8 + js.size() + 8 + b.bin.size()));
    append_u32(out, uint32_t(js.size()));
    out += "JSON" + js;
    append_u32(out, uint32_t(b.bin.size()));
    out += std::string("BIN\0", 4) + b.bin;
    write_file_atomically(path, out);
}

int write_obj_sequence(const std::string & pattern, const body_rig & rig, std::span<const float> xyz, int frames) {
    check_track(pattern, xyz, frames);
    check_rig(rig);
    const bool numbered = pattern.find('%') != std::string::npos;
    const std::filesystem::path dir = numbered ? std::filesystem::path(pattern).parent_path() : std::filesystem::path(pattern);
    if (!dir.empty()) std::filesystem::create_directories(dir);
    for (int f = 0; f < frames; ++f) {
        const std::string path = numbered ? mdmp::format(pattern.c_str(), f) : (std::filesystem::path(pattern) / mdmp::format("frame_%04d.obj", f)).string();
        const body_pose p = pose_body(rig, xyz.subspan(size_t(f) * J * 3, size_t(J) * 3));
        const std::vector<vec3f> v = skin_vertices(rig, p);
        std::string s = mdmp::format("# MDMP Studio: %s, frame %d of %d\n", rig.name.c_str(), f, frames);
        s.reserve(v.size() * 64 + rig.indices.size() * 12);
        for (const vec3f & q : v) s += mdmp::format("v %.5f %.5f %.5f\n", double(q[0]), double(q[1]), double(q[2]));
        for (size_t i = 0; i + 2 < rig.indices.size(); i += 3)
            s += mdmp::format("f %u %u %u\n", rig.indices[i] + 1, rig.indices[i + 1] + 1, rig.indices[i + 2] + 1);
        write_file_atomically(path, s);
    }
    return frames;
}

} // namespace mdmp::body
