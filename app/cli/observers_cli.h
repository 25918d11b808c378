// `--observers FILE` of `vantage solve` and `vantage query`: several observers at once
// (engine/multi_observer.h).
//
// The file has one observer per line, 2 or 3 numbers (the scene's dimension) separated by
// spaces, tabs or commas; blank lines and "#" comments are skipped (the points-file format of
// `vantage query`, read by the same reader). Errors name the file and the line:
//   obs.txt:3: expected 3 numbers (the scene is 3D), got 2 values: "0.1 0.2"
//   obs.txt:2: observer (0.5, 0.5, 0.5) is inside an occluder (phi = -0.14 < 0); move it into free space
//   obs.txt: no observers (expected one point per line, 3 numbers)
// Every observer is checked before any solve.
//
//   solve --observers FILE   writes the count field (per node, how many observers see it:
//                            psi_k >= 0) with --out, in the volume format of psi (field name
//                            "count"), and prints/records the fractions seen by all, by at least
//                            one and by none. Stats keys: those of solve (observer: the list of
//                            observers; hidden_fraction / hidden_nodes: seen by none; psi_min /
//                            psi_max: the count's range) plus observers (K), fraction_all,
//                            fraction_any, fraction_none, nodes_all, nodes_any, observer_ms (per
//                            observer, sweep + accumulation, of the best repeat); solve_ms is all
//                            observers together.
//   query --observers FILE   prints "all any count" per point: count = the observers whose psi,
//                            interpolated at the point as query does, is >= 0; all = 1 when
//                            count = K, any = 1 when count > 0 (0/1 as query's visible column).
//   gui / render --observers FILE   the same file in the viewer (applyViewerObservers): the first
//                            point is the current observer, the rest the other observers of the
//                            scene mode (app/gui/scene_mode.h).
#pragma once

#include "app/cli/common.h"
#include "app/cli/query.h"
#include "app/cli/solve.h"

#include <iosfwd>
#include <string>
#include <vector>

namespace CLI {
class Option;
}

namespace vantage::cli {

// Adds --observers to `cmd`, excluding --observer (which addSceneOptions added before).
CLI::Option* addObserversOption(CLI::App& cmd, std::string& path, const std::string& help);

// The observers of FILE (not "-": stdin is for query's points), every line parsed first.
std::vector<PointLine> readObserversFile(const std::string& path, int dim);

// `vantage gui SCENE --observers FILE` and `vantage render ... --observers FILE`: reads FILE for
// the loaded scene and checks every point before any window opens (the lines, the domain, the
// occluders' continuous phi; scenes grouped by scale have their phi on the grid only, so for them
// the viewer's check once the grid is sampled is the one), each error naming FILE:LINE. The first
// point becomes the scene's observer (ls.observerOrigin = "FILE:LINE", the grouping's origin
// with it, as --observer does); the others are returned for SceneMode::addObservers, which
// checks them again against the sampled phi. Refused for scenes that bend their rays (several
// observers follow straight rays, as in solve).
struct ViewerObservers {
    std::vector<glm::dvec3> others;    // the points after the first (2D: z = 0)
    std::vector<std::string> origins;  // "FILE:LINE" of each
};
ViewerObservers applyViewerObservers(LoadedScene& ls, const std::string& path);

// `vantage solve SCENE --observers FILE` (the options' other members as solve has them).
int runSolveObservers(const SolveOptions& opts, const LoadedScene& ls, VisibilityMethod method,
                      SteadyClock::time_point start, std::ostream& out);

// `vantage query SCENE --points P --observers FILE`: the text it prints (nothing printed on error).
std::string answerObservers(const LoadedScene& ls, VisibilityMethod method, const std::vector<PointLine>& points,
                            const std::string& pointsName, const std::string& observersPath);

}  // namespace vantage::cli
