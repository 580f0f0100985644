#include "engine/core/thread-pool.h"

#include <chrono>
#include <immintrin.h>

namespace mdmp {

thread_pool::thread_pool(int n_threads) {
    if (n_threads <= 0) n_threads = int(std::max(1u, std::thread::hardware_concurrency()));
    n_threads_ = n_threads;
    for (int i = 1; i < n_threads_; ++i) threads_.emplace_back([this, i] { worker(i); });
}

thread_pool::~thread_pool() {
    stop_.store(true);
    generation_.fetch_add(1);
    generation_.notify_all();
    for (auto & t : threads_) t.join();
}

void thread_pool::work(int thread) {
    for (;;) {
        const int task = next_task_.fetch_add(1, std::memory_order_relaxed);
        if (task >= n_tasks_) break;
        (*fn_)(task, thread);
    }
    pending_.fetch_sub(1, std::memory_order_acq_rel);
}

void thread_pool::worker(int index) {
    uint32_t seen = 0;
    for (;;) {
        // Spin for a short while: the forward pass issues parallel regions microseconds apart.
        auto t0 = std::chrono::steady_clock::now();
        uint32_t g;
        for (int i = 0;; ++i) {
            g = generation_.load(std::memory_order_acquire);
            if (g != seen) break;
            _mm_pause();
            if ((i & 255) == 255 && std::chrono::steady_clock::now() - t0 > std::chrono::microseconds(300)) {
                generation_.wait(seen, std::memory_order_acquire);
                t0 = std::chrono::steady_clock::now();
            }
        }
        seen = g;
        if (stop_.load()) return;
        work(index);
    }
}

void thread_pool::run(int n_tasks, function_ref<void(int, int)> fn) {
    if (n_tasks <= 0) return;
    if (n_threads_ == 1 || n_tasks == 1) {
        for (int t = 0; t < n_tasks; ++t) fn(t, 0);
        return;
    }
    fn_ = &fn;
    n_tasks_ = n_tasks;
    next_task_.store(0, std::memory_order_relaxed);
    pending_.store(n_threads_, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
    generation_.notify_all();
    work(0);
    while (pending_.load(std::memory_order_acquire) != 0) _mm_pause();
    fn_ = nullptr;
}

void thread_pool::parallel_for(int64_t n, int64_t grain, function_ref<void(int64_t, int64_t, int)> fn) {
    if (n <= 0) return;
    if (grain < 1) grain = 1;
    int64_t chunks = std::min<int64_t>(n_threads_, (n + grain - 1) / grain);
    if (chunks <= 1) {
        fn(0, n, 0);
        return;
    }
    run(int(chunks), [&](int task, int thread) {
        const int64_t b = n * task / chunks, e = n * (task + 1) / chunks;
        fn(b, e, thread);
    });
}

} // namespace mdmp
