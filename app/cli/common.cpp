#include "app/cli/common.h"

#include "engine/default_scene.h"
#include "engine/error.h"
#include "engine/io/raster_io.h"

#include <CLI/CLI.hpp>

#include <istream>
#include <ostream>
#include <vector>

#include <sys/resource.h>

namespace vantage::cli {

void addSceneOptions(CLI::App& cmd, SceneOptions& opts, bool sceneRequired) {
    auto* scene = cmd.add_option("scene", opts.scenePath,
                                 sceneRequired ? "Scene file (JSON; see assets/scenes/)"
                                               : "Scene file (JSON; see assets/scenes/); default: the built-in city scene");
    scene->type_name("SCENE");
    if (sceneRequired) scene->required();
    cmd.add_option("--observer", opts.observer,
                   "Vantage point X,Y[,Z], overriding the scene's")
        ->type_name("X,Y[,Z]");
    cmd.add_option("--resolution", opts.resolution,
                   "Nodes per axis: N (every axis) or NX,NY[,NZ], overriding the scene's")
        ->type_name("N");
    cmd.add_option("--group-scale", opts.groupScale,
                   "Group occluders by scale S (paper §2.5): dilate and erode by S so that objects closer than "
                   "2 S merge, and drop what an erosion by S more leaves nothing of (isolated objects thinner "
                   "than 2 S); overrides the scene's group_scale (0: none)")
        ->type_name("S");
    cmd.add_option("--method", opts.method, "Visibility method: sweep (Algorithm 2.1), pde (Algorithm 2.4) or exact")
        ->check(CLI::IsMember({"sweep", "pde", "exact"}))
        ->type_name("METHOD")
        ->capture_default_str();
}

void addSweepCellsOption(CLI::App& cmd, SceneOptions& opts) {
    cmd.add_option("--sweep-cells", opts.sweepCells,
                   "Method sweep: where psi has a kink or a zero on a node's upwind face, follow the ray back K "
                   "cells exactly (phi sampled on the planes it crosses) before interpolating psi, so shadow edges "
                   "stay sharp; K = 1 is the paper's Algorithm 2.1. K = 8: max error 1.7h (2D, 1025^2) and 1.6h (3D, "
                   "256^3) against 5.0h and 2.4h, at 2.3-2.6 times the time of K = 1 (docs/visibility.md) (default " +
                       std::to_string(kCliDefaultSweepCells) + ")")
        ->check(CLI::Range(1, kMaxSweepCells))
        ->type_name("K");
}

int sweepCellsFor(const SceneOptions& opts, bool straightSweep) {
    if (opts.sweepCells == 0) return straightSweep ? kCliDefaultSweepCells : 1;
    if (!straightSweep)
        throw InputError("--sweep-cells: only with --method sweep, one observer and straight rays", "sweepCells");
    return opts.sweepCells;
}

LoadedScene loadSceneWithOverrides(const SceneOptions& opts) {
    LoadedScene out;
    out.scene = opts.scenePath.empty() ? defaultScene() : loadScene(opts.scenePath);
    Scene& s = out.scene;
    out.observerOrigin = s.source;
    if (!opts.observer.empty()) {
        s.observer = parseVectorOption("--observer", opts.observer, s.dimension);
        out.observerOrigin = "--observer";
    }
    if (!opts.resolution.empty()) {
        s.resolution = parseResolutionOption("--resolution", opts.resolution, s.dimension);
        if (s.dimension == 2) s.resolution.z = 1;
    }
    if (!opts.groupScale.empty()) {
        const double v = parseNumberOption("--group-scale", opts.groupScale);
        if (!(v >= 0.0)) throw InputError("--group-scale: expected a length >= 0, got " + opts.groupScale, "groupScale");
        s.occluders2.grouping.scale = s.occluders3.grouping.scale = v;
    }
    // The scale grows with the distance from the observer the command uses.
    s.occluders2.grouping.origin = s.occluders3.grouping.origin = s.observer;
    return out;
}

template <int D>
std::string sceneSummaryLines(const Scene& scene, const Grid<D>& grid, std::size_t occluders) {
    std::string dims;
    for (int a = 0; a < D; ++a) dims += (a ? " x " : "") + std::to_string(grid.n[a]);
    return format("scene     %s (%dD, %zu occluders)\n", scene.source.c_str(), D, occluders) +
           format("grid      %s = %zu nodes, h = %.6g\n", dims.c_str(), grid.count(), grid.minSpacing());
}
template std::string sceneSummaryLines<2>(const Scene&, const Grid<2>&, std::size_t);
template std::string sceneSummaryLines<3>(const Scene&, const Grid<3>&, std::size_t);

template <int D>
void checkObserverFrom(const Field<D>& phi, const typename Grid<D>::Vec& observer, const std::string& origin) {
    try {
        checkObserver<D>(phi, observer);
    } catch (const InputError& e) {
        throw InputError(origin + ": " + e.what(), e.field);
    }
}

template <int D>
void checkObserverExact(const Grid<D>& grid, const Occluders<D>& occ, const typename Grid<D>::Vec& observer,
                        const std::string& origin) {
    try {
        checkObserver<D>(grid, occ, observer);
    } catch (const InputError& e) {
        throw InputError(origin + ": " + e.what(), e.field);
    }
}

template void checkObserverFrom<2>(const Field<2>&, const Grid<2>::Vec&, const std::string&);
template void checkObserverFrom<3>(const Field<3>&, const Grid<3>::Vec&, const std::string&);
template void checkObserverExact<2>(const Grid<2>&, const Occluders<2>&, const Grid<2>::Vec&, const std::string&);
template void checkObserverExact<3>(const Grid<3>&, const Occluders<3>&, const Grid<3>::Vec&, const std::string&);

void rethrowWithOptionName(const InputError& e, std::initializer_list<OptionName> names) {
    for (const OptionName& n : names)
        if (e.field == n.member) throw InputError(std::string(n.option), std::string(n.option), e.reason);
    throw e;
}

void checkViewshedOptions(const ViewshedOptions& options) {
    try {
        checkOptions(options);
    } catch (const InputError& e) {
        rethrowWithOptionName(e, {{"observerHeight", "--observer-height"},
                                  {"targetHeight", "--target-height"},
                                  {"maxDistance", "--max-distance"},
                                  {"curvatureCoefficient", "--curvature-coefficient"},
                                  {"sweepLines", "--sweep-lines"},
                                  {"threads", "--threads"}});
    }
}

void checkObserverCellFor(const Dem& dem, glm::ivec2 cell, const std::string& where) {
    try {
        checkObserverCell(dem.field, cell);
    } catch (const InputError& e) {
        throw InputError(where + ": " + dem.info.path + ": " + e.what(), e.field);
    }
}

glm::ivec2 observerFromXY(const Dem& dem, double x, double y, const std::string& where) {
    glm::ivec2 c;
    try {
        c = cellOf(dem.info, dem.field.nx, dem.field.ny, x, y);
    } catch (const InputError& e) {
        throw InputError(where + ": " + e.what());
    }
    checkObserverCellFor(dem, c, where);
    return c;
}

void warnIfHuge(std::size_t nodes, std::ostream& err) {
    // Two float fields (phi and psi) per node at least.
    constexpr std::size_t kWarnNodes = std::size_t(1) << 27;  // ~512^3
    if (nodes < kWarnNodes) return;
    double gib = double(nodes) * 2.0 * sizeof(float) / double(1ull << 30);
    err << kWarningPrefix << nodes << " grid nodes: this needs at least " << format("%.1f", gib)
        << " GiB of memory and may take a while\n";
}

double peakRssMb() {
    struct rusage ru {};
    if (getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
    return double(ru.ru_maxrss) / 1024.0;  // Linux: KiB
}

void forEachDataLine(std::istream& in, const std::string& name, const std::function<void(const DataLine&)>& fn) {
    std::string line;
    std::size_t lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        std::string_view body(line);
        if (auto hash = body.find('#'); hash != std::string_view::npos) body = body.substr(0, hash);
        std::vector<std::string_view> tokens = splitFields(body);
        if (tokens.empty()) continue;
        fn(DataLine{std::move(tokens), line, lineNo, name + ":" + std::to_string(lineNo) + ": "});
    }
    if (in.bad()) throw InputError(name + ": read error");
}

}  // namespace vantage::cli
