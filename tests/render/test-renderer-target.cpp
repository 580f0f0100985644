// The GL backend's contract (render/renderer.h): a renderer made from caps + loader, resize, drawing into a
// viewport of a caller's framebuffer in both orientations, no GL state left changed, uploaded meshes and
// skeletons of any joint count, one-line errors for bad scenes.
#include "engine/core/error.h"
#include "render/build-scene.h"
#include "render/egl-context.h"
#include "render/math.h"
#include "render/renderer.h"
#include "tests/support/demo-clip.h"
#include "tests/support/error-message.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

using namespace mdmp;
using namespace mdmp::render;
using mdmp::test::error_message;

namespace {

using image = std::vector<uint8_t>; // RGBA8, top row first

class RendererTarget : public ::testing::Test {
protected:
    void SetUp() override {
        unsetenv("DISPLAY");
        try {
            ctx_ = egl_context::create({});
        } catch (const mdmp::error & e) {
            GTEST_SKIP() << "no EGL display can be created here: " << e.what();
        }
        gl_ = load_gl_api(egl_context::loader());
    }
    renderer make(int w, int h, int msaa = 4, bool oit = true, bool fxaa = false) {
        return renderer(ctx_.caps(), egl_context::loader(), {.width = w, .height = h, .msaa = msaa, .weighted_blended_oit = oit, .fxaa = fxaa});
    }
    image standalone(const scene & s, int w, int h, int msaa = 4, bool oit = true, bool fxaa = false) {
        renderer r = make(w, h, msaa, oit, fxaa);
        r.draw(s);
        image out;
        r.read_rgba(out);
        return out;
    }
    egl_context ctx_;
    gl_api gl_;
};

// A frame of the demo clip after the prefix: floor, shadows, skeletons, repetitions, trails, OIT zones.
scene demo_scene(int w, int h, int frame = 18) {
    demo_clip_options o;
    o.frames = 24, o.reps = 4, o.prefix_frames = 8, o.bvh_path = "";
    scene_options so;
    so.width = w, so.height = h, so.text = false;
    return frame_scene(prepare_clip(make_demo_results(o), "demo", so), so, frame);
}

// The caller's side: an RGBA8 framebuffer of its own.
struct caller_target {
    gl_framebuffer fbo;
    gl_renderbuffer color;
    caller_target(const gl_api & gl, int w, int h) : fbo(make_framebuffer(gl)), color(make_renderbuffer(gl)) {
        gl.BindRenderbuffer(GL_RENDERBUFFER, color.id());
        gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, w, h);
        gl.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
        gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color.id());
        EXPECT_EQ(gl.CheckFramebufferStatus(GL_FRAMEBUFFER), GLenum(GL_FRAMEBUFFER_COMPLETE));
        gl.BindRenderbuffer(GL_RENDERBUFFER, 0);
        gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    }
};

// Rows y0.. of a framebuffer as glReadPixels gives them (bottom-up), leaving the read binding as it was.
image read_region(const gl_api & gl, GLuint fbo, int x, int y, int w, int h) {
    GLint prev = 0, align = 0;
    gl.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &prev);
    gl.GetIntegerv(GL_PACK_ALIGNMENT, &align);
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    image out(size_t(w) * size_t(h) * 4);
    gl.ReadPixels(x, y, w, h, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
    gl.PixelStorei(GL_PACK_ALIGNMENT, align);
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, GLuint(prev));
    return out;
}

image mirrored(const image & a, int w, int h) {
    image b(a.size());
    const size_t row = size_t(w) * 4;
    for (int y = 0; y < h; ++y) std::copy_n(&a[size_t(y) * row], row, &b[size_t(h - 1 - y) * row]);
    return b;
}

