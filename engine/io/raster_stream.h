// Streaming raster I/O for engine/terrain_stream.h: a GeoTIFF read by rows as the sweep reaches
// them, and a GeoTIFF written by finished rows, so that neither the DEM nor the output is held
// whole.
//
// GeoTiffRowSource: the GeoTIFFs the fast path reads (engine/io/geotiff.h: what readGeoTiff
// accepts, same values), decoded one block row (a row of tiles, or a strip) at a time over the
// requested columns only, with a small cache of decoded block rows as stored samples (the sweep
// asks for each side in turn, and its windows overlap by a few rows and need not start on block
// boundaries); samples become heights (readGeoTiff's conversion) as they are copied out.
// Anything else (other formats, what the fast path declines) is for readDem.
//
// StreamedGeoTiffWriter: writeGeoTiff's file (engine/io/geotiff.h: same tags, uncompressed
// strips), fed rows in any order; a strip is written once all its rows are in. Atomic as
// writeRaster: nothing at the destination until finish() succeeds (then a stale OUT.tif.aux.xml
// is removed, as writeRaster does); destroyed before, the temporary file is removed.
#pragma once

#include "engine/error.h"
#include "engine/io/geotiff.h"
#include "engine/io/raster_io.h"
#include "engine/terrain_stream.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vantage {

// A block that does not decode (a truncated or corrupt file), met while streaming. readDem
// words such files in GDAL's terms: a caller may fall back to it for the message.
struct StreamReadError : InputError {
    using InputError::InputError;
};

class GeoTiffRowSource final : public DemRowSource {
public:
    // nullptr where the fast path declines `path` (not a TIFF, a kind it leaves to GDAL).
    static std::unique_ptr<GeoTiffRowSource> open(const std::string& path);
    ~GeoTiffRowSource() override;

    // The DEM's info, and its field without heights (nx, ny, cell sizes).
    const Dem& header() const;

    int width() const override;
    int height() const override;
    double cellX() const override;
    double cellY() const override;
    int blockRows() const override;
    // Throws StreamReadError naming the file when a block does not decode.
    void readRows(int row0, int rows, int col0, int cols, float* dst, std::size_t stride) override;

    std::size_t cacheBytes() const;  // decoded block rows held

private:
    GeoTiffRowSource();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

class StreamedGeoTiffWriter {
public:
    // nullptr where writeGeoTiff would return false (a CRS known only as WKT: GDAL writes it).
    // InputError naming `path` when the temporary file cannot be created.
    static std::unique_ptr<StreamedGeoTiffWriter> open(const std::string& path, const RasterInfo& info, int nx, int ny,
                                                       geotiff::SampleType type, std::optional<double> noData);
    ~StreamedGeoTiffWriter();
    // Row `row` (nx samples of the type given to open), each row once, in any order.
    void writeRow(int row, const void* data);
    // Writes the directory and renames the file into place; every row must have been written
    // (InputError otherwise, nothing written).
    void finish();

private:
    StreamedGeoTiffWriter();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace vantage
