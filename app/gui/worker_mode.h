// What the scene and terrain modes share: a LatestWinsWorker with a load lane (0) and a frame
// lane (1), and the bookkeeping of what was posted and what has been applied. A mode derives
// from WorkerMode<Job, Result>, posts with postLoad / postFrame, and applies outcomes in apply();
// the ViewMode calls about loading, waiting and staleness are answered here once.
#pragma once

#include "app/gui/latest_wins_worker.h"
#include "app/gui/view_mode.h"
#include "engine/timing.h"

#include <algorithm>
#include <memory>
#include <string>

namespace vantage::gui {

inline constexpr int kLoadLane = 0, kFrameLane = 1;

template <class Job, class Result>
class WorkerMode : public ViewMode {
public:
    using Worker = LatestWinsWorker<Job, Result>;
    using Outcome = typename Worker::Outcome;

    std::string source() const override { return source_; }
    const std::string& loadError() const override { return loadError_; }
    const std::string& observerStatus() const override { return observerStatus_; }
    const std::string& engineError() const override { return engineError_; }
    double loadingMs() const override { return ready() || !loadError_.empty() ? 0.0 : msSince(loadStart_); }
    bool busy() const override { return (!ready() && loadError_.empty()) || stale(); }
    bool stale() const override { return postedId_ > appliedId_; }
    double solvingMs() const override { return worker_->status(kFrameLane).elapsedMs; }
    double expectedMs() const override { return host_.history ? host_.history->last(Stage::Engine) : 0.0; }
    // What the mode's worker holds (the soak benchmark checks that it stays bounded).
    typename Worker::Queues workerQueues() const { return worker_->queues(); }

    void poll(FrameSample& sample) override {
        if (auto o = worker_->take(kLoadLane)) apply(*o, sample);
        if (auto o = worker_->take(kFrameLane)) apply(*o, sample);
        // A frame the worker dropped (made for a model since replaced) leaves nothing to apply.
        if (stale() && worker_->done(kFrameLane, postedId_)) {
            if (auto o = worker_->take(kFrameLane)) apply(*o, sample);
            else appliedId_ = postedId_;
        }
    }

    bool waitLoaded(std::chrono::milliseconds timeout) override {
        if (ready() || !loadError_.empty()) return true;
        auto o = worker_->wait(kLoadLane, loadId_, timeout);
        if (!o) return false;
        FrameSample sample;
        apply(*o, sample);
        return true;
    }

    bool waitFrame(std::chrono::milliseconds timeout, FrameSample& sample) override {
        if (!stale()) return true;
        if (auto o = worker_->wait(kFrameLane, postedId_, timeout)) {
            apply(*o, sample);
            return true;
        }
        if (worker_->done(kFrameLane, postedId_)) {  // dropped
            appliedId_ = postedId_;
            return true;
        }
        return false;
    }

protected:
    WorkerMode(std::string source, ModeHost host, std::unique_ptr<Worker> worker)
        : source_(std::move(source)), host_(host), loadStart_(SteadyClock::now()), worker_(std::move(worker)) {}

    // Applies an outcome of either lane (o.lane); called on the UI thread only.
    virtual void apply(const Outcome& o, FrameSample& sample) = 0;

    void postLoad(Job job) { loadId_ = worker_->post(kLoadLane, std::move(job)); }
    void postFrame(Job job) { postedId_ = worker_->post(kFrameLane, std::move(job)); }
    // An outcome is the newest applied so far (false: an older one that arrived late).
    bool advance(const Outcome& o) {
        if (o.lane == kFrameLane && o.id < appliedId_) return false;
        appliedId_ = std::max(appliedId_, o.id);
        return true;
    }
    // "source: message" (the message already naming the source is left as it is).
    void failLoad(const std::string& source, const std::string& error) {
        std::string msg = error.empty() ? "unknown error" : error;
        if (msg.find(source) == std::string::npos) msg = source + ": " + msg;
        loadError_ = msg;
    }

    std::string source_;  // what is shown: a file, or "the default terrain"
    ModeHost host_;
    std::string loadError_;
    std::string observerStatus_;  // why the last observer move was refused (empty: accepted)
    std::string engineError_;     // the last solve's error (empty: it succeeded)

private:
    SteadyClock::time_point loadStart_;
    std::uint64_t loadId_ = 0, postedId_ = 0, appliedId_ = 0;

protected:
    // (Destroyed after the derived mode's members: the worker's thread touches none of them, its
    // job state is its own.)
    std::unique_ptr<Worker> worker_;
};

}  // namespace vantage::gui
