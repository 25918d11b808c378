// GeoTIFF through libtiff alone: the fast path of engine/io/raster_io for the most common DEM
// format, used before GDAL so that reading and writing a GeoTIFF never loads GDAL (Debian's
// libgdal pulls in some hundred libraries bound at load time: about 37 ms of process start on
// the reference machine, a third of a gdal_viewshed run on a 4.8 M cell DEM).
//
// readGeoTiff handles what it can reproduce exactly as GDAL reads it, and declines (nullopt)
// everything else, which then goes to GDAL:
//   - a classic or BigTIFF file, first image, one sample per pixel (or band 1 of planar
//     separate), photometric min-is-black, 8/16/32-bit unsigned, 16/32-bit signed or 32/64-bit
//     float samples, strips or tiles, any compression libtiff decodes (predictors included);
//   - georeferencing from ModelPixelScale + one ModelTiepoint, or ModelTransformation, with
//     GDAL's half-cell shift for PixelIsPoint rasters (GTRasterTypeGeoKey = 2); no tags: GDAL's
//     default geotransform (0, 1, 0, 0, 0, 1);
//   - CRS kinds: projected with ProjLinearUnitsGeoKey (metre, foot, US survey foot), or
//     geographic in degrees with a known ellipsoid (GeogSemiMajorAxis / GeogInvFlattening keys,
//     or GeographicTypeGeoKey 4326, 4269, 4258, 4283, 4267); no GeoKeys: local coordinates;
//   - nodata from the GDAL_NODATA tag, scale / offset / unit type from GDAL_METADATA;
//   - no side files that GDAL would read instead (.tfw, .tifw, .wld, an .aux.xml with more
//     than statistics in it).
// The CRS is not turned into WKT here: RasterInfo::geoTiffKeys keeps the GeoKeys as read, and
// writeGeoTiff copies them into outputs (resolveCrsWkt gets the WKT through GDAL when needed).
//
// Decoding runs on `decodeThreads` threads (0 = all cores), each with its own TIFF handle on a
// share of the strips or tiles. libtiff's messages go to per-handle handlers (nothing printed);
// a decoding failure declines too, so GDAL reports truncated or corrupt files in its words.
#pragma once

#include "engine/io/raster_io.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace vantage::geotiff {

std::optional<Dem> readGeoTiff(const std::string& path, int decodeThreads);

enum class SampleType { UInt8, UInt16, UInt32, Float32 };

// Writes an uncompressed, striped GeoTIFF atomically (temporary file, then rename) when `info`
// can be represented without GDAL: its CRS known as GeoKeys (read by readGeoTiff) or absent.
// Returns false, writing nothing, when the CRS is known only as WKT (the caller uses GDAL).
// Throws InputError naming `path` on write errors.
bool writeGeoTiff(const std::string& path, const RasterInfo& info, int nx, int ny, SampleType type,
                  const void* data, std::optional<double> noData);

// Streaming (engine/io/raster_stream.h). BlockReader: a GeoTIFF that readGeoTiff would read,
// opened for its header alone, then decoded one block (a tile or a strip) at a time; toHeights
// gives the values readGeoTiff gives (nodata NaN, scale, offset, vertical unit).
class BlockReader {
public:
    // nullptr where readGeoTiff declines the file (before any pixel is decoded).
    static std::unique_ptr<BlockReader> open(const std::string& path);
    ~BlockReader();
    const Dem& header() const;  // info and field (nx, ny, cell sizes); field.z empty
    int blockWidth() const;
    int blockHeight() const;  // rows of a block row (the last one may have fewer)
    int sampleBytes() const;  // bytes of a sample as stored (1, 2, 4 or 8)
    // Block (tile or strip) (blockRow, blockCol) decoded into dst, blockBytes() bytes of stored
    // samples, blockWidth() a row (a short last strip fills fewer rows). false on a decoding
    // failure (a truncated or corrupt file). One thread at a time.
    std::size_t blockBytes() const;
    bool decodeBlock(int blockRow, int blockCol, void* dst);
    // n stored samples to heights exactly as readGeoTiff converts them.
    void toHeights(const void* samples, std::size_t n, float* dst) const;

private:
    BlockReader();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// StripWriter: writeGeoTiff's file (same tags, uncompressed strips of rowsPerStrip() rows),
// written a strip at a time in any order, atomically: nothing at `path` until finish()
// succeeds; destroyed before, the temporary file is removed. open() returns nullptr where
// writeGeoTiff returns false (a CRS known only as WKT); errors are InputErrors naming `path`.
class StripWriter {
public:
    static std::unique_ptr<StripWriter> open(const std::string& path, const RasterInfo& info, int nx, int ny,
                                             SampleType type, std::optional<double> noData);
    ~StripWriter();
    int rowsPerStrip() const;
    int strips() const;
    // Strip s: its rows (rowsPerStrip(), fewer for the last strip), row-major, packed. Each once.
    void writeStrip(int s, const void* data);
    void finish();

private:
    StripWriter();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::geotiff
