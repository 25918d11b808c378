#include "app/gui/terrain_worker.h"

#include "engine/error.h"

#include <cmath>
#include <exception>
#include <new>

namespace vantage::gui {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::string describe(const std::exception_ptr& e) {
    try {
        std::rethrow_exception(e);
    } catch (const std::bad_alloc&) {
        return "out of memory";
    } catch (const std::exception& ex) {
        return ex.what();
    } catch (...) {
        return "unknown error";
    }
}

}  // namespace

// One solve with the worker's ViewshedSolver (its scratch is reused), into a recycled frame when
// the UI has let go of one (its per-cell buffers are then reused too: no fresh memory, no page
// faults, while the observer is dragged over a big raster).
std::shared_ptr<TerrainFrame> TerrainWorker::solve(const TerrainModel& m, glm::ivec2 cell, const ViewshedOptions& o) {
    std::shared_ptr<TerrainFrame> f;
    for (auto& r : recent_)
        if (r && r.use_count() == 1) {
            f = r;
            break;
        }
    if (!f) f = std::make_shared<TerrainFrame>();
    auto t0 = Clock::now();
    solver_.solve(m.dem.field, cell, o, f->viewshed);
    f->solveMs = msSince(t0);
    f->cell = cell;
    f->options = o;
    recent_[recentNext_] = f;
    recentNext_ = (recentNext_ + 1) % recent_.size();
    return f;
}

glm::ivec2 centralValidCell(const Heightfield& f) {
    const double cx = 0.5 * (f.nx - 1), cy = 0.5 * (f.ny - 1);
    double best = -1.0;
    glm::ivec2 cell(-1);
    for (int r = 0; r < f.ny; ++r)
        for (int c = 0; c < f.nx; ++c) {
            if (!f.valid(c, r)) continue;
            double d = (c - cx) * (c - cx) + (r - cy) * (r - cy);
            if (best < 0.0 || d < best) best = d, cell = {c, r};
        }
    if (best < 0.0) throw InputError("the raster has no valid cell (all nodata)");
    return cell;
}

TerrainWorker::TerrainWorker(std::function<void()> onDone) : onDone_(std::move(onDone)), thread_([this] { loop(); }) {}

TerrainWorker::~TerrainWorker() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    work_.notify_all();
    thread_.join();
}

std::uint64_t TerrainWorker::requestLoad(std::function<Dem()> load, std::string source, std::optional<glm::ivec2> observer,
                                         const ViewshedOptions& options) {
    std::uint64_t id;
    {
        std::lock_guard lock(mutex_);
        id = nextId_++;
        pendingLoad_ = LoadJob{id, std::move(load), std::move(source), observer, options};
    }
    work_.notify_one();
    return id;
}

std::uint64_t TerrainWorker::requestFrame(std::uint64_t modelId, glm::ivec2 cell, const ViewshedOptions& options) {
    std::uint64_t id;
    {
        std::lock_guard lock(mutex_);
        id = nextId_++;
        pendingFrame_ = FrameJob{id, modelId, cell, options};
    }
    work_.notify_one();
    return id;
}

std::optional<TerrainLoadOutcome> TerrainWorker::takeLoad() {
    std::lock_guard lock(mutex_);
    auto out = std::move(loadDone_);
    loadDone_.reset();
    return out;
}

std::optional<TerrainFrameOutcome> TerrainWorker::takeFrame() {
    std::lock_guard lock(mutex_);
    auto out = std::move(frameDone_);
    frameDone_.reset();
    return out;
}

std::optional<TerrainLoadOutcome> TerrainWorker::waitLoad(std::uint64_t id, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    done_.wait_for(lock, timeout, [&] { return loadDone_ && loadDone_->id >= id; });
    if (!(loadDone_ && loadDone_->id >= id)) return std::nullopt;
    auto out = std::move(loadDone_);
    loadDone_.reset();
    return out;
}

std::optional<TerrainFrameOutcome> TerrainWorker::waitFrame(std::uint64_t id, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    done_.wait_for(lock, timeout, [&] { return (frameDone_ && frameDone_->id >= id) || latestFrameDone_ >= id; });
    if (!(frameDone_ && frameDone_->id >= id)) return std::nullopt;
    auto out = std::move(frameDone_);
    frameDone_.reset();
    return out;
}

bool TerrainWorker::busy(double* elapsedMs) const {
    std::lock_guard lock(mutex_);
    if (elapsedMs) *elapsedMs = busy_ ? msSince(jobStart_) : 0.0;
    return busy_;
}

std::uint64_t TerrainWorker::latestFrameDone() const {
    std::lock_guard lock(mutex_);
    return latestFrameDone_;
}

void TerrainWorker::loop() {
    std::unique_lock lock(mutex_);
    for (;;) {
        work_.wait(lock, [&] { return stop_ || pendingLoad_ || pendingFrame_; });
        if (stop_) return;
        busy_ = true;
        jobStart_ = Clock::now();
        if (pendingLoad_) {
            LoadJob job = std::move(*pendingLoad_);
            pendingLoad_.reset();
            lock.unlock();
            TerrainLoadOutcome out;
            out.id = job.id;
            try {
                auto t0 = Clock::now();
                auto m = std::make_shared<TerrainModel>();
                m->dem = job.load();
                m->source = job.source;
                const Heightfield& f = m->dem.field;
                TerrainMeshOptions mo;
                mo.stride = terrainStrideFor(f, kTerrainMeshCells);
                m->mesh = buildTerrainMesh(f, mo);
                m->range = heightRange(f);
                m->suggestedExaggeration = suggestedExaggeration(f);
                for (float z : f.z) m->validCells += std::isfinite(z) ? 1u : 0u;
                const glm::ivec2 cell = job.observer ? *job.observer : centralValidCell(f);
                m->buildMs = msSince(t0);
                out.first = solve(*m, cell, job.options);
                out.model = m;
                model_ = m;
                modelId_ = job.id;
            } catch (...) {
                out.error = describe(std::current_exception());
            }
            lock.lock();
            loadDone_ = std::move(out);
        } else {
            FrameJob job = *pendingFrame_;
            pendingFrame_.reset();
            std::shared_ptr<const TerrainModel> model = model_;
            const bool current = model && job.modelId == modelId_;
            lock.unlock();
            std::optional<TerrainFrameOutcome> out;
            if (current) {
                out.emplace();
                out->id = job.id;
                out->modelId = job.modelId;
                try {
                    out->frame = solve(*model, job.cell, job.options);
                } catch (...) {
                    out->error = describe(std::current_exception());
                }
            }
            lock.lock();
            if (out) frameDone_ = std::move(out);
            latestFrameDone_ = job.id;
        }
        busy_ = false;
        lock.unlock();
        done_.notify_all();
        if (onDone_) onDone_();
        lock.lock();
    }
}

}  // namespace vantage::gui
