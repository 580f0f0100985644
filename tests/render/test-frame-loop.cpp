// The frame loop (render/frame-loop.h) on headless EGL: with a helper renderer on a second display the
// frames are the same files, handed over in order; a helper that cannot start leaves its share to the
// caller's renderer; an error on either thread stops the render with that error and no hang.
#include "render/frame-loop.h"
#include "tests/render/render-test-util.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

using namespace mdmp;
using namespace mdmp::render;
using namespace mdmp::render::test;

namespace {

constexpr int frames = 24;

std::string read_all(const fs::path & p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

struct loop_run {
    std::vector<int> progress; // on_frame's `done`, in the order of the calls
    int helped = 0;            // frames the helpers drew
};

// Renders the small clip as a PNG sequence into dir with r and, where make_context is given, one helper.
loop_run run_loop(const egl_context & ctx, const std::string & dir, std::function<egl_context()> make_context,
                  std::function<scene(int)> scene_at = {}) {
    fs::remove_all(dir);
    const scene_options so = small_options();
    const clip c = prepare_clip(small_results(frames), "demo", so);
    if (!scene_at) scene_at = [&](int f) { return frame_scene(c, so, f); };
    const renderer_options ro{W, H, 1};
    frame_helpers helpers;
    if (make_context) helpers.start(make_context, ro, {});
    renderer r(ctx.caps(), egl_context::loader(), ro);
    frame_writer w({frame_output::kind::png_sequence, dir, 0, 0, 2}, W, H);
    frame_writer * const ws[] = {&w};
    loop_run out;
    render_frames(r, frames, scene_at, ws, [&](int done, int) { out.progress.push_back(done); }, &helpers);
    out.helped = helpers.frames_drawn();
    return out;
}

std::vector<int> one_to(int n) {
    std::vector<int> v(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) v[size_t(i)] = i + 1;
    return v;
}

void expect_same_files(const std::string & a, const std::string & b) {
    for (int f = 0; f < frames; ++f) {
        const std::string name = format("frame_%05d.png", f);
        ASSERT_TRUE(fs::exists(fs::path(b) / name)) << name;
        EXPECT_EQ(read_all(fs::path(a) / name), read_all(fs::path(b) / name)) << name << " differs";
    }
}

} // namespace

TEST_F(Render, FrameLoopWithAHelperWritesTheSameFramesInOrder) {
    const std::string other = helper_platform(ctx_.info());
    if (other.empty()) GTEST_SKIP() << "no second platform next to " << ctx_.info().platform;
    egl_options eo{.platform = other, .api = ctx_.info().gles ? "gles" : "gl"};
    std::string why; // on a thread of its own, as a helper: this thread's context stays current
    std::thread([&] {
        try {
            egl_context probe = egl_context::create(eo);
        } catch (const mdmp::error & e) {
            why = e.what();
        }
    }).join();
    if (!why.empty()) GTEST_SKIP() << "no display on " << other << ": " << why;
    const std::string alone = out_dir() + "/loop-alone", helped = out_dir() + "/loop-helped";
    const loop_run a = run_loop(ctx_, alone, {});
    // Small frames go fast: the caller's renderer waits at the middle frame (at most 10 s) until the helper,
    // made meanwhile, has taken a frame, so the helper's part does not depend on the machine's load.
    const scene_options so = small_options();
    const clip c = prepare_clip(small_results(frames), "demo", so);
    const std::thread::id caller = std::this_thread::get_id();
    std::atomic<int> elsewhere{0};
    auto scene_at = [&](int f) {
        if (std::this_thread::get_id() != caller) ++elsewhere;
        for (int i = 0; f == frames / 2 && std::this_thread::get_id() == caller && elsewhere == 0 && i < 10000; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        return frame_scene(c, so, f);
    };
    const loop_run b = run_loop(ctx_, helped, [eo] { return egl_context::create(eo); }, scene_at);
    EXPECT_EQ(a.progress, one_to(frames));
    EXPECT_EQ(b.progress, one_to(frames)) << "the frames reach the writers and on_frame in order";
    EXPECT_EQ(a.helped, 0);
    EXPECT_GT(b.helped, 0) << "the helper on " << other << " drew no frame";
    EXPECT_LT(b.helped, frames) << "the caller's renderer drew no frame";
    expect_same_files(alone, helped);
}

// A slow frame holds up neither renderer: the other one draws on past it, as far as the limit and no further,
// and the frames still reach the writers in order.
TEST_F(Render, FrameLoopDrawsPastASlowFrameUpToTheLimit) {
    const std::string other = helper_platform(ctx_.info());
    if (other.empty()) GTEST_SKIP() << "no second platform next to " << ctx_.info().platform;
    egl_options eo{.platform = other, .api = ctx_.info().gles ? "gles" : "gl"};
    const scene_options so = small_options();
    const clip c = prepare_clip(small_results(frames), "demo", so);
    constexpr int slow = frames / 2;
    std::mutex mu;
    std::thread::id slow_thread;
    bool in_slow = false;
    int past = 0, furthest = -1; // frames after `slow` the other renderer began while `slow` was being drawn
    auto scene_at = [&](int f) {
        {
            std::lock_guard<std::mutex> lk(mu);
            if (in_slow && std::this_thread::get_id() != slow_thread && f > slow) ++past, furthest = std::max(furthest, f);
            if (f == slow) in_slow = true, slow_thread = std::this_thread::get_id();
        }
        if (f == slow) {
            // Until the other renderer has gone as far as it may (at most 10 s), and a moment more to see it stop.
            for (int i = 0; i < 10000; ++i) {
                {
                    std::lock_guard<std::mutex> lk(mu);
                    if (past >= frame_loop_max_ahead) break;
                }
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
            std::lock_guard<std::mutex> lk(mu);
            in_slow = false;
        }
        return frame_scene(c, so, f);
    };
    const std::string alone = out_dir() + "/loop-alone3", helped = out_dir() + "/loop-slow";
    run_loop(ctx_, alone, {});
    const loop_run b = run_loop(ctx_, helped, [eo] { return egl_context::create(eo); }, scene_at);
    if (b.helped == 0) GTEST_SKIP() << "the helper drew no frame (its display was not made in time)";
    EXPECT_EQ(past, frame_loop_max_ahead) << "frames drawn past the slow one meanwhile";
    EXPECT_EQ(furthest, slow + frame_loop_max_ahead);
    EXPECT_EQ(b.progress, one_to(frames));
    expect_same_files(alone, helped);
}

TEST_F(Render, FrameLoopHelperThatCannotStartLeavesItsShare) {
    const std::string alone = out_dir() + "/loop-alone2", helped = out_dir() + "/loop-nohelper";
    run_loop(ctx_, alone, {});
    const loop_run b = run_loop(ctx_, helped, []() -> egl_context { fail("no display for the helper (test)"); });
    EXPECT_EQ(b.helped, 0);
    EXPECT_EQ(b.progress, one_to(frames));
    expect_same_files(alone, helped);
}

TEST_F(Render, FrameLoopErrorOnEitherThreadStopsTheRender) {
    const std::string other = helper_platform(ctx_.info());
    egl_options eo{.platform = other, .api = ctx_.info().gles ? "gles" : "gl"};
    const scene_options so = small_options();
    const clip c = prepare_clip(small_results(frames), "demo", so);
    for (int bad : {0, 7, frames - 1}) {
        std::atomic<int> calls{0};
        auto scene_at = [&](int f) {
            ++calls;
            if (f == bad) fail("scene %d: broken on purpose", f);
            return frame_scene(c, so, f);
        };
        try {
            run_loop(ctx_, out_dir() + "/loop-error", other.empty() ? std::function<egl_context()>{} : [eo] { return egl_context::create(eo); },
                     scene_at);
            FAIL() << "frame " << bad << ": the error was lost";
        } catch (const mdmp::error & e) {
            EXPECT_EQ(std::string(e.what()), format("scene %d: broken on purpose", bad));
        }
        EXPECT_LE(calls.load(), frames);
        EXPECT_FALSE(fs::exists(fs::path(out_dir()) / "loop-error" / format("frame_%05d.png", bad))) << "frame " << bad << " was written";
    }
}
