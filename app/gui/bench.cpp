#include "app/gui/bench.h"

#include "app/gui/frame_stats.h"
#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "engine/io/atomic_file.h"
#include "engine/visibility.h"
#include "engine/terrain_mesh.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <ostream>
#include <thread>

#include <time.h>

namespace vantage::gui {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool freeAt(const SceneModel& m, const glm::dvec3& p, double margin) {
    if (m.dimension == 3) return m.phi3.grid.contains(p) && m.phi3.sample(p) >= margin;
    glm::dvec2 q(p);
    return m.phi2.grid.contains(q) && m.phi2.sample(q) >= margin;
}

// Free distance from p along +/- dir, in steps of `step`, up to `limit`.
double freeRun(const SceneModel& m, const glm::dvec3& p, const glm::dvec3& dir, double step, double limit, double margin) {
    double s = 0.0;
    while (s + step <= limit && freeAt(m, p + (s + step) * dir, margin)) s += step;
    return s;
}

// Window pixel of a world point (3D camera or 2D view), (0, 0) top-left.
glm::dvec2 toPixel(Viewer& v, const glm::dvec3& p, glm::ivec2 viewport, int dim) {
    if (dim == 2) return v.camera().planar.toPixel(glm::dvec2(p), viewport);
    const OrbitCamera& cam = v.camera().orbit;
    glm::dmat4 vp = cam.projectionD(double(viewport.x) / double(viewport.y)) * cam.viewD();
    glm::dvec4 c = vp * glm::dvec4(p, 1.0);
    glm::dvec3 ndc = glm::dvec3(c) / c.w;
    return {(ndc.x + 1.0) * 0.5 * viewport.x, (1.0 - ndc.y) * 0.5 * viewport.y};
}

}  // namespace

DragPath chooseDragPath(const SceneModel& m, const glm::dvec3& start) {
    DragPath best;
    best.start = start;
    const double h = m.dimension == 3 ? m.phi3.grid.minSpacing() : m.phi2.grid.minSpacing();
    for (int axis = 0; axis < 2; ++axis) {
        glm::dvec3 dir(0.0);
        dir[axis] = 1.0;
        double limit = 0.3 * (m.scene.domainMax[axis] - m.scene.domainMin[axis]);
        double a = std::min(freeRun(m, start, dir, 0.5 * h, limit, h), freeRun(m, start, -dir, 0.5 * h, limit, h));
        if (a > best.amplitude) {
            best.amplitude = a;
            best.axis = axis;
        }
    }
    return best;
}

glm::dvec3 dragPathPoint(const DragPath& path, int k, int n) {
    glm::dvec3 p = path.start;
    p[path.axis] += path.amplitude * std::sin(2.0 * kPi * double(k) / double(std::max(n, 2)));
    return p;
}

