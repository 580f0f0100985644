// engine/body/mesh-export.h: the glTF 2.0 track passes a structural check (GLB chunks, accessor counts,
// the node hierarchy, one animation sampler per joint and path) and loads back with assimp with the
// joints where the input put them, frame 0 and the animation keys alike; the skin assimp rebuilds
// deforms the mesh as the CPU skinning does. OBJ sequences: one file per frame, the posed vertices.
#include "engine/body/mesh-export.h"

#include "engine/body/body-pose.h"
#include "engine/body/procedural-body.h"
#include "engine/body/rig-loader.h"
#include "tests/test-util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>

#ifdef MDMP_HAVE_ASSIMP
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#endif

namespace mdmp::body {
namespace {

constexpr int J = skeleton::n_joints;

// A short track: the rest pose turned about Y a little more each frame, knees bending, and walking forward.
std::vector<float> track(const body_rig & rig, int frames) {
    std::vector<float> x;
    for (int f = 0; f < frames; ++f) {
        const float a = 0.3f * float(f), c = std::cos(a), s = std::sin(a);
        for (int j = 0; j < J; ++j) {
            vec3f p = rig.rest_joints[size_t(j)];
            if (j == skeleton::l_ankle || j == skeleton::l_foot) p[2] += 0.05f * float(f), p[1] += 0.03f * float(f);
            x.insert(x.end(), {c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2] + 0.1f * float(f)});
        }
    }
    return x;
}

nlohmann::json glb_json(const std::string & bytes, std::string & bin) {
    EXPECT_GE(bytes.size(), 28u);
    EXPECT_EQ(bytes.substr(0, 4), "glTF");
    uint32_t total = 0, jlen = 0, blen = 0;
    std::memcpy(&total, bytes.data() + 8, 4);
    std::memcpy(&jlen, bytes.data() + 12, 4);
    EXPECT_EQ(total, bytes.size());
    EXPECT_EQ(bytes.substr(16, 4), "JSON");
    std::memcpy(&blen, bytes.data() + 20 + jlen, 4);
    EXPECT_EQ(bytes.substr(24 + jlen, 4), std::string("BIN\0", 4));
    bin = bytes.substr(28 + jlen, blen);
    return nlohmann::json::parse(bytes.substr(20, jlen));
}

TEST(MeshExport, GltfPassesAStructuralCheck) {
    const body_rig rig = procedural_body();
    const int frames = 5;
    const std::vector<float> xyz = track(rig, frames);
    const mdmp::test::temp_dir dir;
    write_gltf_track(dir.file("t.glb"), rig, xyz, frames, 20.0);
    std::string bin;
    const nlohmann::json g = glb_json(mdmp::test::read_bytes(dir.file("t.glb")), bin);
    EXPECT_EQ(g["asset"]["version"], "2.0");
    const auto & acc = g["accessors"];
    const auto & prim = g["meshes"][0]["primitives"][0];
    EXPECT_EQ(acc[prim["attributes"]["POSITION"].get<int>()]["count"], rig.positions.size());
    EXPECT_EQ(acc[prim["attributes"]["JOINTS_0"].get<int>()]["count"], rig.positions.size());
    EXPECT_EQ(acc[prim["indices"].get<int>()]["count"], rig.indices.size());
    for (const auto & v : g["bufferViews"]) EXPECT_LE(v["byteOffset"].get<size_t>() + v["byteLength"].get<size_t>(), bin.size());
    // Hierarchy: the mesh node with the skin, the skeleton root with the 22 joints under it.
    EXPECT_EQ(g["scenes"][0]["nodes"], nlohmann::json({0, 1}));
    EXPECT_EQ(g["nodes"][0]["skin"], 0);
    const auto & skin = g["skins"][0];
    ASSERT_EQ(skin["joints"].size(), size_t(J));
    EXPECT_EQ(g["nodes"][1]["children"], skin["joints"]);
    EXPECT_EQ(acc[skin["inverseBindMatrices"].get<int>()]["count"], J);
    for (int j = 0; j < J; ++j) EXPECT_EQ(g["nodes"][skin["joints"][size_t(j)].get<int>()]["name"], skeleton::names[size_t(j)]);
    // One sampler per joint and path, each with a key per frame, the times 0, 1/20, ...
    const auto & an = g["animations"][0];
    ASSERT_EQ(an["samplers"].size(), size_t(3 * J));
    ASSERT_EQ(an["channels"].size(), size_t(3 * J));
    for (const auto & s : an["samplers"]) {
        EXPECT_EQ(acc[s["input"].get<int>()]["count"], frames);
        EXPECT_EQ(acc[s["output"].get<int>()]["count"], frames);
    }
    EXPECT_FLOAT_EQ(acc[an["samplers"][0]["input"].get<int>()]["max"][0].get<float>(), 4.0f / 20.0f);
}

#ifdef MDMP_HAVE_ASSIMP
aiMatrix4x4 global(const aiNode * n) {
    aiMatrix4x4 m;
    for (; n; n = n->mParent) m = n->mTransformation * m;
    return m;
}

TEST(MeshExport, GltfLoadsBackWithAssimpWithTheSameBones) {
    std::vector<body_rig> rigs{procedural_body()};
    if (std::filesystem::exists(default_body_model)) rigs.push_back(load_body_rig(default_body_model));
    for (const body_rig & rig : rigs) {
        const int frames = 4;
        const std::vector<float> xyz = track(rig, frames);
        const mdmp::test::temp_dir dir;
        write_gltf_track(dir.file("t.glb"), rig, xyz, frames, 20.0);
        Assimp::Importer imp;
        const aiScene * s = imp.ReadFile(dir.file("t.glb"), 0);
        ASSERT_TRUE(s) << imp.GetErrorString();
        // Frame 0: the joint nodes' rest transforms.
        for (int j = 0; j < J; ++j) {
            const aiNode * n = s->mRootNode->FindNode(skeleton::names[size_t(j)]);
            ASSERT_TRUE(n) << skeleton::names[size_t(j)];
            const aiMatrix4x4 m = global(n);
            EXPECT_NEAR(m.a4, xyz[size_t(j) * 3], 1e-4) << rig.name << " " << skeleton::names[size_t(j)];
            EXPECT_NEAR(m.b4, xyz[size_t(j) * 3 + 1], 1e-4);
            EXPECT_NEAR(m.c4, xyz[size_t(j) * 3 + 2], 1e-4);
        }
        // The animation's position keys, every frame.
        ASSERT_EQ(s->mNumAnimations, 1u);
        const aiAnimation * a = s->mAnimations[0];
        ASSERT_EQ(a->mNumChannels, unsigned(J));
        for (unsigned c = 0; c < a->mNumChannels; ++c) {
            const aiNodeAnim * ch = a->mChannels[c];
            int j = 0;
            while (j < J && ch->mNodeName.C_Str() != std::string(skeleton::names[size_t(j)])) ++j;
            ASSERT_LT(j, J) << ch->mNodeName.C_Str();
            ASSERT_EQ(ch->mNumPositionKeys, unsigned(frames));
            for (int f = 0; f < frames; ++f)
                for (int k = 0; k < 3; ++k) EXPECT_NEAR(ch->mPositionKeys[f].mValue[k], xyz[(size_t(f) * J + size_t(j)) * 3 + size_t(k)], 1e-4);
        }
        // The skin as assimp rebuilds it (node transform x offset matrix per bone) deforms the mesh like skin_vertices.
        ASSERT_EQ(s->mNumMeshes, 1u);
        const aiMesh * m = s->mMeshes[0];
        ASSERT_EQ(m->mNumVertices, rig.positions.size());
        std::vector<aiVector3D> v(m->mNumVertices, aiVector3D(0, 0, 0));
        for (unsigned b = 0; b < m->mNumBones; ++b) {
            const aiBone * bone = m->mBones[b];
            const aiMatrix4x4 k = global(s->mRootNode->FindNode(bone->mName)) * bone->mOffsetMatrix;
            for (unsigned w = 0; w < bone->mNumWeights; ++w) v[bone->mWeights[w].mVertexId] += bone->mWeights[w].mWeight * (k * m->mVertices[bone->mWeights[w].mVertexId]);
        }
        const std::vector<vec3f> ref = skin_vertices(rig, pose_body(rig, std::span<const float>(xyz.data(), size_t(J) * 3)));
        float worst = 0;
        for (size_t i = 0; i < ref.size(); ++i)
            for (int k = 0; k < 3; ++k) worst = std::max(worst, std::fabs(v[i][unsigned(k)] - ref[i][size_t(k)]));
        EXPECT_LT(worst, 1e-3f) << rig.name;
    }
}
#endif

TEST(MeshExport, ObjSequenceHasOneFilePerFrame) {
    const body_rig rig = procedural_body();
    const int frames = 3;
    const std::vector<float> xyz = track(rig, frames);
    const mdmp::test::temp_dir dir;
    EXPECT_EQ(write_obj_sequence(dir.file("out_%04d.obj"), rig, xyz, frames), frames);
    EXPECT_EQ(write_obj_sequence(dir.file("frames"), rig, xyz, frames), frames);
    const std::vector<vec3f> ref = skin_vertices(rig, pose_body(rig, std::span<const float>(xyz.data() + 2 * J * 3, size_t(J) * 3)));
    for (const std::string & f : {dir.file("out_0002.obj"), dir.file("frames/frame_0002.obj")}) {
        const std::string text = mdmp::test::read_bytes(f);
        size_t v = 0, faces = 0;
        for (size_t at = 0; (at = text.find('\n', at)) != std::string::npos; ++at) {
            if (text.compare(at + 1, 2, "v ") == 0) ++v;
            if (text.compare(at + 1, 2, "f ") == 0) ++faces;
        }
        EXPECT_EQ(v, rig.positions.size()) << f;
        EXPECT_EQ(faces, rig.indices.size() / 3) << f;
        float x = 0, y = 0, z = 0;
        ASSERT_EQ(std::sscanf(text.c_str() + text.find("\nv ") + 1, "v %f %f %f", &x, &y, &z), 3);
        EXPECT_NEAR(x, ref[0][0], 1e-4f);
        EXPECT_NEAR(z, ref[0][2], 1e-4f);
    }
    EXPECT_FALSE(std::filesystem::exists(dir.file("out_0003.obj")));
}

} // namespace
} // namespace mdmp::body
