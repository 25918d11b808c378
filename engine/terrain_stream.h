// Streaming viewsheds: the slope sweep of engine/terrain.h on a DEM that is never held whole.
//
// The sweep (engine/terrain.cpp) goes quadrant by quadrant, row by row outward from the
// observer's row: row t = |j - orow| of a quadrant reads the swept slopes of rows t - K .. t - 1
// (K = ViewshedOptions::sweepLines, 1 for the one-line sweep) and the DEM rows t - K .. t. So
// the DEM can be read in bands of rows going outward from the observer's row, north and south
// at once, and an output row is finished as soon as the quadrants on its side have done it.
// streamViewshed holds, per side, two windows of B + K DEM rows and their outputs (the band
// being swept by the worker threads, and the previous one, handed to the sink by the calling
// thread, which then reads the next band into its window), plus the quadrants' rings of slopes:
// memory O((B + K) nx) instead of the full rasters.
//
// Results are bit-identical to computeViewshed's (ViewshedMethod::Sweep): the same kernels
// (engine/terrain_sweep.h) run on the same values, pointed at the windows (a window is a
// Heightfield of its rows whose observer row is shifted accordingly: every kernel works with
// offsets from the observer only). tests/engine/test_terrain_stream.cpp checks every cell.
// The exact method is not streamed (its R3 re-check walks back along rays over all rows).
#pragma once

#include "engine/terrain.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <functional>

namespace vantage {

// A DEM read by rows on demand. Implementations: HeightfieldRowSource (below, in memory),
// GeoTiffRowSource (engine/io/raster_stream.h: tiles or strips decoded as the sweep reaches
// them).
class DemRowSource {
public:
    virtual ~DemRowSource() = default;
    virtual int width() const = 0;   // nx
    virtual int height() const = 0;  // ny
    virtual double cellX() const = 0;  // ground size of a cell in metres (as Heightfield)
    virtual double cellY() const = 0;
    // Rows that decode together (a tile or strip height): a hint for the band height; 0: none.
    virtual int blockRows() const { return 0; }
    // Copies rows [row0, row0 + rows) x columns [col0, col0 + cols) into dst, row-major with
    // `stride` floats a row, nodata as NaN. The rows of one call are inside the raster. Called
    // on the calling thread of streamViewshed. Throws on a read failure (streamViewshed then
    // throws it on, having emitted some rows).
    virtual void readRows(int row0, int rows, int col0, int cols, float* dst, std::size_t stride) = 0;
};

// An in-memory Heightfield as a DemRowSource (tests, and callers that have one anyway).
class HeightfieldRowSource final : public DemRowSource {
public:
    explicit HeightfieldRowSource(const Heightfield& dem) : dem_(dem) {}
    int width() const override { return dem_.nx; }
    int height() const override { return dem_.ny; }
    double cellX() const override { return dem_.cellX; }
    double cellY() const override { return dem_.cellY; }
    void readRows(int row0, int rows, int col0, int cols, float* dst, std::size_t stride) override;

private:
    const Heightfield& dem_;
};

// Quadrants, as bits of StreamOptions::quadrants: columns east (i >= oc) or west (i <= oc) of
// the observer, rows south (j >= orow: later rows of the file) or north (j <= orow).
enum ViewshedQuadrant : unsigned {
    kQuadrantSouthEast = 1,  // i >= oc, j >= orow
    kQuadrantSouthWest = 2,  // i <= oc, j >= orow
    kQuadrantNorthEast = 4,  // i >= oc, j <= orow
    kQuadrantNorthWest = 8,  // i <= oc, j <= orow
    kAllQuadrants = 15,
};

struct StreamOptions {
    // Which quadrants to compute (bits of ViewshedQuadrant). Only the rectangle of the selected
    // quadrants is read (readRows' column range is the union of their columns; rows of a side
    // with no selected quadrant are never read) and emitted. The cells on the observer's row
    // and column belong to every selected quadrant they border, and come out the same from
    // each (a caller splitting the quadrants over processes gets them twice; either copy is it).
    unsigned quadrants = kAllQuadrants;
    // Rows a band adds per step on each side; 0: the source's blockRows() within 64 .. 512,
    // else 256. Results do not depend on it.
    int bandRows = 0;
    // Sweep a band on worker threads while the calling thread hands the previous band to the
    // sink and reads the next one (false: read, sweep, emit in turn on the calling thread).
    // The sweep runs on ViewshedOptions::threads threads; 0: all hardware threads, less one
    // with prefetch (the calling thread's), at least one.
    bool prefetch = true;
};

// One finished output row: row `row` of the raster, columns [col0, col0 + cols) (the selected
// quadrants' columns), the DEM's heights there and the viewshed's values as computeViewshed
// would have them at those cells (lowestVisible / shadowAltitude null unless asked for in
// ViewshedOptions). Valid during the call only.
struct ViewshedRow {
    int row = 0, col0 = 0, cols = 0;
    const float* z = nullptr;
    const CellState* state = nullptr;
    const float* lowestVisible = nullptr;
    const float* shadowAltitude = nullptr;
};
// Rows come out each once: the observer's row first, then, band by band, the finished rows of
// the south side and of the north side, each side outward. Called on the calling thread (while
// the worker threads sweep the next band).
using ViewshedRowSink = std::function<void(const ViewshedRow&)>;

struct StreamedViewshed {
    std::size_t visibleCount = 0;   // over the emitted cells
    glm::ivec2 observerCell{0};
    double observerAltitude = 0.0;  // ground + observer height
    // Wall times. With prefetch, reading and the sink overlap the sweep.
    double readMs = 0.0;     // in DemRowSource::readRows (the calling thread)
    double computeMs = 0.0;  // the sweep (its threads' wall time)
    double sinkMs = 0.0;     // in the sink (the calling thread)
    double waitMs = 0.0;     // the calling thread idle, waiting for the sweep of a band
    std::size_t peakBandBytes = 0;  // the windows, outputs and rings held
};

// The viewshed of `src` from `observerCell` (opt.method must be Sweep: InputError otherwise),
// computed by bands and handed to `sink` row by row. Throws InputError on the checks of
// computeViewshed (checkOptions; checkObserverCell's messages, the observer's ground read from
// the source; field "dem" for an empty raster or a bad cell size; "quadrants" for none
// selected); what the source or the sink throws is passed on.
StreamedViewshed streamViewshed(DemRowSource& src, glm::ivec2 observerCell, const ViewshedOptions& opt,
                                const ViewshedRowSink& sink, const StreamOptions& so = {});

}  // namespace vantage
