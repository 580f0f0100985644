// The renderer's passes (render/renderer.h) on headless EGL: golden images (with a tolerance), zones
// growing with sigma, the prefix tag, weighted blended OIT against its formula and independent of order,
// FXAA against 4x MSAA and before the overlays.
// MDMP_UPDATE_GOLDEN=1 rewrites tests/render/golden/*.png from the current renderer.
#include "render/math.h"
#include "render/text.h"
#include "tests/render/render-test-util.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

TEST_F(Render, GoldenFrames) {
    // Geometry at 160x90 without text; the overlays at 320x180, where they are legible.
    scene_options so = small_options();
    so.text = false;
    const clip c = prepare_clip(small_results(), "demo", so);
    expect_golden(draw(frame_scene(c, so, 4)), "observed-frame4.png");
    expect_golden(draw(frame_scene(c, so, 20)), "predicted-frame20.png");
    scene_options side = so;
    side.camera = camera_mode::side;
    expect_golden(draw(strip_scene(c, side, 4)), "strip4-side.png");
    scene_options big = small_options();
    big.width = 320, big.height = 180;
    big.camera = camera_mode::follow;
    big.ghosts = 2;
    expect_golden(draw(frame_scene(prepare_clip(small_results(), "demo", big), big, 16), 320, 180), "overlays-follow-320.png");
}

TEST_F(Render, ZonesGrowWithSigma) {
    scene_options so = small_options();
    so.show_gt = so.show_reps = so.trails = so.text = false;
    so.camera = camera_mode::front;
    const prediction_results r = small_results();
    so.zones = zone_stat::none;
    const int none = zone_pixels(draw(frame_scene(prepare_clip(r, "demo", so), so, 23)));
    int prev = none;
    so.zones = zone_stat::mode_divergence;
    // The same camera for every k: the framing includes the largest zones.
    for (float k : {0.5f, 1.0f, 2.0f}) {
        so.zone_scale = k;
        clip c = prepare_clip(r, "demo", so);
        scene_options big = so;
        big.zone_scale = 2.0f;
        const clip framing = prepare_clip(r, "demo", big);
        c.bound_center = framing.bound_center;
        c.bound_radius = framing.bound_radius;
        c.floor_y = framing.floor_y;
        const int n = zone_pixels(draw(frame_scene(c, so, 23)));
        EXPECT_GT(n, prev) << "k = " << k;
        prev = n;
    }
    EXPECT_GT(prev, none + 50);
}

TEST_F(Render, PrefixTagFlipsAtThePrefixFrame) {
    const prediction_results r = small_results(24, 4, 8);
    scene_options so = small_options();
    so.width = 320, so.height = 180;
    const clip c = prepare_clip(r, "demo", so);
    text_renderer tr(default_font_path());
    for (int f : {7, 8}) {
        const bool observed = f < 8;
        const scene s = frame_scene(c, so, f);
        // In the scene: one tag with both words, the current one highlighted (bold on its colour).
        const text_overlay * tag = nullptr;
        for (const auto & o : s.texts)
            if (o.text == "observed | predicted") tag = &o;
        ASSERT_NE(tag, nullptr) << "frame " << f;
        ASSERT_EQ(tag->spans.size(), 1u);
        const text_span & hl = tag->spans[0];
        EXPECT_TRUE(hl.bold);
        EXPECT_EQ(tag->text.substr(hl.begin, hl.end - hl.begin), observed ? "observed" : "predicted") << "frame " << f;
        EXPECT_GT(hl.box[3], 0.5f);
        // In pixels: the word left of the bar and the word right of it, laid out as text_renderer does.
        const int size = int(std::lround(tag->size_px)), margin = std::max(4, size / 2);
        const int x0 = 320 - margin - tr.measure(tag->text, size, tag->spans);
        const int split = x0 + tr.measure(tag->text.substr(0, tag->text.find('|') + 1), size, tag->spans);
        const cv::Mat m = draw(s, 320, 180);
        struct counts { int orange = 0, dark = 0, dim = 0; };
        auto count = [&](int xa, int xb) {
            counts n;
            for (int y = 0; y <= margin + size; ++y) // down to the baseline: the next line's ascenders start below
                for (int x = std::max(xa, 0); x < std::min(xb, 320); ++x) {
                    const cv::Vec3b p = m.at<cv::Vec3b>(y, x); // BGR
                    const int lo = std::min({p[0], p[1], p[2]}), hi = std::max({p[0], p[1], p[2]});
                    n.orange += int(p[2]) - int(p[0]) > 100;
                    n.dark += hi < 110 && hi - lo < 40;               // the grey "observed" box
                    n.dim += lo >= 100 && hi <= 185 && hi - lo < 30;  // dimmed glyphs on the light tag box
                }
            return n;
        };
        const counts left = count(x0 - margin, split), right = count(split, 320);
        if (observed) {
            EXPECT_GT(left.dark, 100) << "the active 'observed' sits on the grey box";
            EXPECT_EQ(left.orange + right.orange, 0) << "no orange before the prefix frame";
            EXPECT_GT(right.dim, 15) << "'predicted' is drawn, dimmed";
        } else {
            EXPECT_GT(right.orange, 100) << "the active 'predicted' sits on the orange box";
            EXPECT_EQ(left.orange + left.dark, 0) << "'observed' is no longer highlighted";
            EXPECT_GT(left.dim, 15) << "'observed' is drawn, dimmed";
        }
    }
}

