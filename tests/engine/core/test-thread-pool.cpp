// The engine's fork-join pool: every task runs exactly once, chunks cover [0, n) without overlap.
#include "engine/core/thread-pool.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

using namespace mdmp;

TEST(ThreadPool, RunsEveryTaskOnce) {
    thread_pool pool(2);
    for (int rep = 0; rep < 200; ++rep) {
        std::vector<std::atomic<int>> hits(37);
        pool.run(37, [&](int task, int thread) {
            EXPECT_LT(thread, 2);
            hits[size_t(task)]++;
        });
        for (auto & h : hits) ASSERT_EQ(h.load(), 1);
    }
    int64_t total = 0;
    std::atomic<int64_t> sum{0};
    pool.parallel_for(1000, 10, [&](int64_t b, int64_t e, int) {
        int64_t s = 0;
        for (int64_t i = b; i < e; ++i) s += i;
        sum += s;
    });
    for (int i = 0; i < 1000; ++i) total += i;
    EXPECT_EQ(sum.load(), total);
}

TEST(ThreadPool, ParallelForCoversTheRangeInContiguousChunks) {
    thread_pool pool(3);
    EXPECT_EQ(pool.size(), 3);
    for (auto [n, grain] : {std::pair<int64_t, int64_t>{1000, 10}, {7, 1}, {5, 100}, {2, 1}, {1, 0}}) {
        std::mutex mu;
        std::vector<std::pair<int64_t, int64_t>> chunks;
        std::vector<int> hits(size_t(n), 0);
        pool.parallel_for(n, grain, [&](int64_t b, int64_t e, int thread) {
            EXPECT_LT(thread, 3);
            std::lock_guard<std::mutex> lock(mu);
            chunks.push_back({b, e});
            for (int64_t i = b; i < e; ++i) hits[size_t(i)]++;
        });
        for (int h : hits) ASSERT_EQ(h, 1) << "n " << n << ", grain " << grain;
        // At most size() chunks, each at least `grain` long unless the range is shorter; no empty chunk.
        EXPECT_LE(chunks.size(), 3u);
        EXPECT_EQ(chunks.size(), size_t(std::min<int64_t>(3, (n + std::max<int64_t>(grain, 1) - 1) / std::max<int64_t>(grain, 1))));
        std::sort(chunks.begin(), chunks.end());
        EXPECT_EQ(chunks.front().first, 0);
        EXPECT_EQ(chunks.back().second, n);
        for (size_t k = 0; k < chunks.size(); ++k) {
            EXPECT_LT(chunks[k].first, chunks[k].second);
            if (k > 0) {
                EXPECT_EQ(chunks[k].first, chunks[k - 1].second);
            }
        }
    }
    int calls = 0;
    pool.parallel_for(0, 1, [&](int64_t, int64_t, int) { ++calls; });
    EXPECT_EQ(calls, 0) << "an empty range calls nothing";
}

TEST(ThreadPool, EveryWorkerTakesPartAndTheCallerIsThreadZero) {
    thread_pool one(1);
    std::thread::id seen;
    one.run(4, [&](int, int thread) {
        EXPECT_EQ(thread, 0);
        seen = std::this_thread::get_id();
    });
    EXPECT_EQ(seen, std::this_thread::get_id()) << "a pool of one runs on the caller";

    thread_pool pool(2);
    // A task that waits for the other: both threads must run a task at the same time.
    std::atomic<int> arrived{0};
    std::atomic<bool> both{false};
    pool.run(2, [&](int, int) {
        arrived++;
        for (int spin = 0; spin < 20000000 && arrived.load() < 2; ++spin) std::this_thread::yield();
        if (arrived.load() == 2) both = true;
    });
    EXPECT_TRUE(both.load()) << "the two tasks did not run concurrently";
}
