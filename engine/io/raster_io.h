// Reading and writing rasters (DEMs in, viewsheds out).
//
// Input: anything GDAL reads (GeoTIFF, SRTM .hgt, ESRI ASCII grid .asc, DTED, ...), band 1, as
// float; the band's nodata value becomes NaN and its scale/offset are applied. PNG heightmaps
// (8- or 16-bit grayscale; colour images are converted to luminance) are read through stb_image
// instead, with a cell size and a vertical scale given by the caller.
//
// Cell sizes (Heightfield::cellX/cellY) are ground distances in metres:
//   - projected CRS: the geotransform's pixel sizes |(gt1, gt4)| and |(gt2, gt5)| times the
//     CRS's linear unit in metres (OSRGetLinearUnits; 1 for metres, 0.3048 for feet, ...);
//   - no CRS (local coordinates): the pixel sizes, taken as metres;
//   - geographic CRS (lat/lon): the pixel sizes in degrees times the metres per degree of
//     longitude / latitude at the latitude phi of the raster centre, on the CRS's ellipsoid
//     (semi-major axis a, eccentricity e^2 = f (2 - f); WGS84: a = 6378137, 1/f = 298.257223563):
//         metres per degree of latitude  = pi/180 * a (1 - e^2) / (1 - e^2 sin^2 phi)^(3/2)
//         metres per degree of longitude = pi/180 * a cos phi / (1 - e^2 sin^2 phi)^(1/2)
//     (the meridional and the prime-vertical radius of curvature). For a 3 arc-second tile at
//     55.5 N (SRTM N55W003) that is 52.66 m x 92.78 m. The cell size is taken at the centre for
//     the whole raster: over a 1-degree tile the east-west size varies by about +-1.3 %.
//   Heights in feet (band unit "ft", "foot", "feet", "us-ft") are converted to metres.
//
// Output: by extension (case-insensitive): .tif/.tiff GeoTIFF, .asc ESRI ASCII grid (AAIGrid,
// with a .prj side file when there is a CRS), .png (8-bit, or 16-bit when the values need it;
// georeferencing in a .wld world file and a .png.aux.xml side file, nodata as the PNG tRNS
// value). The geotransform, CRS and nodata value of the given RasterInfo are kept.
// Writes are atomic: GDAL writes the raster and its side files into a fresh temporary directory
// next to the destination; only when everything succeeded are the side files and then the
// raster renamed into place (stale side files of an older raster of the same name that the new
// one does not have, e.g. an old OUT.png.aux.xml, are removed so they cannot override it).
// A failure leaves nothing behind.
//
// Two paths. GeoTIFFs (the common case) are read and written through libtiff alone
// (engine/io/geotiff.h: it handles what it can reproduce exactly as GDAL reads it and declines
// the rest); everything else goes to GDAL, in a separate module (libvantage_gdal.so,
// engine/io/gdal_backend.h) loaded on first need, so that a GeoTIFF viewshed never pays the
// load of Debian's libgdal and its dependencies (~37 ms here, bound at load time).
//
// All errors are InputError naming the file. GDAL's messages are captured (a handler pushed for
// the duration of each call, on the calling thread) and included; nothing is printed by GDAL.
// GDAL's driver registry is initialised once (GDALAllRegister, thread-safe) on first use; the
// first multi-threaded GDAL read sets GDAL's process-wide handler quiet (its decoding worker
// threads report there, not to the caller's capture).
#pragma once