// Two translucent spheres on the camera axis, the near one smaller, over a flat background without floor.
scene two_spheres_on_axis(const rgba & near_color, const rgba & far_color) {
    scene s;
    s.floor.visible = false;
    s.camera.eye = {0, 0, 5};
    s.camera.target = {0, 0, 0};
    s.camera.near_m = 0.5f;
    s.camera.far_m = 20.0f;
    s.spheres.push_back({{0, 0, 1}, 0.3f, near_color});  // front surface 3.7 m from the eye
    s.spheres.push_back({{0, 0, -1}, 1.0f, far_color});  // front surface 5.0 m from the eye
    return s;
}

// What shaders/mesh.frag gives a translucent sphere where it faces the eye: colour and alpha.
void shade_facing(const rgba & c, vec3 & out_rgb, float & out_alpha) {
    const vec3 n{0, 0, 1}, l = normalize(vec3{0.35f, 0.9f, 0.45f}), h = normalize(l + n);
    const float diff = std::max(dot(n, l), 0.0f), spec = std::pow(std::max(dot(n, h), 0.0f), 48.0f);
    for (int k = 0; k < 3; ++k) out_rgb[size_t(k)] = c[size_t(k)] * (0.75f + 0.35f * diff) + 0.15f * spec;
    out_alpha = std::clamp(c[3] * 0.55f, 0.0f, 0.85f); // rim term 0 where the surface faces the eye
}

TEST_F(Render, OverlappingZonesDoNotDependOnSubmissionOrder) {
    scene s = two_spheres_on_axis({0.9f, 0.15f, 0.1f, 0.6f}, {0.1f, 0.3f, 0.9f, 0.6f});
    s.spheres[0].center = {-0.25f, 0.1f, 0.8f}; // overlapping, off-centre: silhouettes cross inside the image
    s.spheres[0].radius_m = 0.6f;
    scene swapped = s;
    std::swap(swapped.spheres[0], swapped.spheres[1]);
    for (int msaa : {1, 4})
        for (bool one_pass : {true, false}) {
            renderer r(ctx_.caps(), egl_context::loader(), {96, 64, msaa, true, one_pass});
            ASSERT_NE(r.transparency().find("weighted blended OIT"), std::string::npos) << r.transparency();
            std::vector<uint8_t> a, b;
            r.draw(s);
            r.read_rgba(a);
            r.draw(swapped);
            r.read_rgba(b);
            // Sums and products commute, but each blend rounds to half floats, so the order can move the
            // last bit: at most 1/255, and only in a few pixels where the spheres overlap.
            int max_diff = 0, n_diff = 0;
            for (size_t i = 0; i < a.size(); ++i) {
                const int d = std::abs(int(a[i]) - int(b[i]));
                max_diff = std::max(max_diff, d);
                n_diff += d > 0;
            }
            const char * how = one_pass ? ", one pass" : ", two passes";
            EXPECT_LE(max_diff, 1) << "MSAA " << msaa << how << ": the order of the spheres changed the image";
            EXPECT_LE(n_diff, int(a.size() / 100)) << "MSAA " << msaa << how;
        }
}

