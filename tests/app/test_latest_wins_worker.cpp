// Tests of app/gui/latest_wins_worker.h: the latest request of a lane wins, lanes run in order,
// errors and drops are reported, results are recycled only when nobody holds them, every job
// wakes the UI, and destruction waits for the job in progress.
#include "app/gui/latest_wins_worker.h"

#include <doctest/doctest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

using namespace vantage::gui;
using namespace std::chrono_literals;

namespace {

// A job function that records what ran, can be held at a gate, and does what the job says.
struct Recorder {
    std::mutex m;
    std::condition_variable cv;
    bool open = true, entered = false;
    std::vector<int> ran;  // job values, in order

    void close() {
        std::lock_guard l(m);
        open = false;
        entered = false;
    }
    void release() {
        {
            std::lock_guard l(m);
            open = true;
        }
        cv.notify_all();
    }
    void waitEntered() {
        std::unique_lock l(m);
        cv.wait_for(l, 10s, [&] { return entered; });
    }
    bool run(int job, int& out) {
        std::unique_lock l(m);
        entered = true;
        cv.notify_all();
        cv.wait(l, [&] { return open; });
        ran.push_back(job);
        if (job == -1) throw std::runtime_error("boom");
        if (job == -2) throw std::bad_alloc();
        if (job == -3) return false;  // dropped
        out = job * 10;
        return true;
    }
};

using Worker = LatestWinsWorker<int, int>;

}  // namespace

TEST_CASE("latest wins per lane, lane 0 first, one job at a time") {
    Recorder rec;
    std::atomic<int> wakes{0};
    Worker w(2, {}, [&](int, int& job, int& out) { return rec.run(job, out); }, [&] { ++wakes; });

    rec.close();
    w.post(1, 1);  // starts at once and is held at the gate
    rec.waitEntered();
    w.post(1, 2);  // replaced by 3 before it runs
    const std::uint64_t id3 = w.post(1, 3);
    const std::uint64_t id4 = w.post(0, 4);  // lane 0 runs before lane 1's 3
    CHECK(w.status(1).busy);
    CHECK(w.status(1).elapsedMs >= 0.0);
    CHECK_FALSE(w.status(0).busy);
    rec.release();

    auto o3 = w.wait(1, id3, 10s);
    REQUIRE(o3);
    CHECK(o3->id == id3);
    CHECK(o3->lane == 1);
    REQUIRE(o3->result);
    CHECK(*o3->result == 30);
    CHECK(o3->error.empty());
    auto o4 = w.wait(0, id4, 10s);
    REQUIRE(o4);
    CHECK(*o4->result == 40);
    CHECK(rec.ran == std::vector<int>{1, 4, 3});  // 2 never ran
    CHECK(w.status(1).latestDone == id3);
    CHECK(w.status(1).latestPosted == id3);
    CHECK_FALSE(w.take(1));  // taken by wait
    // onDone runs on the worker after the outcome is published, so the last wake may come just
    // after wait() returns: give it a moment, then there must be one per job that ran.
    for (int i = 0; i < 1000 && wakes.load() < 3; ++i) std::this_thread::sleep_for(10ms);
    CHECK(wakes.load() == 3);
}

TEST_CASE("take returns the newest outcome once, errors and drops are reported") {
    Recorder rec;
    Worker w(1, {}, [&](int, int& job, int& out) { return rec.run(job, out); });
    const std::uint64_t a = w.post(0, -1);
    auto oa = w.wait(0, a, 10s);
    REQUIRE(oa);
    CHECK_FALSE(oa->result);
    CHECK(oa->error == "boom");

    const std::uint64_t b = w.post(0, -2);
    auto ob = w.wait(0, b, 10s);
    REQUIRE(ob);
    CHECK(ob->error.find("out of memory") == 0);

    const std::uint64_t c = w.post(0, -3);  // dropped by the job function: no outcome
    CHECK_FALSE(w.wait(0, c, 10s));
    CHECK(w.done(0, c));

    const std::uint64_t d = w.post(0, 7);
    REQUIRE(w.wait(0, d, 10s));  // (consumes it)
    const std::uint64_t e = w.post(0, 8);
    while (!w.done(0, e)) std::this_thread::sleep_for(1ms);
    auto oe = w.take(0);
    REQUIRE(oe);
    CHECK(*oe->result == 80);
    CHECK_FALSE(w.take(0));  // once
    CHECK_FALSE(w.wait(0, e + 100, 20ms));  // a request that does not exist times out
}

TEST_CASE("recycled lanes reuse a result nobody holds, never one still held") {
    std::vector<const int*> seen;
    Worker w(2, {1}, [&](int, int& job, int& out) {
        seen.push_back(&out);
        out = job;
        return true;
    });
    auto run = [&](int lane, int v) {
        auto o = w.wait(lane, w.post(lane, v), 10s);
        REQUIRE(o);
        return o->result;
    };
    std::shared_ptr<const int> held = run(1, 1);
    std::shared_ptr<const int> second = run(1, 2);
    CHECK(second.get() != held.get());  // the first is still held by the UI
    CHECK(*held == 1);                  // and was not overwritten
    second.reset();
    std::shared_ptr<const int> third = run(1, 3);
    CHECK(third.get() == seen[1]);  // the released one is reused
    CHECK(*third == 3);
    // Lane 0 is not recycled: always a fresh result.
    std::shared_ptr<const int> l0 = run(0, 4);
    l0.reset();
    std::shared_ptr<const int> l0b = run(0, 5);
    CHECK(seen.size() == 5);
    CHECK(*l0b == 5);
}

TEST_CASE("destruction waits for the job in progress and drops the waiting ones") {
    Recorder rec;
    std::thread opener;
    {
        Worker w(2, {}, [&](int, int& job, int& out) { return rec.run(job, out); });
        rec.close();
        w.post(1, 1);
        rec.waitEntered();
        w.post(1, 2);
        opener = std::thread([&] {
            std::this_thread::sleep_for(50ms);
            rec.release();
        });
    }  // joins: 1 finishes; 2 may or may not have started, but nothing crashes or hangs
    opener.join();
    CHECK(rec.ran.size() >= 1);
    CHECK(rec.ran[0] == 1);
}
