// `vantage query SCENE --points FILE [--observer X,Y[,Z]] [--resolution N] [--method M]`
//
// Prints, for each point of FILE (or stdin for "-"), one line "psi visible": psi at the point and
// visible = 1 when psi >= 0, else 0. Methods sweep and pde solve psi on the scene's grid and
// interpolate it at the point (bilinear in 2D, trilinear in 3D, Field::sample); method exact
// evaluates psi at the point itself, min of the analytic phi over the segment observer-point
// (no grid). The points file has one point per line, 2 or 3 numbers (the scene's dimension)
// separated by spaces, tabs or commas; blank lines and "#" comments are skipped (and produce no
// output line). Any other malformed line, or a point outside the domain, is an error naming the
// line; errors print nothing on stdout (all output is written at the end).
//
// With --observers FILE (instead of --observer): one line "all any count" per point, over the
// observers of FILE (app/cli/observers_cli.h).
#pragma once

#include "app/cli/common.h"

#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace vantage::cli {

struct QueryOptions {
    SceneOptions scene;
    std::string points;  // file name, or "-" for stdin
    std::string observers;  // --observers FILE: "all any count" per point (app/cli/observers_cli.h)
    int levels = 0;  // --levels K of --method multilevel (app/cli/multilevel_cli.h); 0: from the grid
};

CLI::App* addQueryCommand(CLI::App& parent, QueryOptions& opts);

// One point of a points file and its 1-based line.
struct PointLine {
    glm::dvec3 p{0.0};
    std::size_t line = 0;
};
// The points of a points file as this command reads them (the format above; the first `dim`
// components of p are set): "-" reads `in` (named <stdin> in messages). Every line is parsed
// first: InputError "FILE:LINE: ..." for a malformed one, naming FILE when it cannot be opened or
// is a directory. `vantage track --points` reads its points with it, and solve/query
// --observers their observers (kind "observers": the word in the messages about the file).
std::vector<PointLine> readPointsFile(const std::string& path, std::istream& in, int dim,
                                      std::string_view kind = "points");

// Runs the command; throws InputError on bad input (nothing written to `out` then).
int runQuery(const QueryOptions& opts, std::istream& in, std::ostream& out, std::ostream& err);

}  // namespace vantage::cli