TEST_F(Render, OitCompositeMatchesTheWeightedBlendedFormula) {
    // Where both spheres face the eye (the centre pixel of an odd-sized image): colours and alphas follow
    // from mesh.frag, weights from render::oit_weight, and the composite from McGuire & Bavoil (2013):
    // background * prod(1 - a_i) + (sum c_i a_i w_i / sum a_i w_i) * (1 - prod(1 - a_i)).
    const rgba near_c{0.9f, 0.15f, 0.1f, 1.0f}, far_c{0.1f, 0.3f, 0.9f, 1.0f};
    const scene s = two_spheres_on_axis(near_c, far_c);
    vec3 cn, cf;
    float an = 0, af = 0;
    shade_facing(near_c, cn, an);
    shade_facing(far_c, cf, af);
    const float wn = oit_weight(3.7f, an), wf = oit_weight(5.0f, af), reveal = (1 - an) * (1 - af);
    const float bg[3] = {std::round(s.background_bottom[0] * 255) / 255, std::round(s.background_bottom[1] * 255) / 255,
                         std::round(s.background_bottom[2] * 255) / 255};
    float oit[3], over[3];
    for (int k = 0; k < 3; ++k) {
        const float avg = (cn[size_t(k)] * an * wn + cf[size_t(k)] * af * wf) / (an * wn + af * wf);
        oit[k] = 255 * (bg[k] * reveal + avg * (1 - reveal));
        over[k] = 255 * (an * cn[size_t(k)] + (1 - an) * (af * cf[size_t(k)] + (1 - af) * bg[k])); // sorted "over"
    }
    // The case discriminates: OIT and sorted blending differ here by more than the tolerance below.
    EXPECT_GT(std::max({std::fabs(oit[0] - over[0]), std::fabs(oit[1] - over[1]), std::fabs(oit[2] - over[2])}), 5.0f);
    constexpr int size = 65; // odd: the centre pixel's centre is on the camera axis
    auto centre = [&](const renderer_options & o) {
        renderer r(ctx_.caps(), egl_context::loader(), o);
        r.draw(s);
        std::vector<uint8_t> rgba;
        r.read_rgba(rgba);
        const uint8_t * p = &rgba[(size_t(size / 2) * size + size / 2) * 4];
        return std::array<int, 3>{p[0], p[1], p[2]};
    };
    for (int msaa : {1, 4})
        for (bool one_pass : {true, false}) {
            const std::array<int, 3> got = centre({size, size, msaa, true, one_pass});
            for (int k = 0; k < 3; ++k)
                EXPECT_NEAR(got[size_t(k)], oit[k], 1.5) << "channel " << k << ", MSAA " << msaa << (one_pass ? ", one pass" : ", two passes");
        }
    const std::array<int, 3> sorted = centre({size, size, 4, false, true});
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(sorted[size_t(k)], over[k], 1.5) << "sorted blending, channel " << k;
}

namespace {

// The frame as RGBA8, top row first, straight from the renderer.
std::vector<uint8_t> rgba_frame(const egl_context & ctx, const scene & s, int w, int h, int msaa, bool fxaa) {
    renderer r(ctx.caps(), egl_context::loader(), {.width = w, .height = h, .msaa = msaa, .fxaa = fxaa});
    r.draw(s);
    std::vector<uint8_t> out;
    r.read_rgba(out);
    return out;
}

int channel_diff(const std::vector<uint8_t> & a, const std::vector<uint8_t> & b, size_t px) {
    int d = 0;
    for (size_t c = 0; c < 3; ++c) d += std::abs(int(a[px * 4 + c]) - int(b[px * 4 + c]));
    return d;
}

} // namespace

