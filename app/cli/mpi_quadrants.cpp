// A single observer's quadrants across MPI ranks: see mpi_quadrants.h.
#include "app/cli/mpi_quadrants.h"

#include "app/cli/common.h"
#include "app/cli/mpi_ranks.h"
#include "app/cli/viewshed_report.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/raster_io.h"
#include "engine/io/raster_stream.h"
#include "engine/parallel.h"
#include "engine/terrain_stream.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace vantage::cli {

namespace {


// The rectangle streamViewshed emits for `quadrants` around cell (oc, orow) of an nx x ny raster:
// the union of the quadrants' columns (east: oc .. nx - 1, west: 0 .. oc) and rows (south:
// orow .. ny - 1, north: 0 .. orow).
RankRect rectOf(unsigned quadrants, glm::ivec2 o, int nx, int ny) {
    RankRect r;
    if (quadrants == 0) return r;
    const bool east = quadrants & (kQuadrantSouthEast | kQuadrantNorthEast);
    const bool west = quadrants & (kQuadrantSouthWest | kQuadrantNorthWest);
    const bool south = quadrants & (kQuadrantSouthEast | kQuadrantSouthWest);
    const bool north = quadrants & (kQuadrantNorthEast | kQuadrantNorthWest);
    r.col0 = west ? 0 : o.x;
    r.cols = (east ? nx : o.x + 1) - r.col0;
    r.row0 = north ? 0 : o.y;
    r.rows = (south ? ny : o.y + 1) - r.row0;
    return r;
}

std::string quadrantNames(unsigned q) {
    std::string s;
    const std::pair<unsigned, const char*> names[] = {{kQuadrantSouthEast, "SE"},
                                                      {kQuadrantSouthWest, "SW"},
                                                      {kQuadrantNorthEast, "NE"},
                                                      {kQuadrantNorthWest, "NW"}};
    for (const auto& [bit, name] : names)
        if (q & bit) s.append(s.empty() ? "" : "+").append(name);  // (append: GCC 12 warns falsely on "+" + string)
    return s.empty() ? "-" : s;
}

}  // namespace

unsigned quadrantsOfRank(int rank, int size) {
    if (size <= 1) return kAllQuadrants;
    // Unions that are rectangles (streamViewshed emits the union of the columns of the quadrants
    // on each side), as even as the count allows.
    if (size == 2) return rank == 0 ? kQuadrantSouthEast | kQuadrantNorthEast : kQuadrantSouthWest | kQuadrantNorthWest;
    if (size == 3) return rank == 0 ? kQuadrantSouthEast | kQuadrantSouthWest : rank == 1 ? kQuadrantNorthEast : kQuadrantNorthWest;
    const unsigned one[4] = {kQuadrantSouthEast, kQuadrantSouthWest, kQuadrantNorthEast, kQuadrantNorthWest};
    return rank < 4 ? one[rank] : 0u;
}

