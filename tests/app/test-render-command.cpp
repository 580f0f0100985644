// `mdmp render` end to end (app/render-command.cpp): byte-identical output for identical input, a PNG
// sequence and an MP4 in one run, bad input reported on one line with exit code 1.
#include "tests/render/render-test-util.h"

#include <algorithm>
#include <fstream>
#include <opencv2/videoio.hpp>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

TEST_F(Render, IdenticalInputGivesIdenticalBytes) {
    ctx_ = egl_context();
    const std::string npz = out_dir() + "/det.npz";
    write_results(npz, small_results(10, 3, 4));
    std::string bytes[2];
    for (int i = 0; i < 2; ++i) {
        const std::string png = out_dir() + "/det-" + std::to_string(i) + ".png";
        int rc = 0;
        const std::string log = run_cli(npz + " --still 6 --width 160 --height 90 --out " + png, rc);
        ASSERT_EQ(rc, 0) << log;
        std::ifstream f(png, std::ios::binary);
        std::stringstream ss;
        ss << f.rdbuf();
        bytes[i] = ss.str();
    }
    EXPECT_GT(bytes[0].size(), 1000u);
    EXPECT_EQ(bytes[0], bytes[1]);
}

TEST_F(Render, CliWritesSequenceAndVideo) {
    ctx_ = egl_context();
    const std::string npz = out_dir() + "/cli.npz", dir = out_dir() + "/cli-frames", mp4 = out_dir() + "/cli.mp4";
    fs::remove_all(dir);
    write_results(npz, small_results(10, 3, 4));
    int rc = 0;
    const std::string log = run_cli(npz + " --out " + dir + " --video " + mp4 + " --width 160 --height 90 --msaa 1 --camera follow", rc);
    ASSERT_EQ(rc, 0) << log;
    int n = 0;
    for (const auto & e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
    EXPECT_EQ(n, 10);
    EXPECT_TRUE(fs::exists(dir + "/frame_00009.png"));
    cv::VideoCapture cap(mp4, cv::CAP_FFMPEG);
    EXPECT_EQ(int(cap.get(cv::CAP_PROP_FRAME_COUNT)), 10);
}

TEST(RenderErrors, CliReportsBadInputOnOneLine) {
    int rc = 0;
    std::string log = run_cli("/nonexistent/r.npz --still 0", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
    EXPECT_NE(log.find("mdmp render: error: /nonexistent/r.npz"), std::string::npos) << log;
    const std::string npz = out_dir() + "/err.npz";
    write_results(npz, small_results(6, 2, 2));
    log = run_cli(npz, rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("nothing to render"), std::string::npos) << log;
    log = run_cli(npz + " --video /nonexistent-dir/v.mp4", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("cannot open for writing"), std::string::npos) << log;
    log = run_cli(npz + " --zones fancy --still 0", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("known statistics"), std::string::npos) << log;
    log = run_cli(npz + " --still 99", rc);
    EXPECT_EQ(rc, 1);
    EXPECT_NE(log.find("--still 99: the clip has frames 0..5"), std::string::npos) << log;
}

TEST_F(Render, CliDrawsBodiesAndRefusesBodyOptionsWithoutThem) {
    const std::string npz = out_dir() + "/body.npz", png = out_dir() + "/body.png", skel = out_dir() + "/body-skel.png";
    write_results(npz, small_results(12, 2, 4));
    int rc = 0;
    std::string log = run_cli(npz + " --still 8 --width 160 --height 90 --body mesh --body-model procedural --body-reps all --out " + png, rc);
    ASSERT_EQ(rc, 0) << log;
    EXPECT_NE(log.find("render: body: procedural"), std::string::npos) << log;
    log = run_cli(npz + " --still 8 --width 160 --height 90 --out " + skel, rc);
    ASSERT_EQ(rc, 0) << log;
    EXPECT_GT(cv::norm(cv::imread(png), cv::imread(skel), cv::NORM_L1), 1000.0);
    log = run_cli(npz + " --still 8 --body-alpha 0.5 --out " + png, rc);
    EXPECT_EQ(rc, 2) << log;
    EXPECT_NE(log.find("--body-alpha: draws bodies"), std::string::npos) << log;
    log = run_cli(npz + " --still 8 --body skin --out " + png, rc);
    EXPECT_EQ(rc, 2) << log;
    // A bone map is a .json that is not a script.
    const std::string map = out_dir() + "/bad-map.json";
    std::ofstream(map) << "{\"bones\": {}}";
    log = run_cli(npz + " --still 8 --body mesh --bone-map " + map + " --out " + png, rc);
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find(map + ": bones: no bone for 'pelvis'"), std::string::npos) << log;
    log = run_cli(npz + " --still 8 --body mesh --body-model /nonexistent/body.glb --out " + png, rc);
    EXPECT_EQ(rc, 1) << log;
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
    EXPECT_NE(log.find("/nonexistent/body.glb: no such file"), std::string::npos) << log;
}
