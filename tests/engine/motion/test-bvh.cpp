#include "engine/motion/bvh-export.h"
#include "engine/motion/bvh.h"
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "engine/motion/retarget.h"
#include "tests/test-util.h"

#include <cmath>

using namespace mdmp;
using namespace mdmp::test;

namespace {

const std::string bvh_dir = "/usr/share/assimp/models/BVH/";

#define REQUIRE_ASSIMP_MODELS()                                                                                                                      \
    if (!std::filesystem::exists(bvh_dir + "01_01.bvh")) GTEST_SKIP() << "Debian's assimp-testmodels is not installed (scripts/install-deps.sh)"

float dist(const std::vector<float> & p, int f, int a, int b) {
    const float * x = p.data() + (size_t(f) * 22 + a) * 3;
    const float * y = p.data() + (size_t(f) * 22 + b) * 3;
    return std::sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]));
}

float height(const std::vector<float> & p, int f) {
    float lo = 1e9f, hi = -1e9f;
    for (int j = 0; j < 22; ++j) lo = std::min(lo, p[(size_t(f) * 22 + j) * 3 + 1]), hi = std::max(hi, p[(size_t(f) * 22 + j) * 3 + 1]);
    return hi - lo;
}

const char * tiny = "HIERARCHY\r\nROOT Hips\r\n{\r\n  OFFSET 0 0 0\r\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation  \r\n"
                    "  JOINT Chest\r\n  {\r\n    OFFSET 0 10 0\r\n    CHANNELS 3 Zrotation Xrotation Yrotation\r\n    End Site\r\n    {\r\n      OFFSET 0 5 0\r\n    }\r\n  }\r\n}\r\n"
                    "MOTION\r\nFrames: 2\r\nFrame Time: 0.5\r\n1 2 3 0 0 0 90 0 0\r\n0 0 0 0 90 0 0 0 0\r\n";

std::string replaced(std::string s, const std::string & from, const std::string & to) {
    const size_t at = s.find(from);
    return at == std::string::npos ? s : s.substr(0, at) + to + s.substr(at + from.size());
}

} // namespace

TEST(Bvh, ParsesAndRunsForwardKinematics) {
    bvh_motion m = parse_bvh(tiny, "tiny.bvh");
    ASSERT_EQ(m.joints.size(), 3u); // Hips, Chest, end site
    EXPECT_EQ(m.channels, 9);
    EXPECT_EQ(m.frames, 2);
    EXPECT_DOUBLE_EQ(m.fps(), 2.0);
    auto p = bvh_positions(m);
    // Frame 0: root at (1,2,3), Chest rotated 90° about z: its end site offset (0,5,0) turns to (−5,0,0).
    EXPECT_NEAR(p[3 + 1], 12.0, 1e-9);
    EXPECT_NEAR(p[6 + 0], 1.0 - 5.0, 1e-9);
    EXPECT_NEAR(p[6 + 1], 12.0, 1e-9);
    // Frame 1: root rotated 90° about x: the chest offset (0,10,0) points along +z.
    EXPECT_NEAR(p[9 + 3 + 2], 10.0, 1e-9);
    // Writing and reading back gives the same motion.
    bvh_motion b = parse_bvh(format_bvh(m), "again.bvh");
    EXPECT_EQ(bvh_positions(b), p);
}

TEST(Bvh, MalformedFilesNameTheLine) {
    std::string t = tiny;
    expect_error([&] { parse_bvh(t.substr(0, t.find("MOTION")), "cut.bvh"); }, {"cut.bvh:", "expected 'MOTION'"});
    const std::string u = replaced(t, "Xrotation Yrotation  ", "Wrotation Yrotation  ");
    expect_error([&] { parse_bvh(u, "chan.bvh"); }, {"chan.bvh:5:", "unknown channel 'Wrotation'"});
    const std::string v = replaced(t, "Frames: 2", "Frames: 9");
    expect_error([&] { parse_bvh(v, "count.bvh"); }, {"count.bvh", "header says 9 frames but the file has 2"});
    std::string w = t + "1 2 3\r\n";
    expect_error([&] { parse_bvh(w, "row.bvh"); }, {"row.bvh:", "ends inside a frame"});
    const std::string x = replaced(t, "0 0 0 90 0 0", "q 0 0 90 0 0");
    expect_error([&] { parse_bvh(x, "num.bvh"); }, {"num.bvh:19:", "expected a number"});
    expect_error([&] { read_bvh("/nonexistent/x.bvh"); }, {"/nonexistent/x.bvh", "cannot open"});
}

