#include "app/cli/solve.h"

#include "app/cli/multilevel_cli.h"

#include "app/cli/observers_cli.h"

#include "engine/bending_rays.h"
#include "app/cli/contour_json.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/volume_io.h"
#include "engine/level_set.h"
#include "engine/parallel.h"
#include "engine/visibility.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <limits>
#include <ostream>
#include <vector>

namespace vantage::cli {

namespace {

struct SolveResult {
    int threads = 1;
    std::vector<double> solveMs;
    double phiMs = 0.0, writeMs = 0.0;
    double hiddenFraction = 0.0;
    std::size_t hiddenNodes = 0;
    double psiMin = 0.0, psiMax = 0.0;
};

template <int D>
int solveD(const SolveOptions& opts, const LoadedScene& ls, VisibilityMethod method, SteadyClock::time_point start,
           std::ostream& out) {
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const typename Grid<D>::Vec observer = scene.observerVec<D>();

    SolveResult r;
    Field<D> exactPsi;
    const Field<D>* psi = nullptr;
    VisibilitySolver<D> solver;
    // A scene with "rays" (engine/bending_rays.h): the bending-ray sweep, or the exact min of phi
    // along each node's curve.
    const bool bent = !scene.rays.straight();
    BendingRaySolver<D> bender(scene.rays, BendingOptions{200, opts.threads});

    if (method == VisibilityMethod::Exact) {
        checkObserverExact<D>(grid, occ, observer, ls.observerOrigin);
        r.threads = parallel::resolveThreads(opts.threads);
        for (int k = 0; k < opts.repeat; ++k) {
            auto t0 = SteadyClock::now();
            exactPsi = bent ? exactBendingVisibility<D>(grid, occ, observer, scene.rays, r.threads)
                            : exactVisibility<D>(grid, occ, observer, r.threads);
            r.solveMs.push_back(msSince(t0));
        }
        psi = &exactPsi;
    } else {
        auto t0 = SteadyClock::now();
        Field<D> phi = sampleLevelSet<D>(grid, occ);
        r.phiMs = msSince(t0);
        checkObserverFrom<D>(phi, observer, ls.observerOrigin);
        SweepOptions so;
        so.method = method;
        so.threads = opts.threads;
        so.sweepCells = sweepCellsFor(opts.scene, method == VisibilityMethod::Sweep && !bent);  // checked in runSolve
        solver.setOptions(so);
        r.threads = solver.threadCount();
        for (int k = 0; k < opts.repeat; ++k) {
            auto t1 = SteadyClock::now();
            if (bent) bender.solve(phi, observer);
            else solver.solve(phi, observer);
            r.solveMs.push_back(msSince(t1));
        }
        psi = bent ? &bender.psi() : &solver.psi();
    }

    r.hiddenFraction = hiddenFraction<D>(*psi);
    r.hiddenNodes = std::size_t(std::llround(r.hiddenFraction * double(psi->values.size())));
    if (!psi->values.empty()) {
        auto [lo, hi] = std::minmax_element(psi->values.begin(), psi->values.end());
        r.psiMin = *lo;
        r.psiMax = *hi;
    }

    if (!opts.out.empty()) {
        auto t0 = SteadyClock::now();
        writeVolume<D>(opts.out, *psi, "psi");
        r.writeMs = msSince(t0);
    }
    const double bestMs = *std::min_element(r.solveMs.begin(), r.solveMs.end());
    const double totalMs = msSince(start);
    const double rss = peakRssMb();

    if (!opts.stats.empty()) {
        nlohmann::ordered_json s = solveStatsHeader<D>(scene.source, grid, std::string(methodName(method)), r.threads, opts.repeat);
        s["observer"] = pointJson<D>(observer, -1);
        s["occluders"] = occ.count();
        s["rays"] = std::string(rayFieldTypeName(scene.rays.type));
        if (method == VisibilityMethod::Sweep && !bent) s["sweep_cells"] = sweepCellsFor(opts.scene, true);
        if (bent && method != VisibilityMethod::Exact) {
            s["sweeps"] = bender.stats().sweeps;
            s["rounds"] = bender.stats().rounds;
            s["converged"] = bender.stats().converged;
        }
        s["solve_ms"] = bestMs;
        s["solve_ms_all"] = r.solveMs;
        s["phi_ms"] = r.phiMs;
        s["write_ms"] = r.writeMs;
        s["total_ms"] = totalMs;
        s["hidden_fraction"] = r.hiddenFraction;
        s["hidden_nodes"] = r.hiddenNodes;
        s["psi_min"] = r.psiMin;
        s["psi_max"] = r.psiMax;
        s["peak_rss_mb"] = rss;
        s["out"] = opts.out.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(opts.out);
        writeFileAtomic(opts.stats, s.dump(2) + "\n");
    }

    // Summary.
    glm::dvec3 obs(0.0);
    for (int a = 0; a < D; ++a) obs[a] = observer[a];
    std::string text = sceneSummaryLines<D>(scene, grid, occ.count());
    text += format("observer  %s\n", formatPoint(obs, D).c_str());
    text += format("method    %s, %d thread%s", std::string(methodName(method)).c_str(), r.threads,
                   r.threads == 1 ? "" : "s");
    if (method == VisibilityMethod::Sweep && !bent && sweepCellsFor(opts.scene, true) != 1)
        text += format(", %d sweep cells", sweepCellsFor(opts.scene, true));
    text += "\n";
    if (bent) {
        text += format("rays      %s", std::string(rayFieldTypeName(scene.rays.type)).c_str());
        if (method != VisibilityMethod::Exact)
            text += format(": %d sweeps (%d rounds)%s", bender.stats().sweeps, bender.stats().rounds,
                           bender.stats().converged ? "" : ", not converged");
        text += "\n";
    }
    text += format("solve     %.3f ms (best of %d)", bestMs, opts.repeat);
    if (method != VisibilityMethod::Exact) text += format("; phi %.3f ms", r.phiMs);
    text += format("; total %.3f ms; peak RSS %.1f MiB\n", totalMs, rss);
    text += format("hidden    %.4f (%.2f %% of nodes)\n", r.hiddenFraction, 100.0 * r.hiddenFraction);
    if (!opts.out.empty()) {
        text += "wrote     " + opts.out;
        if (volumeFormatFor(opts.out) == VolumeFormat::Raw) text += " + " + rawHeaderPath(opts.out);
        text += "\n";
    }
    if (!opts.stats.empty()) text += "stats     " + opts.stats + "\n";
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace

CLI::App* addSolveCommand(CLI::App& parent, SolveOptions& opts) {
    CLI::App* cmd = parent.add_subcommand("solve", "Solve the visibility function psi on the scene's grid");
    addSceneOptions(*cmd, opts.scene, /*sceneRequired=*/false);
    addSweepCellsOption(*cmd, opts.scene);
    cmd->add_option("--threads", opts.threads, "Worker threads (0: all hardware threads)")
        ->check(CLI::Range(0, 1024))
        ->type_name("T")
        ->capture_default_str();
    cmd->add_option("--repeat", opts.repeat, "Solve K times and report the best time")
        ->check(CLI::Range(1, 1000000))
        ->type_name("K")
        ->capture_default_str();
    cmd->add_option("--out", opts.out, "Write psi to FILE.vtk (VTK legacy) or FILE.raw (+ FILE.json header)")
        ->type_name("FILE");
    cmd->add_option("--stats", opts.stats, "Write timings and statistics as JSON")->type_name("FILE.json");
    addObserversOption(*cmd, opts.observers,
                       "Several observers, one point per line: --out writes the count field (how many see each "
                       "node, same volume format as psi), the stats the fractions seen by all / at least one / none");
    addMultilevelOptions(*cmd, opts.levels);
    return cmd;
}

int runSolve(const SolveOptions& opts, std::ostream& out, std::ostream& err) {
    const auto start = SteadyClock::now();
    checkLevelsOption(opts.scene.method, opts.levels);
    const bool multilevel = isMultilevelMethod(opts.scene.method);  // app/cli/multilevel_cli.h
    const VisibilityMethod method = multilevel ? VisibilityMethod::Sweep : parseMethod(opts.scene.method);
    if (multilevel && !opts.observers.empty()) throw InputError("--observers: not with --method multilevel (one observer)");
    try {
        checkOptions(SweepOptions{method, opts.threads});
    } catch (const InputError& e) {
        rethrowWithOptionName(e, {{"threads", "--threads"}});
    }
    if (opts.repeat < 1) throw InputError("--repeat: expected 1 or more, got " + std::to_string(opts.repeat));
    // Fail on bad output paths before a possibly long solve.
    auto checkOutput = [](const char* option, const std::string& path, bool volume) {
        try {
            if (volume) volumeFormatFor(path);
            checkOutputDirectory(path);
        } catch (const InputError& e) {
            throw InputError(std::string(option) + ": " + e.what());
        }
    };
    if (!opts.out.empty()) checkOutput("--out", opts.out, true);
    if (!opts.stats.empty()) {
        checkOutput("--stats", opts.stats, false);
        if (opts.stats == opts.out ||
            (!opts.out.empty() && volumeFormatFor(opts.out) == VolumeFormat::Raw && rawHeaderPath(opts.out) == opts.stats))
            throw InputError("--stats: " + opts.stats + " would overwrite the output of --out " + opts.out);
    }

    LoadedScene ls = loadSceneWithOverrides(opts.scene);
    if (!ls.scene.rays.straight()) {
        // Bent rays (the scene's "rays"): the sweep and the exact method follow them; the others
        // assume straight rays.
        if (multilevel || method == VisibilityMethod::Pde)
            throw InputError("--method " + opts.scene.method + ": " + ls.scene.source +
                             " bends the rays (\"rays\"), which only methods sweep and exact follow");
        if (!opts.observers.empty())
            throw InputError("--observers: " + ls.scene.source + " bends the rays (\"rays\"); several observers need straight rays");
    }
    // --sweep-cells: the straight-ray sweep of one observer only.
    sweepCellsFor(opts.scene, !multilevel && method == VisibilityMethod::Sweep && opts.observers.empty() &&
                                  ls.scene.rays.straight());
    if (multilevel) return runSolveMultilevel(opts, ls, start, out);
    warnIfHuge(ls.scene.nodeCount(), err);
    if (!opts.observers.empty()) return runSolveObservers(opts, ls, method, start, out);
    return ls.scene.dimension == 2 ? solveD<2>(opts, ls, method, start, out) : solveD<3>(opts, ls, method, start, out);
}

}  // namespace vantage::cli
