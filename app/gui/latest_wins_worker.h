// One engine thread for a view mode, so the UI thread never waits for a load or a solve.
//
// The worker has a few lanes, each a single request slot where the latest request wins: posting
// to a lane replaces the job waiting there (a drag posts one solve per frame; only the newest
// matters). Lanes are served in order, lane 0 first (a mode's load goes before its frames), one
// job at a time, by one thread. A job runs through the mode's job function
//
//     bool run(int lane, Job& job, Result& out)      (on the worker thread)
//
// which fills `out` and returns true, returns false to drop the job (it was made for a model
// that has since been replaced: no outcome), or throws (the outcome carries the error text, the
// mode keeps what it shows). For the lanes in `recycledLanes`, `out` is a Result of an earlier
// outcome that nobody holds any more (use_count() == 1), so steady-state solves reuse their
// buffers instead of allocating psi or a viewshed anew; other lanes get a fresh Result.
//
// The UI picks results up with take() (non-blocking, the newest only) or waits for a given
// request with wait() (the benchmark, `vantage render`, tests). Every finished or dropped job
// calls onDone on the worker thread (the viewer wakes its event loop with it).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace vantage::gui {

// The text shown for a failed job: the exception's message; out of memory named as such.
inline std::string describeJobError(const std::exception_ptr& e) {
    try {
        std::rethrow_exception(e);
    } catch (const std::bad_alloc&) {
        return "out of memory (try a smaller grid or raster)";
    } catch (const std::exception& ex) {
        return ex.what();
    } catch (...) {
        return "unknown error";
    }
}

template <class Job, class Result>
class LatestWinsWorker {
public:
    struct Outcome {
        std::uint64_t id = 0;  // request id (increasing over all lanes)
        int lane = 0;
        std::shared_ptr<const Result> result;  // null on failure
        std::string error;                     // empty on success
        double wallMs = 0.0;                   // the job function's wall time
    };
    struct Status {
        bool busy = false;       // a job of this lane is running
        double elapsedMs = 0.0;  // of that job
        std::uint64_t latestPosted = 0, latestDone = 0;  // ids (done includes dropped)
    };
    // What the worker holds, over all lanes (the soak benchmark watches that none grows): jobs
    // waiting in the slots (at most one per lane), outcomes not yet taken (at most one per lane),
    // and results kept for recycling (at most 4 per recycled lane).
    struct Queues {
        std::size_t pending = 0, outcomes = 0, pooled = 0;
    };
    using RunFn = std::function<bool(int lane, Job& job, Result& out)>;

    LatestWinsWorker(int lanes, std::vector<int> recycledLanes, RunFn run, std::function<void()> onDone = {})
        : lanes_(std::size_t(lanes)), run_(std::move(run)), onDone_(std::move(onDone)) {
        for (int l : recycledLanes) lanes_.at(std::size_t(l)).recycle = true;
        thread_ = std::thread([this] { loop(); });
    }
    ~LatestWinsWorker() {  // waits for the job in progress
        {
            std::lock_guard lock(mutex_);
            stop_ = true;
        }
        work_.notify_all();
        thread_.join();
    }
    LatestWinsWorker(const LatestWinsWorker&) = delete;
    LatestWinsWorker& operator=(const LatestWinsWorker&) = delete;

    std::uint64_t post(int lane, Job job) {
        std::uint64_t id;
        {
            std::lock_guard lock(mutex_);
            id = nextId_++;
            Lane& l = lanes_.at(std::size_t(lane));
            l.pending.emplace(Pending{id, std::move(job)});
            l.latestPosted = id;
        }
        work_.notify_one();
        return id;
    }

    std::optional<Outcome> take(int lane) {
        std::lock_guard lock(mutex_);
        Lane& l = lanes_.at(std::size_t(lane));
        std::optional<Outcome> out = std::move(l.done);
        l.done.reset();
        return out;
    }