TEST(Bvh, RealCmuFileRetargets) {
    REQUIRE_ASSIMP_MODELS();
    bvh_motion m = read_bvh(bvh_dir + "01_01.bvh");
    EXPECT_EQ(m.frames, 2752);
    EXPECT_NEAR(m.fps(), 120.0, 1e-3);
    EXPECT_EQ(m.channels, 96);
    joint_map map = pick_joint_map(m, "01_01.bvh");
    EXPECT_EQ(map.name, "cmu-cgspeed");
    retargeted r = retarget_bvh(m, map, 20.0, "01_01.bvh");
    EXPECT_EQ(r.frames, 459); // 22.93 s at 20 fps
    EXPECT_NEAR(height(r.positions, 0), 1.4, 0.1); // T-pose reference frame: feet to the head joint
    for (int f : {0, 100, 300}) {
        EXPECT_NEAR(dist(r.positions, f, 1, 4), 0.40, 0.08) << f; // thigh
        EXPECT_NEAR(dist(r.positions, f, 4, 7), 0.40, 0.08) << f; // shin
        EXPECT_NEAR(dist(r.positions, f, 16, 18), 0.27, 0.07) << f; // upper arm
    }
    // Resampling keeps positions: frame 10 at 20 fps is source frame 60.
    const auto all = bvh_positions(m);
    const int hips = m.find("Hips");
    EXPECT_NEAR(r.positions[size_t(10) * 66 + 1], all[(size_t(60) * m.joints.size() + size_t(hips)) * 3 + 1] * 0.056444, 1e-5);
    // Features from the real motion come back through recover_from_ric.
    humanml::extracted_features e = humanml::features_from_positions(r.positions, r.frames);
    auto ric = humanml::recover_from_ric(e.features, e.frames);
    EXPECT_LE(max_abs_diff(ric.data(), e.canonical.data(), ric.size()), 1e-4f);
}

TEST(Bvh, RealBoxingFileToleratesTheExtraRow) {
    REQUIRE_ASSIMP_MODELS();
    bvh_motion m = read_bvh(bvh_dir + "Boxing_Toes.bvh");
    EXPECT_EQ(m.frames, 3070);
    EXPECT_NE(m.warning.find("header says 3069 frames"), std::string::npos);
    retargeted r = retarget_bvh(m, pick_joint_map(m, "Boxing_Toes.bvh"), 20.0, "Boxing_Toes.bvh");
    EXPECT_EQ(r.map_name, "boxing-toes");
    EXPECT_NEAR(r.fps, 20.0, 1e-9);
    EXPECT_NEAR(height(r.positions, 0), 1.65, 0.2);
    bvh_motion c = read_bvh(bvh_dir + "01_03.bvh");
    EXPECT_EQ(c.frames, 4511);
}

TEST(Bvh, ExportedSkeletonReproducesPositions) {
    REQUIRE_ASSIMP_MODELS();
    bvh_motion m = read_bvh(bvh_dir + "01_01.bvh");
    retargeted r = retarget_bvh(m, pick_joint_map(m, "01_01.bvh"), 20.0, "01_01.bvh");
    const int T = 120;
    std::vector<float> p(r.positions.begin() + 60 * 66, r.positions.begin() + (60 + T) * 66);
    bvh_motion out = bvh_from_positions(p, T, 20.0);
    bvh_motion back = parse_bvh(format_bvh(out), "export.bvh");
    EXPECT_EQ(back.frames, T);
    EXPECT_EQ(back.find("left_wrist") >= 0, true);
    auto q = bvh_positions(back);
    float worst = 0;
    int worst_joint = -1;
    for (int f = 0; f < T; ++f)
        for (int j = 0; j < 22; ++j) {
            const int b = back.find(skeleton::names[size_t(j)]);
            for (int c = 0; c < 3; ++c)
            {
                const float e = std::fabs(float(q[(size_t(f) * back.joints.size() + size_t(b)) * 3 + size_t(c)]) - p[(size_t(f) * 22 + j) * 3 + size_t(c)]);
                if (e > worst) worst = e, worst_joint = j;
            }
        }
    // Rest bones have the mean length; real mocap bones stretch by a few millimetres, and branching
    // joints (pelvis, spine3) are fitted in the least-squares sense.
    EXPECT_LT(worst, 0.05f) << "worst joint " << worst_joint;
}

