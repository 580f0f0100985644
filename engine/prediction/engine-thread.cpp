#include "engine/prediction/engine-thread.h"

namespace mdmp {

bool prediction_job::snapshot(int & step, std::vector<float> & x0_xyz) const {
    std::lock_guard<std::mutex> lock(snap_mutex_);
    if (snap_step_ < 0) return false;
    step = snap_step_;
    x0_xyz = snap_;
    return true;
}

prediction_results prediction_job::wait() { return future_.get(); }

engine_thread::engine_thread(int compute_threads) : compute_threads_(compute_threads), thread_([this] { loop(); }) {}

engine_thread::~engine_thread() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
        for (auto & q : queue_) q.job->cancel();
        if (running_) running_->cancel();
    }
    cv_.notify_all();
    thread_.join();
}

std::shared_ptr<prediction_job> engine_thread::submit(std::shared_ptr<const mdmp_model> model, prediction_request req, bool want_snapshots,
                                                      std::function<void(const prediction_progress &)> on_progress) {
    auto job = std::make_shared<prediction_job>();
    {
        std::lock_guard<std::mutex> lock(mutex_);
        queue_.push_back({std::move(model), std::move(req), want_snapshots, std::move(on_progress), job});
    }
    cv_.notify_all();
    return job;
}

void engine_thread::loop() {
    thread_pool pool(compute_threads_); // owned by this thread: compute never runs on the caller's
    for (;;) {
        queued q;
        {
            std::unique_lock<std::mutex> lock(mutex_);
            cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
            if (queue_.empty()) return; // stop requested and nothing left
            q = std::move(queue_.front());
            queue_.pop_front();
            running_ = q.job;
        }
        prediction_job & job = *q.job;
        try {
            if (job.cancelled_) throw sample_cancelled();
            prediction_callbacks cb;
            cb.want_x0 = q.want_snapshots;
            cb.on_step = [&](const prediction_progress & p) {
                job.steps_ = p.steps;
                job.step_ = p.step + 1;
                if (p.x0_xyz) {
                    std::lock_guard<std::mutex> lock(job.snap_mutex_);
                    job.snap_ = *p.x0_xyz;
                    job.snap_step_ = p.step;
                }
                if (q.on_progress) q.on_progress(p);
                return !job.cancelled_;
            };
            prediction_results r = run_prediction(*q.model, pool, q.req, cb);
            job.finished_ = true; // before the promise: a waiter that wakes sees the job finished
            job.promise_.set_value(std::move(r));
        } catch (...) {
            job.finished_ = true;
            job.promise_.set_exception(std::current_exception());
        }
        std::lock_guard<std::mutex> lock(mutex_);
        running_.reset();
    }
}

} // namespace mdmp
