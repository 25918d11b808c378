#include "app/cli/viewshed_report.h"

#include "app/cli/common.h"

namespace vantage::cli {

std::string fmtMs(double ms) { return format("%.1f ms", ms); }

nlohmann::ordered_json observerStatsJson(const ViewshedObserverReport& o) {
    nlohmann::ordered_json j;
    j["x"] = o.given.x;
    j["y"] = o.given.y;
    j["col"] = o.cell.x;
    j["row"] = o.cell.y;
    j["ground"] = o.ground;
    j["height"] = o.height;
    j["altitude"] = o.altitude;
    return j;
}

std::string observerSummaryLine(const ViewshedObserverReport& o) {
    return format("observer   cell (%d, %d), centre (%.10g, %.10g); ground %.6g m, eye at %.6g m\n", o.cell.x, o.cell.y,
                  o.centre.x, o.centre.y, o.ground, o.altitude);
}

std::string visibleSummaryLine(std::size_t visible, std::size_t valid, std::size_t outOfRange) {
    std::string text = format("visible    %zu of %zu valid cells (%.2f %%)", visible, valid,
                              valid ? 100.0 * double(visible) / double(valid) : 0.0);
    if (outOfRange) text += format("; %zu beyond --max-distance", outOfRange);
    return text + "\n";
}

std::string timeSummaryLine(double readMs, double computeMs, double writeMs, double totalMs, double rssMb) {
    return "time       read " + fmtMs(readMs) + ", compute " + fmtMs(computeMs) + ", write " + fmtMs(writeMs) +
           ", total " + fmtMs(totalMs) + format("; peak RSS %.1f MiB\n", rssMb);
}

ViewshedStatsReport streamedStatsReport(const ViewshedCommandOptions& opts, const ViewshedOptions& vo, int threads,
                                        const Dem& header, std::optional<double> noData,
                                        const ViewshedObserverReport& observer) {
    ViewshedStatsReport r;
    r.mode = opts.mode;
    r.method = vo.method;
    r.threads = threads;
    r.nx = header.field.nx;
    r.ny = header.field.ny;
    r.cellX = header.field.cellX;
    r.cellY = header.field.cellY;
    r.geographic = header.info.geographic;
    r.middle["nodata"] = noData ? nlohmann::ordered_json(*noData) : nlohmann::ordered_json(nullptr);
    r.middle["observer"] = observerStatsJson(observer);
    r.sweepLines = vo.sweepLines;
    r.streamed = true;
    return r;
}

nlohmann::ordered_json viewshedStatsJson(const ViewshedCommandOptions& opts, const ViewshedOptions& vo,
                                         const ViewshedStatsReport& r) {
    nlohmann::ordered_json s;
    s["command"] = "viewshed";
    s["dem"] = opts.dem;
    s["out"] = opts.out;
    s["mode"] = r.mode;
    s["method"] = std::string(viewshedMethodName(r.method));
    s["threads"] = r.threads;
    s["nx"] = r.nx;
    s["ny"] = r.ny;
    s["cell_size_m"] = {r.cellX, r.cellY};
    s["geographic"] = r.geographic;
    for (const auto& [k, v] : r.middle.items()) s[k] = v;
    s["sweep_lines"] = r.sweepLines;
    s["options"] = {{"observer_height", vo.observerHeight},
                    {"target_height", vo.targetHeight},
                    {"max_distance", vo.maxDistance},
                    {"curvature_coefficient", vo.curvatureCoefficient}};
    s["cells"] = r.cells;
    s["valid_cells"] = r.validCells;
    s["visible_cells"] = r.visibleCells;
    if (!r.cumulative) {
        s["invisible_cells"] = r.invisibleCells;
        s["out_of_range_cells"] = r.outOfRangeCells;
    }
    s["exact_checks"] = r.exactChecks;
    s["read_ms"] = r.readMs;
    s["compute_ms"] = r.computeMs;
    s["write_ms"] = r.writeMs;
    s["total_ms"] = r.totalMs;
    s["peak_rss_mb"] = r.peakRssMb;
    s["streamed"] = r.streamed;
    return s;
}

}  // namespace vantage::cli
