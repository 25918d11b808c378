// Small helpers shared by engine/io/raster_io.cpp, geotiff.cpp and the GDAL module
// (gdal/gdal_backend.cpp), which is a separate binary and so cannot call into the engine.
#pragma once

#include "engine/error.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

namespace vantage::raster_util {

inline std::string lowerExtension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

inline std::string fmtDouble(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

inline double determinant(const double gt[6]) { return gt[1] * gt[5] - gt[2] * gt[4]; }

inline void checkGeoTransform(const std::string& path, const double gt[6]) {
    for (int k = 0; k < 6; ++k)
        if (!std::isfinite(gt[k])) throw InputError(path + ": the geotransform has a non-finite coefficient");
    if (determinant(gt) == 0.0)
        throw InputError(path + ": degenerate geotransform (zero pixel size): [" + fmtDouble(gt[0]) + ", " +
                         fmtDouble(gt[1]) + ", " + fmtDouble(gt[2]) + ", " + fmtDouble(gt[3]) + ", " +
                         fmtDouble(gt[4]) + ", " + fmtDouble(gt[5]) + "]");
}

// Vertical unit -> metres, from a band's unit type ("" or "m" -> 1).
inline double verticalUnitToMetres(std::string u) {
    std::transform(u.begin(), u.end(), u.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (u == "ft" || u == "foot" || u == "feet" || u == "international foot") return 0.3048;
    if (u == "us-ft" || u == "us survey foot" || u == "ftus") return 1200.0 / 3937.0;
    return 1.0;
}

}  // namespace vantage::raster_util
