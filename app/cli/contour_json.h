// Output helpers shared by the commands that write JSON (`vantage contours`, `vantage track`,
// the --stats of `vantage solve`): output-path checks named by their option, the extension of a path, numbers
// rounded to the grid's precision, points as JSON arrays, the stats' first keys.
#pragma once

#include "engine/grid.h"

#include <nlohmann/json.hpp>

#include <string>

namespace vantage::cli {

// The extension of `path`, lower case, with its dot ("" when none).
std::string lowerExtension(const std::string& path);

// v rounded to `decimals` decimals (decimals < 0: as it is); -0 written 0. Values too large for
// the scaled rounding to matter are kept.
double rounded(double v, int decimals);

// checkOutputDirectory (engine/io/atomic_file.h) with the InputError named by the option:
// "--out: <why>", field = option.
void checkOutput(const char* option, const std::string& path);

// A point as a JSON array of D numbers, each rounded to `decimals` decimals.
template <int D>
nlohmann::ordered_json pointJson(const typename Grid<D>::Vec& p, int decimals) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (int k = 0; k < D; ++k) a.push_back(rounded(p[k], decimals));
    return a;
}

// The first keys of a solve's --stats JSON, in this order: scene, dimension, method, threads,
// repeat, resolution, nodes, cells, h, domain_min, domain_max (solve, solve --observers, solve
// --method multilevel; each adds its observer and timings after them).
template <int D>
nlohmann::ordered_json solveStatsHeader(const std::string& source, const Grid<D>& grid, const std::string& method,
                                        int threads, int repeat) {
    nlohmann::ordered_json s;
    s["scene"] = source;
    s["dimension"] = D;
    s["method"] = method;
    s["threads"] = threads;
    s["repeat"] = repeat;
    s["resolution"] = nlohmann::ordered_json::array();
    for (int a = 0; a < D; ++a) s["resolution"].push_back(grid.n[a]);
    s["nodes"] = grid.count();
    s["cells"] = grid.count();
    s["h"] = pointJson<D>(grid.spacing, -1);
    s["domain_min"] = pointJson<D>(grid.origin, -1);
    s["domain_max"] = pointJson<D>(grid.maxCorner(), -1);
    return s;
}

}  // namespace vantage::cli