// Every piece of GL state the contract names, queried here independently of render/gl-state.cpp.
struct state_value {
    std::string name;
    std::vector<double> v;
    bool operator==(const state_value &) const = default;
};
std::vector<state_value> query_state(const gl_api & gl) {
    std::vector<state_value> s;
    auto ints = [&](const char * name, GLenum e, int n) {
        GLint v[4] = {};
        gl.GetIntegerv(e, v);
        s.push_back({name, std::vector<double>(v, v + n)});
    };
    auto floats = [&](const char * name, GLenum e, int n) {
        GLfloat v[4] = {};
        gl.GetFloatv(e, v);
        s.push_back({name, std::vector<double>(v, v + n)});
    };
    auto bools = [&](const char * name, GLenum e, int n) {
        GLboolean v[4] = {};
        gl.GetBooleanv(e, v);
        s.push_back({name, std::vector<double>(v, v + n)});
    };
#define MDMP_INT(e, n) ints(#e, e, n)
    MDMP_INT(GL_DRAW_FRAMEBUFFER_BINDING, 1); MDMP_INT(GL_READ_FRAMEBUFFER_BINDING, 1); MDMP_INT(GL_RENDERBUFFER_BINDING, 1);
    MDMP_INT(GL_VIEWPORT, 4); MDMP_INT(GL_SCISSOR_BOX, 4);
    MDMP_INT(GL_BLEND_SRC_RGB, 1); MDMP_INT(GL_BLEND_DST_RGB, 1); MDMP_INT(GL_BLEND_SRC_ALPHA, 1); MDMP_INT(GL_BLEND_DST_ALPHA, 1);
    MDMP_INT(GL_BLEND_EQUATION_RGB, 1); MDMP_INT(GL_BLEND_EQUATION_ALPHA, 1);
    MDMP_INT(GL_DEPTH_FUNC, 1); MDMP_INT(GL_CULL_FACE_MODE, 1); MDMP_INT(GL_FRONT_FACE, 1);
    MDMP_INT(GL_CURRENT_PROGRAM, 1); MDMP_INT(GL_VERTEX_ARRAY_BINDING, 1); MDMP_INT(GL_ARRAY_BUFFER_BINDING, 1);
    MDMP_INT(GL_ELEMENT_ARRAY_BUFFER_BINDING, 1); MDMP_INT(GL_PIXEL_PACK_BUFFER_BINDING, 1); MDMP_INT(GL_PIXEL_UNPACK_BUFFER_BINDING, 1);
    MDMP_INT(GL_ACTIVE_TEXTURE, 1); MDMP_INT(GL_TEXTURE_BINDING_2D, 1); MDMP_INT(GL_PACK_ALIGNMENT, 1); MDMP_INT(GL_UNPACK_ALIGNMENT, 1);
#undef MDMP_INT
    bools("GL_DEPTH_WRITEMASK", GL_DEPTH_WRITEMASK, 1);
    bools("GL_COLOR_WRITEMASK", GL_COLOR_WRITEMASK, 4);
    floats("GL_COLOR_CLEAR_VALUE", GL_COLOR_CLEAR_VALUE, 4);
    floats("GL_DEPTH_CLEAR_VALUE", GL_DEPTH_CLEAR_VALUE, 1);
    floats("GL_POLYGON_OFFSET_FACTOR", GL_POLYGON_OFFSET_FACTOR, 1);
    floats("GL_POLYGON_OFFSET_UNITS", GL_POLYGON_OFFSET_UNITS, 1);
    for (auto [name, cap] : {std::pair{"GL_DEPTH_TEST", GL_DEPTH_TEST}, {"GL_BLEND", GL_BLEND}, {"GL_CULL_FACE", GL_CULL_FACE},
                             {"GL_SCISSOR_TEST", GL_SCISSOR_TEST}, {"GL_POLYGON_OFFSET_FILL", GL_POLYGON_OFFSET_FILL},
                             {"GL_STENCIL_TEST", GL_STENCIL_TEST}, {"GL_SAMPLE_ALPHA_TO_COVERAGE", GL_SAMPLE_ALPHA_TO_COVERAGE}})
        s.push_back({name, {double(gl.IsEnabled(cap))}});
    GLint unit = 0;
    gl.GetIntegerv(GL_ACTIVE_TEXTURE, &unit);
    for (GLenum u = 0; u < 2; ++u) { // the units the OIT composite samples
        GLint b = 0;
        gl.ActiveTexture(GL_TEXTURE0 + u);
        gl.GetIntegerv(GL_TEXTURE_BINDING_2D, &b);
        s.push_back({"GL_TEXTURE_BINDING_2D of unit " + std::to_string(u), {double(b)}});
    }
    gl.ActiveTexture(GLenum(unit));
    return s;
}

