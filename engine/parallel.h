// Small threading helpers shared by the sweeps (no global state: threads live for one call).
#pragma once

#include <atomic>
#include <thread>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace vantage::parallel {

// Threads to use for a request of `requested` (0: hardware concurrency).
inline int resolveThreads(int requested) {
    if (requested > 0) return requested;
    unsigned hc = std::thread::hardware_concurrency();
    return hc == 0 ? 1 : int(hc);
}

// Runs fn(tid) for tid = 0..threads-1, the caller being thread 0; returns when all are done.
template <class F>
void runThreads(int threads, F&& fn) {
    if (threads <= 1) {
        fn(0);
        return;
    }
    std::vector<std::jthread> pool;
    pool.reserve(threads - 1);
    for (int t = 1; t < threads; ++t) pool.emplace_back([&fn, t] { fn(t); });
    fn(0);
}

// A progress counter alone on its cache line: neighbouring counters are written by different
// threads, and sharing a line would bounce it between cores on every update.
struct alignas(64) ProgressCounter {
    std::atomic<int> value{0};
};

// Waits until counter >= value (acquire). Spins briefly (the producer is usually a row ahead),
// then sleeps on the counter (futex), so that a waiter never burns the time slice that the
// thread it waits for needs when the machine is oversubscribed.
inline void spinWaitAtLeast(const std::atomic<int>& counter, int value) {
    for (int spins = 0; spins < 2000; ++spins) {
        if (counter.load(std::memory_order_acquire) >= value) return;
#if defined(__x86_64__) || defined(__i386__)
        _mm_pause();
#endif
    }
    while (true) {
        int v = counter.load(std::memory_order_acquire);
        if (v >= value) return;
        counter.wait(v, std::memory_order_acquire);
    }
}

// Publishes progress (release) and wakes any sleeping waiter.
inline void publish(ProgressCounter& c, int value) {
    c.value.store(value, std::memory_order_release);
    c.value.notify_all();
}

}  // namespace vantage::parallel