TEST_F(Render, FxaaSmoothsEdgesTowardsMultisampling) {
    constexpr int w = 320, h = 180;
    scene_options so = small_options();
    so.width = w, so.height = h, so.text = false;
    const scene s = frame_scene(prepare_clip(small_results(), "demo", so), so, 20);
    const auto one = rgba_frame(ctx_, s, w, h, 1, false), fxaa = rgba_frame(ctx_, s, w, h, 1, true), ms4 = rgba_frame(ctx_, s, w, h, 4, false);
    // Edge pixels: where one sample and four differ clearly. FXAA must bring them much closer to 4x MSAA.
    double err_one = 0, err_fxaa = 0;
    int edges = 0, flat = 0, flat_changed = 0;
    for (size_t p = 0; p < size_t(w) * h; ++p) {
        if (channel_diff(one, ms4, p) > 3 * 40) {
            ++edges;
            err_one += channel_diff(one, ms4, p);
            err_fxaa += channel_diff(fxaa, ms4, p);
        }
        // Flat pixels (the 3x3 neighbourhood of one value) have no edge to smooth: FXAA keeps them exactly.
        const int x = int(p % w), y = int(p / w);
        if (x == 0 || y == 0 || x == w - 1 || y == h - 1) continue;
        bool same = true;
        for (int dy = -1; dy <= 1 && same; ++dy)
            for (int dx = -1; dx <= 1 && same; ++dx) same = std::equal(&one[p * 4], &one[p * 4 + 3], &one[(size_t(y + dy) * w + size_t(x + dx)) * 4]);
        if (!same) continue;
        ++flat;
        flat_changed += channel_diff(one, fxaa, p) != 0;
    }
    ASSERT_GT(edges, 200) << "the scene has too few aliased edges to judge";
    EXPECT_LT(err_fxaa, 0.8 * err_one) << edges << " edge pixels: mean error against 4x MSAA " << err_one / edges / 3 << " without, "
                                      << err_fxaa / edges / 3 << " with FXAA";
    ASSERT_GT(flat, w * h / 4);
    EXPECT_EQ(flat_changed, 0) << "of " << flat << " flat pixels";
}

TEST_F(Render, FxaaRunsBeforeTheOverlays) {
    constexpr int w = 320, h = 180;
    scene_options so = small_options();
    so.width = w, so.height = h;
    const clip c = prepare_clip(small_results(), "demo", so);
    const scene with_text = frame_scene(c, so, 20);
    scene no_text = with_text;
    no_text.texts.clear();
    const auto text_plain = rgba_frame(ctx_, with_text, w, h, 1, false), text_fxaa = rgba_frame(ctx_, with_text, w, h, 1, true);
    const auto bare_plain = rgba_frame(ctx_, no_text, w, h, 1, false), bare_fxaa = rgba_frame(ctx_, no_text, w, h, 1, true);
    // Where the overlays changed the picture, the glyphs are the same with and without FXAA: they are drawn
    // after it, one texel per pixel, so FXAA never blurs text.
    int text_px = 0, text_changed = 0;
    for (size_t p = 0; p < size_t(w) * h; ++p) {
        if (channel_diff(text_plain, bare_plain, p) == 0) continue;
        if (channel_diff(bare_plain, bare_fxaa, p) != 0) continue; // geometry FXAA smoothed under a translucent box
        ++text_px;
        text_changed += channel_diff(text_plain, text_fxaa, p) != 0;
    }
    ASSERT_GT(text_px, 500);
    EXPECT_EQ(text_changed, 0) << "of " << text_px << " overlay pixels";
}

