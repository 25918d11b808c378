// `vantage solve [SCENE] [--observer X,Y[,Z]] [--resolution N] [--method M] [--threads T]
//                [--levels K] (method multilevel: app/cli/multilevel_cli.h)
//                [--repeat K] [--out FILE.vtk|FILE.raw] [--stats FILE.json]`
//
// Solves psi on the scene's grid (the built-in city scene when SCENE is omitted), prints a short
// summary on stdout, and optionally writes psi (.vtk, or .raw + .json side header; see
// engine/io/volume_io.h) and a statistics JSON. solve_ms is the solve alone (VisibilitySolver::
// solve, or exactVisibility for method exact), best of K repeats, timed with steady_clock.
// Output paths are checked before the solve; files are written atomically (temp + rename), so a
// failure leaves none behind.
//
// Stats keys: scene, dimension, method, threads, repeat, resolution, nodes, cells (= nodes: the
// number of psi values solved), h, domain_min, domain_max, observer, occluders, solve_ms,
// solve_ms_all, phi_ms, write_ms, total_ms, hidden_fraction, hidden_nodes, psi_min, psi_max,
// peak_rss_mb, out.
//
// --observers FILE (instead of --observer): several observers at once; --out writes the count
// field (observers seeing each node) in the same volume format, and the stats add observers,
// fraction_all, fraction_any, fraction_none (app/cli/observers_cli.h).
#pragma once

#include "app/cli/common.h"

#include <iosfwd>
#include <string>

namespace vantage::cli {

struct SolveOptions {
    SceneOptions scene;
    int threads = 0;  // 0: all hardware threads
    int repeat = 1;
    std::string out;    // .vtk or .raw; empty: no volume output
    std::string stats;  // stats JSON; empty: none
    std::string observers;  // --observers FILE: several observers, the count field (app/cli/observers_cli.h)
    int levels = 0;  // --levels K of --method multilevel (app/cli/multilevel_cli.h); 0: from the grid
};

CLI::App* addSolveCommand(CLI::App& parent, SolveOptions& opts);

// Runs the command; throws InputError on bad input (no output files then).
int runSolve(const SolveOptions& opts, std::ostream& out, std::ostream& err);

}  // namespace vantage::cli
