#include "viewer/timeline.h"

#include <gtest/gtest.h>

using namespace mdmp::viewer;

namespace {

timeline_state clip(int frames = 200, float fps = 20) {
    timeline_state t;
    set_clip(t, frames, 50, fps);
    t.loop = false;
    t.playing = true;
    return t;
}

} // namespace

TEST(Timeline, OneSecondAtSpeedOneIsTwentyFramesInAnySplit) {
    for (int parts : {1, 2, 3, 7, 60, 144, 1000}) {
        timeline_state t = clip();
        for (int i = 0; i < parts; ++i) advance(t, 1.0 / parts);
        EXPECT_EQ(t.frame, 20) << parts << " parts";
    }
    // Uneven splits that sum to 1 s.
    timeline_state t = clip();
    for (double dt : {0.013, 0.4, 0.087, 0.25, 0.2, 0.05}) advance(t, dt);
    EXPECT_EQ(t.frame, 20);
}

TEST(Timeline, SpeedScalesFramesPerSecond) {
    timeline_state t = clip();
    set_speed(t, 0.5f);
    for (int i = 0; i < 30; ++i) advance(t, 1.0 / 30);
    EXPECT_EQ(t.frame, 10);
    timeline_state u = clip();
    set_speed(u, 4);
    for (int i = 0; i < 16; ++i) advance(u, 1.0 / 16);
    EXPECT_EQ(u.frame, 80);
    set_speed(u, 100);
    EXPECT_FLOAT_EQ(u.speed, 4);
    set_speed(u, 0);
    EXPECT_FLOAT_EQ(u.speed, 0.1f);
}

TEST(Timeline, NoDriftOverManySmallSteps) {
    timeline_state t = clip(100000);
    for (int i = 0; i < 100000; ++i) advance(t, 1.0 / 1000); // 100 s
    EXPECT_EQ(t.frame, 2000);
    timeline_state u = clip(100000);
    set_speed(u, 0.3f);
    for (int i = 0; i < 100000; ++i) advance(u, 1.0 / 1000);
    EXPECT_NEAR(u.frame, 600, 1); // 0.3f is not exactly 0.3
}

TEST(Timeline, StopsAtTheEndWithoutLoop) {
    timeline_state t = clip(30);
    advance(t, 10);
    EXPECT_EQ(t.frame, 29);
    EXPECT_FALSE(t.playing);
    toggle_play(t); // restarts from the start
    EXPECT_TRUE(t.playing);
    EXPECT_EQ(t.frame, 0);
}

TEST(Timeline, LoopWrapsInsideTheMarks) {
    timeline_state t = clip(200);
    t.loop = true;
    scrub(t, 10);
    set_loop_begin(t);
    scrub(t, 14);
    set_loop_end(t);
    EXPECT_EQ(loop_first(t), 10);
    EXPECT_EQ(loop_last(t), 14);
    int seen_min = 1000, seen_max = -1;
    for (int i = 0; i < 40; ++i) {
        advance(t, 0.05); // one frame each
        seen_min = std::min(seen_min, t.frame), seen_max = std::max(seen_max, t.frame);
    }
    EXPECT_EQ(seen_min, 10);
    EXPECT_EQ(seen_max, 14);
    EXPECT_EQ(t.frame, 14); // 40 frames from 14 over a 5-frame loop
    advance(t, 0.05);
    EXPECT_EQ(t.frame, 10);
    home(t);
    EXPECT_EQ(t.frame, 10);
    end(t);
    EXPECT_EQ(t.frame, 14);
    // Outside the range, playback jumps in.
    scrub(t, 100);
    advance(t, 0.05);
    EXPECT_EQ(t.frame, 10);
    clear_loop_marks(t);
    EXPECT_EQ(loop_last(t), 199);
}

TEST(Timeline, MarksStayOrdered) {
    timeline_state t = clip(200);
    scrub(t, 50);
    set_loop_end(t);
    scrub(t, 80);
    set_loop_begin(t); // after the end: the end follows
    EXPECT_EQ(t.loop_begin, 80);
    EXPECT_EQ(t.loop_end, 80);
    scrub(t, 20);
    set_loop_end(t); // before the begin: the begin follows
    EXPECT_EQ(t.loop_begin, 20);
    EXPECT_EQ(t.loop_end, 20);
}

TEST(Timeline, StepAndScrubClampAndPause) {
    timeline_state t = clip(30);
    step(t, -1);
    EXPECT_EQ(t.frame, 0);
    EXPECT_FALSE(t.playing);
    step(t, 5);
    EXPECT_EQ(t.frame, 5);
    scrub(t, 1000);
    EXPECT_EQ(t.frame, 29);
    scrub(t, -3);
    EXPECT_EQ(t.frame, 0);
    advance(t, 1); // paused
    EXPECT_EQ(t.frame, 0);
    set_clip(t, 0, 0, 20);
    advance(t, 1);
    EXPECT_EQ(t.frame, 0);
}
