// The frame loop of every offscreen render (run_render_job, the viewer's headless view and its video export):
// scene per frame -> renderer -> read back -> frame writers, in frame order.
//
// On a software renderer one frame keeps the CPU busy only in part: the thread that records the frame's GL
// calls and reads it back waits while the frame is rasterised, and the rasteriser waits for the next frame.
// So a render can have helpers: renderers on threads of their own, each with its own GL display (Mesa's
// llvmpipe rasterises the contexts of one display one scene at a time), that take the next frame when they
// are free. The frames reach the writers in order, and a helper's image of a frame is the same as the caller's
// renderer's (a frame does not depend on the earlier ones, renderer.h). A renderer done with a frame before
// the one ahead of it is leaves it and draws on, up to frame_loop_max_ahead frames past the writers' next.
//
//   frame_helpers helpers;
//   helpers.start([] { return egl_context::create({.platform = "surfaceless"}); }, options, {}); // made meanwhile
//   renderer r(...);                                       // the caller's, on its own context
//   render_frames(r, frames, scene_at, writers, on_frame, &helpers);
#pragma once
#include "render/egl-context.h"
#include "render/renderer.h"

#include <atomic>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace mdmp::render {

// How far a renderer may draw past the frame the writers take next: enough that neither renderer waits for
// the other's slower frame, few enough that the frames in flight fit the writers' recycled buffers.
inline constexpr int frame_loop_max_ahead = 3;

class frame_writer;
struct frame_job;

class frame_helpers {
public:
    frame_helpers();
    ~frame_helpers(); // stops the helpers that are still waiting, joins them
    frame_helpers(const frame_helpers &) = delete;
    frame_helpers & operator=(const frame_helpers &) = delete;

    // Starts a helper thread: it makes its context (make_context, on that thread, current there) and a renderer
    // with `options` at once, then waits for render_frames, which runs prepare(renderer) on it before its first
    // frame (upload the body meshes the scenes refer to; throw if a handle differs from the caller's). A helper
    // whose context, renderer or prepare fails draws no frame: the others draw its share.
    void start(std::function<egl_context()> make_context, const renderer_options & options, std::function<void(renderer &)> prepare);
    int count() const { return int(helpers_.size()); }
    int frames_drawn() const { return drawn_.load(); } // by the helpers, in all

private:
    friend void render_frames(renderer &, int, const std::function<scene(int)> &, std::span<frame_writer * const>,
                              const std::function<void(int, int)> &, frame_helpers *);
    struct helper;
    void run(frame_job & job); // gives the job to every helper
    void wait(frame_job & job); // until every helper is done with it
    std::vector<std::unique_ptr<helper>> helpers_;
    std::atomic<int> drawn_{0};
};

// The EGL platform of a helper's display where the caller's context is on `main` ("" where there is none):
// a display of another platform is another llvmpipe screen, with a rasteriser of its own.
std::string helper_platform(const egl_context_info & main);

// Draws one scene and hands the pixels to every writer (the last one gets them without a copy).
void draw_to_writers(renderer & r, const scene & s, std::span<frame_writer * const> writers);

// Frames 0..frames-1 of scene_at, drawn (by r and the helpers) and handed to the writers in order; then
// finishes the writers. on_frame(done, total) runs after each frame is handed over, in order, on the thread
// that drew it. With helpers, scene_at is called from several threads at once and must be safe for that.
void render_frames(renderer & r, int frames, const std::function<scene(int frame)> & scene_at, std::span<frame_writer * const> writers,
                   const std::function<void(int done, int total)> & on_frame = {}, frame_helpers * helpers = nullptr);

} // namespace mdmp::render
