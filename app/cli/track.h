// `vantage track SCENE --trajectory FILE --out FILE.json [--points FILE] [--recompute]
//                [--resolution N] [--method sweep|pde] [--threads T] [--visible-tolerance CELLS]
//                [--drift-tolerance CELLS] [--drift-check-every N]`
//
// Horizons and terminators along a trajectory of the observer (paper §3.2-3.6, issue #10;
// engine/tracking.h, engine/trajectory.h, engine/emergence.h). Scenes only (a raster's moving
// observer: `vantage viewshed DEM --trajectory FILE`).
//
// FILE (engine/trajectory.h): one frame per line, "t x y" (2D) or "t x y z" (3D), times strictly
// increasing; blank lines and # comments skipped. A bad line is an InputError "FILE:LINE: ...";
// so is an observer outside the domain or inside an occluder on some line ("FILE:LINE: observer
// ... is inside an occluder ..."): every line is checked before any work.
//
// Default (advection): a ContourTracker (engine/tracking.h) is started at the first line and
// advanced to each later one: hbar and psi~ move by their motion laws, the contours are cut from
// them, psi is swept at each frame; re-seeds from the static solve on drift (--drift-tolerance
// CELLS; 0: never), on speed (too many CFL sub-steps) and on emergence: the emergence times are
// estimated at the first frame (estimateEmergence with the velocity of the first trajectory
// segment, looking ahead over the whole trajectory) and the frame at or after an occluder's
// predicted time is re-seeded (cause "emergence"). The drift is measured against the static
// answer every --drift-check-every N frames (0: never). The defaults of both are TrackOptions'
// (engine/tracking.h; `vantage track --help` prints them).
// --recompute: the static answer at every frame (ContourSolver, engine/contours.h), nothing
// advected; the velocities are then the motion laws at the static points (the horizon law, and
// the terminator law with the generator taken as the horizon point whose ray from the observer
// is nearest the terminator's); drift 0 and no re-seeds.
//
// --out FILE.json:
//   {"command": "track", "scene", "dimension", "mode": "advect" | "recompute", "method",
//    "trajectory", "resolution", "h", "decimals", "visible_tolerance_cells",
//    "drift_tolerance_cells", "drift_check_every",
//    "emergence": [{"occluder": index into the scene's occluders, "time": t | null (not within
//                   the trajectory), "first_order_time": t | null, "clearance": g_k(t0)}]
//                 (every primitive hidden at the first frame; heightfields never listed),
//    "reinitializations": re-seeds after the start,
//    "reseeds": [{"frame", "t", "cause": "start" | "drift" | "speed" | "emergence" | "request",
//                 "drift_cells"}] (the start first),
//    "drift": {"max_horizon_cells", "max_terminator_cells"} (over the frames that measured it),
//    "frames": [one per trajectory line: {"frame", "line", "t", "observer",
//               "visible_horizons", "horizon_velocities", "visible_terminators",
//               "terminator_velocities", "counts": {"horizons", "terminators", "visible_horizons",
//               "visible_terminators"} (advect mode: "horizons" / "terminators" count the ones the
//               tracker follows, by default the visible side only), "reseeded", "cause": name | null,
//               "drift_cells": {"horizons", "terminators"} (null: not measured this frame),
//               "substeps", and in advect mode "band_nodes": {"hbar", "psi_tilde"},
//               "singular": {"horizon", "terminator"} (band nodes flagged), "tracker_ms": {"advect",
//               "generators", "psi", "extract", "check", "static", "total"} (TrackStats), "ms"}],
//    "timings_ms": {"phi", "emergence", "frames", "frame_mean", "frame_max", "total"}}
// Contours as `vantage contours` writes them: lists of polylines of points [x, y] / [x, y, z]
// (2D: each polyline one point), rounded to decimalsForSpacing(h); each velocity list has the
// same shape (one vector per point), 6 significant digits: the motion laws for the observer's
// velocity over the trajectory segment that ends at the frame (zero at the first frame), zero
// at the points the laws flag singular.
//
// --points FILE (the format of `vantage query --points`; "-": stdin): psi of each point sampled
// at every frame (CumulativeVisibility, engine/trajectory.h); stdout then holds one line per point,
// "psi_min psi_max" over the trajectory (%.9g; hidden for all time: psi_max < 0, visible for all
// time: psi_min >= 0), and nothing else. Without --points a summary goes to stdout.
//
// Errors (bad option, trajectory line, point, unwritable --out): InputError naming the option,
// FILE:LINE or file; --out is checked before any work and written atomically, so a failure
// leaves no file behind.
#pragma once

#include "app/cli/common.h"

#include <iosfwd>
#include <string>

namespace vantage::cli {

struct TrackCommandOptions {
    SceneOptions scene;  // scenePath, resolution, method (--observer is not an option: the trajectory's)
    std::string trajectory;
    std::string out;
    std::string points;
    bool recompute = false;
    std::string visibleTolerance;  // cells; empty: the engine's default (0.5)
    std::string driftTolerance;    // cells; empty: TrackOptions' default
    std::string driftCheckEvery;   // frames; empty: TrackOptions' default
    int threads = 0;
};

CLI::App* addTrackCommand(CLI::App& parent, TrackCommandOptions& opts);

// Runs the command; throws InputError on bad input (no output file, nothing on `out` then).
int runTrack(const TrackCommandOptions& opts, std::istream& in, std::ostream& out, std::ostream& err);

}  // namespace vantage::cli
