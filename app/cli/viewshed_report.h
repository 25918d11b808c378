// The summary lines and the --stats JSON of `vantage viewshed` (the keys: app/cli/viewshed.h),
// written once for its three paths: in memory (viewshed.cpp), streamed (viewshed_stream.cpp) and
// by quadrants across MPI ranks (mpi_quadrants.cpp). Each path adds its own keys after these.
#pragma once

#include "app/cli/viewshed.h"
#include "engine/io/raster_io.h"
#include "engine/terrain.h"

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <string>

namespace vantage::cli {

// The observer as the summary and the stats give it.
struct ViewshedObserverReport {
    glm::dvec2 given{0.0};   // the stats' x, y: --observer X,Y as given, else the cell's centre
    glm::ivec2 cell{0};
    glm::dvec2 centre{0.0};  // of the cell
    double ground = 0.0, height = 0.0, altitude = 0.0;
};
// {"x", "y", "col", "row", "ground", "height", "altitude"}
nlohmann::ordered_json observerStatsJson(const ViewshedObserverReport& o);
// "observer   cell (c, r), centre (x, y); ground G m, eye at A m\n"
std::string observerSummaryLine(const ViewshedObserverReport& o);
// "visible    V of N valid cells (P %)[; K beyond --max-distance]\n"
std::string visibleSummaryLine(std::size_t visible, std::size_t valid, std::size_t outOfRange);
// "12.3 ms"
std::string fmtMs(double ms);
// "time       read R, compute C, write W, total T; peak RSS M MiB\n"
std::string timeSummaryLine(double readMs, double computeMs, double writeMs, double totalMs, double rssMb);

struct ViewshedStatsReport {
    std::string mode;  // the stats' "mode" ("cumulative" for counts)
    ViewshedMethod method = ViewshedMethod::Sweep;
    int threads = 1;
    int nx = 0, ny = 0;
    double cellX = 0.0, cellY = 0.0;
    bool geographic = false;
    nlohmann::ordered_json middle = nlohmann::ordered_json::object();  // after "geographic": nodata, observer(s), ...
    int sweepLines = 1;
    std::size_t cells = 0, validCells = 0, visibleCells = 0, invisibleCells = 0, outOfRangeCells = 0, exactChecks = 0;
    bool cumulative = false;  // counts: no invisible_cells / out_of_range_cells
    double readMs = 0.0, computeMs = 0.0, writeMs = 0.0, totalMs = 0.0, peakRssMb = 0.0;
    bool streamed = false;
};
// command, dem, out, mode, method, threads, nx, ny, cell_size_m, geographic, the middle keys,
// sweep_lines, options, cells, valid_cells, visible_cells, [invisible_cells, out_of_range_cells],
// exact_checks, read_ms, compute_ms, write_ms, total_ms, peak_rss_mb, streamed.
// The part of the report a streamed single-observer viewshed takes from its header, options and
// observer (viewshed_stream.cpp, mpi_quadrants.cpp): mode .. the middle's nodata and observer,
// sweep_lines, streamed; the counts and times are the caller's.
ViewshedStatsReport streamedStatsReport(const ViewshedCommandOptions& opts, const ViewshedOptions& vo, int threads,
                                        const Dem& header, std::optional<double> noData,
                                        const ViewshedObserverReport& observer);
nlohmann::ordered_json viewshedStatsJson(const ViewshedCommandOptions& opts, const ViewshedOptions& vo,
                                         const ViewshedStatsReport& r);

}  // namespace vantage::cli