// Resource limits: what a BVH declares (frames, joints, nesting, frame time) is bounded before the
// values, positions or the resampled motion are allocated.
TEST(Bvh, DeclaredSizesAreBoundedBeforeAllocating) {
    // Frames: 10^15 over two rows of data: the reserve asked for 7 PB before the check.
    expect_error([&] { parse_bvh(replaced(tiny, "Frames: 2", "Frames: 1000000000000000"), "frames.bvh"); },
                 {"frames.bvh:", "Frames: 1e+15 is more than 10000000"});
    // Nesting 1000 deep: the recursive reader ran out of stack before the check.
    std::string deep = "HIERARCHY\nROOT r\n{\nCHANNELS 1 Xposition\n";
    for (int i = 0; i < 1000; ++i) deep += "JOINT j" + std::to_string(i) + "\n{\n";
    expect_error([&] { parse_bvh(deep, "deep.bvh"); }, {"deep.bvh:", "nests deeper than 256"});
    // 5000 joints side by side.
    std::string wide = "HIERARCHY\nROOT r\n{\nCHANNELS 1 Xposition\n";
    for (int i = 0; i < 5000; ++i) wide += "JOINT j" + std::to_string(i) + "\n{\n}\n";
    expect_error([&] { parse_bvh(wide + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n", "wide.bvh"); }, {"wide.bvh:", "more than 4096 joints"});
    // A frame time of 10^300 s: resampled to 20 fps that asked for 10^301 frames.
    expect_error([&] { parse_bvh(replaced(tiny, "Frame Time: 0.5", "Frame Time: 1e300"), "slow.bvh"); }, {"slow.bvh:", "Frame Time: 1e+300 s is not in (0, 60]"});
    expect_error([&] { parse_bvh(replaced(tiny, "Frame Time: 0.5", "Frame Time: 1e-300"), "fast.bvh"); }, {"fast.bvh:", "below a microsecond"});
    // 4000 joints of no channels and 40000 one-value frames: 160 M joint positions from a 200 KB file.
    std::string many = "HIERARCHY\nROOT r\n{\nCHANNELS 1 Xposition\n";
    for (int i = 0; i < 4000; ++i) many += "JOINT j" + std::to_string(i) + "\n{\n}\n";
    many += "}\nMOTION\nFrames: 40000\nFrame Time: 0.1\n";
    for (int f = 0; f < 40000; ++f) many += "0\n";
    expect_error([&] { parse_bvh(many, "many.bvh"); }, {"many.bvh", "40000 frames of 4001 joints", "joint-frames"});
}

TEST(JointMap, FuzzRegressions) {
    replay_fuzz_regressions("joint-map", [](const std::string & bytes, const std::string & name) { parse_joint_map(bytes, name); });
    expect_error([] { parse_joint_map("\"name\"", "s.json"); }, {"s.json", "a joint map is a JSON object"});
}

// Resource limits: resampling to 20 fps is bounded too (a minute per frame made 1200 frames of each).
TEST(Bvh, ResampledMotionIsBounded) {
    std::string slow = replaced(replaced(tiny, "Frame Time: 0.5", "Frame Time: 60"), "Frames: 2", "Frames: 1000");
    slow = slow.substr(0, slow.find("Frame Time: 60") + 15);
    for (int f = 0; f < 1000; ++f) slow += "0 0 0 0 0 0 0 0 0\n";
    const bvh_motion m = parse_bvh(slow, "slow.bvh");
    joint_map map;
    map.name = "hips";
    map.scale_to_m = 1;
    for (auto & j : map.joints) j.a = "Hips";
    expect_error([&] { retarget_bvh(m, map, 20, "slow.bvh"); }, {"slow.bvh", "1000 frames at 0.0166667 fps", "more than 1000000"});
    EXPECT_EQ(retarget_bvh(m, map, 0.01, "slow.bvh").frames, 600);
}
