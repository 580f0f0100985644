// What one frame shows, as plain data with no GL, engine or virtual types (like ImDrawData): the GL backend
// (render/renderer.h) draws it, the text compositor (render/text.h) writes its overlays, and
// render/build-scene.h makes one from a results file.
//
//   scene s;
//   s.skeletons.push_back({.joints = xyz, .parents = {-1, 0, 1}, .colors = {c, c, c}});
//   s.spheres.push_back({{0, 1, 0}, 0.1f, {0.2f, 0.8f, 0.9f, 0.25f}});
//   s.meshes.push_back({r.upload_mesh(cube), model_4x4, {0.8f, 0.2f, 0.2f, 1}});  // renderer::upload_mesh
//   s.camera = look_at({0, 1.5f, 4}, {0, 1, 0});
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mdmp::render {

using vec3 = std::array<float, 3>;
using rgba = std::array<float, 4>; // linear 0..1, straight (not premultiplied) alpha

// One drawn skeleton of any joint count: joints in world space (metres, Y up), each joint's parent (-1 for a
// root, else an index below the joint's own) and a colour per joint, shared by its sphere and the bone from
// its parent. Joint j is drawn as sphere j then bone parents[j] -> j, in index order.
// render/build-scene.h fills one from the 22-joint skeleton (skeleton_22).
struct skeleton_draw {
    std::vector<vec3> joints{};
    std::vector<int> parents{};     // same size as joints
    std::vector<rgba> colors{};     // same size as joints
    float joint_radius_m = 0.035f;  // 0: bones only (faint repetitions)
    float bone_radius_m = 0.022f;
    bool detailed = true;           // false: coarse meshes (faint repetitions, ghosts)
    std::vector<int> contact_joints{}; // joints casting a soft contact shadow on the floor (detailed only)
};

// A triangle mesh for renderer::upload_mesh: per-vertex positions and normals, three indices per triangle
// (counter-clockwise seen from outside where it is drawn translucent).
struct mesh_data {
    std::vector<vec3> positions, normals;
    std::vector<uint32_t> indices;
};

// A mesh uploaded to one renderer (renderer::upload_mesh); 0: none.
struct mesh_handle {
    uint32_t id = 0;
};

// One instance of an uploaded mesh: model matrix (column-major; rotation, per-axis scale and translation:
// the lit shader's normal transform assumes orthogonal axes) and a colour. Alpha 1: opaque (both sides lit);
// alpha < 1: drawn with the translucent spheres (front faces only).
struct mesh_draw {
    mesh_handle mesh;
    std::array<float, 16> model{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    rgba color{0.8f, 0.8f, 0.8f, 1};
};

// A skinned body mesh for renderer::upload_body_mesh (render/body-pass.h): bind-pose positions and normals,
// four joint indices and weights per vertex (the weights of a vertex sum to 1), triangles counter-clockwise
// seen from outside.
struct body_mesh_data {
    std::vector<vec3> positions, normals;
    std::vector<std::array<uint8_t, 4>> joints;
    std::vector<std::array<float, 4>> weights;
    std::vector<uint32_t> indices;
};

struct body_mesh_handle {
    uint32_t id = 0;
};

inline constexpr int max_body_joints = 32; // matrices in a body's palette (shaders/skinned.vert)

// One posed body: the uploaded mesh, one skinning matrix per joint (row-major 3x4, bind space -> world:
// linear blend skinning in the vertex shader) and a colour. Alpha 1: opaque; alpha < 1: drawn with the
// translucent spheres (front faces only). lo/hi bound the posed body in world space (the translucent
// pass's scissor rectangle).
struct body_draw {
    body_mesh_handle mesh;
    std::vector<std::array<float, 12>> palette{};
    rgba color{0.8f, 0.8f, 0.8f, 1};
    vec3 lo{}, hi{};
};

// A translucent (or opaque when alpha = 1) sphere, e.g. a presence zone.
struct sphere_draw {
    vec3 center{};
    float radius_m = 0.1f;
    rgba color{0.3f, 0.7f, 0.9f, 0.25f};
};

// A flat segment on the floor (root trails) or any thin tube.
struct segment_draw {
    vec3 a{}, b{};
    float radius_m = 0.01f;
    rgba color{0, 0, 0, 1};
};

struct floor_desc {
    bool visible = true;
    float height_m = 0.0f;
    vec3 center{};          // grid centre (x, z used)
    float half_size_m = 5.0f;
    float cell_m = 0.5f;
    rgba color_a{0.86f, 0.87f, 0.89f, 1}, color_b{0.78f, 0.80f, 0.83f, 1};
    bool contact_shadows = true; // soft dark discs under the opaque skeletons' joints
};

struct camera_desc {
    vec3 eye{0, 1.5f, 4}, target{0, 1, 0}, up{0, 1, 0};
    float fov_y_deg = 40.0f;
    float near_m = 0.05f, far_m = 100.0f;
};

enum class text_anchor { top_left, top_right, bottom_left, bottom_right, top_center };

// A byte range of text_overlay::text drawn in its own colour, box and weight (the active word of a tag).
struct text_span {
    size_t begin = 0, end = 0;  // bytes of the overlay's text
    rgba color{1, 1, 1, 1};
    rgba box{0, 0, 0, 0};       // behind the span (alpha 0: none), over the overlay's box
    bool bold = false;          // emboldened outlines (synthetic bold)
};

struct text_overlay {
    std::string text;        // UTF-8, one line
    text_anchor anchor = text_anchor::top_left;
    int line = 0;            // line index from the anchor's edge
    float size_px = 0;       // 0: scaled from the image height
    rgba color{0.1f, 0.1f, 0.12f, 1};
    rgba box{0, 0, 0, 0};    // background box (alpha 0: none)
    std::vector<text_span> spans{}; // parts drawn differently; the rest of the text uses color
};

struct scene {
    rgba background_top{0.95f, 0.95f, 0.96f, 1}, background_bottom{0.95f, 0.95f, 0.96f, 1}; // equal: flat, no gradient pass
    floor_desc floor;
    camera_desc camera;
    std::vector<skeleton_draw> skeletons; // drawn opaque
    std::vector<sphere_draw> spheres;     // translucent: weighted blended OIT (any order), else sorted by the backend
    std::vector<segment_draw> segments;
    std::vector<mesh_draw> meshes;        // uploaded meshes (renderer::upload_mesh)
    std::vector<body_draw> bodies;        // skinned bodies (renderer::upload_body_mesh)
    std::vector<text_overlay> texts;
};

} // namespace mdmp::render
