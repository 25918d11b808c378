// `--method multilevel [--levels K]` of `vantage solve` and `vantage query`: the multi-resolution
// algorithm of §2.3-2.4 (engine/multilevel.h). Scenes of balls, boxes and heightfields (no meshes).
//
//   solve   solves the hierarchy; --out FILE.vtk writes the classification on a coarse grid (every
//           2^s-th node, at most 256 per axis) as VTK legacy STRUCTURED_POINTS with the point
//           fields "class" (1 visible, -1 hidden), "psi" (the finest level's psi, NaN where the
//           finest level did not solve the node) and "level" (the finest level that solved it);
//           --stats adds levels, error_factor, nodes_touched, stored_values, classification_stride
//           and level_stats (per level: level, stride, nodes_per_axis, tiles, nodes_touched,
//           cells_visible, cells_hidden, cells_inconclusive) to the keys of solve. solve_ms is the
//           whole hierarchy, phi included (phi is evaluated on demand, phi_ms is 0);
//           hidden_fraction and hidden_nodes count the nodes of the classification grid.
//   query   prints "psi visible" per point, psi from the finest level that covers the point.
//
// --levels K: 0 (default) chooses K from the grid (the coarsest grid keeps at least 16 cells on
// its shortest axis); 1 is the single-level sweep; at most floor(log2(cells)) + 1.
#pragma once

#include "app/cli/common.h"
#include "app/cli/query.h"
#include "app/cli/solve.h"

#include <iosfwd>
#include <string>
#include <vector>

namespace vantage::cli {

// True for "multilevel".
bool isMultilevelMethod(const std::string& method);

// Lets --method of `cmd` (added by addSceneOptions) take "multilevel" too, and adds --levels.
void addMultilevelOptions(CLI::App& cmd, int& levels);

// InputError "--levels: ..." when --levels is given without --method multilevel or is negative.
void checkLevelsOption(const std::string& method, int levels);

// `solve --method multilevel` after the common checks (output paths, --threads, --repeat).
int runSolveMultilevel(const SolveOptions& opts, const LoadedScene& ls, SteadyClock::time_point start,
                       std::ostream& out);

// `query --method multilevel`: the "psi visible" lines.
std::string answerMultilevel(const LoadedScene& ls, int levels, const std::vector<PointLine>& points,
                             const std::string& pointsName);

}  // namespace vantage::cli
