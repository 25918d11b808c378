#include "app/gui/trajectory_recorder.h"

#include "engine/error.h"
#include "engine/io/atomic_file.h"

#include <cmath>
#include <utility>

namespace vantage::gui {

void TrajectoryRecorder::setKind(TrajectoryKind kind) {
    kind_ = kind;
    setSamples({});
}

void TrajectoryRecorder::setSamples(Trajectory<3> samples) {
    samples_ = std::move(samples);
    state_ = State::Idle;
    stillRun_ = false;
    finished_ = false;
    laps_ = 0;
    playTime_ = samples_.empty() ? 0.0 : samples_.front().t;
}

// ---- recording ---------------------------------------------------------------------------------

void TrajectoryRecorder::startRecording(double now) {
    setSamples({});
    state_ = State::Recording;
    recordStart_ = now;
    error_.clear();
}

void TrajectoryRecorder::stopRecording() {
    if (state_ == State::Recording) state_ = State::Idle;
}

void TrajectoryRecorder::recordFrame(double now, const glm::dvec3& p) {
    if (state_ != State::Recording) return;
    bool finite = std::isfinite(now);
    for (int a = 0; a < 3; ++a) finite = finite && std::isfinite(p[a]);
    if (!finite) return;
    const double t = now - recordStart_;
    if (!samples_.empty() && !(t > samples_.back().t)) return;
    if (!samples_.empty() && samples_.back().position == p) {
        // Standing still: the first repeat is a new sample (the run's end), later ones move it.
        if (stillRun_) {
            samples_.back().t = t;
            return;
        }
        stillRun_ = true;
    } else {
        stillRun_ = false;
    }
    TrajectorySample<3> s;
    s.t = t;
    s.position = p;
    samples_.push_back(s);
}

// ---- playback ----------------------------------------------------------------------------------

bool TrajectoryRecorder::startPlayback(double now) {
    finished_ = false;
    laps_ = 0;
    if (samples_.empty()) {
        state_ = State::Idle;
        return false;
    }
    state_ = State::Playing;
    playTime_ = samples_.front().t;
    lastNow_ = now;
    return true;
}

void TrajectoryRecorder::stopPlayback() {
    if (state_ == State::Playing) state_ = State::Idle;
}

std::optional<glm::dvec3> TrajectoryRecorder::playbackFrame(double now) {
    if (state_ != State::Playing || samples_.empty()) return std::nullopt;
    const double dt = std::max(0.0, now - lastNow_);
    lastNow_ = now;
    const double s = std::isfinite(speed) && speed > 0.0 ? speed : 1.0;
    playTime_ += dt * s;
    const double t0 = samples_.front().t, t1 = samples_.back().t, d = t1 - t0;
    if (playTime_ > t1) {
        if (loop && d > 0.0) {
            const double over = playTime_ - t0;
            laps_ += int(std::floor(over / d));
            playTime_ = t0 + std::fmod(over, d);
        } else {
            playTime_ = t1;
            state_ = State::Idle;
            finished_ = true;
        }
    }
    return trajectoryPosition(samples_, playTime_);
}

// ---- files -------------------------------------------------------------------------------------

std::string TrajectoryRecorder::format(const Trajectory<3>& samples, TrajectoryKind kind) {
    switch (kind) {
    case TrajectoryKind::Scene3D: return formatTrajectory<3>(samples);
    case TrajectoryKind::Scene2D: {
        Trajectory<2> t;
        t.reserve(samples.size());
        for (const auto& s : samples) t.push_back({s.t, {s.position.x, s.position.y}, s.line});
        return formatTrajectory<2>(t);
    }
    case TrajectoryKind::Terrain: {
        std::vector<TerrainTrajectorySample> t;
        t.reserve(samples.size());
        for (const auto& s : samples) t.push_back({s.t, s.position.x, s.position.y, s.position.z, s.line});
        return formatTerrainTrajectory(t);
    }
    }
    return {};
}

Trajectory<3> TrajectoryRecorder::read(const std::string& path, TrajectoryKind kind, double defaultHeight) {
    Trajectory<3> out;
    switch (kind) {
    case TrajectoryKind::Scene3D: out = readTrajectory<3>(path); break;
    case TrajectoryKind::Scene2D:
        for (const auto& s : readTrajectory<2>(path)) out.push_back({s.t, {s.position.x, s.position.y, 0.0}, s.line});
        break;
    case TrajectoryKind::Terrain:
        for (const auto& s : readTerrainTrajectory(path))
            out.push_back({s.t, {s.x, s.y, s.height.value_or(defaultHeight)}, s.line});
        break;
    }
    return out;
}

bool TrajectoryRecorder::save(const std::string& path) {
    try {
        if (path.empty()) throw InputError("no file name to save the trajectory to");
        writeFileAtomic(path, format(samples_, kind_));
        error_.clear();
        return true;
    } catch (const std::exception& e) {
        error_ = e.what();
        if (error_.find(path) == std::string::npos && !path.empty()) error_ = path + ": " + error_;
        return false;
    }
}

bool TrajectoryRecorder::load(const std::string& path, double defaultHeight) {
    try {
        if (path.empty()) throw InputError("no file name to load a trajectory from");
        setSamples(read(path, kind_, defaultHeight));
        error_.clear();
        return true;
    } catch (const std::exception& e) {
        error_ = e.what();
        return false;
    }
}

// ---- terrain accumulation ----------------------------------------------------------------------

void TerrainCumulative::add(const Viewshed& v) {
    const std::size_t n = std::size_t(v.nx) * std::size_t(v.ny);
    if (v.state.size() != n || n == 0) return;
    if (v.nx != nx_ || v.ny != ny_ || counts_.size() != n) {
        counts_.assign(n, 0u);
        noData_.assign(n, 0u);
        samples_ = 0;
        nx_ = v.nx;
        ny_ = v.ny;
    }
    for (std::size_t i = 0; i < n; ++i) {
        const CellState s = v.state[i];
        counts_[i] += s == CellState::Visible ? 1u : 0u;
        noData_[i] = s == CellState::NoData ? 1u : 0u;
    }
    ++samples_;
}

std::vector<std::uint8_t> TerrainCumulative::classes() const {
    if (samples_ == 0) return {};
    const std::vector<TrajectoryClass> c = classifyCounts(counts_, samples_);
    std::vector<std::uint8_t> out(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) out[i] = noData_[i] ? kNoClass : std::uint8_t(c[i]);
    return out;
}

std::array<std::size_t, 3> TerrainCumulative::classCounts() const {
    std::array<std::size_t, 3> n{0, 0, 0};
    for (std::uint8_t c : classes())
        if (c < 3) ++n[c];
    return n;
}

}  // namespace vantage::gui