#include "engine/terrain.h"

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace vantage {

// GeoTIFF GeoKeys as read from a file (engine/io/geotiff.h), copied into GeoTIFF outputs.
struct GeoTiffKeys {
    std::vector<std::uint16_t> directory;  // GeoKeyDirectoryTag (34735)
    std::vector<double> doubleParams;      // GeoDoubleParamsTag (34736)
    std::string asciiParams;               // GeoAsciiParamsTag (34737)
};

struct RasterInfo {
    // GDAL convention: X = gt[0] + col * gt[1] + row * gt[2], Y = gt[3] + col * gt[4] + row * gt[5]
    // for the corner (col, row) of a cell (the centre of cell (c, r) is at col = c + 0.5, row = r + 0.5).
    double geoTransform[6] = {0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    // The CRS: as WKT (read through GDAL), or as GeoKeys (read by the GeoTIFF fast path, which
    // does not load GDAL; resolveCrsWkt gives the WKT then). Neither: no CRS (local coordinates).
    std::string crsWkt;
    std::shared_ptr<const GeoTiffKeys> geoTiffKeys;
    bool geographic = false;  // CRS is geographic (lat/lon)
    bool hasNoData = false;
    double noData = 0.0;      // the input band's nodata value (cells holding it are NaN in a Dem)
    std::string driver;       // GDAL driver short name ("GTiff", "SRTMHGT", "AAIGrid", ...; "PNG" via stb)
    std::string path;
};

struct Dem {
    Heightfield field;
    RasterInfo info;
};

// Reads band 1 of any raster GDAL opens. Throws InputError naming `path` when the file does not
// exist or cannot be read, is not a raster, has no cells, more than kMaxRasterCells cells, a
// degenerate (non-invertible) geotransform, or when reading the pixels fails (truncated file).
// decodeThreads: threads that decode compressed blocks (0 = all cores, 1 = the calling thread
// only): the GeoTIFF path's own threads, or GDAL's (GTiff's NUM_THREADS open option).
Dem readDem(const std::string& path, int decodeThreads = 1);
inline constexpr std::size_t kMaxRasterCells = std::size_t(1) << 31;

// Reads a PNG heightmap through stb_image: 16-bit PNGs as 16-bit, others as 8-bit, converted to
// one grey channel; height = pixel value * verticalScale. No nodata. The geotransform is
// (0, cellSize, 0, 0, 0, -cellSize): X = col * cellSize east, Y = -row * cellSize (north-up, origin
// at the top-left corner), no CRS. Throws InputError naming `path` (not a PNG, unreadable,
// truncated, non-positive or non-finite cellSize, non-finite verticalScale).
Dem readPngHeightmap(const std::string& path, double cellSize, double verticalScale);

// The CRS of `info` as WKT: crsWkt, or, for GeoKeys, the WKT GDAL reads from info.path; empty
// without a CRS. Throws InputError naming info.path when GDAL cannot read it.
std::string resolveCrsWkt(const RasterInfo& info);

// Reads `path` with readPngHeightmap when its extension is .png, with readDem otherwise.
Dem readDemOrHeightmap(const std::string& path, double pngCellSize, double pngVerticalScale, int decodeThreads = 1);

enum class RasterFormat { GeoTiff, AsciiGrid, Png };
// By extension (.tif/.tiff, .asc, .png; case-insensitive); InputError naming `path` otherwise.
RasterFormat rasterFormatFor(const std::string& path);

// Writes an nx x ny raster (row-major, row 0 first, like Heightfield) to `path` with the
// georeferencing of `info` (geoTransform, crsWkt; info.hasNoData/noData are ignored: pass the
// output's nodata explicitly).
//
// Float data: NaN cells are written as `noData`, which is declared as the band's nodata value.
//   GeoTIFF and ASCII grid keep float32 values exactly. PNG: when every valid value is an integer
//   in [0, 254] (resp. [0, 65534]) the PNG is 8-bit (resp. 16-bit) holding the values themselves,
//   with nodata 255 (resp. 65535) if there are NaN cells; otherwise values are quantized to 16 bits,
//   stored = 1 + round((v - min) / (max - min) * 65534), 0 = nodata, and the band's scale and
//   offset (value = offset + scale * stored, kept in the .aux.xml side file) restore them to within
//   (max - min) / 131068 (readDem applies scale and offset).
// Integer data: written as Byte / UInt16 / UInt32 GeoTIFF or integer ASCII grid; PNG is 8-bit when
//   every value (and the nodata value) is <= 255, 16-bit when <= 65535, else an InputError.
//   `noData`, when given, is declared as the band's nodata value.
void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny, const std::vector<float>& data,
                 double noData);
void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny, const std::vector<std::uint8_t>& data,
                 std::optional<double> noData = std::nullopt);
void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny,
                 const std::vector<std::uint16_t>& data, std::optional<double> noData = std::nullopt);
void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny,
                 const std::vector<std::uint32_t>& data, std::optional<double> noData = std::nullopt);

// Georeferenced coordinates of the centre of cell (col, row).
glm::dvec2 cellCentre(const RasterInfo& info, int col, int row);
// Fractional (col, row) position of a georeferenced point through the inverse geotransform
// (cell (c, r) covers [c, c+1) x [r, r+1)). Throws InputError when the geotransform is degenerate.
glm::dvec2 pixelOf(const RasterInfo& info, double x, double y);
// The cell containing the georeferenced point (X, Y); throws InputError when it lies outside the
// nx x ny raster (the message gives the raster's extent).
glm::ivec2 cellOf(const RasterInfo& info, int nx, int ny, double x, double y);

// Metres per degree of latitude / longitude at latitude `latDeg` on an ellipsoid (semi-major axis
// `a` in metres, inverse flattening `invF`; defaults WGS84). See the formula above.
// (Inline: the GDAL module, a separate binary, uses them too.)
inline double metresPerDegreeLatitude(double latDeg, double a = 6378137.0, double invF = 298.257223563) {
    const double f = invF > 0.0 ? 1.0 / invF : 0.0;
    const double e2 = f * (2.0 - f);
    const double s = std::sin(latDeg * std::numbers::pi / 180.0);
    const double w = 1.0 - e2 * s * s;
    return std::numbers::pi / 180.0 * a * (1.0 - e2) / (w * std::sqrt(w));
}
inline double metresPerDegreeLongitude(double latDeg, double a = 6378137.0, double invF = 298.257223563) {
    const double f = invF > 0.0 ? 1.0 / invF : 0.0;
    const double e2 = f * (2.0 - f);
    const double phi = latDeg * std::numbers::pi / 180.0;
    const double s = std::sin(phi);
    return std::numbers::pi / 180.0 * a * std::cos(phi) / std::sqrt(1.0 - e2 * s * s);
}

}  // namespace vantage