// A cube of half size 1 about the origin, face normals, counter-clockwise seen from outside.
mesh_data unit_cube() {
    mesh_data m;
    for (int axis = 0; axis < 3; ++axis)
        for (float sign : {-1.0f, 1.0f}) {
            vec3 n{}, u{}, v{};
            n[size_t(axis)] = sign;
            u[size_t((axis + 1) % 3)] = 1;
            v[size_t((axis + 2) % 3)] = 1;
            if (sign < 0) std::swap(u, v); // keeps u x v along n
            const uint32_t base = uint32_t(m.positions.size());
            for (auto [a, b] : {std::pair{-1.0f, -1.0f}, {1.0f, -1.0f}, {1.0f, 1.0f}, {-1.0f, 1.0f}}) {
                m.positions.push_back(n + u * a + v * b);
                m.normals.push_back(n);
            }
            m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        }
    return m;
}

scene empty_scene() {
    scene s;
    s.floor.visible = false;
    s.camera.eye = {0, 0, 5};
    s.camera.target = {0, 0, 0};
    return s;
}

std::array<float, 16> scaled_at(vec3 t, float scale) { return {scale, 0, 0, 0, 0, scale, 0, 0, 0, 0, scale, 0, t[0], t[1], t[2], 1}; }

const uint8_t * pixel(const image & img, int w, int x, int y) { return &img[(size_t(y) * size_t(w) + size_t(x)) * 4]; }

} // namespace

TEST_F(RendererTarget, CapsQueriedFromTheContextGiveTheSameRendererAsTheEglCaps) {
    const gl_caps q = query_gl_caps(gl_);
    EXPECT_EQ(q.gles, ctx_.info().gles);
    EXPECT_EQ(q.major * 10 + q.minor >= 30, true) << q.version;
    EXPECT_EQ(q.renderer, ctx_.info().renderer);
    EXPECT_EQ(q.max_samples, ctx_.info().max_samples);
    const scene s = demo_scene(96, 64);
    // A window's context has no egl_context_info: its capabilities come from querying GL, as here.
    renderer from_query(q, egl_context::loader(), {96, 64, 4});
    from_query.draw(s);
    image a;
    from_query.read_rgba(a);
    EXPECT_EQ(a, standalone(s, 96, 64)) << "renderer(query_gl_caps(gl)) and renderer(egl_context::caps()) differ";
}

TEST_F(RendererTarget, ResizeEqualsAFreshRenderer) {
    for (auto [msaa, fxaa] : {std::pair{1, false}, std::pair{4, false}, std::pair{1, true}, std::pair{4, true}}) {
        renderer r = make(96, 64, msaa, true, fxaa);
        r.draw(demo_scene(96, 64, 10)); // fills the layer cache and the OIT targets at the old size
        for (auto [w, h] : {std::pair{160, 90}, std::pair{97, 61}}) {
            r.resize(w, h);
            ASSERT_EQ(r.width(), w);
            ASSERT_EQ(r.height(), h);
            const scene s = demo_scene(w, h);
            r.draw(s);
            image got;
            r.read_rgba(got);
            ASSERT_EQ(got.size(), size_t(w) * size_t(h) * 4);
            EXPECT_EQ(got, standalone(s, w, h, msaa, true, fxaa)) << w << "x" << h << ", MSAA " << msaa << (fxaa ? " + FXAA" : "")
                                                                  << ": resized and fresh renderers differ";
        }
    }
    EXPECT_NE(error_message([&] { make(96, 64).resize(1, 64); }).find("renderer::resize: image size 1x64 is out of range"), std::string::npos);
}

