#include "app/cli/viewshed.h"

#include "app/cli/viewshed_report.h"

#include "app/cli/mpi_quadrants.h"
#include "app/cli/mpi_ranks.h"
#include "app/cli/viewshed_stream.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/raster_io.h"
#include "engine/parallel.h"
#include "engine/terrain.h"
#include "engine/trajectory.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <ostream>
#include <vector>

namespace vantage::cli {

namespace {

enum class OutputMode { Visibility, Height, Ground, Psi };

OutputMode parseMode(const std::string& s) {
    if (s == "visibility") return OutputMode::Visibility;
    if (s == "height") return OutputMode::Height;
    if (s == "ground") return OutputMode::Ground;
    if (s == "psi") return OutputMode::Psi;
    throw InputError("--mode: expected visibility, height, ground or psi, got \"" + s + "\"");
}

std::uint8_t byteOption(std::string_view option, const std::string& text) {
    double v = 0.0;
    if (!parseNumber(common::trim(text), v) || v != std::floor(v) || v < 0.0 || v > 255.0)
        throw InputError(std::string(option) + ": expected a whole number 0 .. 255 (the output is a Byte raster), got \"" +
                         text + "\"");
    return std::uint8_t(v);
}

// Nodata value for a float output: the DEM's (finite) nodata value when no valid output takes it,
// else -9999 if free, else -FLT_MAX.
double chooseFloatNoData(const Dem& dem, const std::vector<float>& values) {
    std::vector<double> candidates;
    if (dem.info.hasNoData && std::isfinite(dem.info.noData) &&
        std::abs(dem.info.noData) <= double(std::numeric_limits<float>::max()))
        candidates.push_back(dem.info.noData);
    candidates.push_back(-9999.0);
    for (double c : candidates) {
        const float fc = float(c);
        if (std::none_of(values.begin(), values.end(), [fc](float v) { return v == fc; })) return double(fc);
    }
    return -double(std::numeric_limits<float>::max());
}


}  // namespace

std::vector<TerrainObserverLine> readTerrainObserversFile(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, expected an observers file");
    std::ifstream in(path);
    if (!in) {
        int e = errno;
        throw InputError(path + ": cannot open observers file: " + std::strerror(e));
    }
    std::vector<TerrainObserverLine> obs;
    forEachDataLine(in, path, [&](const DataLine& l) {
        if (l.fields.size() != 2 && l.fields.size() != 3)
            throw InputError(l.where + "expected \"X Y [height]\" (2 or 3 numbers), got " +
                             std::to_string(l.fields.size()) + " values: \"" + l.text + "\"");
        double v[3] = {0, 0, 0};
        for (std::size_t k = 0; k < l.fields.size(); ++k)
            if (!parseNumber(l.fields[k], v[k]))
                throw InputError(l.where + "\"" + std::string(l.fields[k]) + "\" is not a finite number");
        TerrainObserverLine o;
        o.x = v[0];
        o.y = v[1];
        if (l.fields.size() == 3) o.height = v[2];
        o.line = l.number;
        obs.push_back(o);
    });
    if (obs.empty()) throw InputError(path + ": no observers (expected lines \"X Y [height]\")");
    return obs;
}

CLI::App* addViewshedCommand(CLI::App& parent, ViewshedCommandOptions& opts) {
    CLI::App* cmd = parent.add_subcommand(
        "viewshed", "Viewshed of a DEM (heightfield) from an observer: what gdal_viewshed computes, exactly or by sweep");
    cmd->add_option("DEM", opts.dem,
                    "Elevation raster: anything GDAL reads (GeoTIFF, SRTM .hgt, ESRI .asc, ...), band 1; "
                    "a .png is a heightmap (see --png-cell-size)")
        ->required()
        ->type_name("DEM");
    auto* ob = cmd->add_option("--observer", opts.observer,
                               "Observer position in the DEM's georeferenced coordinates (gdal -ox -oy); "
                               "write --observer=-1,2 when X is negative")
                   ->type_name("X,Y");
    auto* oc = cmd->add_option("--observer-cell", opts.observerCell,
                               "Observer cell (column, row; row 0 is the first row of the file)")
                   ->type_name("COL,ROW");
    auto* obs = cmd->add_option("--observers", opts.observers,
                                "Cumulative viewshed: file of observers, one \"X Y [height]\" per line; each cell "
                                "counts the observers that see it")
                    ->type_name("FILE");
    auto* traj = cmd->add_option("--trajectory", opts.trajectory,
                                 "Cumulative viewshed of a moving observer: file of samples, one \"t x y [height]\" "
                                 "per line (time increasing); each cell counts the samples that see it")
                     ->type_name("FILE");
    ob->excludes(oc)->excludes(obs)->excludes(traj);
    oc->excludes(obs)->excludes(traj);
    obs->excludes(traj);
    cmd->add_option("--observer-height", opts.observerHeight, "Eye height above the ground at the observer (gdal -oz)")
        ->type_name("H")
        ->capture_default_str();
    cmd->add_option("--target-height", opts.targetHeight, "Target height above the ground at each cell (gdal -tz)")
        ->type_name("H")
        ->capture_default_str();
    cmd->add_option("--max-distance", opts.maxDistance, "Maximum distance in metres, 0 = unlimited (gdal -md)")
        ->type_name("D")
        ->capture_default_str();
    cmd->add_option("--curvature-coefficient", opts.curvatureCoefficient,
                    "Earth curvature and refraction: heights drop by cc d^2 / 12741994 m; 0 = off (gdal -cc)")
        ->type_name("CC")
        ->capture_default_str();
    cmd->add_option("--mode", opts.mode,
                    "visibility (Byte values), height (lowest visible altitude, gdal DEM mode), ground (lowest "
                    "visible height above ground, gdal GROUND mode) or psi (ground + target height - lowest "
                    "visible altitude, >= 0 visible)")
        ->type_name("MODE")
        ->capture_default_str();
    cmd->add_option("--method", opts.method,
                    "sweep (slope sweep, eq. 2.3) or exact (sweep + exact line-of-sight re-checks: agrees with "
                    "the brute-force R3 model)")
        ->type_name("METHOD")
        ->capture_default_str();
    cmd->add_option("--sweep-lines", opts.sweepLines,
                    "sweep: grid lines crossed exactly before the swept slope is interpolated (1 = the one-line "
                    "sweep, fastest). Default 2 with --mode visibility: about a third fewer wrong cells for about "
                    "1.4 x its time; 4 with height, ground and psi: about half, for about 1.7 x, and a lowest "
                    "visible altitude closer than gdal's DEM mode")
        ->type_name("N")
        ->check(CLI::Range(1, 64));
    cmd->add_option("--visible-value", opts.visibleValue, "Visibility mode: value of visible cells (gdal -vv)")
        ->type_name("V")
        ->capture_default_str();
    cmd->add_option("--invisible-value", opts.invisibleValue, "Visibility mode: value of hidden cells (gdal -iv)")
        ->type_name("V")
        ->capture_default_str();
    cmd->add_option("--out-of-range-value", opts.outOfRangeValue,
                    "Visibility mode: value beyond --max-distance and on nodata cells (gdal -ov)")
        ->type_name("V")
        ->capture_default_str();
    cmd->add_option("--threads", opts.threads, "Worker threads (0: all hardware threads); results do not depend on it")
        ->check(CLI::Range(0, 1024))
        ->type_name("T")
        ->capture_default_str();
    cmd->add_option("--png-cell-size", opts.pngCellSize, "PNG heightmap DEM: cell size in metres")
        ->type_name("S")
        ->capture_default_str();
    cmd->add_option("--png-vertical-scale", opts.pngVerticalScale, "PNG heightmap DEM: metres per pixel value")
        ->type_name("V")
        ->capture_default_str();
    cmd->add_option("--out", opts.out,
                    "Output raster with the DEM's georeferencing: .tif (GeoTIFF), .asc (ESRI ASCII grid) or .png")
        ->required()
        ->type_name("OUT");
    cmd->add_option("--stats", opts.stats, "Write timings and counts as JSON (compute_ms, cells, visible_cells, ...)")
        ->type_name("FILE.json");
    cmd->footer(
        "Exactly one of --observer, --observer-cell, --observers, --trajectory. Heights in metres above the ground; distances "
        "in metres (geographic DEMs: cell sizes from the latitude). Nodata cells never block and are never "
        "visible.");
    return cmd;
}

int runViewshed(const ViewshedCommandOptions& opts, std::ostream& out, std::ostream& /*err*/) {
    const auto start = SteadyClock::now();

    // ---- options (all checked before any reading) ----
    const int observerSources = int(!opts.observer.empty()) + int(!opts.observerCell.empty()) +
                                int(!opts.observers.empty()) + int(!opts.trajectory.empty());
    if (observerSources == 0)
        throw InputError("an observer is required: --observer X,Y, --observer-cell COL,ROW, --observers FILE or "
                         "--trajectory FILE");
    if (observerSources > 1)
        throw InputError("give only one of --observer, --observer-cell, --observers and --trajectory");
    const OutputMode mode = parseMode(opts.mode);
    const bool trajectory = !opts.trajectory.empty();
    const bool cumulative = !opts.observers.empty() || trajectory;
    // The file the observers come from (and its lines name in the messages).
    const std::string& observersFile = trajectory ? opts.trajectory : opts.observers;
    if (cumulative && mode != OutputMode::Visibility)
        throw InputError(std::string(trajectory ? "--trajectory" : "--observers") +
                         " (cumulative viewshed) writes observer counts; --mode " + opts.mode +
                         " is only for a single observer");
    ViewshedOptions vo;
    vo.method = parseViewshedMethod(opts.method);
    vo.observerHeight = parseNumberOption("--observer-height", opts.observerHeight);
    vo.targetHeight = parseNumberOption("--target-height", opts.targetHeight);
    vo.maxDistance = parseNumberOption("--max-distance", opts.maxDistance);
    vo.curvatureCoefficient = parseNumberOption("--curvature-coefficient", opts.curvatureCoefficient);
    vo.threads = opts.threads;
    vo.lowestVisible = mode != OutputMode::Visibility;  // the altitude only for height/ground/psi
    vo.exactHeights = vo.lowestVisible;                 // with --method exact: R3's on every cell
    vo.sweepLines = opts.sweepLines > 0 ? opts.sweepLines : defaultSweepLines(vo.lowestVisible);
    checkViewshedOptions(vo);  // the engine's checks, named by the options here
    const std::uint8_t vv = byteOption("--visible-value", opts.visibleValue);
    const std::uint8_t iv = byteOption("--invisible-value", opts.invisibleValue);
    const std::uint8_t ov = byteOption("--out-of-range-value", opts.outOfRangeValue);
    const double pngCell = parseNumberOption("--png-cell-size", opts.pngCellSize);
    const double pngScale = parseNumberOption("--png-vertical-scale", opts.pngVerticalScale);
    if (!(pngCell > 0.0)) throw InputError("--png-cell-size: expected a positive size in metres, got \"" + opts.pngCellSize + "\"");
    glm::dvec2 observerXY(0.0);
    glm::ivec2 observerCell(0);
    if (!opts.observer.empty()) observerXY = parsePairOption("--observer", opts.observer, "X,Y");
    if (!opts.observerCell.empty()) observerCell = parseCellOption("--observer-cell", opts.observerCell);

    rasterFormatFor(opts.out);
    checkOutputDirectory(opts.out);
    if (!opts.stats.empty()) {
        checkOutputDirectory(opts.stats);
        if (std::filesystem::path(opts.stats).lexically_normal() == std::filesystem::path(opts.out).lexically_normal())
            throw InputError("--stats: " + opts.stats + " is the same file as --out");
    }
    std::vector<TerrainObserverLine> observerLines;
    double trajectoryStart = 0.0, trajectoryEnd = 0.0;
    if (trajectory) {
        // The samples of the moving observer are observers of a cumulative viewshed (their
        // times only order them: the count per cell is the number of samples that see it).
        const std::vector<TerrainTrajectorySample> samples = readTerrainTrajectory(opts.trajectory);
        for (const TerrainTrajectorySample& s : samples)
            observerLines.push_back({s.x, s.y, s.height, std::size_t(s.line)});
        trajectoryStart = samples.front().t;
        trajectoryEnd = samples.back().t;
    } else if (cumulative) {
        observerLines = readTerrainObserversFile(opts.observers);
    }

    // ---- streamed (app/cli/viewshed_stream.h): one observer, --method sweep, a GeoTIFF the
    // fast path reads, a .tif output; otherwise (or when it declines) in memory below ----
    if (!cumulative) {
        StreamedViewshedRequest req;
        req.opts = &opts;
        req.vo = vo;
        req.mode = mode == OutputMode::Visibility ? ViewshedOutput::Visibility
                   : mode == OutputMode::Height   ? ViewshedOutput::Height
                   : mode == OutputMode::Ground   ? ViewshedOutput::Ground
                                                  : ViewshedOutput::Psi;
        req.visibleValue = vv;
        req.invisibleValue = iv;
        req.outOfRangeValue = ov;
        req.byXY = !opts.observer.empty();
        req.observerXY = observerXY;
        req.observerCell = observerCell;
        req.start = start;
        // Under mpirun -np N (N > 1): the quadrants on different ranks (app/cli/mpi_quadrants.h).
        if (mpiSize() > 1) return runViewshedQuadrants(req, out);
        if (std::optional<int> rc = runViewshedStreamed(req, out)) return *rc;
    }

    // ---- read ----
    auto t0 = SteadyClock::now();
    // Decoded on all threads (the GeoTIFF path's or GDAL's; raster_io keeps GDAL's worker
    // threads quiet), every message captured into InputErrors.
    Dem dem = readDemOrHeightmap(opts.dem, pngCell, pngScale, opts.threads);
    const double readMs = msSince(t0);
    const Heightfield& f = dem.field;
    const std::size_t cells = f.count();
    std::size_t validCells = 0;
    for (float z : f.z) validCells += z == z;

    const int threads = parallel::resolveThreads(opts.threads);

    nlohmann::ordered_json stats;
    std::string text;
    text += format("dem        %s: %d x %d cells, %.6g x %.6g m%s, %zu valid\n", opts.dem.c_str(), f.nx, f.ny,
                   f.cellX, f.cellY, dem.info.geographic ? " (geographic: from the latitude)" : "", validCells);
    double computeMs = 0.0, writeMs = 0.0;
    std::size_t visibleCells = 0, invisibleCells = 0, outOfRange = 0, exactChecks = 0;

    if (cumulative) {
        std::vector<ObserverSpec> specs;
        specs.reserve(observerLines.size());
        for (const TerrainObserverLine& ol : observerLines) {
            const std::string where = observersFile + ":" + std::to_string(ol.line);
            glm::ivec2 c = observerFromXY(dem, ol.x, ol.y, where);
            double h = ol.height ? *ol.height : vo.observerHeight;
            specs.push_back({c, h});
        }
        // Across MPI ranks (app/cli/mpi_ranks.h; one rank without mpirun): every rank has read
        // the DEM and checked every observer, computes the counts of its contiguous block, and
        // the counts are summed onto rank 0, which alone writes. compute_ms: until the sum is on
        // rank 0; compute_ms_per_rank: each rank's own block.
        ranksAgree(nullptr);
        const RankBlock block = rankBlock(specs.size(), mpiRank(), mpiSize());
        const std::vector<ObserverSpec> mine(specs.begin() + std::ptrdiff_t(block.begin),
                                             specs.begin() + std::ptrdiff_t(block.end));
        auto t1 = SteadyClock::now();
        std::vector<std::uint32_t> counts = cumulativeViewshed(f, mine, vo);
        const double blockMs = msSince(t1);
        ranksAgree(nullptr);
        const std::vector<double> rankComputeMs = ranksGatherToRoot(blockMs);
        const std::vector<double> rankRssMb = ranksGatherToRoot(peakRssMb());
        ranksSumToRoot(counts);
        computeMs = msSince(t1);
        std::uint32_t maxCount = 0;
        for (std::size_t i = 0; i < cells; ++i) {
            if (counts[i] > 0) ++visibleCells;
            maxCount = std::max(maxCount, counts[i]);
        }
        auto t2 = SteadyClock::now();
        if (mpiRank() != 0) {
            // only rank 0 holds the sums and writes
        } else if (specs.size() <= 65535) {
            std::vector<std::uint16_t> c16(counts.begin(), counts.end());
            writeRaster(opts.out, dem.info, f.nx, f.ny, c16);
        } else {
            writeRaster(opts.out, dem.info, f.nx, f.ny, counts);
        }
        writeMs = msSince(t2);
        stats["observers"] = specs.size();
        stats["ranks"] = mpiSize();
        stats["observers_per_rank"] = rankBlockSizes(specs.size(), mpiSize());
        stats["compute_ms_per_rank"] = rankComputeMs;
        stats["peak_rss_mb_per_rank"] = rankRssMb;
        if (mpiSize() > 1) {
            std::string split;
            for (int n : rankBlockSizes(specs.size(), mpiSize())) split += (split.empty() ? "" : ", ") + std::to_string(n);
            text += format("ranks      %d (MPI), observers per rank: %s\n", mpiSize(), split.c_str());
        }
        stats["max_count"] = maxCount;
        if (trajectory) {
            stats["trajectory"] = {{"file", opts.trajectory},
                                   {"samples", specs.size()},
                                   {"t_start", trajectoryStart},
                                   {"t_end", trajectoryEnd}};
            text += format("trajectory %zu samples from %s, t = %.9g .. %.9g\n", specs.size(), opts.trajectory.c_str(),
                           trajectoryStart, trajectoryEnd);
        } else {
            text += format("observers  %zu from %s\n", specs.size(), opts.observers.c_str());
        }
        text += format("method     %s, %d thread%s\n", std::string(viewshedMethodName(vo.method)).c_str(), threads,
                       threads == 1 ? "" : "s");
        text += format("seen       %zu of %zu valid cells seen by at least one %s (%.2f %%); most: %u %ss\n",
                       visibleCells, validCells, trajectory ? "sample" : "observer",
                       validCells ? 100.0 * double(visibleCells) / double(validCells) : 0.0, maxCount,
                       trajectory ? "sample" : "observer");
        if (trajectory) {
            // The three classes of Fig. 13: seen by no sample, by some, by every one.
            std::size_t always = 0;
            for (std::size_t i = 0; i < cells; ++i)
                always += f.z[i] == f.z[i] && counts[i] == std::uint32_t(specs.size());
            stats["visible_always_cells"] = always;
            stats["visible_sometimes_cells"] = visibleCells - always;
            text += format("classes    visible always %zu, visible sometimes %zu, hidden always %zu valid cells\n",
                           always, visibleCells - always, validCells - visibleCells);
        }
    } else {
        std::string where;
        if (!opts.observer.empty()) {
            where = "--observer " + opts.observer;
            observerCell = observerFromXY(dem, observerXY.x, observerXY.y, where);
        } else {
            where = "--observer-cell " + opts.observerCell;
            checkObserverCellFor(dem, observerCell, where);
        }
        auto t1 = SteadyClock::now();
        Viewshed v = computeViewshed(f, observerCell, vo);
        computeMs = msSince(t1);
        visibleCells = v.visibleCount;
        exactChecks = v.exactChecks;
        for (CellState s : v.state) {
            invisibleCells += s == CellState::Invisible;
            outOfRange += s == CellState::OutOfRange;
        }

        auto t2 = SteadyClock::now();
        if (mode == OutputMode::Visibility) {
            std::vector<std::uint8_t> px(cells);
            for (std::size_t i = 0; i < cells; ++i) {
                switch (v.state[i]) {
                case CellState::Visible: px[i] = vv; break;
                case CellState::Invisible: px[i] = iv; break;
                default: px[i] = ov; break;
                }
            }
            std::optional<double> nd;
            if (ov != vv && ov != iv) nd = double(ov);
            writeRaster(opts.out, dem.info, f.nx, f.ny, px, nd);
            stats["nodata"] = nd ? nlohmann::ordered_json(*nd) : nlohmann::ordered_json(nullptr);
        } else {
            const float nan = std::numeric_limits<float>::quiet_NaN();
            std::vector<float> val(cells, nan);
            for (std::size_t i = 0; i < cells; ++i) {
                const CellState s = v.state[i];
                if (s != CellState::Visible && s != CellState::Invisible) continue;
                const double lv = v.lowestVisible[i], g = f.z[i];
                if (mode == OutputMode::Height) val[i] = float(lv);
                else if (mode == OutputMode::Ground) val[i] = float(std::max(0.0, lv - g));
                else val[i] = float(g + vo.targetHeight - lv);
            }
            const double nd = chooseFloatNoData(dem, val);
            writeRaster(opts.out, dem.info, f.nx, f.ny, val, nd);
            stats["nodata"] = nd;
        }
        writeMs = msSince(t2);

        ViewshedObserverReport obs;
        obs.centre = cellCentre(dem.info, observerCell.x, observerCell.y);
        obs.given = opts.observer.empty() ? obs.centre : observerXY;
        obs.cell = observerCell;
        obs.ground = f.z[f.index(observerCell.x, observerCell.y)];
        obs.height = vo.observerHeight;
        obs.altitude = v.observerAltitude;
        stats["observer"] = observerStatsJson(obs);
        text += observerSummaryLine(obs);
        text += format("method     %s, %d thread%s", std::string(viewshedMethodName(vo.method)).c_str(), threads,
                       threads == 1 ? "" : "s");
        if (vo.method == ViewshedMethod::Exact) text += format(", %zu exact re-checks", exactChecks);
        text += "\n";
        text += visibleSummaryLine(visibleCells, validCells, outOfRange);
    }

    const double totalMs = msSince(start);
    const double rss = peakRssMb();
    text += timeSummaryLine(readMs, computeMs, writeMs, totalMs, rss);
    text += "wrote      " + opts.out + " (" + (cumulative ? std::string("observer counts") : opts.mode) + ")\n";

    if (!opts.stats.empty() && mpiRank() == 0) {
        ViewshedStatsReport r;
        r.mode = cumulative ? std::string("cumulative") : opts.mode;
        r.method = vo.method;
        r.threads = threads;
        r.nx = f.nx;
        r.ny = f.ny;
        r.cellX = f.cellX;
        r.cellY = f.cellY;
        r.geographic = dem.info.geographic;
        r.middle = stats;
        r.sweepLines = vo.method == ViewshedMethod::Sweep ? vo.sweepLines : 1;
        r.cells = cells;
        r.validCells = validCells;
        r.visibleCells = visibleCells;
        r.invisibleCells = invisibleCells;
        r.outOfRangeCells = outOfRange;
        r.cumulative = cumulative;
        r.exactChecks = exactChecks;
        r.readMs = readMs;
        r.computeMs = computeMs;
        r.writeMs = writeMs;
        r.totalMs = totalMs;
        r.peakRssMb = rss;
        r.streamed = false;
        const nlohmann::ordered_json s = viewshedStatsJson(opts, vo, r);
        writeFileAtomic(opts.stats, s.dump(2) + "\n");
        text += "stats      " + opts.stats + "\n";
    }
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace vantage::cli