    // Blocks until request `id` of `lane` (or a later one) has finished and returns its outcome;
    // nullopt on timeout, or when the job was dropped by the job function or replaced in its
    // slot by a later request that was then dropped (done(lane, id) is true in those cases).
    std::optional<Outcome> wait(int lane, std::uint64_t id, std::chrono::milliseconds timeout) {
        std::unique_lock lock(mutex_);
        Lane& l = lanes_.at(std::size_t(lane));
        done_.wait_for(lock, timeout, [&] { return (l.done && l.done->id >= id) || l.latestDone >= id; });
        if (!(l.done && l.done->id >= id)) return std::nullopt;
        std::optional<Outcome> out = std::move(l.done);
        l.done.reset();
        return out;
    }

    // True when request `id` of `lane` has finished or was dropped (its result may be waiting).
    bool done(int lane, std::uint64_t id) const {
        std::lock_guard lock(mutex_);
        return lanes_.at(std::size_t(lane)).latestDone >= id;
    }

    Status status(int lane) const {
        std::lock_guard lock(mutex_);
        const Lane& l = lanes_.at(std::size_t(lane));
        Status s;
        s.busy = running_ == lane;
        s.elapsedMs = s.busy ? msSinceStart() : 0.0;
        s.latestPosted = l.latestPosted;
        s.latestDone = l.latestDone;
        return s;
    }

    Queues queues() const {
        std::lock_guard lock(mutex_);
        Queues q;
        for (const Lane& l : lanes_) {
            q.pending += l.pending ? 1 : 0;
            q.outcomes += l.done ? 1 : 0;
        }
        q.pooled = pooled_;
        return q;
    }

private:
    struct Pending {
        std::uint64_t id;
        Job job;
    };
    struct Lane {
        std::optional<Pending> pending;
        std::optional<Outcome> done;
        std::uint64_t latestPosted = 0, latestDone = 0;
        bool recycle = false;
        std::vector<std::shared_ptr<Result>> pool;  // worker thread only
    };

    double msSinceStart() const {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - jobStart_).count();
    }

    std::shared_ptr<Result> freeResult(Lane& l) {
        if (!l.recycle) return std::make_shared<Result>();
        for (const auto& r : l.pool)
            if (r.use_count() == 1) return r;
        auto r = std::make_shared<Result>();
        if (l.pool.size() < 4) {
            l.pool.push_back(r);
            std::lock_guard lock(mutex_);  // (the pool itself is the worker's; its size is reported)
            ++pooled_;
        }
        return r;
    }

    void loop() {
        std::unique_lock lock(mutex_);
        for (;;) {
            Lane* next = nullptr;
            work_.wait(lock, [&] {
                if (stop_) return true;
                for (Lane& l : lanes_)
                    if (l.pending) return true;
                return false;
            });
            if (stop_) return;
            int lane = 0;
            for (; lane < int(lanes_.size()); ++lane)
                if (lanes_[std::size_t(lane)].pending) {
                    next = &lanes_[std::size_t(lane)];
                    break;
                }
            Pending p = std::move(*next->pending);
            next->pending.reset();
            running_ = lane;
            jobStart_ = std::chrono::steady_clock::now();
            lock.unlock();

            std::optional<Outcome> out(std::in_place);
            out->id = p.id;
            out->lane = lane;
            try {
                std::shared_ptr<Result> r = freeResult(*next);
                if (run_(lane, p.job, *r)) out->result = std::move(r);
                else out.reset();  // dropped
            } catch (...) {
                out->error = describeJobError(std::current_exception());
            }
            if (out) out->wallMs = msSinceStart();

            lock.lock();
            if (out) next->done = std::move(out);
            next->latestDone = p.id;
            running_ = -1;
            lock.unlock();
            done_.notify_all();
            if (onDone_) onDone_();
            lock.lock();
        }
    }

    mutable std::mutex mutex_;
    std::condition_variable work_, done_;
    std::vector<Lane> lanes_;
    std::uint64_t nextId_ = 1;
    int running_ = -1;
    std::chrono::steady_clock::time_point jobStart_{};
    bool stop_ = false;
    std::size_t pooled_ = 0;  // sum of the lanes' pool sizes
    RunFn run_;
    std::function<void()> onDone_;
    std::thread thread_;  // last: starts after everything above exists
};

}  // namespace vantage::gui
