// Threading for the sweeps (no global state: threads live for one call): thread counts, a fork-join
// runner, progress counters, and the scheduler of pipelined rows that the heightfield sweep runs
// on (RowChains).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <memory>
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

// Sleeping without lost wake-ups: a thread with nothing ready waits on one epoch counter that
// every progress bumps while anyone sleeps (a thread may wait for any of several rows, so waiting
// on one row's counter could miss the one that frees it). The sleeper announces itself and scans
// once more before sleeping; the publisher stores its progress, then checks for sleepers: with a
// seq_cst fence on both sides one of them sees the other, and a run without sleepers pays one
// fence per published chunk.
struct EpochWake {
    alignas(64) std::atomic<int> epoch{0};
    alignas(64) std::atomic<int> sleepers{0};

    void progressed() {
        std::atomic_thread_fence(std::memory_order_seq_cst);
        if (sleepers.load(std::memory_order_relaxed) > 0) {
            epoch.fetch_add(1, std::memory_order_release);
            epoch.notify_all();
        }
    }
    void sleep(int seen) {
        for (int spins = 0; spins < 2000; ++spins) {
            if (epoch.load(std::memory_order_acquire) != seen) return;
#if defined(__x86_64__) || defined(__i386__)
            _mm_pause();
#endif
        }
        epoch.wait(seen, std::memory_order_acquire);
    }
};

// N independent chains of rows, computed in chunks of positions by `threads` threads: row t of a
// chain (t = 1 .. rows) needs row t - 1 of the same chain done up to the end of the chunk it
// computes (and so every earlier row), and may be started only once row t - claimLag is complete
// (its storage is reused: a ring of rows). Positions of a row are 1 .. end - 1.
//
// Scheduling: a thread owns at most one row per chain and works on whichever of its rows is
// ready, claiming the next row of a chain when it owns none there. It stays on a chain while
// that chain has work ready for it: a row finished, it claims the next row at once (ready, as
// the row it depends on is the one it just finished), and it moves to the next chain only when
// blocked or the chain is exhausted. Thread tid starts on the (tid n / threads)-th of the n
// chains that have rows, so threads spread over them and, the chains being about equal, each
// sweeps its own without waiting on another thread or reading rows another core just wrote. (Before, a thread left a
// chain after every row, so two threads ended up interleaving their rows in every chain, each
// waiting chunk by chunk on the other's previous row: the 1-line terrain sweep on N48W125
// ran 5.1 ms on 2 threads against 5.7-5.9 on one; now 2.9-3.5 ms; issue 12.) The chains are
// independent, so a thread that would wait on a row held by a descheduled thread (cores shared
// with other processes) works elsewhere; it sleeps only when nothing it owns or can claim is
// ready (until anything progresses: EpochWake). The first unfinished row of a chain is always
// ready, so this cannot deadlock. The progress counters are kept between runs (no allocation
// per solve).
template <int N>
class RowChains {
public:
    struct Chain {
        int rows = 0;      // rows 1 .. rows; a chain with rows < 1 or end <= 1 is empty
        int end = 1;       // one past the last position of a row
        int claimLag = 1;  // row t may be claimed once row t - claimLag is complete
    };

    // kernel(tid, chain, t, u0, u1) computes positions [u0, u1) of row t of `chain`.
    template <class Kernel>
    void run(int threads, const std::array<Chain, N>& chains, int chunk, Kernel&& kernel) {
        int base[N] = {};  // progress_[base[q] + t - 1]: positions done on row t of chain q
        std::size_t nRows = 0;
        for (int q = 0; q < N; ++q) {
            base[q] = int(nRows);
            if (!empty(chains[q])) nRows += std::size_t(chains[q].rows);
        }
        // progress_[nRows + q]: the last row of chain q claimed (0: none yet).
        if (capacity_ < nRows + N) {
            progress_ = std::make_unique<ProgressCounter[]>(nRows + N);
            capacity_ = nRows + N;
        } else {
            for (std::size_t k = 0; k < nRows + N; ++k) progress_[k].value.store(0, std::memory_order_relaxed);
        }
        EpochWake wake;
        runThreads(threads, [&](int tid) {
            int ownRow[N] = {}, ownU0[N] = {};
            bool announced = false;
            // The chains that have rows, and the one this thread starts on: thread tid of T takes
            // the (tid nActive / T)-th, so the threads spread over the chains that have work.
            int active[N], nActive = 0;
            for (int q = 0; q < N; ++q)
                if (!empty(chains[q])) active[nActive++] = q;
            const int offset = nActive > 0 ? int((long(tid) * nActive / threads) % nActive) : 0;
            while (true) {
                const int epochSeen = wake.epoch.load(std::memory_order_acquire);
                bool worked = false, anyLeft = false;
                for (int k = 0; k < nActive; ++k) {
                    const int q = active[(k + offset) % nActive];
                    const Chain& c = chains[q];
                    // Stay on chain q while it has work ready: a row finished, claim the next one
                    // (ready: this thread just completed the row it depends on).
                    while (true) {
                        if (ownRow[q] == 0) {
                            std::atomic<int>& next = progress_[nRows + std::size_t(q)].value;
                            int claimed = next.load(std::memory_order_acquire);
                            const int t = claimed + 1;
                            if (t > c.rows) break;
                            anyLeft = true;
                            const int need = t - c.claimLag;
                            if (need >= 1 &&
                                progress_[std::size_t(base[q] + need - 1)].value.load(std::memory_order_acquire) < c.end)
                                break;
                            if (!next.compare_exchange_strong(claimed, t, std::memory_order_acq_rel)) break;
                            ownRow[q] = t;
                            ownU0[q] = 1;
                        }
                        anyLeft = true;
                        bool blocked = false;
                        while (ownRow[q] != 0) {
                            const int t = ownRow[q], u0 = ownU0[q];
                            const int u1 = std::min(c.end, u0 + chunk);
                            if (t > 1 &&
                                progress_[std::size_t(base[q] + t - 2)].value.load(std::memory_order_acquire) < u1) {
                                blocked = true;
                                break;
                            }
                            kernel(tid, q, t, u0, u1);
                            progress_[std::size_t(base[q] + t - 1)].value.store(u1, std::memory_order_release);
                            wake.progressed();
                            worked = true;
                            ownU0[q] = u1;
                            if (u1 == c.end) ownRow[q] = 0;
                        }
                        if (blocked) break;
                    }
                }
                if (!anyLeft) {
                    if (announced) wake.sleepers.fetch_sub(1, std::memory_order_relaxed);
                    break;
                }
                if (worked) {
                    if (announced) {
                        wake.sleepers.fetch_sub(1, std::memory_order_relaxed);
                        announced = false;
                    }
                    continue;
                }
                // Nothing ready: announce the sleep and scan once more (a row finished in
                // between is then seen), and only then sleep until anything progresses.
                if (!announced) {
                    wake.sleepers.fetch_add(1, std::memory_order_seq_cst);
                    std::atomic_thread_fence(std::memory_order_seq_cst);
                    announced = true;
                    continue;
                }
                wake.sleep(epochSeen);
                wake.sleepers.fetch_sub(1, std::memory_order_relaxed);
                announced = false;
            }
        });
    }

private:
    static bool empty(const Chain& c) { return c.rows < 1 || c.end <= 1; }

    std::unique_ptr<ProgressCounter[]> progress_;
    std::size_t capacity_ = 0;
};

}  // namespace vantage::parallel
