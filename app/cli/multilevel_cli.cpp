#include "app/cli/multilevel_cli.h"

#include "app/cli/contour_json.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/volume_io.h"
#include "engine/multilevel.h"
#include "engine/parallel.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>

namespace vantage::cli {

namespace {

// The engine's option and observer errors in the command's terms.
template <int D>
MultilevelOptions checkedOptions(int levels, int threads, const Grid<D>& grid) {
    MultilevelOptions mo;
    mo.levels = levels;
    mo.threads = threads;
    try {
        checkOptions<D>(mo, grid);
    } catch (const InputError& e) {
        rethrowWithOptionName(e, {{"levels", "--levels"}, {"threads", "--threads"}});
    }
    return mo;
}

template <int D>
void solveChecked(MultilevelSolver<D>& solver, const Grid<D>& grid, const Occluders<D>& occ,
                  const typename Grid<D>::Vec& observer, const std::string& origin) {
    try {
        solver.solve(grid, occ, observer);
    } catch (const InputError& e) {
        if (e.field == "observer") throw InputError(origin + ": " + e.what(), e.field);
        throw;
    }
}

template <int D>
int solveD(const SolveOptions& opts, const LoadedScene& ls, SteadyClock::time_point start, std::ostream& out) {
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const typename Grid<D>::Vec observer = scene.observerVec<D>();
    const MultilevelOptions mo = checkedOptions<D>(opts.levels, opts.threads, grid);
    checkObserverExact<D>(grid, occ, observer, ls.observerOrigin);

    MultilevelSolver<D> solver(mo);
    std::vector<double> solveMs;
    for (int k = 0; k < opts.repeat; ++k) {
        auto t0 = SteadyClock::now();
        solveChecked<D>(solver, grid, occ, observer, ls.observerOrigin);
        solveMs.push_back(msSince(t0));
    }
    const MultilevelStats& st = solver.stats();

    // The classification grid's counts; its fields are stored only for --out (they would
    // otherwise dominate the peak memory of a large solve).
    auto tc = SteadyClock::now();
    const MultilevelCounts counts = countClasses(solver);
    const double classifyMs = msSince(tc);
    const std::size_t hidden = counts.hidden;
    const double hiddenFraction = double(hidden) / double(counts.nodes);
    const double psiMin = st.psiMin, psiMax = st.psiMax;

    double writeMs = 0.0;
    if (!opts.out.empty()) {
        auto t0 = SteadyClock::now();
        writeClassificationVtk<D>(opts.out, classify(solver, counts.stride));
        writeMs = msSince(t0);
    }
    const double bestMs = *std::min_element(solveMs.begin(), solveMs.end());
    const double totalMs = msSince(start);
    const double rss = peakRssMb();
    const int threads = parallel::resolveThreads(opts.threads);

    if (!opts.stats.empty()) {
        nlohmann::ordered_json s = solveStatsHeader<D>(scene.source, grid, std::string("multilevel"), threads, opts.repeat);
        s["observer"] = pointJson<D>(observer, -1);
        s["occluders"] = occ.count();
        s["solve_ms"] = bestMs;
        s["solve_ms_all"] = solveMs;
        s["phi_ms"] = 0.0;  // phi on demand, inside solve_ms
        s["classify_ms"] = classifyMs;
        s["write_ms"] = writeMs;
        s["total_ms"] = totalMs;
        s["hidden_fraction"] = hiddenFraction;
        s["hidden_nodes"] = hidden;
        s["psi_min"] = psiMin;
        s["psi_max"] = psiMax;
        s["peak_rss_mb"] = rss;
        s["out"] = opts.out.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(opts.out);
        s["levels"] = st.levels;
        s["error_factor"] = mo.errorFactor;
        s["nodes_touched"] = st.nodesTouched;
        s["stored_values"] = st.storedValues;
        s["classification_stride"] = counts.stride;
        auto levels = nlohmann::ordered_json::array();
        for (const MultilevelLevelStats& l : st.perLevel) {
            nlohmann::ordered_json j;
            j["level"] = l.level;
            j["stride"] = l.stride;
            j["nodes_per_axis"] = l.nodesPerAxis;
            j["tiles"] = l.tiles;
            j["nodes_touched"] = l.nodesTouched;
            j["cells_visible"] = l.cellsVisible;
            j["cells_hidden"] = l.cellsHidden;
            j["cells_inconclusive"] = l.cellsInconclusive;
            levels.push_back(j);
        }
        s["level_stats"] = levels;
        writeFileAtomic(opts.stats, s.dump(2) + "\n");
    }

    glm::dvec3 obs(0.0);
    for (int a = 0; a < D; ++a) obs[a] = observer[a];
    std::string text = sceneSummaryLines<D>(scene, grid, occ.count());
    text += format("observer  %s\n", formatPoint(obs, D).c_str());
    text += format("method    multilevel, %d levels, %d thread%s\n", st.levels, threads, threads == 1 ? "" : "s");
    text += format("solve     %.3f ms (best of %d, phi on demand included); total %.3f ms; peak RSS %.1f MiB\n",
                   bestMs, opts.repeat, totalMs, rss);
    text += format("touched   %zu nodes (%.2f %% of the grid); finest level %zu\n", st.nodesTouched,
                   100.0 * double(st.nodesTouched) / double(grid.count()), st.perLevel.back().nodesTouched);
    text += format("hidden    %.4f (%.2f %% of the classification grid, node stride %d)\n", hiddenFraction,
                   100.0 * hiddenFraction, counts.stride);
    if (!opts.out.empty()) text += "wrote     " + opts.out + "\n";
    if (!opts.stats.empty()) text += "stats     " + opts.stats + "\n";
    out << text;
    out.flush();
    return kExitOk;
}

template <int D>
std::string answerD(const LoadedScene& ls, int levelsOption, const std::vector<PointLine>& points,
                    const std::string& pointsName) {
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const typename Grid<D>::Vec observer = scene.observerVec<D>();
    std::vector<typename Grid<D>::Vec> pts;
    for (const PointLine& pt : points) {
        typename Grid<D>::Vec v;
        for (int a = 0; a < D; ++a) v[a] = pt.p[a];
        if (!grid.contains(v)) {
            const int decimals = decimalsForSpacing(grid.minSpacing());
            glm::dvec3 lo3(0.0), hi3(0.0);
            for (int a = 0; a < D; ++a) lo3[a] = grid.origin[a], hi3[a] = grid.maxCorner()[a];
            throw InputError(pointsName + ":" + std::to_string(pt.line) + ": point " + formatPoint(pt.p, D, decimals) +
                             " is outside the domain " + formatPoint(lo3, D, decimals) + " .. " +
                             formatPoint(hi3, D, decimals));
        }
        pts.push_back(v);
    }
    const MultilevelOptions mo = checkedOptions<D>(levelsOption, 0, grid);
    checkObserverExact<D>(grid, occ, observer, ls.observerOrigin);
    MultilevelSolver<D> solver(mo);
    solveChecked<D>(solver, grid, occ, observer, ls.observerOrigin);
    std::string text;
    text.reserve(pts.size() * 16);
    for (const auto& p : pts) {
        const double v = solver.psiAt(p);
        text += format("%.9g %d\n", v, v >= 0.0 ? 1 : 0);
    }
    return text;
}

}  // namespace

bool isMultilevelMethod(const std::string& method) { return method == "multilevel"; }

void addMultilevelOptions(CLI::App& cmd, int& levels) {
    // addSceneOptions allows sweep, pde and exact: its check is switched off (and hidden from the
    // help) and one that allows multilevel too takes its place.
    if (CLI::Option* m = cmd.get_option_no_throw("--method")) {
        try {
            m->get_validator()->active(false).description("");
        } catch (const CLI::OptionNotFound&) {
        }
        m->check(CLI::IsMember({"sweep", "pde", "exact", "multilevel"}));
        m->description(
            "Visibility method: sweep (Algorithm 2.1), pde (Algorithm 2.4), exact, or multilevel (the "
            "multi-resolution algorithm of §2.4, scenes of balls, boxes and heightfields)");
    }
    cmd.add_option("--levels", levels,
                   "Grids of the multilevel method, the coarsest with 2^(K-1) h (0: chosen from the grid; "
                   "1: the single-level sweep)")
        ->type_name("K")
        ->capture_default_str();
}

void checkLevelsOption(const std::string& method, int levels) {
    if (levels < 0)
        throw InputError("--levels", "--levels", "expected 0 (chosen from the grid) or more, got " + std::to_string(levels));
    if (levels != 0 && !isMultilevelMethod(method))
        throw InputError("--levels", "--levels", "only with --method multilevel (method is " + method + ")");
}

int runSolveMultilevel(const SolveOptions& opts, const LoadedScene& ls, SteadyClock::time_point start,
                       std::ostream& out) {
    if (!opts.observers.empty()) throw InputError("--observers: not with --method multilevel (one observer)");
    if (!opts.out.empty() && volumeFormatFor(opts.out) != VolumeFormat::Vtk)
        throw InputError("--out: method multilevel writes a VTK legacy file (.vtk), got " + opts.out);
    return ls.scene.dimension == 2 ? solveD<2>(opts, ls, start, out) : solveD<3>(opts, ls, start, out);
}

std::string answerMultilevel(const LoadedScene& ls, int levels, const std::vector<PointLine>& points,
                             const std::string& pointsName) {
    return ls.scene.dimension == 2 ? answerD<2>(ls, levels, points, pointsName)
                                   : answerD<3>(ls, levels, points, pointsName);
}

}  // namespace vantage::cli