namespace {

std::vector<uint8_t> rgba_frame(const egl_context & ctx, const scene & s, const renderer_options & o) {
    renderer r(ctx.caps(), egl_context::loader(), o);
    r.draw(s);
    std::vector<uint8_t> out;
    r.read_rgba(out);
    return out;
}

// Pixels whose colour is nearer to c than to the background (both 0..255).
int pixels_near(const std::vector<uint8_t> & img, std::array<int, 3> c, std::array<int, 3> bg) {
    int n = 0;
    for (size_t p = 0; p + 3 < img.size(); p += 4) {
        int dc = 0, db = 0;
        for (size_t k = 0; k < 3; ++k) dc += std::abs(int(img[p + k]) - c[k]), db += std::abs(int(img[p + k]) - bg[k]);
        n += dc < db;
    }
    return n;
}

} // namespace

TEST_F(Render, SphereImpostorsAreExactSpheres) {
    constexpr int w = 321, h = 181; // odd: the centre pixel's centre on the camera axis
    const float r = 0.5f, d = 4.0f;
    scene s;
    s.floor.visible = false;
    s.camera.eye = {0, 0, d}, s.camera.target = {0, 0, 0};
    s.skeletons.push_back({.joints = {{0, 0, 0}}, .parents = {-1}, .colors = {{0.9f, 0.1f, 0.1f, 1}}, .joint_radius_m = r});
    renderer_options imp{.width = w, .height = h, .msaa = 1}, tess = imp;
    tess.impostors = false;
    const std::array<int, 3> bg{242, 242, 245}, red{200, 40, 40};
    // A sphere on the axis projects to a disc of radius f * r / sqrt(d^2 - r^2) pixels.
    const double f = 0.5 * h / std::tan(s.camera.fov_y_deg * std::numbers::pi / 360.0);
    const double disc = std::numbers::pi * std::pow(f * r / std::sqrt(d * d - r * r), 2);
    const int n_imp = pixels_near(rgba_frame(ctx_, s, imp), red, bg), n_tess = pixels_near(rgba_frame(ctx_, s, tess), red, bg);
    EXPECT_NEAR(n_imp, disc, 0.015 * disc) << "impostor silhouette against the exact disc";
    EXPECT_NEAR(n_tess, disc, 0.08 * disc) << "the tessellated sphere (inscribed polygon): the test's own check";
    EXPECT_GT(std::abs(n_tess - disc), std::abs(n_imp - disc)) << "the impostor is the rounder of the two";
}

TEST_F(Render, SphereImpostorsDepthAndShadingMatchMeshes) {
    // Two joint spheres that intersect, one half sunk into the floor, a translucent zone over both: where
    // the surfaces cross, what the floor hides and the shading must agree with the tessellated spheres.
    constexpr int w = 320, h = 180;
    scene s;
    s.camera.eye = {0.3f, 1.2f, 3.0f}, s.camera.target = {0, 0.2f, 0};
    s.floor.contact_shadows = false;
    s.skeletons.push_back({.joints = {{-0.2f, 0.0f, 0}, {0.25f, 0.3f, 0.1f}},
                           .parents = {-1, 0},
                           .colors = {{0.9f, 0.1f, 0.1f, 1}, {0.1f, 0.2f, 0.9f, 1}},
                           .joint_radius_m = 0.35f,
                           .bone_radius_m = 0.05f});
    renderer_options imp{.width = w, .height = h, .msaa = 1}, tess = imp;
    tess.impostors = false;
    const auto a = rgba_frame(ctx_, s, imp), b = rgba_frame(ctx_, s, tess);
    const std::array<int, 3> floor{210, 212, 216}, red{200, 40, 40}, blue{40, 60, 200};
    const int red_a = pixels_near(a, red, floor), red_b = pixels_near(b, red, floor);
    const int blue_a = pixels_near(a, blue, floor), blue_b = pixels_near(b, blue, floor);
    ASSERT_GT(red_b, 1500);
    ASSERT_GT(blue_b, 1500);
    EXPECT_NEAR(red_a, red_b, 0.06 * red_b) << "the sunk sphere: floor and the other sphere hide as much";
    EXPECT_NEAR(blue_a, blue_b, 0.06 * blue_b);
    double diff = 0;
    for (size_t p = 0; p < size_t(w) * h; ++p) diff += channel_diff(a, b, p) / 3.0;
    EXPECT_LT(diff / (w * h), 1.0) << "mean absolute difference per channel, 0..255";
    // The zone: translucent, over both.
    s.spheres.push_back({{0, 0.2f, 0}, 0.6f, {0.3f, 0.7f, 0.9f, 0.3f}});
    const auto za = rgba_frame(ctx_, s, imp), zb = rgba_frame(ctx_, s, tess);
    double zdiff = 0;
    for (size_t p = 0; p < size_t(w) * h; ++p) zdiff += channel_diff(za, zb, p) / 3.0;
    EXPECT_LT(zdiff / (w * h), 1.0) << "with the zone: mean absolute difference per channel";
}

