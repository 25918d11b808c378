#include "app/cli/query.h"

#include "app/cli/multilevel_cli.h"
#include "app/cli/observers_cli.h"

#include "engine/bending_rays.h"
#include "engine/error.h"
#include "engine/level_set.h"
#include "engine/visibility.h"

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <istream>
#include <ostream>
#include <vector>

namespace vantage::cli {

namespace {

using Point = PointLine;

// Parses every point first, so that a bad line fails before any work or output.
std::vector<Point> readPoints(std::istream& in, const std::string& name, int dim) {
    std::vector<Point> points;
    forEachDataLine(in, name, [&](const DataLine& l) {
        if (int(l.fields.size()) != dim)
            throw InputError(l.where + "expected " + std::to_string(dim) + " numbers (the scene is " +
                             std::to_string(dim) + "D), got " + std::to_string(l.fields.size()) + " values: \"" +
                             l.text + "\"");
        Point pt;
        pt.line = l.number;
        for (int a = 0; a < dim; ++a)
            if (!parseNumber(l.fields[std::size_t(a)], pt.p[a]))
                throw InputError(l.where + "\"" + std::string(l.fields[std::size_t(a)]) + "\" is not a finite number");
        points.push_back(pt);
    });
    return points;
}

template <int D>
std::string answer(const LoadedScene& ls, VisibilityMethod method, const std::vector<Point>& points,
                   const std::string& pointsName, int sweepCells) {
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const typename Grid<D>::Vec observer = scene.observerVec<D>();

    typename Grid<D>::Vec lo = grid.origin, hi = grid.maxCorner();
    glm::dvec3 lo3(0.0), hi3(0.0);
    for (int a = 0; a < D; ++a) lo3[a] = lo[a], hi3[a] = hi[a];
    std::vector<typename Grid<D>::Vec> pts;
    pts.reserve(points.size());
    for (const Point& pt : points) {
        typename Grid<D>::Vec v;
        for (int a = 0; a < D; ++a) v[a] = pt.p[a];
        if (!grid.contains(v)) {
            const int decimals = decimalsForSpacing(grid.minSpacing());  // the grid's precision
            throw InputError(pointsName + ":" + std::to_string(pt.line) + ": point " + formatPoint(pt.p, D, decimals) +
                             " is outside the domain " + formatPoint(lo3, D, decimals) + " .. " +
                             formatPoint(hi3, D, decimals));
        }
        pts.push_back(v);
    }

    std::vector<double> psi(pts.size());
    const bool bent = !scene.rays.straight();  // the scene's "rays" (engine/bending_rays.h)
    if (method == VisibilityMethod::Exact && bent) {
        // min of phi along each point's curve from the observer (h/8 samples, refined).
        checkObserverExact<D>(grid, occ, observer, ls.observerOrigin);
        RayFieldGeometry<D> geo(scene.rays, observer);
        for (std::size_t i = 0; i < pts.size(); ++i)
            psi[i] = minAlongCurve<D>(occ, geo.curveTo(pts[i]), grid.minSpacing() / 8.0);
    } else if (bent) {
        Field<D> phi = sampleLevelSet<D>(grid, occ);
        checkObserverFrom<D>(phi, observer, ls.observerOrigin);
        BendingRaySolver<D> solver(scene.rays);
        const Field<D>& field = solver.solve(phi, observer);
        for (std::size_t i = 0; i < pts.size(); ++i) psi[i] = field.sample(pts[i]);
    } else if (method == VisibilityMethod::Exact) {
        checkObserverExact<D>(grid, occ, observer, ls.observerOrigin);
        for (std::size_t i = 0; i < pts.size(); ++i) {
            double m = occ.minOnSegment(observer, pts[i]);
            psi[i] = std::isfinite(m) ? m : 1e30;  // no occluders: everything visible
        }
    } else {
        Field<D> phi = sampleLevelSet<D>(grid, occ);
        checkObserverFrom<D>(phi, observer, ls.observerOrigin);
        SweepOptions so;
        so.method = method;
        so.sweepCells = sweepCells;  // --sweep-cells, checked in runQuery
        VisibilitySolver<D> solver(so);
        const Field<D>& field = solver.solve(phi, observer);
        for (std::size_t i = 0; i < pts.size(); ++i) psi[i] = field.sample(pts[i]);
    }

    std::string text;
    text.reserve(pts.size() * 16);
    for (double v : psi) text += format("%.9g %d\n", v, v >= 0.0 ? 1 : 0);
    return text;
}

}  // namespace

std::vector<PointLine> readPointsFile(const std::string& path, std::istream& in, int dim, std::string_view kind) {
    if (path == "-") return readPoints(in, "<stdin>", dim);
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw InputError(path + ": is a directory, expected " + (kind == "observers" ? "an " : "a ") + std::string(kind) +
                         " file");
    std::ifstream file(path);
    if (!file) {
        int e = errno;
        throw InputError(path + ": cannot open " + std::string(kind) + " file: " + std::strerror(e));
    }
    return readPoints(file, path, dim);
}

CLI::App* addQueryCommand(CLI::App& parent, QueryOptions& opts) {
    CLI::App* cmd = parent.add_subcommand(
        "query", "Visibility of given points: prints \"psi visible\" per point (visible = 1 when psi >= 0)");
    addSceneOptions(*cmd, opts.scene, /*sceneRequired=*/true);
    addSweepCellsOption(*cmd, opts.scene);
    cmd->add_option("--points", opts.points,
                    "File with one point per line (2 or 3 numbers; blank lines and # comments skipped), "
                    "or - for stdin")
        ->required()
        ->type_name("FILE");
    addObserversOption(*cmd, opts.observers,
                       "Several observers (one point per line): prints \"all any count\" per point instead (all = 1 "
                       "when every observer sees it, any = 1 when one does, count = how many)");
    addMultilevelOptions(*cmd, opts.levels);
    cmd->footer(
        "Methods sweep and pde solve psi on the grid and interpolate it at each point (bilinear/trilinear); "
        "method exact evaluates min of phi on the segment from the observer to the point directly.");
    return cmd;
}

int runQuery(const QueryOptions& opts, std::istream& in, std::ostream& out, std::ostream& err) {
    checkLevelsOption(opts.scene.method, opts.levels);
    const bool multilevel = isMultilevelMethod(opts.scene.method);  // app/cli/multilevel_cli.h
    const VisibilityMethod method = multilevel ? VisibilityMethod::Sweep : parseMethod(opts.scene.method);
    if (multilevel && !opts.observers.empty()) throw InputError("--observers: not with --method multilevel (one observer)");
    LoadedScene ls = loadSceneWithOverrides(opts.scene);
    if (!ls.scene.rays.straight()) {
        if (multilevel || method == VisibilityMethod::Pde)
            throw InputError("--method " + opts.scene.method + ": " + ls.scene.source +
                             " bends the rays (\"rays\"), which only methods sweep and exact follow");
        if (!opts.observers.empty())
            throw InputError("--observers: " + ls.scene.source + " bends the rays (\"rays\"); several observers need straight rays");
    }
    const int D = ls.scene.dimension;
    // --sweep-cells: the straight-ray sweep of one observer only.
    const int sweepCells = sweepCellsFor(opts.scene, !multilevel && method == VisibilityMethod::Sweep &&
                                                         opts.observers.empty() && ls.scene.rays.straight());
    if (method != VisibilityMethod::Exact && !multilevel) warnIfHuge(ls.scene.nodeCount(), err);

    const std::vector<Point> points = readPointsFile(opts.points, in, D);
    const std::string pointsName = opts.points == "-" ? "<stdin>" : opts.points;
    std::string text = multilevel ? answerMultilevel(ls, opts.levels, points, pointsName)
                       : !opts.observers.empty() ? answerObservers(ls, method, points, pointsName, opts.observers)
                       : D == 2            ? answer<2>(ls, method, points, pointsName, sweepCells)
                                           : answer<3>(ls, method, points, pointsName, sweepCells);
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace vantage::cli