namespace {

// The measured part of a benchmark: n frames of a scripted drag (frame k's input by
// script(k, in, ctx), which returns false when the move was refused), then a short camera orbit.
struct DragRun {
    int frames = 0, rejected = 0, withResult = 0;
    std::vector<double> frameMs, waitMs, renderMs, engineMs, solveMs, meshMs, contourMs, horizonMs, uploadMs,
        shadowTris, advectMs;
    std::vector<double> orbitMs;
    double totalMs = 0.0, cpuMs = 0.0;
};

double cpuNowMs() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

template <class Script>
DragRun runDrag(Viewer& viewer, int n, Script&& script) {
    DragRun r;
    r.frames = n;
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpuNowMs();
    for (int k = 0; k < n; ++k) {
        glfwPollEvents();
        FrameSample s = viewer.frame([&](InputController& in, InputContext& ctx) { r.rejected += !script(k, in, ctx); },
                                     true);
        r.frameMs.push_back(s.frameMs);
        r.waitMs.push_back(s.waitMs);
        r.renderMs.push_back(s.renderMs);
        if (s.newResult) {
            ++r.withResult;
            r.engineMs.push_back(s.engine.engineMs());
            r.solveMs.push_back(s.engine.solveMs);
            r.meshMs.push_back(s.engine.meshingMs);
            r.contourMs.push_back(s.engine.contoursMs);
            r.horizonMs.push_back(s.engine.horizonsMs);
            r.advectMs.push_back(s.engine.advectMs);
            r.uploadMs.push_back(s.uploadMs);
            r.shadowTris.push_back(double(s.shadowTriangles));
        }
    }
    r.totalMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.cpuMs = cpuNowMs() - cpu0;
    glfwPollEvents();
    viewer.frame([](InputController& in, InputContext& ctx) { in.mouseUp(MouseButton::Left, ctx); }, true);
    return r;
}

// A short orbit of the camera (left drag on the background, the same input path): the cost of
// frames whose view changes.
std::vector<double> runOrbit(Viewer& viewer, int frames) {
    std::vector<double> ms;
    for (int k = 0; k < frames; ++k) {
        glfwPollEvents();
        auto script = [&](InputController& in, InputContext& ctx) {
            glm::dvec2 p(4.0, 4.0);  // a corner of the view: background, not the observer
            if (k == 0) in.mouseDown(MouseButton::Left, p, false, ctx);
            in.mouseMove(p + glm::dvec2(6.0 * (k + 1), 0.0), ctx);
            if (k + 1 == frames) in.mouseUp(MouseButton::Left, ctx);
        };
        ms.push_back(viewer.frame(script, true).frameMs);
    }
    return ms;
}

// The keys both modes write.
void timingJson(nlohmann::ordered_json& j, const DragRun& r, GlWindow& window) {
    double sum = 0.0;
    for (double x : r.frameMs) sum += x;
    const int n = r.frames;
    j["frames"] = n;
    j["frame_ms_p50"] = percentile(r.frameMs, 50);
    j["frame_ms_p95"] = percentile(r.frameMs, 95);
    j["frame_ms_mean"] = r.frameMs.empty() ? 0.0 : sum / double(r.frameMs.size());
    j["engine_ms_p50"] = percentile(r.engineMs, 50);
    j["engine_ms_p95"] = percentile(r.engineMs, 95);
    j["solve_ms_p50"] = percentile(r.solveMs, 50);
    j["upload_ms_p50"] = percentile(r.uploadMs, 50);
    j["render_ms_p50"] = percentile(r.renderMs, 50);
    j["render_ms_p95"] = percentile(r.renderMs, 95);
    j["wait_ms_p50"] = percentile(r.waitMs, 50);
    if (!r.orbitMs.empty()) {
        j["orbit_frames"] = r.orbitMs.size();
        j["orbit_frame_ms_p50"] = percentile(r.orbitMs, 50);
    }
    j["fps"] = r.totalMs > 0.0 ? 1000.0 * n / r.totalMs : 0.0;
    j["cpu_ms_per_frame"] = n > 0 ? r.cpuMs / n : 0.0;  // process CPU time (all threads) per frame
    j["frames_with_result"] = r.withResult;
    j["rejected_moves"] = r.rejected;
    j["hardware_threads"] = std::thread::hardware_concurrency();
    glm::ivec2 win = window.windowSize(), fb = window.framebufferSize();
    j["window"] = {win.x, win.y};
    j["framebuffer"] = {fb.x, fb.y};
    j["gl_renderer"] = window.glRenderer();
}

// Terrain mode: the observer marker is pressed and dragged across the terrain (mouse events
// through the InputController, the ray hitting the heightfield), east-west through its start,
// +-25 % of the raster's width, with the camera at the home view (north up).
int runTerrainBench(Viewer& viewer, GlWindow& window, const BenchOptions& options, std::ostream& out) {
    TerrainMode& mode = *viewer.terrainMode();
    const TerrainModel& t = *mode.model();
    const Heightfield& f = t.dem.field;
    viewer.homeView();
    for (int i = 0; i < 2; ++i) {
        glfwPollEvents();
        viewer.frame({}, true);
    }
    const glm::ivec2 startCell = mode.observerCell();
    const double e = mode.exaggeration();
    const glm::dvec3 start = cellCentreWorld(f, startCell, e);
    const double amplitude = 0.25 * f.nx * f.cellX;
    const int n = options.frames;
    auto groundAt = [&](double x) {
        glm::dvec3 p(std::clamp(x, 0.5 * f.cellX, (f.nx - 0.5) * f.cellX), start.y, start.z);
        if (auto c = cellAtWorld(f, glm::dvec2(p)); c && f.valid(c->x, c->y)) p.z = double(f.z[f.index(c->x, c->y)]) * e;
        return p;
    };
    DragRun r = runDrag(viewer, n, [&](int k, InputController& in, InputContext& ctx) {
        glm::ivec2 vp = ctx.viewport;
        if (k == 0) in.mouseDown(MouseButton::Left, toPixel(viewer, ctx.observer, vp, 3), false, ctx);
        const glm::ivec2 before = mode.observerCell();
        bool accepted = false;
        auto inner = ctx.moveObserver;
        ctx.moveObserver = [&](const glm::dvec3& p) { return accepted = inner(p); };
        double x = start.x + amplitude * std::sin(2.0 * kPi * double(k + 1) / double(std::max(n, 2)));
        in.mouseMove(toPixel(viewer, groundAt(x), vp, 3), ctx);
        if (!accepted || mode.observerCell() == before) {
            mode.post();  // solve anyway, so every frame measures a solve
            return false;
        }
        return true;
    });
    r.orbitMs = runOrbit(viewer, std::min(n, 20));
    nlohmann::ordered_json j;
    timingJson(j, r, window);
    j["mode"] = "terrain";
    j["terrain"] = t.source;
    j["cells"] = {f.nx, f.ny};
    j["cell_size"] = {f.cellX, f.cellY};
    j["mesh_triangles"] = t.mesh.mesh.triangleCount();
    j["mesh_stride"] = t.mesh.stride;
    j["exaggeration"] = e;
    j["method"] = std::string(viewshedMethodName(mode.viewshedOptions().method));
    j["path"] = {{"axis", "x"}, {"amplitude_m", amplitude}, {"start_cell", {startCell.x, startCell.y}}};
    const std::string text = j.dump(2) + "\n";
    if (!options.out.empty()) writeFileAtomic(options.out, text);
    char line[256];
    std::snprintf(line, sizeof line,
                  "bench (terrain): %d frames, frame %.1f ms p50 (%.1f p95), viewshed %.1f ms p50, render %.1f ms p50, "
                  "%.1f fps, cpu %.1f ms/frame\n",
                  n, double(j["frame_ms_p50"]), double(j["frame_ms_p95"]), double(j["solve_ms_p50"]),
                  double(j["render_ms_p50"]), double(j["fps"]), double(j["cpu_ms_per_frame"]));
    out << line;
    if (!options.out.empty()) out << "bench: wrote " << options.out << "\n";
    return 0;
}

}  // namespace

