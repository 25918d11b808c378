// engine/parallel.h: RowChains, the pipelined scheduler of the terrain sweep's quadrants and the
// 3D sweep's octant groups. Whatever the thread count and however the threads interleave, every
// position of every row of every chain is computed exactly once, in order along the row, and a
// chunk runs only when the row before it is done up to the chunk's end and (its first chunk) the
// row claimLag back is complete: the properties the kernels' ring buffers rely on.
#include "engine/parallel.h"

#include <doctest/doctest.h>

#include <array>
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

using namespace vantage;

namespace {

template <int N>
struct Recorder {
    std::array<parallel::RowChains<4>::Chain, N> chains{};
    // done[q][t]: positions done on row t of chain q (1 + the last done; 1 = none).
    std::array<std::unique_ptr<std::atomic<int>[]>, N> done;
    std::atomic<int> violations{0}, calls{0};
    std::atomic<long> cells{0};
    std::vector<std::atomic<int>> byThread;

    explicit Recorder(const std::array<parallel::RowChains<4>::Chain, N>& c, int threads) : chains(c), byThread(8) {
        for (int q = 0; q < N; ++q) {
            const int rows = std::max(chains[q].rows, 0);
            done[q] = std::make_unique<std::atomic<int>[]>(std::size_t(rows) + 1);
            for (int t = 0; t <= rows; ++t) done[q][t].store(1);
        }
        (void)threads;
    }

    void kernel(int tid, int q, int t, int u0, int u1) {
        const auto& c = chains[q];
        bool ok = q >= 0 && q < N && t >= 1 && t <= c.rows && u0 >= 1 && u0 < u1 && u1 <= c.end;
        if (ok) {
            ok = done[q][t].load(std::memory_order_acquire) == u0;  // in order along its row, once
            if (t > 1) ok = ok && done[q][t - 1].load(std::memory_order_acquire) >= u1;  // the row before
            if (u0 == 1 && t - c.claimLag >= 1)
                ok = ok && done[q][t - c.claimLag].load(std::memory_order_acquire) == c.end;  // its ring slot free
        }
        if (!ok) violations.fetch_add(1);
        calls.fetch_add(1);
        cells.fetch_add(u1 - u0);
        if (tid >= 0 && tid < int(byThread.size())) byThread[std::size_t(tid)].fetch_add(1);
        if (ok) done[q][t].store(u1, std::memory_order_release);
    }

    long expectedCells() const {
        long n = 0;
        for (const auto& c : chains)
            if (c.rows >= 1 && c.end > 1) n += long(c.rows) * long(c.end - 1);
        return n;
    }
    bool allComplete() const {
        for (int q = 0; q < N; ++q)
            for (int t = 1; t <= chains[q].rows; ++t)
                if (chains[q].end > 1 && done[q][t].load() != chains[q].end) return false;
        return true;
    }
};

void runCase(const std::array<parallel::RowChains<4>::Chain, 4>& chains, int chunk, const std::string& what) {
    parallel::RowChains<4> scheduler;  // reused across thread counts: its counters are reset per run
    for (int threads : {1, 2, 3, 5}) {
        for (int rep = 0; rep < 3; ++rep) {
            Recorder<4> rec(chains, threads);
            scheduler.run(threads, chains, chunk,
                          [&](int tid, int q, int t, int u0, int u1) { rec.kernel(tid, q, t, u0, u1); });
            INFO(what, ", threads ", threads, ", repeat ", rep);
            CHECK(rec.violations.load() == 0);
            CHECK(rec.cells.load() == rec.expectedCells());
            CHECK(rec.allComplete());
            int used = 0;
            for (int k = 0; k < 8; ++k) used += rec.byThread[std::size_t(k)].load() > 0;
            CHECK(used <= threads);
        }
    }
}

}  // namespace

TEST_CASE("RowChains computes every chunk once, after the row before it and the ring slot's row") {
    using C = parallel::RowChains<4>::Chain;
    runCase({C{40, 300, 3}, C{40, 300, 3}, C{40, 300, 3}, C{40, 300, 3}}, 64, "four equal chains");
    runCase({C{90, 1000, 2}, C{3, 17, 1}, C{0, 50, 1}, C{25, 2, 1}}, 64, "unequal chains, one empty, one of one position");
    runCase({C{60, 129, 1}, C{60, 129, 1}, C{1, 1, 1}, C{60, 129, 60}}, 16, "claim lag 1 (a row waits for the one before it)");
    runCase({C{200, 40, 4}, C{0, 0, 1}, C{0, 0, 1}, C{0, 0, 1}}, 8, "one chain alone (the K-line sweep's)");
}

TEST_CASE("RowChains with more threads than ready work finishes (no deadlock) and does it all") {
    using C = parallel::RowChains<4>::Chain;
    parallel::RowChains<4> scheduler;
    const std::array<C, 4> chains{C{5, 3, 1}, C{0, 0, 1}, C{0, 0, 1}, C{0, 0, 1}};
    Recorder<4> rec(chains, 8);
    scheduler.run(8, chains, 1, [&](int tid, int q, int t, int u0, int u1) { rec.kernel(tid, q, t, u0, u1); });
    CHECK(rec.violations.load() == 0);
    CHECK(rec.cells.load() == 5 * 2);
    CHECK(rec.allComplete());
}
