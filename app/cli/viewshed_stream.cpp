// The streamed path of `vantage viewshed`: see viewshed_stream.h.
#include "app/cli/viewshed_stream.h"

#include "app/cli/common.h"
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

std::string fmtMs(double ms) { return format("%.1f ms", ms); }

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
    const glm::dvec2 centre = cellCentre(info, cell.x, cell.y);
    text += format("observer   cell (%d, %d), centre (%.10g, %.10g); ground %.6g m, eye at %.6g m\n", cell.x, cell.y,
                   centre.x, centre.y, ground, res.observerAltitude);
    const int sweepThreads = opts.threads == 0 ? std::max(1, threads - 1) : threads;  // (streamViewshed's choice)
    text += format("method     %s, %d thread%s, streamed (%d sweeping, 1 reading and writing)\n",
                   std::string(viewshedMethodName(vo.method)).c_str(), threads, threads == 1 ? "" : "s", sweepThreads);
    text += format("visible    %zu of %zu valid cells (%.2f %%)", visibleCells, validCells,
                   validCells ? 100.0 * double(visibleCells) / double(validCells) : 0.0);
    if (outOfRange) text += format("; %zu beyond --max-distance", outOfRange);
    text += "\n";
    const double totalMs = msSince(req.start);
    const double rss = peakRssMb();
    text += "time       read " + fmtMs(readMs) + ", compute " + fmtMs(computeMs) + ", write " + fmtMs(writeMs) +
            ", total " + fmtMs(totalMs) + format("; peak RSS %.1f MiB\n", rss);
    text += "wrote      " + opts.out + " (" + opts.mode + ")\n";

    if (!opts.stats.empty()) {
        nlohmann::ordered_json s;
        s["command"] = "viewshed";
        s["dem"] = opts.dem;
        s["out"] = opts.out;
        s["mode"] = opts.mode;
        s["method"] = std::string(viewshedMethodName(vo.method));
        s["threads"] = threads;
        s["nx"] = nx;
        s["ny"] = ny;
        s["cell_size_m"] = {hdr.field.cellX, hdr.field.cellY};
        s["geographic"] = info.geographic;
        s["nodata"] = noData ? nlohmann::ordered_json(*noData) : nlohmann::ordered_json(nullptr);
        nlohmann::ordered_json o;
        o["x"] = req.byXY ? req.observerXY.x : centre.x;
        o["y"] = req.byXY ? req.observerXY.y : centre.y;
        o["col"] = cell.x;
        o["row"] = cell.y;
        o["ground"] = ground;
        o["height"] = vo.observerHeight;
        o["altitude"] = res.observerAltitude;
        s["observer"] = o;
        s["sweep_lines"] = vo.sweepLines;
        s["options"] = {{"observer_height", vo.observerHeight},
                        {"target_height", vo.targetHeight},
                        {"max_distance", vo.maxDistance},
                        {"curvature_coefficient", vo.curvatureCoefficient}};
        s["cells"] = cells;
        s["valid_cells"] = validCells;
        s["visible_cells"] = visibleCells;
        s["invisible_cells"] = invisibleCells;
        s["out_of_range_cells"] = outOfRange;
        s["exact_checks"] = 0;
        s["read_ms"] = readMs;
        s["compute_ms"] = computeMs;
        s["write_ms"] = writeMs;
        s["total_ms"] = totalMs;
        s["peak_rss_mb"] = rss;
        s["streamed"] = true;
        s["wait_ms"] = res.waitMs;
        writeFileAtomic(opts.stats, s.dump(2) + "\n");
        text += "stats      " + opts.stats + "\n";
    }
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace vantage::cli
