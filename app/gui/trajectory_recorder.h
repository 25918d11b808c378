// The viewer's trajectory tools, GL-free (tests/app/test_trajectory_recorder.cpp): recording the
// observer's path with the frame clock, playing it back at real time (a speed factor, looping or
// not), saving and loading it in the `--trajectory` format (engine/trajectory.h), and the
// accumulation of the per-frame visibility into the three classes of the paper's Fig. 13
// (hidden for all time / visible at some time / visible for all time).
//
// Positions are what the file holds:
//   scene 2D   (x, y, 0)           saved "t x y"
//   scene 3D   (x, y, z)           saved "t x y z"
//   terrain    (X, Y, height)      X, Y georeferenced (as `viewshed --observers`), height above
//                                  the ground; saved "t X Y height"; a loaded line without a
//                                  height takes the viewer's observer height at the time of loading
// The trajectory_tool (app/gui/trajectory_tool.h) converts them to and from the mode's observer.
#pragma once

#include "engine/terrain.h"
#include "engine/trajectory.h"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace vantage::gui {

enum class TrajectoryKind { Scene2D, Scene3D, Terrain };

class TrajectoryRecorder {
public:
    enum class State { Idle, Recording, Playing };

    explicit TrajectoryRecorder(TrajectoryKind kind = TrajectoryKind::Scene3D) : kind_(kind) {}
    TrajectoryKind kind() const { return kind_; }
    // A new kind (another mode opened): the samples are dropped, the state is Idle.
    void setKind(TrajectoryKind kind);

    State state() const { return state_; }
    bool recording() const { return state_ == State::Recording; }
    bool playing() const { return state_ == State::Playing; }

    // ---- recording ----
    // Starts a new recording at the frame time `now` (seconds; the samples are timed from it).
    void startRecording(double now);
    void stopRecording();
    // One frame while recording: appends (now - start, p). A run of frames at the same position
    // keeps only its two ends (the last sample's time moves forward), so a pause is a pause in
    // the file and a still observer does not fill it. Frames not later than the last sample are
    // ignored. Nothing when not recording.
    void recordFrame(double now, const glm::dvec3& p);

    // ---- playback ----
    // Starts from the first sample at the frame time `now`; false (and Idle) without samples.
    bool startPlayback(double now);
    void stopPlayback();
    // One frame while playing: advances the playback time by (now - previous frame) * speed and
    // returns the position there (trajectoryPosition: linear between the samples). At the end it
    // wraps around when looping, else returns the last position and stops (finished() is then
    // true until the next start). nullopt when not playing.
    std::optional<glm::dvec3> playbackFrame(double now);
    double playbackTime() const { return playTime_; }  // trajectory time (samples' t)
    bool finished() const { return finished_; }
    int laps() const { return laps_; }  // completed loops
    double speed = 1.0;                 // playback speed factor (> 0)
    bool loop = false;

    // ---- the samples ----
    const Trajectory<3>& samples() const { return samples_; }
    // Replaces them (Idle); the kind is kept.
    void setSamples(Trajectory<3> samples);
    void clear() { setSamples({}); }
    double duration() const { return samples_.size() < 2 ? 0.0 : samples_.back().t - samples_.front().t; }

    // ---- files (the `--trajectory` format of engine/trajectory.h) ----
    // False on failure, with the message (naming the file) in error(); a failed save leaves the
    // file as it was, a failed load leaves the samples as they were.
    bool save(const std::string& path);
    // defaultHeight: terrain lines without a height.
    bool load(const std::string& path, double defaultHeight = 2.0);
    const std::string& error() const { return error_; }
    // Reads a file of `kind` into samples (throws InputError: FILE:LINE ...).
    static Trajectory<3> read(const std::string& path, TrajectoryKind kind, double defaultHeight);
    static std::string format(const Trajectory<3>& samples, TrajectoryKind kind);

private:
    TrajectoryKind kind_;
    State state_ = State::Idle;
    Trajectory<3> samples_;
    double recordStart_ = 0.0;
    bool stillRun_ = false;  // the last two samples are at the same position
    double playTime_ = 0.0, lastNow_ = 0.0;
    bool finished_ = false;
    int laps_ = 0;
    std::string error_;
};

// Per cell of a terrain: how many of the accumulated viewsheds see it (the running
// cumulativeViewshed of engine/terrain.h over the frames of a recording or playback).
class TerrainCumulative {
public:
    void reset() {
        counts_.clear();
        noData_.clear();
        samples_ = 0;
        nx_ = ny_ = 0;
    }
    // Adds one frame's viewshed (a different raster size starts over).
    void add(const Viewshed& v);
    std::uint32_t samples() const { return samples_; }
    int nx() const { return nx_; }
    int ny() const { return ny_; }
    const std::vector<std::uint32_t>& counts() const { return counts_; }
    // Per cell (row-major, row 0 first, as the viewshed): TrajectoryClass 0 / 1 / 2, or
    // kNoClass on nodata cells; empty before the first add.
    std::vector<std::uint8_t> classes() const;
    // Valid cells per class (index: TrajectoryClass).
    std::array<std::size_t, 3> classCounts() const;

private:
    std::vector<std::uint32_t> counts_;
    std::vector<std::uint8_t> noData_;
    std::uint32_t samples_ = 0;
    int nx_ = 0, ny_ = 0;
};

inline constexpr std::uint8_t kNoClass = 3;  // no class: nodata cell, inside an occluder

}  // namespace vantage::gui
