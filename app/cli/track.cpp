#include "app/cli/track.h"

#include "app/cli/contour_json.h"
#include "app/cli/gui_options.h"  // isScenePath: the one rule for scene vs raster
#include "app/cli/query.h"        // readPointsFile: the points files of `vantage query`
#include "engine/contours.h"
#include "engine/dynamics.h"
#include "engine/emergence.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/level_set.h"
#include "engine/tracking.h"
#include "engine/trajectory.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <ostream>
#include <vector>

namespace vantage::cli {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// v to 6 significant digits (the velocities: no grid precision to go by); -0 written 0.
double significant(double v) {
    if (v == 0.0 || !std::isfinite(v)) return v == 0.0 ? 0.0 : v;
    const int decimals = 5 - int(std::floor(std::log10(std::abs(v))));
    if (decimals <= 0 || decimals > 300) return v;
    return rounded(v, decimals);
}

// A finite number as it is, infinity (and NaN) as null: JSON has no infinity.
Json finiteOrNull(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

template <int D>
Json velocityJson(const typename Grid<D>::Vec& v) {
    Json a = Json::array();
    for (int k = 0; k < D; ++k) a.push_back(significant(v[k]));
    return a;
}

// The visible contours and their velocities, in the shapes of `vantage contours`.
struct FrameLists {
    Json horizons = Json::array(), horizonVelocities = Json::array(), terminators = Json::array(),
         terminatorVelocities = Json::array();
    std::size_t allHorizons = 0, allTerminators = 0;
};

FrameLists listsOf(const Contours2& c, const ContourVelocities2& v, int decimals) {
    FrameLists l;
    auto add = [&](const std::vector<ContourPoint2>& pts, const std::vector<glm::dvec2>& vel, Json& points,
                   Json& velocities) {
        for (std::size_t i = 0; i < pts.size(); ++i) {
            if (!pts[i].visible) continue;
            points.push_back(Json::array({pointJson<2>(pts[i].point, decimals)}));
            velocities.push_back(Json::array({velocityJson<2>(i < vel.size() ? vel[i] : glm::dvec2(0.0))}));
        }
    };
    add(c.horizons, v.horizons, l.horizons, l.horizonVelocities);
    add(c.terminators, v.terminators, l.terminators, l.terminatorVelocities);
    l.allHorizons = c.horizons.size();
    l.allTerminators = c.terminators.size();
    return l;
}

FrameLists listsOf(const Contours3& c, const ContourVelocities3& v, int decimals) {
    FrameLists l;
    auto add = [&](const std::vector<ContourCurve3>& curves, const std::vector<std::vector<glm::dvec3>>& vel,
                   Json& points, Json& velocities) {
        for (std::size_t i = 0; i < curves.size(); ++i) {
            if (!curves[i].visible) continue;
            Json line = Json::array(), lineV = Json::array();
            for (std::size_t k = 0; k < curves[i].points.size(); ++k) {
                line.push_back(pointJson<3>(curves[i].points[k], decimals));
                const bool has = i < vel.size() && k < vel[i].size();
                lineV.push_back(velocityJson<3>(has ? vel[i][k] : glm::dvec3(0.0)));
            }
            points.push_back(std::move(line));
            velocities.push_back(std::move(lineV));
        }
    };
    add(c.horizons, v.horizons, l.horizons, l.horizonVelocities);
    add(c.terminators, v.terminators, l.terminators, l.terminatorVelocities);
    l.allHorizons = c.horizons.size();
    l.allTerminators = c.terminators.size();
    return l;
}

// ---- --recompute: the motion laws at the static contours ------------------------------------

// Every horizon point (2D points, 3D curve vertices).
std::vector<glm::dvec2> horizonPointsOf(const Contours2& c) {
    std::vector<glm::dvec2> p;
    for (const ContourPoint2& h : c.horizons) p.push_back(h.point);
    return p;
}
std::vector<glm::dvec3> horizonPointsOf(const Contours3& c) {
    std::vector<glm::dvec3> p;
    for (const ContourCurve3& h : c.horizons) p.insert(p.end(), h.points.begin(), h.points.end());
    return p;
}

// The singular rules are the tracker's (engine/tracking.h): a horizon point is singular where
// |II r| <= max(1 / (flatRadiusCells h), 1 / (maxSpeedRatio |x - x_o|)), a terminator point where
// |r . n| <= rDotNMin (a fast terminator is reported at the law's speed).
template <int D>
struct StaticVelocities {
    using Vec = typename Grid<D>::Vec;
    const Field<D>& phi;
    Vec xo, xoDot;
    const TrackOptions& options;
    double h;
    std::vector<Vec> horizons;  // the generators' candidates

    Vec horizon(const Vec& p) const {
        const double kappaMin =
            std::max(1.0 / (options.flatRadiusCells * h), 1.0 / (options.maxSpeedRatio * glm::length(p - xo)));
        const HorizonVelocity<D> v = horizonVelocity<D>(phi, p, xo, xoDot, kappaMin);
        return v.singular ? Vec(0.0) : v.velocity;
    }
    // The generator of terminator p: the horizon point nearer the observer than p whose direction
    // from the observer is closest to p's (the ray from x_o through p grazes it); none: zero.
    Vec terminator(const Vec& p) const {
        const Vec s = p - xo;
        const double ls = glm::length(s);
        double bestCos = -2.0;
        const Vec* gen = nullptr;
        for (const Vec& h : horizons) {
            const Vec sh = h - xo;
            const double lh = glm::length(sh);
            if (!(lh > 0.0) || !(lh < ls)) continue;
            const double c = glm::dot(sh, s) / (lh * ls);
            if (c > bestCos) bestCos = c, gen = &h;
        }
        if (!gen) return Vec(0.0);
        const Vec gv = horizon(*gen);
        const TerminatorVelocity<D> tv = terminatorVelocity<D>(phi, p, *gen, gv, xo, xoDot, options.rDotNMin);
        return tv.singular ? Vec(0.0) : tv.velocity;
    }
};

ContourVelocities2 staticVelocities(const Contours2& c, const StaticVelocities<2>& law) {
    ContourVelocities2 v;
    v.horizons.assign(c.horizons.size(), glm::dvec2(0.0));
    v.terminators.assign(c.terminators.size(), glm::dvec2(0.0));
    if (glm::length(law.xoDot) == 0.0) return v;
    for (std::size_t i = 0; i < c.horizons.size(); ++i) v.horizons[i] = law.horizon(c.horizons[i].point);
    for (std::size_t i = 0; i < c.terminators.size(); ++i) v.terminators[i] = law.terminator(c.terminators[i].point);
    return v;
}
ContourVelocities3 staticVelocities(const Contours3& c, const StaticVelocities<3>& law) {
    ContourVelocities3 v;
    const bool moving = glm::length(law.xoDot) > 0.0;
    auto fill = [&](const std::vector<ContourCurve3>& curves, std::vector<std::vector<glm::dvec3>>& out, bool h) {
        out.resize(curves.size());
        for (std::size_t i = 0; i < curves.size(); ++i) {
            out[i].assign(curves[i].points.size(), glm::dvec3(0.0));
            if (!moving) continue;
            for (std::size_t k = 0; k < curves[i].points.size(); ++k)
                out[i][k] = h ? law.horizon(curves[i].points[k]) : law.terminator(curves[i].points[k]);
        }
    };
    fill(c.horizons, v.horizons, true);
    fill(c.terminators, v.terminators, false);
    return v;
}

// ---- the command ----------------------------------------------------------------------------

template <int D>
int trackD(const TrackCommandOptions& opts, const LoadedScene& ls, const TrackOptions& to,
           const std::vector<PointLine>& pointLines, SteadyClock::time_point start, std::ostream& out) {
    using Vec = typename Grid<D>::Vec;
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const Occluders<D>& occ = scene.occluders<D>();
    const int decimals = decimalsForSpacing(grid.minSpacing());

    // ---- inputs, all checked before any work ----
    const Trajectory<D> traj = readTrajectory<D>(opts.trajectory);
    std::vector<Vec> points;
    for (const PointLine& pl : pointLines) {
        Vec v;
        for (int a = 0; a < D; ++a) v[a] = pl.p[a];
        if (!grid.contains(v)) {
            glm::dvec3 lo(0.0), hi(0.0);
            for (int a = 0; a < D; ++a) lo[a] = grid.origin[a], hi[a] = grid.maxCorner()[a];
            const std::string name = opts.points == "-" ? "<stdin>" : opts.points;
            throw InputError(name + ":" + std::to_string(pl.line) + ": point " + formatPoint(pl.p, D, decimals) +
                             " is outside the domain " + formatPoint(lo, D, decimals) + " .. " +
                             formatPoint(hi, D, decimals));
        }
        points.push_back(v);
    }
    auto t0 = SteadyClock::now();
    const Field<D> phi = sampleLevelSet<D>(grid, occ);
    const double phiMs = msSince(t0);
    for (const TrajectorySample<D>& s : traj)
        checkObserverFrom<D>(phi, s.position, opts.trajectory + ":" + std::to_string(s.line));

    // ---- emergence, predicted at the first frame ----
    t0 = SteadyClock::now();
    std::vector<Emergence<D>> emergence;
    const double tFirst = traj.front().t, tLast = traj.back().t;
    if (traj.size() > 1) {
        EmergenceOptions eo;
        eo.lookAhead = tLast - tFirst;
        eo.threads = opts.threads;
        emergence = estimateEmergence<D>(occ, traj.front().position, trajectoryVelocity<D>(traj, tFirst), tFirst, eo);
    }
    const double emergenceMs = msSince(t0);
    std::vector<bool> emerged(emergence.size(), false);

    // ---- frames ----
    CumulativeVisibility<D> cumulative;
    cumulative.reset(grid, points);
    ContourTracker<D> tracker(to);
    ContourSolver<D> solver(to.contours);
    const double h = grid.minSpacing();
    Json frames = Json::array();
    double maxDriftH = -1.0, maxDriftT = -1.0, framesMs = 0.0, frameMax = 0.0;
    for (std::size_t i = 0; i < traj.size(); ++i) {
        const TrajectorySample<D>& s = traj[i];
        const auto f0 = SteadyClock::now();
        Json frame;
        frame["frame"] = i;
        frame["line"] = s.line;
        frame["t"] = s.t;
        frame["observer"] = pointJson<D>(s.position, -1);
        FrameLists lists;
        if (opts.recompute) {
            const ContoursOf<D>& c = solver.solve(phi, s.position);
            const Vec xoDot = i == 0 ? Vec(0.0) : (s.position - traj[i - 1].position) / (s.t - traj[i - 1].t);
            StaticVelocities<D> law{phi, s.position, xoDot, to, h, horizonPointsOf(c)};
            lists = listsOf(c, staticVelocities(c, law), decimals);
            cumulative.add(solver.psi());
            frame["reseeded"] = false;
            frame["cause"] = nullptr;
            frame["drift_cells"] = {{"horizons", nullptr}, {"terminators", nullptr}};
            frame["substeps"] = 0;
        } else {
            if (i == 0) {
                tracker.start(phi, s.position, s.t);
            } else {
                // An occluder predicted to emerge by now: the advection cannot create its contours.
                bool due = false;
                for (std::size_t k = 0; k < emergence.size(); ++k)
                    if (!emerged[k] && emergence[k].time <= s.t) emerged[k] = due = true;
                if (due) tracker.requestReseed(ReseedCause::Emergence);
                tracker.advance(s.position, s.t);
            }
            const TrackStats& st = tracker.stats();
            lists = listsOf(tracker.contours(), tracker.velocities(), decimals);
            cumulative.add(tracker.psi());
            frame["reseeded"] = st.reseeded;
            frame["cause"] = st.reseeded ? Json(std::string(reseedCauseName(st.cause))) : Json(nullptr);
            auto drift = [](double d) { return d >= 0.0 ? Json(d) : Json(nullptr); };
            frame["drift_cells"] = {{"horizons", drift(st.driftHorizonCells)},
                                    {"terminators", drift(st.driftTerminatorCells)}};
            frame["substeps"] = st.substeps;
            frame["band_nodes"] = {{"hbar", st.bandNodes}, {"psi_tilde", st.tildeBandNodes}};
            frame["singular"] = {{"horizon", st.singularHorizon}, {"terminator", st.singularTerminator}};
            frame["tracker_ms"] = {{"advect", st.advectMs},   {"generators", st.generatorMs}, {"psi", st.psiMs},
                                   {"extract", st.extractMs}, {"check", st.checkMs},          {"static", st.staticMs},
                                   {"total", st.totalMs}};
            maxDriftH = std::max(maxDriftH, st.driftHorizonCells);
            maxDriftT = std::max(maxDriftT, st.driftTerminatorCells);
        }
        frame["counts"] = {{"horizons", lists.allHorizons},
                           {"terminators", lists.allTerminators},
                           {"visible_horizons", lists.horizons.size()},
                           {"visible_terminators", lists.terminators.size()}};
        frame["visible_horizons"] = std::move(lists.horizons);
        frame["horizon_velocities"] = std::move(lists.horizonVelocities);
        frame["visible_terminators"] = std::move(lists.terminators);
        frame["terminator_velocities"] = std::move(lists.terminatorVelocities);
        const double ms = msSince(f0);
        frame["ms"] = ms;
        framesMs += ms;
        frameMax = std::max(frameMax, ms);
        frames.push_back(std::move(frame));
    }

    // ---- JSON ----
    Json j;
    j["command"] = "track";
    j["scene"] = scene.source;
    j["dimension"] = D;
    j["mode"] = opts.recompute ? "recompute" : "advect";
    j["method"] = std::string(methodName(to.contours.sweep.method));
    j["trajectory"] = opts.trajectory;
    j["resolution"] = Json::array();
    for (int a = 0; a < D; ++a) j["resolution"].push_back(grid.n[a]);
    j["h"] = pointJson<D>(grid.spacing, -1);
    j["decimals"] = decimals;
    j["visible_tolerance_cells"] = to.contours.visibleToleranceCells;
    j["drift_tolerance_cells"] = to.driftToleranceCells;
    j["drift_check_every"] = to.driftCheckEvery;
    Json em = Json::array();
    for (const Emergence<D>& e : emergence)
        em.push_back({{"occluder", e.occluder},
                      {"time", finiteOrNull(e.time)},
                      {"first_order_time", finiteOrNull(e.firstOrderTime)},
                      {"clearance", e.clearance}});
    j["emergence"] = std::move(em);
    Json reseeds = Json::array();
    if (!opts.recompute)
        for (const Reseed& r : tracker.reseeds())
            reseeds.push_back({{"frame", r.frame},
                               {"t", r.t},
                               {"cause", std::string(reseedCauseName(r.cause))},
                               {"drift_cells", r.driftCells}});
    j["reinitializations"] = reseeds.empty() ? 0 : reseeds.size() - 1;
    j["reseeds"] = std::move(reseeds);
    j["drift"] = {{"max_horizon_cells", opts.recompute ? Json(0.0) : (maxDriftH >= 0.0 ? Json(maxDriftH) : Json(nullptr))},
                  {"max_terminator_cells",
                   opts.recompute ? Json(0.0) : (maxDriftT >= 0.0 ? Json(maxDriftT) : Json(nullptr))}};
    const std::size_t frameCount = frames.size();
    j["frames"] = std::move(frames);
    j["timings_ms"] = {{"phi", phiMs},
                       {"emergence", emergenceMs},
                       {"frames", framesMs},
                       {"frame_mean", framesMs / double(frameCount)},
                       {"frame_max", frameMax},
                       {"total", msSince(start)}};
    writeFileAtomic(opts.out, j.dump() + "\n");

    std::string text;
    if (!opts.points.empty()) {
        // The points only, one line each, as `vantage query` prints its answers.
        text.reserve(points.size() * 24);
        for (std::size_t k = 0; k < points.size(); ++k)
            text += format("%.9g %.9g\n", cumulative.pointMin()[k], cumulative.pointMax()[k]);
    } else {
        text += format("scene        %s (%dD), %s, grid h = %.6g\n", scene.source.c_str(), D,
                       std::string(methodName(to.contours.sweep.method)).c_str(), h);
        text += format("trajectory   %s: %zu frames, t = %.9g .. %.9g\n", opts.trajectory.c_str(), frameCount, tFirst,
                       tLast);
        text += format("mode         %s\n", opts.recompute ? "recompute (the static answer per frame)"
                                                           : "advect (contours moved by their motion laws)");
        std::size_t hidden = emergence.size(), emerging = 0;
        for (const Emergence<D>& e : emergence) emerging += std::isfinite(e.time);
        text += format("emergence    %zu occluders hidden at the start, %zu predicted to emerge\n", hidden, emerging);
        if (!opts.recompute)
            text += format("reseeds      %zu after the start; drift max %.3g cells (horizons), %.3g (terminators)\n",
                           tracker.reseeds().empty() ? std::size_t(0) : tracker.reseeds().size() - 1,
                           std::max(0.0, maxDriftH), std::max(0.0, maxDriftT));
        text += format("time         %.3f ms per frame (max %.3f), phi %.3f ms, emergence %.3f ms; total %.3f ms\n",
                       framesMs / double(frameCount), frameMax, phiMs, emergenceMs, msSince(start));
        text += "wrote        " + opts.out + "\n";
    }
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace

CLI::App* addTrackCommand(CLI::App& parent, TrackCommandOptions& opts) {
    CLI::App* cmd = parent.add_subcommand(
        "track", "Horizons and terminators along a trajectory of the observer (paper §3.2-3.6): advected, as JSON");
    addSceneOptions(*cmd, opts.scene, /*sceneRequired=*/true);
    cmd->remove_option(cmd->get_option("--observer"));  // the trajectory gives the observer
    cmd->get_option("--method")->description("Visibility solver: sweep (Algorithm 2.1) or pde (Algorithm 2.4)");
    cmd->add_option("--trajectory", opts.trajectory,
                    "Observer path: one frame per line, \"t x y\" (2D) or \"t x y z\" (3D), times increasing")
        ->required()
        ->type_name("FILE");
    cmd->add_option("--out", opts.out, "Output: FILE.json, the contours and velocities per frame")
        ->required()
        ->type_name("FILE");
    cmd->add_option("--points", opts.points,
                    "Points (as `vantage query --points`; - for stdin): prints \"psi_min psi_max\" over the "
                    "trajectory per point")
        ->type_name("FILE");
    cmd->add_flag("--recompute", opts.recompute, "The static contours at every frame instead of advecting them");
    cmd->add_option("--threads", opts.threads, "Worker threads (0: all hardware threads)")
        ->check(CLI::Range(0, 1024))
        ->type_name("T")
        ->capture_default_str();
    cmd->add_option("--visible-tolerance", opts.visibleTolerance,
                    "A contour point is visible where psi >= -CELLS h (default 0.5)")
        ->type_name("CELLS");
    const TrackOptions defaults;
    cmd->add_option("--drift-tolerance", opts.driftTolerance,
                    "Re-seed from the static solve when the advected contours drift farther than CELLS cells "
                    "(default " + format("%g", defaults.driftToleranceCells) + "; 0: never)")
        ->type_name("CELLS");
    cmd->add_option("--drift-check-every", opts.driftCheckEvery,
                    "The static answer every N frames, to measure the drift (default " +
                        std::to_string(defaults.driftCheckEvery) + "; 0: never)")
        ->type_name("N");
    return cmd;
}

int runTrack(const TrackCommandOptions& opts, std::istream& in, std::ostream& out, std::ostream& err) {
    const auto start = SteadyClock::now();
    if (opts.out.empty()) throw InputError("--out: the output file is required", "--out");
    if (opts.trajectory.empty()) throw InputError("--trajectory: the trajectory file is required", "--trajectory");
    if (opts.scene.scenePath.empty()) throw InputError("SCENE: a scene file is required", "SCENE");
    if (!isScenePath(opts.scene.scenePath))
        throw InputError("SCENE: " + opts.scene.scenePath +
                             " is a raster; track takes a scene (.json). A raster's moving observer: vantage viewshed "
                             "DEM --trajectory FILE",
                         "SCENE");

    TrackOptions to;
    ContourOptions& co = to.contours;
    co.sweep.method = parseMethod(opts.scene.method);
    if (co.sweep.method == VisibilityMethod::Exact)
        throw InputError("--method: exact does not apply to contours (they are found on the sampled phi); use sweep "
                         "(Algorithm 2.1) or pde (Algorithm 2.4)",
                         "--method");
    co.sweep.threads = opts.threads;
    to.advection.threads = opts.threads;
    if (!opts.visibleTolerance.empty())
        co.visibleToleranceCells = parseNumberOption("--visible-tolerance", opts.visibleTolerance);
    if (!opts.driftTolerance.empty())
        to.driftToleranceCells = parseNumberOption("--drift-tolerance", opts.driftTolerance);
    if (!opts.driftCheckEvery.empty()) {
        const double n = parseNumberOption("--drift-check-every", opts.driftCheckEvery);
        if (n != std::floor(n) || n < 0.0 || n > 1e9)
            throw InputError("--drift-check-every: expected a whole number of frames >= 0, got \"" +
                                 opts.driftCheckEvery + "\"",
                             "--drift-check-every");
        to.driftCheckEvery = int(n);
    }
    if (!(to.driftToleranceCells >= 0.0))
        throw InputError("--drift-tolerance: expected 0 (never) or a positive number of cells, got \"" +
                             opts.driftTolerance + "\"",
                         "--drift-tolerance");
    try {
        checkOptions(to);
    } catch (const InputError& e) {
        rethrowWithOptionName(e, {{"visibleToleranceCells", "--visible-tolerance"},
                                  {"driftToleranceCells", "--drift-tolerance"},
                                  {"driftCheckEvery", "--drift-check-every"},
                                  {"threads", "--threads"}});
    }

    // Output path, before the scene is read.
    if (lowerExtension(opts.out) != ".json")
        throw InputError("--out: " + opts.out + ": expected a .json file", "--out");
    checkOutput("--out", opts.out);

    LoadedScene ls = loadSceneWithOverrides(opts.scene);
    const int D = ls.scene.dimension;
    std::vector<PointLine> pointLines;
    if (!opts.points.empty()) pointLines = readPointsFile(opts.points, in, D);
    warnIfHuge(ls.scene.nodeCount(), err);
    return D == 2 ? trackD<2>(opts, ls, to, pointLines, start, out) : trackD<3>(opts, ls, to, pointLines, start, out);
}

}  // namespace vantage::cli
