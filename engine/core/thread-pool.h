// One fork-join pool for the whole engine. GEMMs run single-threaded OpenBLAS calls on each worker,
// so no second pool competes for the cores. Idle workers spin briefly, then sleep.
#pragma once
#include <atomic>
#include <cstdint>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace mdmp {

// Non-owning callable reference: no allocation per parallel region.
template <typename Sig> class function_ref;
template <typename R, typename... A>
class function_ref<R(A...)> {
public:
    template <typename F, typename = std::enable_if_t<!std::is_same_v<std::decay_t<F>, function_ref>>>
    function_ref(F && f) noexcept
        : obj_(const_cast<void *>(static_cast<const void *>(&f))),
          call_([](void * o, A... a) -> R { return (*static_cast<std::remove_reference_t<F> *>(o))(std::forward<A>(a)...); }) {}
    R operator()(A... a) const { return call_(obj_, std::forward<A>(a)...); }

private:
    void * obj_;
    R (*call_)(void *, A...);
};

class thread_pool {
public:
    // n_threads counts the calling thread; 0 = hardware concurrency.
    explicit thread_pool(int n_threads = 0);
    ~thread_pool();
    thread_pool(const thread_pool &) = delete;
    thread_pool & operator=(const thread_pool &) = delete;

    int size() const { return n_threads_; }

    // Runs fn(task, thread) for task in [0, n_tasks); the caller takes part. Tasks must not throw.
    void run(int n_tasks, function_ref<void(int, int)> fn);

    // Splits [0, n) into at most size() contiguous chunks of at least `grain` items: fn(begin, end, thread).
    void parallel_for(int64_t n, int64_t grain, function_ref<void(int64_t, int64_t, int)> fn);

private:
    void worker(int index);
    void work(int thread);

    int n_threads_ = 1;
    std::vector<std::thread> threads_;
    std::atomic<uint32_t> generation_{0};
    std::atomic<int> next_task_{0};
    std::atomic<int> pending_{0};
    std::atomic<bool> stop_{false};
    int n_tasks_ = 0;
    function_ref<void(int, int)> * fn_ = nullptr;
};

} // namespace mdmp
