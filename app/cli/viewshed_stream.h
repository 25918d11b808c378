// The streamed path of `vantage viewshed` (app/cli/viewshed.h): one observer, --method sweep,
// a DEM the GeoTIFF fast path reads (engine/io/raster_stream.h) and a .tif output. The DEM is
// read band by band as the sweep reaches it (engine/terrain_stream.h): while worker threads
// sweep a band, this thread writes the rows of the previous one to a GeoTIFF, strip by strip
// (atomically), and decodes the next one: peak memory is a few hundred rows instead of the DEM, the state
// and the output. Outputs, stdout and --stats are those of the in-memory path (bit for bit:
// tests/app/test_viewshed_stream_cli.cpp), plus "streamed": true and "wait_ms" (this thread
// idle, waiting for the sweep); read_ms and write_ms then overlap compute_ms.
// Internal to app/cli.
#pragma once

#include "app/cli/viewshed.h"
#include "engine/terrain.h"
#include "engine/timing.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <ostream>

namespace vantage::cli {

enum class ViewshedOutput { Visibility, Height, Ground, Psi };

struct StreamedViewshedRequest {
    const ViewshedCommandOptions* opts = nullptr;
    ViewshedOptions vo;
    ViewshedOutput mode = ViewshedOutput::Visibility;
    std::uint8_t visibleValue = 255, invisibleValue = 0, outOfRangeValue = 0;
    bool byXY = false;  // --observer X,Y (else --observer-cell)
    glm::dvec2 observerXY{0.0};
    glm::ivec2 observerCell{0};
    SteadyClock::time_point start;
};

// Runs the command streamed and returns its exit status, or nullopt (nothing written) where the
// in-memory path must run instead: the DEM is not for the GeoTIFF fast path, the output is not a
// GeoTIFF libtiff writes, a float output's nodata value is taken by a valid cell (the in-memory
// path picks another one), or a block does not decode (the in-memory path words the error as
// GDAL does). Throws InputError as the in-memory path does (observer outside or on nodata).
std::optional<int> runViewshedStreamed(const StreamedViewshedRequest& req, std::ostream& out);

}  // namespace vantage::cli
