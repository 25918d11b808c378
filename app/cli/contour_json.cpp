#include "app/cli/contour_json.h"

#include "engine/error.h"
#include "engine/io/atomic_file.h"  // checkOutputDirectory

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

namespace vantage::cli {

std::string lowerExtension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

double rounded(double v, int decimals) {
    if (decimals < 0 || !std::isfinite(v)) return v;
    const double s = std::pow(10.0, decimals);
    if (std::abs(v * s) >= 4.5e15) return v;
    const double r = std::round(v * s) / s;
    return r == 0.0 ? 0.0 : r;
}

void checkOutput(const char* option, const std::string& path) {
    try {
        checkOutputDirectory(path);
    } catch (const InputError& e) {
        throw InputError(std::string(option) + ": " + e.what(), option);
    }
}

}  // namespace vantage::cli