int runViewshedQuadrants(const StreamedViewshedRequest& req, std::ostream& out) {
    const ViewshedCommandOptions& opts = *req.opts;
    const ViewshedOptions& vo = req.vo;
    const int rank = mpiRank(), size = mpiSize();
    const std::string ranksText = "across MPI ranks (mpirun -np " + std::to_string(size) + ") a single observer";
    if (req.mode != ViewshedOutput::Visibility)
        throw InputError(ranksText + " is split into quadrants for --mode visibility only (got --mode " + opts.mode +
                         "); run it without mpirun");
    if (vo.method != ViewshedMethod::Sweep)
        throw InputError(ranksText + " is split into quadrants for --method sweep only (the exact re-check walks "
                                     "rays over all rows); run it without mpirun");

    // ---- open (the header only; every rank) ----
    auto t0 = SteadyClock::now();
    std::unique_ptr<GeoTiffRowSource> src = GeoTiffRowSource::open(opts.dem);
    if (!src)
        throw InputError(ranksText + " needs a GeoTIFF DEM that the streaming reader decodes (" + opts.dem +
                         " is not one); run it without mpirun");
    const double openMs = msSince(t0);
    const Dem& hdr = src->header();
    const RasterInfo& info = hdr.info;
    const int nx = hdr.field.nx, ny = hdr.field.ny;
    const std::size_t cells = std::size_t(nx) * std::size_t(ny);
    glm::ivec2 cell = req.observerCell;
    const std::string where = req.byXY ? "--observer " + opts.observer : "--observer-cell " + opts.observerCell;
    if (req.byXY) {
        try {
            cell = cellOf(info, nx, ny, req.observerXY.x, req.observerXY.y);
        } catch (const InputError& e) {
            throw InputError(where + ": " + e.what());
        }
    }
    ranksAgree(nullptr);  // every rank opened the DEM and placed the observer

    // ---- this rank's quadrants, streamed; its rectangle's states kept ----
    const unsigned mine = quadrantsOfRank(rank, size);
    std::vector<RankRect> rects;
    for (int r = 0; r < size; ++r) rects.push_back(rectOf(quadrantsOfRank(r, size), cell, nx, ny));
    const RankRect& rect = rects[std::size_t(rank)];
    // Rank 0 writes its rows straight into the whole raster's states; the others into their
    // rectangle, sent afterwards.
    std::vector<std::uint8_t> full(rank == 0 ? cells : 0), local(rank == 0 ? 0 : rect.cells());
    double ground = 0.0;
    StreamedViewshed res;
    const auto t1 = SteadyClock::now();
    if (mine != 0) {
        auto sink = [&](const ViewshedRow& r) {
            if (r.col0 != rect.col0 || r.cols != rect.cols || r.row < rect.row0 || r.row >= rect.row0 + rect.rows)
                throw std::logic_error(format("quadrants: row %d columns %d + %d outside the expected rectangle", r.row,
                                              r.col0, r.cols));
            if (r.row == cell.y) ground = r.z[cell.x - r.col0];
            std::uint8_t* dst = rank == 0 ? full.data() + std::size_t(r.row) * std::size_t(nx) + std::size_t(r.col0)
                                          : local.data() + std::size_t(r.row - rect.row0) * std::size_t(rect.cols);
            static_assert(sizeof(CellState) == 1);
            std::memcpy(dst, r.state, std::size_t(r.cols));
        };
        ViewshedOptions so = vo;
        so.lowestVisible = false;
        so.shadowAltitude = false;
        StreamOptions sopt;
        sopt.quadrants = mine;
        try {
            res = streamViewshed(*src, cell, so, sink, sopt);
        } catch (const InputError& e) {
            if (e.field == "observer") throw InputError(where + ": " + info.path + ": " + e.what(), e.field);
            throw;
        }
    }
    const double ownMs = msSince(t1);
    ranksAgree(nullptr);  // every rank has its quadrants
    const std::vector<double> rankComputeMs = ranksGatherToRoot(ownMs);
    ranksGatherRectsToRoot(rects, local, full, nx);
    std::vector<std::uint8_t>().swap(local);
    const double computeMs = msSince(t1);  // until rank 0 has every quadrant
    const std::vector<double> rankRssMb = ranksGatherToRoot(peakRssMb());
    if (rank != 0) return kExitOk;

    // ---- rank 0: counts, values (in place), output ----
    std::size_t validCells = 0, visibleCells = 0, invisibleCells = 0, outOfRange = 0;
    const std::uint8_t vv = req.visibleValue, iv = req.invisibleValue, ov = req.outOfRangeValue;
    for (std::uint8_t& b : full) {
        const CellState s = CellState(b);
        validCells += s != CellState::NoData;
        visibleCells += s == CellState::Visible;
        invisibleCells += s == CellState::Invisible;
        outOfRange += s == CellState::OutOfRange;
        b = s == CellState::Visible ? vv : s == CellState::Invisible ? iv : ov;
    }
    std::optional<double> noData;
    if (ov != vv && ov != iv) noData = double(ov);
    const auto t2 = SteadyClock::now();
    writeRaster(opts.out, info, nx, ny, full, noData);
    const double writeMs = msSince(t2);
    const int threads = parallel::resolveThreads(opts.threads);

    std::string text;
    text += format("dem        %s: %d x %d cells, %.6g x %.6g m%s, %zu valid\n", opts.dem.c_str(), nx, ny, hdr.field.cellX,
                   hdr.field.cellY, info.geographic ? " (geographic: from the latitude)" : "", validCells);
    ViewshedObserverReport obs;
    obs.centre = cellCentre(info, cell.x, cell.y);
    obs.given = req.byXY ? req.observerXY : obs.centre;
    obs.cell = cell;
    obs.ground = ground;
    obs.height = vo.observerHeight;
    obs.altitude = res.observerAltitude;
    text += observerSummaryLine(obs);
    std::string split;
    for (int r = 0; r < size; ++r) split.append(r ? ", " : "").append(quadrantNames(quadrantsOfRank(r, size)));
    text += format("ranks      %d (MPI), quadrants per rank: %s\n", size, split.c_str());
    text += format("method     %s, %d thread%s a rank, streamed by quadrants\n",
                   std::string(viewshedMethodName(vo.method)).c_str(), threads, threads == 1 ? "" : "s");
    text += visibleSummaryLine(visibleCells, validCells, outOfRange);
    const double totalMs = msSince(req.start);
    const double rss = peakRssMb();
    std::string rssText;
    for (std::size_t r = 0; r < rankRssMb.size(); ++r) rssText += format("%s%.1f", r ? ", " : "", rankRssMb[r]);
    text += "time       open " + fmtMs(openMs) + ", compute " + fmtMs(computeMs) + ", write " + fmtMs(writeMs) +
            ", total " + fmtMs(totalMs) + "; peak RSS per rank " + rssText + " MiB\n";
    text += "wrote      " + opts.out + " (" + opts.mode + ")\n";

    if (!opts.stats.empty()) {
        ViewshedStatsReport rep = streamedStatsReport(opts, vo, threads, hdr, noData, obs);
        rep.cells = cells;
        rep.validCells = validCells;
        rep.visibleCells = visibleCells;
        rep.invisibleCells = invisibleCells;
        rep.outOfRangeCells = outOfRange;
        rep.readMs = openMs;
        rep.computeMs = computeMs;
        rep.writeMs = writeMs;
        rep.totalMs = totalMs;
        rep.peakRssMb = rss;
        nlohmann::ordered_json s = viewshedStatsJson(opts, vo, rep);
        s["ranks"] = size;
        nlohmann::ordered_json q = nlohmann::ordered_json::array();
        for (int r = 0; r < size; ++r) q.push_back(quadrantNames(quadrantsOfRank(r, size)));
        s["quadrants_per_rank"] = q;
        nlohmann::ordered_json cellsPerRank = nlohmann::ordered_json::array();
        for (const RankRect& r : rects) cellsPerRank.push_back(r.cells());
        s["cells_per_rank"] = cellsPerRank;
        s["compute_ms_per_rank"] = rankComputeMs;
        s["peak_rss_mb_per_rank"] = rankRssMb;
        writeFileAtomic(opts.stats, s.dump(2) + "\n");
        text += "stats      " + opts.stats + "\n";
    }
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace vantage::cli
