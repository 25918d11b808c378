// The streamed path of `vantage viewshed`: see viewshed_stream.h.
#include "app/cli/viewshed_stream.h"

#include "app/cli/common.h"
#include "app/cli/viewshed_report.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/raster_io.h"
#include "engine/io/raster_stream.h"
#include "engine/parallel.h"
#include "engine/terrain_stream.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace vantage::cli {

namespace {

// Not streamed after all: the in-memory path runs (nothing was written).
struct FallBack {};


}  // namespace

std::optional<int> runViewshedStreamed(const StreamedViewshedRequest& req, std::ostream& out) {
    const ViewshedCommandOptions& opts = *req.opts;
    const ViewshedOptions& vo = req.vo;
    if (vo.method != ViewshedMethod::Sweep || rasterFormatFor(opts.out) != RasterFormat::GeoTiff) return std::nullopt;

    // ---- open (the header only) ----
    auto t0 = SteadyClock::now();
    std::unique_ptr<GeoTiffRowSource> src = GeoTiffRowSource::open(opts.dem);
    if (!src) return std::nullopt;
    double readMs = msSince(t0);
    const Dem& hdr = src->header();
    const RasterInfo& info = hdr.info;
    const int nx = hdr.field.nx, ny = hdr.field.ny;
    const std::size_t cells = std::size_t(nx) * std::size_t(ny);

    // The observer, with the in-memory path's messages (observerFromXY, checkObserverCellFor).
    glm::ivec2 cell = req.observerCell;
    const std::string where = req.byXY ? "--observer " + opts.observer : "--observer-cell " + opts.observerCell;
    if (req.byXY) {
        try {
            cell = cellOf(info, nx, ny, req.observerXY.x, req.observerXY.y);
        } catch (const InputError& e) {
            throw InputError(where + ": " + e.what());
        }
    }

    // ---- the output: values per row as the in-memory path computes them ----
    const bool vis = req.mode == ViewshedOutput::Visibility;
    std::optional<double> noData;
    if (vis) {
        if (req.outOfRangeValue != req.visibleValue && req.outOfRangeValue != req.invisibleValue)
            noData = double(req.outOfRangeValue);
    } else {
        // chooseFloatNoData's first candidate; should a valid cell take it, the in-memory path
        // (which looks at every value first) runs instead.
        if (info.hasNoData && std::isfinite(info.noData) && std::abs(info.noData) <= double(std::numeric_limits<float>::max()))
            noData = double(float(info.noData));
        else
            noData = -9999.0;
    }
    std::unique_ptr<StreamedGeoTiffWriter> writer = StreamedGeoTiffWriter::open(
        opts.out, info, nx, ny, vis ? geotiff::SampleType::UInt8 : geotiff::SampleType::Float32, noData);
    if (!writer) return std::nullopt;
    const float ndf = noData ? float(*noData) : 0.0f;

    std::size_t validCells = 0, invisibleCells = 0, outOfRange = 0;
    double ground = 0.0;
    std::vector<std::uint8_t> px(vis ? std::size_t(nx) : 0);
    std::vector<float> val(vis ? 0 : std::size_t(nx));
    const double ht = vo.targetHeight;
    const std::uint8_t vv = req.visibleValue, iv = req.invisibleValue, ov = req.outOfRangeValue;
    auto sink = [&](const ViewshedRow& r) {
        if (r.row == cell.y) ground = r.z[cell.x - r.col0];
        // Counts and values in local variables through restrict pointers: the states are bytes,
        // which may alias anything, and would otherwise keep every counter in memory.
        const std::uint8_t* __restrict st = reinterpret_cast<const std::uint8_t*>(r.state);
        const int n = r.cols;
        std::size_t nd = 0, inv = 0, oor = 0;
        if (vis) {  // counts and values in one pass
            std::uint8_t* __restrict p = px.data();
            const std::uint8_t v1 = vv, v0 = iv, vr = ov;  // (locals: not reloaded through p)
            for (int c = 0; c < n; ++c) {
                const std::uint8_t x = st[c];
                nd += x == std::uint8_t(CellState::NoData);
                inv += x == std::uint8_t(CellState::Invisible);
                oor += x == std::uint8_t(CellState::OutOfRange);
                p[c] = x == std::uint8_t(CellState::Visible) ? v1 : (x == std::uint8_t(CellState::Invisible) ? v0 : vr);
            }
        } else {
            for (int c = 0; c < n; ++c) {
                nd += st[c] == std::uint8_t(CellState::NoData);
                inv += st[c] == std::uint8_t(CellState::Invisible);
                oor += st[c] == std::uint8_t(CellState::OutOfRange);
            }
        }
        validCells += std::size_t(n) - nd;
        invisibleCells += inv;
        outOfRange += oor;
        if (vis) {
            writer->writeRow(r.row, px.data());
            return;
        }
        bool taken = false;
        for (int c = 0; c < r.cols; ++c) {
            const CellState s = r.state[c];
            float v = ndf;
            if (s == CellState::Visible || s == CellState::Invisible) {
                const double lv = r.lowestVisible[c], g = r.z[c];
                if (req.mode == ViewshedOutput::Height) v = float(lv);
                else if (req.mode == ViewshedOutput::Ground) v = float(std::max(0.0, lv - g));
                else v = float(g + ht - lv);
                if (std::isnan(v)) v = ndf;  // (as writeRaster: NaN cells are nodata)
                else taken = taken || v == ndf;
            }
            val[std::size_t(c)] = v;
        }
        if (taken) throw FallBack{};
        writer->writeRow(r.row, val.data());
    };

    ViewshedOptions so = vo;
    so.lowestVisible = !vis;
    so.shadowAltitude = false;
    StreamedViewshed res;
    try {
        res = streamViewshed(*src, cell, so, sink);
    } catch (const FallBack&) {
        return std::nullopt;
    } catch (const StreamReadError&) {
        return std::nullopt;  // readDem words it (through GDAL), as without streaming
    } catch (const InputError& e) {
        if (e.field == "observer") throw InputError(where + ": " + info.path + ": " + e.what(), e.field);
        throw;
    }
    const auto t2 = SteadyClock::now();
    writer->finish();
    const double finishMs = msSince(t2);
    readMs += res.readMs;
    const double computeMs = res.computeMs;
    const double writeMs = res.sinkMs + finishMs;
    const std::size_t visibleCells = res.visibleCount;
    const int threads = parallel::resolveThreads(opts.threads);

    // ---- summary and stats: the in-memory path's ----
    std::string text;
    text += format("dem        %s: %d x %d cells, %.6g x %.6g m%s, %zu valid\n", opts.dem.c_str(), nx, ny,
                   hdr.field.cellX, hdr.field.cellY, info.geographic ? " (geographic: from the latitude)" : "", validCells);
    ViewshedObserverReport obs;
    obs.centre = cellCentre(info, cell.x, cell.y);
    obs.given = req.byXY ? req.observerXY : obs.centre;
    obs.cell = cell;
    obs.ground = ground;
    obs.height = vo.observerHeight;
    obs.altitude = res.observerAltitude;
    text += observerSummaryLine(obs);
    const int sweepThreads = opts.threads == 0 ? std::max(1, threads - 1) : threads;  // (streamViewshed's choice)
    text += format("method     %s, %d thread%s, streamed (%d sweeping, 1 reading and writing)\n",
                   std::string(viewshedMethodName(vo.method)).c_str(), threads, threads == 1 ? "" : "s", sweepThreads);
    text += visibleSummaryLine(visibleCells, validCells, outOfRange);
    const double totalMs = msSince(req.start);
    const double rss = peakRssMb();
    text += timeSummaryLine(readMs, computeMs, writeMs, totalMs, rss);
    text += "wrote      " + opts.out + " (" + opts.mode + ")\n";

    if (!opts.stats.empty()) {
        ViewshedStatsReport r = streamedStatsReport(opts, vo, threads, hdr, noData, obs);
        r.cells = cells;
        r.validCells = validCells;
        r.visibleCells = visibleCells;
        r.invisibleCells = invisibleCells;
        r.outOfRangeCells = outOfRange;
        r.readMs = readMs;
        r.computeMs = computeMs;
        r.writeMs = writeMs;
        r.totalMs = totalMs;
        r.peakRssMb = rss;
        nlohmann::ordered_json s = viewshedStatsJson(opts, vo, r);
        s["wait_ms"] = res.waitMs;
        writeFileAtomic(opts.stats, s.dump(2) + "\n");
        text += "stats      " + opts.stats + "\n";
    }
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace vantage::cli
