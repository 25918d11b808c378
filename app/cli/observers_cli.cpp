#include "app/cli/observers_cli.h"

#include "app/cli/contour_json.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/volume_io.h"
#include "engine/level_set.h"
#include "engine/multi_observer.h"
#include "engine/parallel.h"
#include "engine/visibility.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <sstream>

namespace vantage::cli {

namespace {

template <int D>
typename Grid<D>::Vec toVec(const glm::dvec3& p) {
    typename Grid<D>::Vec v;
    for (int a = 0; a < D; ++a) v[a] = p[a];
    return v;
}

// "FILE:LINE" of an observer, the origin its check errors are prefixed with.
std::string whereOf(const std::string& path, const PointLine& l) { return path + ":" + std::to_string(l.line); }

// The observers as engine points, each checked (outside the grid, inside an occluder) with the
// error naming its line: against the sampled phi for the grid methods, the occluders' continuous
// phi for the exact one (phi null).
template <int D>
std::vector<typename Grid<D>::Vec> checkedObservers(const std::vector<PointLine>& lines, const std::string& path,
                                                    const Field<D>* phi, const Grid<D>& grid, const Occluders<D>& occ) {
    std::vector<typename Grid<D>::Vec> obs;
    obs.reserve(lines.size());
    for (const PointLine& l : lines) {
        const typename Grid<D>::Vec v = toVec<D>(l.p);
        if (phi) checkObserverFrom<D>(*phi, v, whereOf(path, l));
        else checkObserverExact<D>(grid, occ, v, whereOf(path, l));
        obs.push_back(v);
    }
    return obs;
}

template <int D>
int solveObserversD(const SolveOptions& opts, const LoadedScene& ls, VisibilityMethod method,
                    SteadyClock::time_point start, std::ostream& out) {
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const std::vector<PointLine> lines = readObserversFile(opts.observers, D);

    int threads = 1;
    double phiMs = 0.0, writeMs = 0.0;
    std::vector<double> solveMs;
    MultiObserverStats best;
    Field<D> exactCount;
    const Field<D>* count = nullptr;
    MultiObserverSolver<D> solver;
    std::vector<typename Grid<D>::Vec> observers;

    if (method == VisibilityMethod::Exact) {
        observers = checkedObservers<D>(lines, opts.observers, nullptr, grid, occ);
        threads = parallel::resolveThreads(opts.threads);
        for (int k = 0; k < opts.repeat; ++k) {
            const auto t0 = SteadyClock::now();
            exactCount = Field<D>(grid, 0.0f);
            std::vector<double> perObserver;
            for (const auto& o : observers) {
                const auto t1 = SteadyClock::now();
                const Field<D> psi = exactVisibility<D>(grid, occ, o, threads);
                for (std::size_t i = 0; i < psi.values.size(); ++i) exactCount[i] += psi[i] >= 0.0f ? 1.0f : 0.0f;
                perObserver.push_back(msSince(t1));
            }
            solveMs.push_back(msSince(t0));
            if (solveMs.back() <= *std::min_element(solveMs.begin(), solveMs.end())) best.observerMs = perObserver;
        }
        count = &exactCount;
    } else {
        const auto t0 = SteadyClock::now();
        const Field<D> phi = sampleLevelSet<D>(grid, occ);
        phiMs = msSince(t0);
        observers = checkedObservers<D>(lines, opts.observers, &phi, grid, occ);
        solver.setOptions(SweepOptions{method, opts.threads});
        threads = solver.threadCount();
        for (int k = 0; k < opts.repeat; ++k) {
            solver.solve(phi, observers);
            solveMs.push_back(solver.stats().solveMs);
            if (solveMs.back() <= *std::min_element(solveMs.begin(), solveMs.end()))
                best.observerMs = solver.stats().observerMs;
        }
        count = &solver.count();
    }
    {
        MultiObserverStats s = countStats<D>(*count, observers.size());
        s.observerMs = std::move(best.observerMs);
        best = std::move(s);
    }
    double countMin = 0.0, countMax = 0.0;
    if (!count->values.empty()) {
        auto [lo, hi] = std::minmax_element(count->values.begin(), count->values.end());
        countMin = *lo;
        countMax = *hi;
    }
    if (!opts.out.empty()) {
        const auto t0 = SteadyClock::now();
        writeVolume<D>(opts.out, *count, "count");
        writeMs = msSince(t0);
    }
    const double bestMs = *std::min_element(solveMs.begin(), solveMs.end());
    const double totalMs = msSince(start);
    const double rss = peakRssMb();
    const std::size_t nodesNone = best.nodes - best.nodesAny;

    if (!opts.stats.empty()) {
        nlohmann::ordered_json s = solveStatsHeader<D>(scene.source, grid, std::string(methodName(method)), threads, opts.repeat);
        s["observer"] = nlohmann::ordered_json::array();
        for (const auto& o : observers) s["observer"].push_back(pointJson<D>(o, -1));
        s["occluders"] = occ.count();
        s["solve_ms"] = bestMs;
        s["solve_ms_all"] = solveMs;
        s["phi_ms"] = phiMs;
        s["write_ms"] = writeMs;
        s["total_ms"] = totalMs;
        s["hidden_fraction"] = best.fractionNone;
        s["hidden_nodes"] = nodesNone;
        s["psi_min"] = countMin;
        s["psi_max"] = countMax;
        s["peak_rss_mb"] = rss;
        s["out"] = opts.out.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(opts.out);
        s["observers"] = observers.size();
        s["observers_file"] = opts.observers;
        s["fraction_all"] = best.fractionAll;
        s["fraction_any"] = best.fractionAny;
        s["fraction_none"] = best.fractionNone;
        s["nodes_all"] = best.nodesAll;
        s["nodes_any"] = best.nodesAny;
        s["observer_ms"] = best.observerMs;
        s["field"] = "count";
        writeFileAtomic(opts.stats, s.dump(2) + "\n");
    }

    std::string text = sceneSummaryLines<D>(scene, grid, occ.count());
    text += format("observers %zu from %s\n", observers.size(), opts.observers.c_str());
    text += format("method    %s, %d thread%s\n", std::string(methodName(method)).c_str(), threads,
                   threads == 1 ? "" : "s");
    text += format("solve     %.3f ms for %zu observers (best of %d; %.3f ms per observer)", bestMs, observers.size(),
                   opts.repeat, bestMs / double(observers.size()));
    if (method != VisibilityMethod::Exact) text += format("; phi %.3f ms", phiMs);
    text += format("; total %.3f ms; peak RSS %.1f MiB\n", totalMs, rss);
    text += format("seen by   all %.4f, at least one %.4f, none %.4f (fractions of nodes)\n", best.fractionAll,
                   best.fractionAny, best.fractionNone);
    if (!opts.out.empty()) {
        text += "wrote     " + opts.out + " (count: observers seeing each node)";
        if (volumeFormatFor(opts.out) == VolumeFormat::Raw) text += " + " + rawHeaderPath(opts.out);
        text += "\n";
    }
    if (!opts.stats.empty()) text += "stats     " + opts.stats + "\n";
    out << text;
    out.flush();
    return kExitOk;
}

template <int D>
std::string answerObserversD(const LoadedScene& ls, VisibilityMethod method, const std::vector<PointLine>& points,
                             const std::string& pointsName, const std::string& observersPath) {
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const std::vector<PointLine> lines = readObserversFile(observersPath, D);

    // The points first, as query checks them.
    std::vector<typename Grid<D>::Vec> pts;
    pts.reserve(points.size());
    glm::dvec3 lo3(0.0), hi3(0.0);
    for (int a = 0; a < D; ++a) lo3[a] = grid.origin[a], hi3[a] = grid.maxCorner()[a];
    const int decimals = decimalsForSpacing(grid.minSpacing());
    for (const PointLine& pt : points) {
        const typename Grid<D>::Vec v = toVec<D>(pt.p);
        if (!grid.contains(v))
            throw InputError(pointsName + ":" + std::to_string(pt.line) + ": point " + formatPoint(pt.p, D, decimals) +
                             " is outside the domain " + formatPoint(lo3, D, decimals) + " .. " +
                             formatPoint(hi3, D, decimals));
        pts.push_back(v);
    }

    std::vector<int> count(pts.size(), 0);
    if (method == VisibilityMethod::Exact) {
        const auto observers = checkedObservers<D>(lines, observersPath, nullptr, grid, occ);
        for (const auto& o : observers)
            for (std::size_t i = 0; i < pts.size(); ++i) {
                const double m = occ.minOnSegment(o, pts[i]);
                count[i] += !std::isfinite(m) || m >= 0.0 ? 1 : 0;  // no occluders: visible
            }
    } else {
        const Field<D> phi = sampleLevelSet<D>(grid, occ);
        const auto observers = checkedObservers<D>(lines, observersPath, &phi, grid, occ);
        VisibilitySolver<D> solver(SweepOptions{method, 0});
        // psi of each observer interpolated at the points as query does (Field::sample), not the
        // count field interpolated (which would mix neighbouring nodes' counts).
        for (const auto& o : observers) {
            const Field<D>& psi = solver.solve(phi, o);
            for (std::size_t i = 0; i < pts.size(); ++i) count[i] += psi.sample(pts[i]) >= 0.0 ? 1 : 0;
        }
    }
    const int k = int(lines.size());
    std::string text;
    text.reserve(pts.size() * 8);
    for (int c : count) text += format("%d %d %d\n", c == k ? 1 : 0, c > 0 ? 1 : 0, c);
    return text;
}

template <int D>
ViewerObservers applyViewerObserversD(LoadedScene& ls, const std::string& path) {
    Scene& scene = ls.scene;
    if (!scene.rays.straight())
        throw InputError("--observers: " + scene.source + " bends the rays (\"rays\"); several observers need straight rays");
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const std::vector<PointLine> lines = readObserversFile(path, D);
    const bool grouped = occ.grouping.enabled();
    const int decimals = decimalsForSpacing(grid.minSpacing());
    glm::dvec3 lo3(0.0), hi3(0.0);
    for (int a = 0; a < D; ++a) lo3[a] = grid.origin[a], hi3[a] = grid.maxCorner()[a];
    ViewerObservers out;
    for (const PointLine& l : lines) {
        const typename Grid<D>::Vec v = toVec<D>(l.p);
        if (!grouped) {
            checkObserverExact<D>(grid, occ, v, whereOf(path, l));
        } else if (!grid.contains(v)) {  // (the grouped phi exists on the grid only)
            throw InputError(whereOf(path, l) + ": observer " + formatPoint(l.p, D, decimals) + " is outside the domain " +
                                 formatPoint(lo3, D, decimals) + " .. " + formatPoint(hi3, D, decimals),
                             "observer");
        }
        glm::dvec3 p = l.p;
        if (D == 2) p.z = 0.0;
        if (&l == &lines.front()) {
            scene.observer = p;
            ls.observerOrigin = whereOf(path, l);
            // The grouping scale grows with the distance from the command's observer (as --observer).
            scene.occluders2.grouping.origin = scene.occluders3.grouping.origin = p;
        } else {
            out.others.push_back(p);
            out.origins.push_back(whereOf(path, l));
        }
    }
    return out;
}

}  // namespace

ViewerObservers applyViewerObservers(LoadedScene& ls, const std::string& path) {
    return ls.scene.dimension == 2 ? applyViewerObserversD<2>(ls, path) : applyViewerObserversD<3>(ls, path);
}

CLI::Option* addObserversOption(CLI::App& cmd, std::string& path, const std::string& help) {
    CLI::Option* o = cmd.add_option("--observers", path, help)->type_name("FILE");
    if (CLI::Option* single = cmd.get_option_no_throw("--observer")) o->excludes(single);
    return o;
}

std::vector<PointLine> readObserversFile(const std::string& path, int dim) {
    if (path == "-") throw InputError("--observers: expected a file name (stdin is not read for observers)");
    std::istringstream none;
    std::vector<PointLine> lines = readPointsFile(path, none, dim, "observers");
    if (lines.empty())
        throw InputError(path + ": no observers (expected one point per line, " + std::to_string(dim) + " numbers)");
    return lines;
}

int runSolveObservers(const SolveOptions& opts, const LoadedScene& ls, VisibilityMethod method,
                      SteadyClock::time_point start, std::ostream& out) {
    return ls.scene.dimension == 2 ? solveObserversD<2>(opts, ls, method, start, out)
                                   : solveObserversD<3>(opts, ls, method, start, out);
}

std::string answerObservers(const LoadedScene& ls, VisibilityMethod method, const std::vector<PointLine>& points,
                            const std::string& pointsName, const std::string& observersPath) {
    return ls.scene.dimension == 2 ? answerObserversD<2>(ls, method, points, pointsName, observersPath)
                                   : answerObserversD<3>(ls, method, points, pointsName, observersPath);
}

}  // namespace vantage::cli
