// Shared pieces of the `vantage` commands: scene/observer/resolution/method options, parsing of
// option values with messages that name the option, timing and error reporting.
#pragma once

#include "engine/grid.h"
#include "engine/io/scene.h"
#include "engine/visibility.h"

#include <glm/glm.hpp>

#include <chrono>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
}

namespace vantage::cli {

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
};

// Adds SCENE (positional; required or optional), --observer, --resolution and --method.
void addSceneOptions(CLI::App& cmd, SceneOptions& opts, bool sceneRequired);

// Where the observer came from, for messages: "--observer" or the scene's source name.
struct LoadedScene {
    Scene scene;
    std::string observerOrigin;
};

// Loads SCENE (or the default 3D scene when it is empty) and applies --observer/--resolution.
// Throws InputError naming the file or the option.
LoadedScene loadSceneWithOverrides(const SceneOptions& opts);

// "1,2.5,3" -> a vector of `dim` numbers; whitespace around numbers is allowed. Throws InputError
// "<option>: expected D comma-separated numbers ..." on a wrong count or a non-number.
glm::dvec3 parseVectorOption(std::string_view option, std::string_view text, int dim);
// "N" or "NX,NY[,NZ]" -> nodes per axis (each >= 2). Throws InputError naming the option.
glm::ivec3 parseResolutionOption(std::string_view option, std::string_view text, int dim);

// A whole string as a finite double (std::from_chars; no trailing junk). False otherwise.
bool parseNumber(std::string_view text, double& out);

// The fields of one line of a points/observers file: separated by spaces, tabs, '\r' and/or
// commas (empty fields are skipped).
std::vector<std::string_view> splitFields(std::string_view line);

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

// "(0.5, 0.25[, 1])" with up to 9 significant digits.
std::string formatPoint(const glm::dvec3& p, int dim);
// printf-style formatting into a std::string.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

// Prefixes an observer error from checkObserver with where the observer came from.
template <int D>
void checkObserverFrom(const Field<D>& phi, const typename Grid<D>::Vec& observer, const std::string& origin);
// For the exact method (no sampled phi): observer inside the grid and phi(observer) >= 0.
template <int D>
void checkObserverExact(const Grid<D>& grid, const Occluders<D>& occ, const typename Grid<D>::Vec& observer,
                        const std::string& origin);

// Warns on stderr when a grid needs several GiB of memory.
void warnIfHuge(std::size_t nodes, std::ostream& err);

using Clock = std::chrono::steady_clock;
inline double millisecondsSince(Clock::time_point t0, Clock::time_point t1 = Clock::now()) {
    return std::chrono::duration<double, std::milli>(t1 - t0).count();
}
// Peak resident set size of this process in MiB (getrusage ru_maxrss).
double peakRssMb();

}  // namespace vantage::cli