TEST_F(RendererTarget, ViewportOfALargerTargetEqualsTheStandaloneRender) {
    constexpr int big_w = 200, big_h = 120, x = 17, y = 11, w = 96, h = 64;
    const scene s = demo_scene(w, h);
    caller_target big(gl_, big_w, big_h);
    for (bool fxaa : {false, true}) {
        const image ref = standalone(s, w, h, 4, true, fxaa);
        renderer r = make(64, 48, 4, true, fxaa); // another size: draw(scene, target) resizes
        for (bool top_row_first : {true, false}) {
            gl_.BindFramebuffer(GL_FRAMEBUFFER, big.fbo.id());
            gl_.ClearColor(1, 0, 1, 1);
            gl_.Clear(GL_COLOR_BUFFER_BIT);
            r.draw(s, {big.fbo.id(), x, y, w, h, top_row_first});
            const image got = read_region(gl_, big.fbo.id(), x, y, w, h); // bottom-up rows
            // top_row_first: the image's top row at y, so glReadPixels gives image order; else the GL convention.
            EXPECT_EQ(got, top_row_first ? ref : mirrored(ref, w, h)) << "top_row_first " << top_row_first << ", FXAA " << fxaa;
            const image all = read_region(gl_, big.fbo.id(), 0, 0, big_w, big_h);
            int outside_changed = 0;
            for (int py = 0; py < big_h; ++py)
                for (int px = 0; px < big_w; ++px) {
                    if (px >= x && px < x + w && py >= y && py < y + h) continue;
                    const uint8_t * p = pixel(all, big_w, px, py);
                    outside_changed += !(p[0] == 255 && p[1] == 0 && p[2] == 255);
                }
            EXPECT_EQ(outside_changed, 0) << "pixels outside the viewport were written";
        }
        EXPECT_EQ(r.width(), w);
        EXPECT_NE(error_message([&] { r.draw(s, {big.fbo.id(), 0, 0, 0, 10}); }).find("draw_target: viewport size 0x10 is out of range"), std::string::npos);
    }
}

TEST_F(RendererTarget, DrawLeavesTheCallersGlStateUnchanged) {
    constexpr int w = 96, h = 64;
    const scene s = demo_scene(w, h);
    // With FXAA, the pass that binds the most (a texture, a program, the scissor).
    const image ref = standalone(s, w, h, 4, true, true);
    caller_target target(gl_, 128, 96);
    renderer r = make(w, h, 4, true, true);
    // The caller's state: unlike the defaults where it can be, and unlike what the renderer sets.
    gl_buffer vbo = make_buffer(gl_), ebo = make_buffer(gl_);
    gl_vertex_array vao = make_vertex_array(gl_);
    gl_texture t0 = make_texture(gl_), t1 = make_texture(gl_), t3 = make_texture(gl_);
    gl_.BindVertexArray(vao.id());
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, vbo.id());
    gl_.ActiveTexture(GL_TEXTURE0);
    gl_.BindTexture(GL_TEXTURE_2D, t0.id());
    gl_.ActiveTexture(GL_TEXTURE1);
    gl_.BindTexture(GL_TEXTURE_2D, t1.id());
    gl_.ActiveTexture(GL_TEXTURE3);
    gl_.BindTexture(GL_TEXTURE_2D, t3.id());
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, target.fbo.id());
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, target.color.id());
    gl_.Viewport(3, 5, 50, 40);
    gl_.Enable(GL_SCISSOR_TEST);
    gl_.Scissor(1, 2, 10, 10);
    gl_.Enable(GL_BLEND);
    gl_.BlendFuncSeparate(GL_ONE, GL_ONE, GL_DST_COLOR, GL_ZERO);
    gl_.BlendEquationSeparate(GL_FUNC_REVERSE_SUBTRACT, GL_MAX);
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_GREATER);
    gl_.DepthMask(GL_FALSE);
    gl_.Enable(GL_CULL_FACE);
    gl_.CullFace(GL_FRONT);
    gl_.FrontFace(GL_CCW); // the renderer draws with GL_CW
    gl_.ColorMask(GL_TRUE, GL_FALSE, GL_TRUE, GL_FALSE);
    gl_.ClearColor(0.1f, 0.2f, 0.3f, 0.4f);
    gl_.Enable(GL_POLYGON_OFFSET_FILL);
    gl_.PolygonOffset(2, 3);
    gl_.Enable(GL_STENCIL_TEST);
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 8);
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 2);
    ASSERT_EQ(gl_.GetError(), GLenum(GL_NO_ERROR));
    const std::vector<state_value> before = query_state(gl_);
    for (int i = 0; i < 2; ++i) r.draw(s, {target.fbo.id(), 20, 16, w, h, true});
    r.draw(s); // the offscreen path and the readback keep it too
    image back;
    r.read_rgba(back);
    const std::vector<state_value> after = query_state(gl_);
    ASSERT_EQ(before.size(), after.size());
    for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(before[i].v, after[i].v) << before[i].name << " changed";
    EXPECT_EQ(gl_.GetError(), GLenum(GL_NO_ERROR));
    // Nor did the caller's state change the picture.
    EXPECT_EQ(back, ref);
    EXPECT_EQ(read_region(gl_, target.fbo.id(), 20, 16, w, h), ref);
    // Leave the context as the other tests expect it.
    gl_.Disable(GL_SCISSOR_TEST), gl_.Disable(GL_BLEND), gl_.Disable(GL_DEPTH_TEST), gl_.Disable(GL_CULL_FACE);
    gl_.Disable(GL_POLYGON_OFFSET_FILL), gl_.Disable(GL_STENCIL_TEST);
    gl_.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    gl_.DepthMask(GL_TRUE);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl_.BindVertexArray(0);
}