TEST_F(Render, CapsuleImpostorsMatchTubesAndSpheres) {
    // Bones whose joint spheres cap them (joint radius = bone radius): capsules ray-cast on one square each
    // must cover what the tessellated tubes and spheres cover, seen from the side, end on, and from a camera
    // standing among the bones (one reaching behind the eye: the whole-viewport square).
    constexpr int w = 320, h = 180;
    skeleton_draw k{.joints = {{-0.6f, 0.5f, 0}, {0.1f, 0.9f, 0.2f}, {0.5f, 0.3f, -0.3f}},
                    .parents = {-1, 0, 1},
                    .colors = {{0.9f, 0.1f, 0.1f, 1}, {0.1f, 0.2f, 0.9f, 1}, {0.1f, 0.7f, 0.2f, 1}},
                    .joint_radius_m = 0.08f,
                    .bone_radius_m = 0.08f};
    struct view {
        const char * name;
        vec3 eye, target;
        bool long_bone; // a bone from joint 1 to behind the eye
    };
    for (const view & v : {view{"side", {0.2f, 1.0f, 3.0f}, {0, 0.6f, 0}, false}, view{"end on", {1.85f, 1.9f, 0.7f}, {-0.6f, 0.5f, 0}, false},
                           view{"among the bones", {0.4f, 1.1f, 2.0f}, {0.0f, 0.6f, 0.0f}, true}}) {
        scene s;
        s.floor.contact_shadows = false;
        s.camera.eye = v.eye, s.camera.target = v.target;
        s.skeletons.push_back(k);
        if (v.long_bone) {
            skeleton_draw & b = s.skeletons.back();
            b.joints.push_back({0.1f, 0.9f, 3.5f}), b.parents.push_back(1), b.colors.push_back({0.8f, 0.6f, 0.1f, 1});
        }
        renderer_options imp{.width = w, .height = h, .msaa = 1}, tess = imp;
        tess.impostors = false;
        const auto a = rgba_frame(ctx_, s, imp), b = rgba_frame(ctx_, s, tess);
        scene empty = s;
        empty.skeletons.clear();
        const auto bg = rgba_frame(ctx_, empty, imp);
        int cover_a = 0, cover_b = 0, both = 0;
        double diff = 0;
        for (size_t p = 0; p < size_t(w) * h; ++p) {
            const bool ia = channel_diff(a, bg, p) > 30, ib = channel_diff(b, bg, p) > 30;
            cover_a += ia, cover_b += ib, both += ia && ib;
            diff += channel_diff(a, b, p) / 3.0;
        }
        ASSERT_GT(cover_b, 1500) << v.name;
        EXPECT_GT(both, 0.95 * cover_b) << v.name << ": " << cover_a << " pixels covered by capsules, " << cover_b << " by tubes";
        EXPECT_LT(cover_a, 1.06 * cover_b) << v.name;
        EXPECT_LT(diff / (w * h), 2.0) << v.name << ": mean absolute difference per channel";
    }
}
