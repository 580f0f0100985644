#include "engine/body/rig-loader.h"

#include "engine/body/procedural-body.h"
#include "engine/core/error.h"

#include <algorithm>
#include <filesystem>
#include <map>

#ifdef MDMP_HAVE_ASSIMP
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#endif

namespace mdmp::body {

#ifdef MDMP_HAVE_ASSIMP

namespace {

constexpr int J = skeleton::n_joints;

const aiScene * import(Assimp::Importer & imp, const std::string & path) {
    if (!std::filesystem::exists(path)) fail("%s: no such file", path.c_str());
    imp.SetPropertyInteger(AI_CONFIG_PP_LBW_MAX_WEIGHTS, 4);
    const aiScene * s = imp.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_LimitBoneWeights |
                                               aiProcess_GenSmoothNormals | aiProcess_SortByPType);
    if (!s || !s->mRootNode) fail("%s: cannot read the mesh: %s", path.c_str(), imp.GetErrorString());
    return s;
}

bool has_skin(const aiScene * s) {
    for (unsigned i = 0; i < s->mNumMeshes; ++i)
        if (s->mMeshes[i]->mNumBones > 0 && s->mMeshes[i]->HasFaces()) return true;
    return false;
}

aiMatrix4x4 global_transform(const aiNode * n) {
    aiMatrix4x4 m;
    for (; n; n = n->mParent) m = n->mTransformation * m;
    return m;
}

// The joint each node follows: its own when mapped, else its nearest mapped ancestor's, else the pelvis.
int follow_joint(const aiNode * n, const std::map<std::string, int> & mapped) {
    for (; n; n = n->mParent) {
        const auto it = mapped.find(n->mName.C_Str());
        if (it != mapped.end()) return it->second;
    }
    return skeleton::pelvis;
}

std::string missing_bones(const aiScene * s, const bone_map & map) {
    std::string miss;
    int n = 0;
    for (int j = 0; j < J; ++j)
        if (!s->mRootNode->FindNode(map.bones[size_t(j)].c_str()) && n++ < 2) miss += (miss.empty() ? "" : ", ") + map.bones[size_t(j)];
    if (n > 2) miss += mdmp::format(" and %d more", n - 2);
    return miss;
}

body_rig make_rig(const aiScene * s, const std::string & path, const bone_map & map) {
    const char * p = path.c_str();
    if (!has_skin(s)) fail("%s: skin: the file has no skinned mesh (no mesh carries bone weights); use --body-model procedural", p);
    std::map<std::string, int> mapped;
    for (int j = 0; j < J; ++j) {
        const std::string & b = map.bones[size_t(j)];
        if (!s->mRootNode->FindNode(b.c_str()))
            fail("%s: bones.%s: bone '%s' (%s) is not in the file", p, skeleton::names[size_t(j)], b.c_str(), map.where.c_str());
        if (!mapped.emplace(b, j).second) fail("%s: bones.%s: bone '%s' (%s) is mapped to two joints", p, skeleton::names[size_t(j)], b.c_str(), map.where.c_str());
    }
    body_rig rig;
    rig.name = std::filesystem::path(path).stem().string();
    rig.source = path;
    // Bind poses from the skin's offset matrices (mesh space -> bone space), else the node hierarchy.
    std::map<std::string, aiMatrix4x4> bind;
    for (unsigned i = 0; i < s->mNumMeshes; ++i)
        for (unsigned b = 0; b < s->mMeshes[i]->mNumBones; ++b) {
            const aiBone * bone = s->mMeshes[i]->mBones[b];
            aiMatrix4x4 m = bone->mOffsetMatrix;
            bind.emplace(bone->mName.C_Str(), m.Inverse());
        }
    for (int j = 0; j < J; ++j) {
        const std::string & b = map.bones[size_t(j)];
        const auto it = bind.find(b);
        const aiMatrix4x4 m = it != bind.end() ? it->second : global_transform(s->mRootNode->FindNode(b.c_str()));
        rig.rest_joints[size_t(j)] = {m.a4, m.b4, m.c4};
    }
    std::map<std::string, int> bone_index;
    for (const auto & [name, m] : bind) {
        (void)m;
        bone_index[name] = int(rig.bone_names.size());
        rig.bone_names.push_back(name);
        rig.bone_joint.push_back(follow_joint(s->mRootNode->FindNode(name.c_str()), mapped));
    }
    for (unsigned i = 0; i < s->mNumMeshes; ++i) {
        const aiMesh * m = s->mMeshes[i];
        if (m->mNumBones == 0 || !(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        const uint32_t base = uint32_t(rig.positions.size());
        std::vector<std::array<float, J>> w(m->mNumVertices);
        for (auto & a : w) a.fill(0.0f);
        for (unsigned b = 0; b < m->mNumBones; ++b) {
            const aiBone * bone = m->mBones[b];
            const int joint = rig.bone_joint[size_t(bone_index.at(bone->mName.C_Str()))];
            for (unsigned k = 0; k < bone->mNumWeights; ++k)
                if (bone->mWeights[k].mVertexId < m->mNumVertices) w[bone->mWeights[k].mVertexId][size_t(joint)] += bone->mWeights[k].mWeight;
        }
        for (unsigned v = 0; v < m->mNumVertices; ++v) {
            rig.positions.push_back({m->mVertices[v].x, m->mVertices[v].y, m->mVertices[v].z});
            rig.normals.push_back(m->HasNormals() ? vec3f{m->mNormals[v].x, m->mNormals[v].y, m->mNormals[v].z} : vec3f{0, 1, 0});
            // The four heaviest joints, renormalised; a vertex with no weight follows the pelvis.
            std::array<int, J> order;
            for (int j = 0; j < J; ++j) order[size_t(j)] = j;
            std::partial_sort(order.begin(), order.begin() + 4, order.end(), [&](int a, int b) { return w[v][size_t(a)] > w[v][size_t(b)]; });
            float sum = 0;
            for (int k = 0; k < 4; ++k) sum += w[v][size_t(order[size_t(k)])];
            std::array<uint8_t, 4> ids{};
            std::array<float, 4> ws{};
            for (int k = 0; k < 4; ++k) {
                ids[size_t(k)] = uint8_t(order[size_t(k)]);
                ws[size_t(k)] = sum > 0 ? w[v][size_t(order[size_t(k)])] / sum : 0.0f;
            }
            if (!(sum > 0)) ids = {uint8_t(skeleton::pelvis), 0, 0, 0}, ws = {1, 0, 0, 0};
            rig.joints.push_back(ids);
            rig.weights.push_back(ws);
        }
        for (unsigned f = 0; f < m->mNumFaces; ++f) {
            if (m->mFaces[f].mNumIndices != 3) continue;
            for (int k = 0; k < 3; ++k) rig.indices.push_back(base + m->mFaces[f].mIndices[k]);
        }
    }
    check_rig(rig);
    return rig;
}

} // namespace

bool have_rig_loader() { return true; }

body_rig load_body_rig(const std::string & path, const bone_map & map) {
    Assimp::Importer imp;
    return make_rig(import(imp, path), path, map);
}

body_rig load_body_rig(const std::string & path) {
    Assimp::Importer imp;
    const aiScene * s = import(imp, path);
    if (!has_skin(s)) fail("%s: skin: the file has no skinned mesh (no mesh carries bone weights); use --body-model procedural", path.c_str());
    std::string why;
    for (const bone_map & m : builtin_bone_maps()) {
        const std::string miss = missing_bones(s, m);
        if (miss.empty()) return make_rig(s, path, m);
        why += mdmp::format("%s%s lacks %s", why.empty() ? "" : "; ", m.name.c_str(), miss.c_str());
    }
    fail("%s: bones: no built-in bone map fits (%s); give --bone-map MAP.json", path.c_str(), why.c_str());
}

#else

bool have_rig_loader() { return false; }

body_rig load_body_rig(const std::string & path, const bone_map &) {
    fail("%s: this build has no rigged-mesh loader (libassimp-dev); use --body-model procedural", path.c_str());
}
body_rig load_body_rig(const std::string & path) { return load_body_rig(path, bone_map{}); }

#endif

body_rig open_body_rig(const std::string & model, const std::string & bone_map_path, std::string & note) {
    note.clear();
    if (model == "procedural") return procedural_body();
    if (!model.empty()) return bone_map_path.empty() ? load_body_rig(model) : load_body_rig(model, load_bone_map(bone_map_path));
    if (!have_rig_loader() || !std::filesystem::exists(default_body_model)) {
        note = have_rig_loader() ? mdmp::format("%s is missing (Debian package assimp-testmodels); drawing the procedural body", default_body_model)
                                 : "this build has no rigged-mesh loader (libassimp-dev); drawing the procedural body";
        return procedural_body();
    }
    return bone_map_path.empty() ? load_body_rig(default_body_model, builtin_bone_map("bcn-epileptic"))
                                 : load_body_rig(default_body_model, load_bone_map(bone_map_path));
}

} // namespace mdmp::body