TEST_F(RendererTarget, UploadedCubeIsDrawnWhereItProjects) {
    constexpr int w = 120, h = 80;
    renderer r = make(w, h);
    const mesh_handle cube = r.upload_mesh(unit_cube());
    EXPECT_NE(cube.id, 0u);
    scene s = empty_scene();
    const vec3 at{0.6f, 0.3f, 0};
    constexpr float half = 0.25f;
    s.meshes.push_back({cube, scaled_at(at, half), {0.9f, 0.1f, 0.1f, 1}});
    r.draw(s);
    image img;
    r.read_rgba(img);
    // The silhouette of a box is the bounding box of its projected corners.
    const mat4 vp = view_projection(s.camera, float(w) / float(h));
    float lo_x = 1e9f, hi_x = -1e9f, lo_y = 1e9f, hi_y = -1e9f;
    for (int k = 0; k < 8; ++k) {
        float px = 0, py = 0;
        ASSERT_TRUE(project(vp, at + vec3{k & 1 ? half : -half, k & 2 ? half : -half, k & 4 ? half : -half}, w, h, px, py));
        lo_x = std::min(lo_x, px), hi_x = std::max(hi_x, px), lo_y = std::min(lo_y, py), hi_y = std::max(hi_y, py);
    }
    int rx0 = w, rx1 = -1, ry0 = h, ry1 = -1, red = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const uint8_t * p = pixel(img, w, x, y);
            if (p[0] > 120 && p[1] < 80 && p[2] < 80) {
                ++red;
                rx0 = std::min(rx0, x), rx1 = std::max(rx1, x), ry0 = std::min(ry0, y), ry1 = std::max(ry1, y);
            }
        }
    ASSERT_GT(red, 20) << "the cube is not drawn";
    EXPECT_GE(rx0, int(lo_x) - 1);
    EXPECT_LE(rx1, int(hi_x) + 1);
    EXPECT_GE(ry0, int(lo_y) - 1);
    EXPECT_LE(ry1, int(hi_y) + 1);
    EXPECT_LE(rx0, int(lo_x) + 2);
    EXPECT_GE(rx1, int(hi_x) - 2);
    EXPECT_LE(ry0, int(lo_y) + 2);
    EXPECT_GE(ry1, int(hi_y) - 2);
    // Where it is not: the mirrored position shows the background.
    float mx = 0, my = 0;
    project(vp, {-at[0], at[1], at[2]}, w, h, mx, my);
    const uint8_t * bg = pixel(img, w, int(mx), int(my));
    EXPECT_TRUE(bg[0] > 230 && bg[1] > 230 && bg[2] > 230) << int(bg[0]) << " " << int(bg[1]) << " " << int(bg[2]);
}

