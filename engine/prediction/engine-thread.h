// The engine on its own thread: submit prediction jobs, watch progress and x̂0 snapshots as they are
// computed, cancel, and collect results (or the job's exception) from any thread.
#pragma once
#include "engine/prediction/prediction.h"
#include "engine/core/thread-pool.h"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <thread>

namespace mdmp {

class prediction_job {
public:
    void cancel() { cancelled_ = true; }
    bool cancelled() const { return cancelled_; }
    bool finished() const { return finished_; }
    int step() const { return step_; }   // steps completed
    int steps() const { return steps_; } // T, once started
    // Copies the latest x̂0 snapshot (positions [R, N, 22, 3]); false when none yet or not requested.
    bool snapshot(int & step, std::vector<float> & x0_xyz) const;
    // Blocks until the job ends; returns the results or rethrows its error (sample_cancelled if cancelled).
    prediction_results wait();

private:
    friend class engine_thread;
    std::atomic<bool> cancelled_{false}, finished_{false};
    std::atomic<int> step_{0}, steps_{0};
    mutable std::mutex snap_mutex_;
    int snap_step_ = -1;
    std::vector<float> snap_;
    std::promise<prediction_results> promise_;
    std::future<prediction_results> future_ = promise_.get_future();
};

class engine_thread {
public:
    explicit engine_thread(int compute_threads = 0);
    ~engine_thread(); // cancels queued and running jobs, then joins
    engine_thread(const engine_thread &) = delete;
    engine_thread & operator=(const engine_thread &) = delete;

    // Jobs run one after another in submission order. on_progress runs on the engine thread.
    std::shared_ptr<prediction_job> submit(std::shared_ptr<const mdmp_model> model, prediction_request req, bool want_snapshots = false,
                                           std::function<void(const prediction_progress &)> on_progress = {});

private:
    struct queued {
        std::shared_ptr<const mdmp_model> model;
        prediction_request req;
        bool want_snapshots;
        std::function<void(const prediction_progress &)> on_progress;
        std::shared_ptr<prediction_job> job;
    };
    void loop();

    int compute_threads_;
    std::mutex mutex_;
    std::condition_variable cv_;
    std::deque<queued> queue_;
    std::shared_ptr<prediction_job> running_;
    bool stop_ = false;
    std::thread thread_;
};

} // namespace mdmp
