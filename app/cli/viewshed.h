// `vantage viewshed DEM (--observer X,Y | --observer-cell COL,ROW | --observers FILE |
//                       --trajectory FILE)
//                   [--observer-height 2] [--target-height 0] [--max-distance D]
//                   [--curvature-coefficient 0.85714] [--mode visibility|height|ground|psi]
//                   [--method sweep|exact] [--visible-value 255] [--invisible-value 0]
//                   [--out-of-range-value 0] [--threads T] [--png-cell-size S]
//                   [--png-vertical-scale V] --out OUT.tif|.asc|.png [--stats FILE.json]`
//
// The viewshed of a heightfield (engine/terrain.h) read with GDAL (engine/io/raster_io.h; a .png
// DEM is a heightmap read with stb, cell size and vertical scale from the --png-* options).
// Options mean what gdal_viewshed's -ox -oy -oz -tz -md -cc -vv -iv -ov mean. `--observer` is in
// the DEM's georeferenced coordinates, `--observer-cell` in cells (row 0 = first row of the
// file); heights are above the ground at that cell. --max-distance is in metres on the ground
// (0: unlimited); --curvature-coefficient 0 turns the earth curvature off.
//
// Output (--out, georeferencing of the DEM):
//   visibility  Byte: --visible-value / --invisible-value for valid cells in range,
//               --out-of-range-value beyond --max-distance and on the DEM's nodata cells; the
//               out-of-range value is declared the output's nodata only when it differs from
//               both the visible and the invisible value (else no nodata is declared).
//   height      float32: the lowest visible altitude above each cell (gdal's DEM mode).
//   ground      float32: the lowest visible height above the ground (gdal's GROUND mode), >= 0.
//   psi         float32: ground + target height - lowest visible altitude (>= 0: visible).
//               Float outputs write nodata / out-of-range cells as the DEM's nodata value when the
//               DEM declares a finite one that no output cell takes, else -9999 if free, else
//               -FLT_MAX.
//   --observers FILE: cumulative viewshed (visibility mode only): each cell holds the number of
//               observers that see it (UInt16, or UInt32 beyond 65535 observers; nodata cells 0;
//               no nodata declared). FILE has one observer per line, `X Y [height]`
//               (georeferenced; height above ground, default --observer-height), separated by
//               spaces, tabs or commas; blank lines and # comments are skipped.
//   --trajectory FILE: the cumulative viewshed of a moving observer (paper Fig. 13 on a
//               terrain): each cell holds the number of trajectory samples that see it, exactly as
//               --observers with the samples' positions and heights (0: hidden for all time; the
//               sample count: visible for all time; in between: visible at some time). FILE has
//               one sample per line, `t x y [height]` (engine/trajectory.h: times strictly
//               increasing, x y georeferenced, height above the ground, default
//               --observer-height); errors name FILE:LINE. The stats add trajectory (file,
//               samples, t_start, t_end), visible_always_cells and visible_sometimes_cells.
//
// --stats FILE.json keys: command, dem, out, mode, method, threads, nx, ny, cell_size_m,
//   geographic, observer (x, y, col, row, ground, height, altitude) or observers (count), options
//   (observer_height, target_height, max_distance, curvature_coefficient), cells, valid_cells,
//   visible_cells, invisible_cells, out_of_range_cells, exact_checks, read_ms, compute_ms (the
//   engine alone), write_ms, total_ms, peak_rss_mb, streamed. A human summary goes to stdout.
//
// Across MPI ranks (mpirun -np N, app/cli/mpi_ranks.h, docs/scale.md): --observers and
// --trajectory split the observers in contiguous blocks (counts summed onto rank 0: the same
// file), a single observer on a GeoTIFF splits the quadrants (app/cli/mpi_quadrants.h); rank 0
// alone writes and prints. Cumulative stats add ranks (1 without mpirun), observers_per_rank,
// compute_ms_per_rank, peak_rss_mb_per_rank; quadrants add ranks, quadrants_per_rank,
// cells_per_rank and the same per-rank times and memory.
//
// Streaming (app/cli/viewshed_stream.h): a single observer with --method sweep, a DEM the GeoTIFF
// fast path reads and a .tif output are computed band by band (engine/terrain_stream.h): the DEM
// is decoded as the sweep reaches it and finished rows are written strip by strip, both while
// worker threads sweep the next band, so that neither the DEM nor the output is held whole; the
// results are the in-memory path's bit for bit. "streamed": true in the stats then, with wait_ms
// (reading and writing waiting for the sweep); read_ms and write_ms then overlap compute_ms.
// --method exact (its R3 re-check walks back along rays over all rows), --observers,
// --trajectory, other DEM or output formats, and a float output whose first-choice nodata value
// a valid cell takes, run in memory ("streamed": false).
//
// Errors (observer outside the raster or on nodata, bad numbers, unreadable DEM, unknown output
// extension, bad observers or trajectory file line): InputError, nothing written (outputs are atomic, and
// output paths are checked before the DEM is read).
#pragma once

#include "app/cli/common.h"

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace vantage::cli {

struct ViewshedCommandOptions {
    std::string dem;
    std::string observer;      // "X,Y" georeferenced
    std::string observerCell;  // "COL,ROW"
    std::string observers;     // cumulative: observers file
    std::string trajectory;    // cumulative: trajectory file (a moving observer)
    std::string observerHeight = "2";
    std::string targetHeight = "0";
    std::string maxDistance = "0";
    std::string curvatureCoefficient = "0.85714";
    std::string mode = "visibility";
    std::string method = "sweep";
    int sweepLines = 0;  // --sweep-lines; 0: not given, defaultSweepLines(the mode computes an altitude)
    std::string visibleValue = "255";
    std::string invisibleValue = "0";
    std::string outOfRangeValue = "0";
    std::string pngCellSize = "1";
    std::string pngVerticalScale = "1";
    int threads = 0;
    std::string out;
    std::string stats;
};

CLI::App* addViewshedCommand(CLI::App& parent, ViewshedCommandOptions& opts);

// Runs the command; throws InputError on bad input (no output files then).
int runViewshed(const ViewshedCommandOptions& opts, std::ostream& out, std::ostream& err);

// One line of a `viewshed --observers` file: `X Y [height]` (georeferenced; the height above the
// ground, unset: --observer-height) and its 1-based line.
struct TerrainObserverLine {
    double x = 0, y = 0;
    std::optional<double> height;
    std::size_t line = 0;
};
// Reads a `viewshed --observers` file (the format above: spaces, tabs or commas, # comments,
// blank lines skipped). InputError "FILE:LINE: ..." for a bad line, "FILE: ..." when it cannot be
// opened, is a directory or has no observers.
std::vector<TerrainObserverLine> readTerrainObserversFile(const std::string& path);

}  // namespace vantage::cli
