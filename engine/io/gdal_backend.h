// The GDAL side of engine/io/raster_io, built as a separate module (libvantage_gdal.so) that
// raster_io loads with dlopen the first time a raster needs GDAL: a DEM the GeoTIFF fast path
// (engine/io/geotiff.h) declines, an .asc or .png output, a CRS known only as WKT. Binaries
// that never need it never load GDAL and its hundred-odd libraries (tens of milliseconds of
// start-up). Internal to raster_io and the module; errors come back as messages, so that no
// exception crosses the module boundary.
#pragma once

#include "engine/io/raster_io.h"

#include <optional>
#include <string>

namespace vantage::gdal_backend {

enum class BandType { Byte, UInt16, UInt32, Float32 };
struct Band {
    BandType type = BandType::Byte;
    const void* data = nullptr;
    std::optional<double> noData, scale, offset;
};

inline constexpr int kApiVersion = 1;
inline constexpr const char* kEntryPoint = "vantage_gdal_backend_v1";

struct Api {
    int version = kApiVersion;
    // Each returns "" on success, else the whole error message (naming the file).
    std::string (*readDem)(const std::string& path, int decodeThreads, Dem& out);
    std::string (*writeRaster)(const std::string& path, RasterFormat format, const RasterInfo& info, int nx, int ny,
                               const Band& band);
    std::string (*crsWkt)(const std::string& path, std::string& wkt);
};

}  // namespace vantage::gdal_backend

extern "C" const vantage::gdal_backend::Api* vantage_gdal_backend_v1();