TEST_F(RendererTarget, TranslucentMeshBlendsOverTheBackground) {
    constexpr int w = 65, h = 65;
    for (bool oit : {true, false}) {
        renderer r = make(w, h, 4, oit);
        scene s = empty_scene();
        s.meshes.push_back({r.upload_mesh(unit_cube()), scaled_at({0, 0, 0}, 0.4f), {0.9f, 0.1f, 0.1f, 0.5f}});
        r.draw(s);
        image img;
        r.read_rgba(img);
        const uint8_t * c = pixel(img, w, w / 2, h / 2);
        // Between red and the light background: reddish, but the background shows through.
        EXPECT_GT(int(c[0]) - int(c[1]), 40) << (oit ? "OIT" : "sorted");
        EXPECT_GT(int(c[1]), 60) << (oit ? "OIT" : "sorted") << ": drawn opaque";
        const uint8_t * corner = pixel(img, w, 2, 2);
        EXPECT_GT(int(corner[1]), 230);
    }
}

TEST_F(RendererTarget, SkeletonOfAnyJointCount) {
    constexpr int w = 120, h = 80;
    scene s = empty_scene();
    const rgba green{0.1f, 0.8f, 0.2f, 1};
    skeleton_draw k;
    k.joints = {{-0.8f, -0.4f, 0}, {0, 0.5f, 0}, {0.8f, -0.4f, 0}};
    k.parents = {-1, 0, 1};
    k.colors = {green, green, green};
    k.joint_radius_m = 0.08f;
    k.bone_radius_m = 0.05f;
    s.skeletons.push_back(k);
    const image img = standalone(s, w, h);
    const mat4 vp = view_projection(s.camera, float(w) / float(h));
    auto at = [&](vec3 p) {
        float x = 0, y = 0;
        project(vp, p, w, h, x, y);
        return pixel(img, w, int(x), int(y));
    };
    for (vec3 p : {k.joints[0], (k.joints[0] + k.joints[1]) * 0.5f, (k.joints[1] + k.joints[2]) * 0.5f, k.joints[2]}) {
        const uint8_t * c = at(p);
        EXPECT_TRUE(c[1] > c[0] + 40 && c[1] > c[2] + 40) << "no green at (" << p[0] << ", " << p[1] << ")";
    }
    const uint8_t * gap = at({0, -0.4f, 0}); // between the two end joints: no bone joins them
    EXPECT_TRUE(gap[0] > 230 && gap[1] > 230) << int(gap[0]) << " " << int(gap[1]);
}

TEST_F(RendererTarget, BadScenesGiveOneLineErrors) {
    renderer r = make(32, 32);
    scene s = empty_scene();
    s.meshes.push_back({mesh_handle{7}});
    EXPECT_NE(error_message([&] { r.draw(s); }).find("scene.meshes[0]: mesh handle 7 was not uploaded to this renderer"), std::string::npos);
    s = empty_scene();
    s.skeletons.push_back({.joints = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}}, .parents = {-1, 0}, .colors = {{}, {}, {}}});
    EXPECT_NE(error_message([&] { r.draw(s); }).find("scene.skeletons[0]: 2 parents for 3 joints"), std::string::npos);
    s.skeletons[0].parents = {-1, 0, 3};
    EXPECT_NE(error_message([&] { r.draw(s); }).find("scene.skeletons[0]: parents[2] = 3, expected -1 or another joint (0..2)"), std::string::npos);
    mesh_data bad = unit_cube();
    bad.indices[5] = 99;
    EXPECT_NE(error_message([&] { r.upload_mesh(bad); }).find("upload_mesh: indices[5] = 99 is outside the 24 positions"), std::string::npos);
    bad = unit_cube();
    bad.normals.pop_back();
    EXPECT_NE(error_message([&] { r.upload_mesh(bad); }).find("upload_mesh: 23 normals for 24 positions"), std::string::npos);
}
