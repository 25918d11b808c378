// Output helpers shared by the commands that write contours as JSON (`vantage contours`,
// `vantage track`): output-path checks named by their option, the extension of a path, numbers
// rounded to the grid's precision, points as JSON arrays.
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

}  // namespace vantage::cli