int runBench(Viewer& viewer, GlWindow& window, const BenchOptions& options, std::ostream& out) {
    if (!options.out.empty()) checkOutputDirectory(options.out);
    viewer.waitUntilReady();
    window.setVsync(false);
    if (viewer.terrainMode()) return runTerrainBench(viewer, window, options, out);
    SceneMode& mode = *viewer.sceneMode();
    const SceneModel& model = *mode.model();
    const int dim = model.dimension;
    const glm::dvec3 start = viewer.observer();
    const DragPath path = chooseDragPath(model, start);

    viewer.homeView();
    if (dim == 3) {
        // Turn the camera so the path axis is the view's horizontal (right = (-sin yaw, cos yaw, 0)).
        viewer.camera().orbit.yaw = path.axis == 0 ? -kPi / 2 : 0.0;
        viewer.camera().orbit.target = model.scene.domainMin + 0.5 * (model.scene.domainMax - model.scene.domainMin);
    }
    // Two frames to settle the UI layout and the GL state before measuring.
    for (int i = 0; i < 2; ++i) {
        glfwPollEvents();
        viewer.frame({}, true);
    }

    const int n = options.frames;
    int staticModeCount = 0;  // advected drag: the frames the tracker recomputed instead (autoStatic)
    bool counting = true;
    auto drag = [&](int k, InputController& in, InputContext& ctx) {
        if (const FrameResult* fr = mode.result(); counting && k > 0 && fr && fr->advected && fr->track.staticMode)
            ++staticModeCount;  // the previous frame's result
        glm::ivec2 vp = ctx.viewport;
        if (k == 0) in.mouseDown(MouseButton::Left, toPixel(viewer, ctx.observer, vp, dim), false, ctx);
        bool accepted = false;
        auto inner = ctx.moveObserver;
        ctx.moveObserver = [&](const glm::dvec3& p) { return accepted = inner(p); };
        in.mouseMove(toPixel(viewer, dragPathPoint(path, k + 1, n), vp, dim), ctx);
        // A refused point of the path (not free): solve where the observer is, so every frame
        // still measures a solve.
        if (!accepted) inner(viewer.observer());
        return accepted;
    };
    DragRun r = runDrag(viewer, n, drag);
    // Issue #10: with the contours shown, the drag above advected them (the scene mode's default);
    // the same drag again with the static recomputation every frame, for the comparison.
    const FrameResult* last = mode.result();
    const bool advected = last && last->advected;
    const int reseeds = last ? last->reseedCount : 0;
    const std::string lastCause = last && last->haveLastReseed ? last->lastReseedCause : "";
    const int staticModeFrames = staticModeCount;
    std::optional<DragRun> still;
    counting = false;
    if (advected) {
        mode.dynamics().advect = false;
        still = runDrag(viewer, n, drag);
        mode.dynamics().advect = true;
    }
    // (3D: the occluder G-buffer is re-rendered every frame the view changes.)
    if (dim == 3) r.orbitMs = runOrbit(viewer, std::min(n, 20));
    nlohmann::ordered_json j;
    timingJson(j, r, window);
    j["meshing_ms_p50"] = percentile(r.meshMs, 50);
    j["contours_ms_p50"] = percentile(r.contourMs, 50);
    // Horizons and terminators (§3.1; 0 while no layer shows them): scenes, hbar, the sweep of
    // phi~ and the extraction; terrains, the lines' extraction from the viewshed.
    j["horizons_ms_p50"] = percentile(r.horizonMs, 50);
    // Advection (issue #10): the advection of hbar and psi~ (advect_ms_p50; in engine_ms_p50 with
    // the sweep of phi and the extraction), the re-seeds over the drag, and the same drag with the
    // contours recomputed every frame (static_*: engine, the sweep of phi, the contours' rest).
    j["advected"] = advected;
    j["advect_ms_p50"] = percentile(r.advectMs, 50);
    j["advect_ms_p95"] = percentile(r.advectMs, 95);
    if (advected) {
        j["reseeds"] = reseeds;
        j["static_mode_frames"] = staticModeFrames;  // recomputed by the tracker's autoStatic
        j["last_reseed_cause"] = lastCause;
        j["static_engine_ms_p50"] = percentile(still->engineMs, 50);
        j["static_solve_ms_p50"] = percentile(still->solveMs, 50);
        j["static_horizons_ms_p50"] = percentile(still->horizonMs, 50);
        j["static_frame_ms_p50"] = percentile(still->frameMs, 50);
    }
    j["shadow_triangles_p50"] = percentile(r.shadowTris, 50);
    j["occluder_triangles"] = mode.occluders() ? mode.occluders()->triangleCount() : 0;
    j["scene"] = model.scene.source;
    j["dimension"] = dim;
    if (dim == 3) j["resolution"] = {model.phi3.grid.n.x, model.phi3.grid.n.y, model.phi3.grid.n.z};
    else j["resolution"] = {model.phi2.grid.n.x, model.phi2.grid.n.y};
    j["nodes"] = dim == 3 ? model.phi3.values.size() : model.phi2.values.size();
    j["method"] = std::string(methodName(mode.request().method));
    j["path"] = {{"axis", path.axis == 0 ? "x" : "y"},
                 {"amplitude", path.amplitude},
                 {"start", {start.x, start.y, start.z}}};
    const std::string text = j.dump(2) + "\n";
    if (!options.out.empty()) writeFileAtomic(options.out, text);

    char line[256];
    std::snprintf(line, sizeof line,
                  "bench: %d frames, frame %.1f ms p50 (%.1f p95), engine %.1f ms p50 (solve %.1f, meshing %.1f), "
                  "render %.1f ms p50, %.1f fps, cpu %.1f ms/frame\n",
                  n, double(j["frame_ms_p50"]), double(j["frame_ms_p95"]), double(j["engine_ms_p50"]),
                  double(j["solve_ms_p50"]), double(j["meshing_ms_p50"]), double(j["render_ms_p50"]), double(j["fps"]), double(j["cpu_ms_per_frame"]));
    out << line;
    if (advected) {
        std::snprintf(line, sizeof line,
                      "bench: advected contours: engine %.1f ms p50 (advection %.1f, sweep %.1f, rest %.1f), %d re-seeds, "
                      "%d frames recomputed (autoStatic); recomputed: engine %.1f ms p50 (sweep %.1f, contours %.1f)\n",
                      double(j["engine_ms_p50"]), double(j["advect_ms_p50"]), double(j["solve_ms_p50"]),
                      double(j["horizons_ms_p50"]), reseeds, staticModeFrames, double(j["static_engine_ms_p50"]),
                      double(j["static_solve_ms_p50"]), double(j["static_horizons_ms_p50"]));
        out << line;
    }
    if (!options.out.empty()) out << "bench: wrote " << options.out << "\n";
    return 0;
}

}  // namespace vantage::gui
