// Shared pieces of the `vantage` commands: scene/observer/resolution/method options, the lines of
// points/observers files, observer checks that say where the observer came from, exit codes and
// error reporting. (Parsing of option values: app/common/lists.h.)
#pragma once

#include "app/common/format.h"
#include "app/common/lists.h"
#include "engine/error.h"
#include "engine/format.h"
#include "engine/grid.h"
#include "engine/io/scene.h"
#include "engine/terrain.h"
#include "engine/timing.h"
#include "engine/visibility.h"

#include <glm/glm.hpp>

#include <functional>
#include <initializer_list>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
}

namespace vantage {
struct Dem;  // engine/io/raster_io.h
}

namespace vantage::cli {

// The shared parsers and formatters (app/common/lists.h, app/common/format.h; points and numbers
// at a grid's precision: engine/format.h), by their short names in the commands.
using common::format;
using common::parseCellOption;
using common::parseNumber;
using common::parseNumberList;
using common::parseNumberOption;
using common::parsePairOption;
using common::parseResolutionOption;
using common::parseVectorOption;
using common::splitFields;

// Exit codes of every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInputError = 1;  // bad scene, observer, points, output path, ...
inline constexpr int kExitUsage = 2;       // unknown option, missing argument (CLI11 errors)

// Prefix of every error line on stderr.
inline constexpr std::string_view kErrorPrefix = "vantage: error: ";
inline constexpr std::string_view kWarningPrefix = "vantage: warning: ";

// Options every scene-based command shares.
struct SceneOptions {
    std::string scenePath;   // empty: the embedded default scene (where the command allows it)
    std::string observer;    // "X,Y[,Z]"; empty: the scene's
    std::string resolution;  // "N" (all axes) or "NX,NY[,NZ]"; empty: the scene's
    std::string method = "sweep";
    std::string groupScale;  // --group-scale S; empty: the scene's (engine/grouping.h)
    int sweepCells = 0;      // --sweep-cells K (solve, query); 0: not given (kDefaultSweepCells)
};

// Adds SCENE (positional; required or optional), --observer, --resolution and --method.
void addSceneOptions(CLI::App& cmd, SceneOptions& opts, bool sceneRequired);

// solve's and query's K when --sweep-cells is not given (issue 12: the K that meets max |psi -
// psi_exact| <= 2h at 1025^2 and 256^3 within 3x the time of K = 1; docs/visibility.md). The
// engine's SweepOptions default, which the viewer's per-frame solves use, stays the paper's K = 1
// (kDefaultSweepCells).
inline constexpr int kCliDefaultSweepCells = 8;

// Adds --sweep-cells K (SweepOptions::sweepCells, 1 .. kMaxSweepCells) to solve and query.
void addSweepCellsOption(CLI::App& cmd, SceneOptions& opts);
// The sweep's cells: the option's K; when it was not given, kCliDefaultSweepCells for the
// straight-ray sweep of one observer and 1 for everything else. InputError
// "--sweep-cells: ..." when it was given for what does not run the straight-ray sweep (method
// pde, exact or multilevel, several observers, a scene with bent rays).
int sweepCellsFor(const SceneOptions& opts, bool straightSweep);

// The first lines of a solve's summary: "scene ... (ND, K occluders)" and "grid NX x NY = N
// nodes, h = ..." (solve, solve --observers, solve --method multilevel).
template <int D>
std::string sceneSummaryLines(const Scene& scene, const Grid<D>& grid, std::size_t occluders);

// Where the observer came from, for messages: "--observer" or the scene's source name.
struct LoadedScene {
    Scene scene;
    std::string observerOrigin;
};

// Loads SCENE (or the default 3D scene when it is empty) and applies --observer/--resolution.
// Throws InputError naming the file or the option.
LoadedScene loadSceneWithOverrides(const SceneOptions& opts);

// One data line of a points/observers file, as forEachDataLine hands it over.
struct DataLine {
    std::vector<std::string_view> fields;  // splitFields of the line without its comment
    const std::string& text;               // the whole line, for messages
    std::size_t number;                    // 1-based
    std::string where;                     // "NAME:LINE: ", the prefix of an error message
};
// Reads `in` to the end, line by line; '#' starts a comment, lines without fields are skipped,
// fn gets every other line. Throws InputError "NAME: read error" when the stream fails.
void forEachDataLine(std::istream& in, const std::string& name, const std::function<void(const DataLine&)>& fn);

// Prefixes an observer error from checkObserver with where the observer came from.
template <int D>
void checkObserverFrom(const Field<D>& phi, const typename Grid<D>::Vec& observer, const std::string& origin);
// For the exact method (no sampled phi): observer inside the grid and phi(observer) >= 0.
template <int D>
void checkObserverExact(const Grid<D>& grid, const Occluders<D>& occ, const typename Grid<D>::Vec& observer,
                        const std::string& origin);

// An engine option error (checkOptions: InputError::field is the option's member name) in the
// command's terms: "<--option>: <reason>", the option found in `names` ({member, option} pairs),
// field = the option. An error about no option in `names` is rethrown as it is.
struct OptionName {
    std::string_view member, option;
};
[[noreturn]] void rethrowWithOptionName(const InputError& e, std::initializer_list<OptionName> names);
// checkOptions (engine/terrain.h) with the errors named by the options of `viewshed` and `gui`
// ("--observer-height", "--target-height", "--max-distance", "--curvature-coefficient",
// "--sweep-lines", "--threads").
void checkViewshedOptions(const ViewshedOptions& options);

// A raster observer (viewshed, contours): the engine's observer-cell check (inside, on data), the
// message prefixed with where the observer came from ("--observer-cell 3,4") and the raster.
void checkObserverCellFor(const Dem& dem, glm::ivec2 cell, const std::string& where);
// The cell holding the georeferenced point (X, Y) of `dem`, checked as above; InputError
// "<where>: ..." when it lies outside the raster or on nodata.
glm::ivec2 observerFromXY(const Dem& dem, double x, double y, const std::string& where);

// Warns on stderr when a grid needs several GiB of memory.
void warnIfHuge(std::size_t nodes, std::ostream& err);

// Peak resident set size of this process in MiB (getrusage ru_maxrss).
double peakRssMb();

}  // namespace vantage::cli
