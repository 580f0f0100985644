#include "render/frame-loop.h"

#include "render/egl-context.h"
#include "render/frame-writer.h"

#include <atomic>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

namespace mdmp::render {

// What the renderers of one render_frames call share: the frames, the next one to draw, the next one the
// writers take, the first error.
struct frame_job {
    int frames = 0;
    const std::function<scene(int)> * scene_at = nullptr;
    std::span<frame_writer * const> writers;
    const std::function<void(int, int)> * on_frame = nullptr;
    std::atomic<int> next{0};
    std::mutex mu;
    std::condition_variable changed;
    int turn = 0;      // the frame the writers take next
    std::map<int, std::vector<uint8_t>> ready; // drawn, waiting for their turn
    bool handing = false; // a renderer is handing frames over (one at a time keeps their order)
    int helping = 0;   // helpers still at work on the job
    bool failed = false;
    std::exception_ptr error;

    void fail_with(std::exception_ptr e) {
        {
            std::lock_guard<std::mutex> lk(mu);
            if (!failed) failed = true, error = e;
        }
        changed.notify_all();
    }
};

namespace {

// Gives the frame to every writer: copies for all but the last, which takes the buffer itself.
void hand_to_writers(std::vector<uint8_t> && rgba, std::span<frame_writer * const> writers) {
    for (size_t k = 0; k + 1 < writers.size(); ++k) {
        std::vector<uint8_t> copy = writers[k]->take_buffer();
        copy.assign(rgba.begin(), rgba.end());
        writers[k]->submit(std::move(copy));
    }
    if (!writers.empty()) writers.back()->submit(std::move(rgba));
}

// Draws a scene and reads it back into a buffer the writers are done with.
std::vector<uint8_t> draw_and_read(renderer & r, const scene & s, std::span<frame_writer * const> writers) {
    std::vector<uint8_t> rgba = writers.empty() ? std::vector<uint8_t>{} : writers.back()->take_buffer();
    r.draw(s);
    r.read_rgba(rgba);
    return rgba;
}

// Hands over the frame in turn and every one after it that is ready. The thread that finds the next frame
// in turn does it, with the lock let go while the writers take each; the other renderer goes on drawing.
void hand_over_ready(frame_job & job, std::unique_lock<std::mutex> & lk) {
    if (job.handing) return;
    job.handing = true;
    for (auto it = job.ready.find(job.turn); it != job.ready.end() && !job.failed; it = job.ready.find(job.turn)) {
        std::vector<uint8_t> rgba = std::move(it->second);
        job.ready.erase(it);
        const int f = job.turn;
        lk.unlock();
        hand_to_writers(std::move(rgba), job.writers);
        if (*job.on_frame) (*job.on_frame)(f + 1, job.frames);
        lk.lock();
        ++job.turn;
        job.changed.notify_all();
    }
    job.handing = false;
}

// One renderer's share: takes frames until none are left, leaves each for its turn; counts them in `drawn`.
void draw_frames(renderer & r, frame_job & job, std::atomic<int> * drawn = nullptr) {
    for (;;) {
        const int f = job.next.fetch_add(1);
        if (f >= job.frames) return;
        {
            std::unique_lock<std::mutex> lk(job.mu);
            job.changed.wait(lk, [&] { return f - job.turn <= frame_loop_max_ahead || job.failed; });
            if (job.failed) return;
        }
        std::vector<uint8_t> rgba = draw_and_read(r, (*job.scene_at)(f), job.writers);
        if (drawn) ++*drawn;
        std::unique_lock<std::mutex> lk(job.mu);
        if (job.failed) return;
        job.ready.emplace(f, std::move(rgba));
        hand_over_ready(job, lk);
    }
}

} // namespace

struct frame_helpers::helper {
    std::thread thread;
    std::mutex mu;
    std::condition_variable cv;
    frame_job * job = nullptr;
    bool stop = false;
    bool taken = false; // a helper draws for one render_frames call
};

frame_helpers::frame_helpers() = default;

frame_helpers::~frame_helpers() {
    for (auto & h : helpers_) {
        {
            std::lock_guard<std::mutex> lk(h->mu);
            h->stop = true;
        }
        h->cv.notify_all();
    }
    for (auto & h : helpers_) h->thread.join();
}

void frame_helpers::start(std::function<egl_context()> make_context, const renderer_options & options, std::function<void(renderer &)> prepare) {
    helpers_.push_back(std::make_unique<helper>());
    helper & h = *helpers_.back();
    h.thread = std::thread([&h, drawn = &drawn_, make_context = std::move(make_context), options, prepare = std::move(prepare)] {
        egl_context ctx;
        std::unique_ptr<renderer> r;
        try {
            ctx = make_context();
            r = std::make_unique<renderer>(ctx.caps(), egl_context::loader(), options);
        } catch (...) {
            r.reset(); // no helper: its share goes to the others
        }
        frame_job * job = nullptr;
        {
            std::unique_lock<std::mutex> lk(h.mu);
            h.cv.wait(lk, [&] { return h.job || h.stop; });
            job = h.stop ? nullptr : h.job;
        }
        if (!job) return;
        bool ready = r != nullptr;
        if (ready && prepare) try {
                prepare(*r);
            } catch (...) {
                ready = false;
            }
        if (ready) try {
                draw_frames(*r, *job, drawn);
            } catch (...) {
                job->fail_with(std::current_exception());
            }
        r.reset(); // its GL objects go while its context is current
        // Notified under the lock: once helping is 0 the caller may destroy the job, which it cannot before
        // this thread lets go of the mutex.
        std::lock_guard<std::mutex> lk(job->mu);
        --job->helping;
        job->changed.notify_all();
    });
}

void frame_helpers::run(frame_job & job) {
    job.helping = 0;
    for (auto & h : helpers_) {
        if (h->taken) continue;
        h->taken = true;
        ++job.helping;
        {
            std::lock_guard<std::mutex> lk(h->mu);
            h->job = &job;
        }
        h->cv.notify_all();
    }
}

void frame_helpers::wait(frame_job & job) {
    std::unique_lock<std::mutex> lk(job.mu);
    job.changed.wait(lk, [&] { return job.helping == 0; });
}

std::string helper_platform(const egl_context_info & main) {
    if (main.platform.rfind("device", 0) == 0) return "surfaceless";
    if (main.platform == "surfaceless") return "device";
    return "";
}

void draw_to_writers(renderer & r, const scene & s, std::span<frame_writer * const> writers) {
    hand_to_writers(draw_and_read(r, s, writers), writers);
}

void render_frames(renderer & r, int frames, const std::function<scene(int)> & scene_at, std::span<frame_writer * const> writers,
                   const std::function<void(int, int)> & on_frame, frame_helpers * helpers) {
    frame_job job;
    job.frames = frames;
    job.scene_at = &scene_at;
    job.writers = writers;
    job.on_frame = &on_frame;
    if (helpers) helpers->run(job);
    try {
        draw_frames(r, job);
    } catch (...) {
        job.fail_with(std::current_exception());
    }
    if (helpers) helpers->wait(job);
    if (job.error) std::rethrow_exception(job.error);
    for (frame_writer * w : writers) w->finish();
}

} // namespace mdmp::render
