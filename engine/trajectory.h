// Trajectories of the observer and visibility along them (paper §3, Fig. 13).
//
// File format (the contract of `vantage track --trajectory` and `vantage viewshed --trajectory`,
// and what the app saves): plain text, one sample (one frame) per line,
//     scene    t x y        (2D)      t x y z   (3D)
//     terrain  t x y [height]          (x, y in the raster's georeferenced coordinates, as
//                                        `--observers`; height above the ground, optional)
// numbers separated by spaces or tabs (a comma between numbers is accepted too), times strictly
// increasing, all finite. Blank lines and lines whose first non-blank character is '#' are
// skipped. Errors are InputErrors "FILE:LINE: what was expected, got \"the text\"" (a wrong count
// of numbers, a non-number, NaN/inf, a time not greater than the previous line's), or
// "FILE: no samples" for a file with none; an unreadable file or a directory: "FILE: cannot open
// trajectory file: reason".
//
// Cumulative visibility (Fig. 13): per node, the min and max of psi over the samples:
//     hidden for all time      max psi <  0
//     visible at some time     max psi >= 0 and min psi < 0
//     visible for all time     min psi >= 0
// (the visibility of each sample's psi; the samples are the trajectory's frames, so a fast
// observer should be sampled finely enough). On terrain the count per cell of the samples that
// see it is cumulativeViewshed (engine/terrain.h) with the trajectory's positions as observers.
#pragma once

#include "engine/grid.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vantage {

template <int D>
struct TrajectorySample {
    double t = 0.0;
    typename Grid<D>::Vec position{0.0};
    int line = 0;  // 1-based line in the file (0: made in code)
};
template <int D>
using Trajectory = std::vector<TrajectorySample<D>>;

struct TerrainTrajectorySample {
    double t = 0.0;
    double x = 0.0, y = 0.0;
    std::optional<double> height;  // above the ground; none: the command's --observer-height
    int line = 0;
};

// Parsing: `name` is the file name used in the messages. D numbers after t exactly.
template <int D>
Trajectory<D> parseTrajectory(std::string_view text, const std::string& name);
template <int D>
Trajectory<D> readTrajectory(const std::string& path);
std::vector<TerrainTrajectorySample> parseTerrainTrajectory(std::string_view text, const std::string& name);
std::vector<TerrainTrajectorySample> readTerrainTrajectory(const std::string& path);

// Writing (the app's "save"): "t x y [z]" per line with %.17g (round-trips exactly), a first
// comment line "# t x y[ z]"; atomically (temp file, then rename: InputError naming the file on
// failure, nothing left behind). InputError ("trajectory") for an empty trajectory, non-finite
// numbers or times not increasing.
template <int D>
std::string formatTrajectory(const Trajectory<D>& trajectory);
template <int D>
void writeTrajectory(const Trajectory<D>& trajectory, const std::string& path);
// The terrain format: "t x y" per line, "t x y height" for the samples that have a height; the
// first comment line "# t x y [height]"; same checks and atomic write.
std::string formatTerrainTrajectory(const std::vector<TerrainTrajectorySample>& trajectory);
void writeTerrainTrajectory(const std::vector<TerrainTrajectorySample>& trajectory, const std::string& path);

// The position at time t: linear between the samples around t, the end samples outside
// [front.t, back.t]. Needs a non-empty trajectory (InputError "trajectory").
template <int D>
typename Grid<D>::Vec trajectoryPosition(const Trajectory<D>& trajectory, double t);
// The velocity at time t: that of the segment containing t (the first/last segment outside; zero
// for a single sample). At a sample time, the segment that starts there (the last one at the end).
template <int D>
typename Grid<D>::Vec trajectoryVelocity(const Trajectory<D>& trajectory, double t);

enum class TrajectoryClass : std::uint8_t { HiddenAlways = 0, VisibleSometimes = 1, VisibleAlways = 2 };
std::string_view trajectoryClassName(TrajectoryClass c);  // "hidden_always", "visible_sometimes", "visible_always"
inline TrajectoryClass classifyTrajectory(double psiMin, double psiMax) {
    if (psiMin >= 0.0) return TrajectoryClass::VisibleAlways;
    if (psiMax >= 0.0) return TrajectoryClass::VisibleSometimes;
    return TrajectoryClass::HiddenAlways;
}

// Accumulates the visibility of the nodes of a grid (and optionally of given points) over the
// samples of a trajectory: add() each sample's psi.
template <int D>
class CumulativeVisibility {
public:
    using Vec = typename Grid<D>::Vec;
    CumulativeVisibility() = default;
    // Starts over on `grid` (every node unvisited) with optional points (psi sampled there
    // multilinearly, Field::sample).
    void reset(const Grid<D>& grid, std::vector<Vec> points = {});
    // InputError ("psi") when psi is not on the grid of reset().
    void add(const Field<D>& psi);

    int samples() const { return samples_; }
    const Field<D>& psiMin() const { return min_; }  // +inf before the first add
    const Field<D>& psiMax() const { return max_; }  // -inf before the first add
    // Per node: how many samples saw it (psi >= 0).
    const std::vector<std::uint32_t>& visibleCount() const { return count_; }
    // Per node: TrajectoryClass as a float 0 / 1 / 2 (for the colour maps and volume writers).
    Field<D> classes() const;
    const std::vector<Vec>& points() const { return points_; }
    const std::vector<double>& pointMin() const { return pointMin_; }
    const std::vector<double>& pointMax() const { return pointMax_; }
    // Nodes per class (index: TrajectoryClass); all zero before the first add.
    std::array<std::size_t, 3> classCounts() const;

private:
    Field<D> min_, max_;
    std::vector<std::uint32_t> count_;
    std::vector<Vec> points_;
    std::vector<double> pointMin_, pointMax_;
    int samples_ = 0;
};

// Per terrain cell, from the counts of cumulativeViewshed over `samples` samples: 0 hidden
// always, `samples` visible always, else sometimes.
std::vector<TrajectoryClass> classifyCounts(const std::vector<std::uint32_t>& counts, std::uint32_t samples);

}  // namespace vantage
