#include "app/gui/bench.h"

#include "app/gui/frame_stats.h"
#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "engine/io/atomic_file.h"
#include "engine/sanitizer.h"
#include "engine/visibility.h"
#include "engine/terrain_mesh.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <ostream>
#include <thread>

#include <cstdio>
#include <string_view>
#include <utility>

#include <malloc.h>
#include <time.h>
#include <unistd.h>

#if VANTAGE_ASAN
// The allocator's live bytes (compiler-rt's sanitizer/allocator_interface.h; GCC 12 ships no
// such header, libasan exports the function).
extern "C" std::size_t __sanitizer_get_current_allocated_bytes();
#endif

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

std::uint64_t fnv1a(std::uint64_t h, const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
        h ^= p[i];
        h *= 1099511628211ull;  // the 64-bit FNV prime
    }
    return h;
}

double residentMb() {
    long pages = 0, resident = 0;
    if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
        if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
        std::fclose(f);
    }
    return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double heapInUseMb() {
#if VANTAGE_ASAN
    return double(__sanitizer_get_current_allocated_bytes()) / (1024.0 * 1024.0);
#elif defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
    const struct mallinfo2 mi = mallinfo2();
    return double(mi.uordblks + mi.hblkhd) / (1024.0 * 1024.0);  // small chunks in use + mmapped ones
#else
    return 0.0;
#endif
}

double trimmedResidentMb() {
#if defined(__GLIBC__) && !VANTAGE_ASAN
    malloc_trim(0);
#endif
    return residentMb();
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

struct NoHook {
    void operator()(int, const FrameSample&) const {}
};

// after(k, sample) follows frame k (k = n: the release frame at the end).
template <class Script, class After = NoHook>
DragRun runDrag(Viewer& viewer, int n, Script&& script, After&& after = After{}) {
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
        after(k, s);
    }
    r.totalMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.cpuMs = cpuNowMs() - cpu0;
    glfwPollEvents();
    after(n, viewer.frame([](InputController& in, InputContext& ctx) { in.mouseUp(MouseButton::Left, ctx); }, true));
    return r;
}

// Frame k (of n) of the scene drag: a press on the observer at k = 0, then the mouse to the
// path's point k + 1. A refused point of the path (not free): solve where the observer is, so
// every frame still measures a solve. False when the move was refused.
bool sceneDragStep(Viewer& viewer, const DragPath& path, int dim, int k, int n, InputController& in,
                   InputContext& ctx) {
    glm::ivec2 vp = ctx.viewport;
    if (k == 0) in.mouseDown(MouseButton::Left, toPixel(viewer, ctx.observer, vp, dim), false, ctx);
    bool accepted = false;
    auto inner = ctx.moveObserver;
    ctx.moveObserver = [&](const glm::dvec3& p) { return accepted = inner(p); };
    in.mouseMove(toPixel(viewer, dragPathPoint(path, k + 1, n), vp, dim), ctx);
    if (!accepted) inner(viewer.observer());
    return accepted;
}

// The scene drag's path through the observer, the camera at the home view (3D: turned so that
// the path's axis is the view's horizontal, right = (-sin yaw, cos yaw, 0)), then two frames to
// settle the UI layout and the GL state before measuring.
DragPath prepareSceneDrag(Viewer& viewer) {
    const SceneModel& model = *viewer.sceneMode()->model();
    const DragPath path = chooseDragPath(model, viewer.observer());
    viewer.homeView();
    if (model.dimension == 3) {
        viewer.camera().orbit.yaw = path.axis == 0 ? -kPi / 2 : 0.0;
        viewer.camera().orbit.target = model.scene.domainMin + 0.5 * (model.scene.domainMax - model.scene.domainMin);
    }
    for (int i = 0; i < 2; ++i) {
        glfwPollEvents();
        viewer.frame({}, true);
    }
    return path;
}

// Terrain mode: the observer marker is pressed and dragged across the terrain (the ray hitting
// the heightfield), east-west through its start, +-25 % of the raster's width, with the camera
// at the home view (north up).
struct TerrainDrag {
    glm::ivec2 startCell{0};
    glm::dvec3 start{0.0};
    double amplitude = 0.0, exaggeration = 1.0;
};

TerrainDrag prepareTerrainDrag(Viewer& viewer) {
    TerrainMode& mode = *viewer.terrainMode();
    const Heightfield& f = mode.model()->dem.field;
    viewer.homeView();
    for (int i = 0; i < 2; ++i) {
        glfwPollEvents();
        viewer.frame({}, true);
    }
    TerrainDrag d;
    d.startCell = mode.observerCell();
    d.exaggeration = mode.exaggeration();
    d.start = cellCentreWorld(f, d.startCell, d.exaggeration);
    d.amplitude = 0.25 * f.nx * f.cellX;
    return d;
}

// Frame k (of n) of the terrain drag; a refused or unmoved step solves anyway, so every frame
// measures a solve. False when the observer did not move.
bool terrainDragStep(Viewer& viewer, TerrainMode& mode, const TerrainDrag& d, int k, int n, InputController& in,
                     InputContext& ctx) {
    const Heightfield& f = mode.model()->dem.field;
    auto groundAt = [&](double x) {
        glm::dvec3 p(std::clamp(x, 0.5 * f.cellX, (f.nx - 0.5) * f.cellX), d.start.y, d.start.z);
        if (auto c = cellAtWorld(f, glm::dvec2(p)); c && f.valid(c->x, c->y))
            p.z = double(f.z[f.index(c->x, c->y)]) * d.exaggeration;
        return p;
    };
    glm::ivec2 vp = ctx.viewport;
    if (k == 0) in.mouseDown(MouseButton::Left, toPixel(viewer, ctx.observer, vp, 3), false, ctx);
    const glm::ivec2 before = mode.observerCell();
    bool accepted = false;
    auto inner = ctx.moveObserver;
    ctx.moveObserver = [&](const glm::dvec3& p) { return accepted = inner(p); };
    double x = d.start.x + d.amplitude * std::sin(2.0 * kPi * double(k + 1) / double(std::max(n, 2)));
    in.mouseMove(toPixel(viewer, groundAt(x), vp, 3), ctx);
    if (!accepted || mode.observerCell() == before) {
        mode.post();  // solve anyway, so every frame measures a solve
        return false;
    }
    return true;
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

// Terrain mode: the drag of terrainDragStep (mouse events through the InputController), then a
// short orbit.
int runTerrainBench(Viewer& viewer, GlWindow& window, const BenchOptions& options, std::ostream& out) {
    TerrainMode& mode = *viewer.terrainMode();
    const TerrainModel& t = *mode.model();
    const Heightfield& f = t.dem.field;
    const TerrainDrag d = prepareTerrainDrag(viewer);
    const glm::ivec2 startCell = d.startCell;
    const double e = d.exaggeration;
    const double amplitude = d.amplitude;
    const int n = options.frames;
    DragRun r = runDrag(viewer, n, [&](int k, InputController& in, InputContext& ctx) {
        return terrainDragStep(viewer, mode, d, k, n, in, ctx);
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

// ---- the soak (issue #13) ------------------------------------------------------------------------

// The longest queues seen: the active mode's worker (LatestWinsWorker::Queues), the screenshot
// writes in flight, and whether a mode was still loading during a drag frame.
struct QueueMax {
    std::size_t pending = 0, outcomes = 0, pooled = 0, screenshots = 0, opening = 0;
    void note(std::size_t p, std::size_t o, std::size_t pool, std::size_t shots, bool loading) {
        pending = std::max(pending, p);
        outcomes = std::max(outcomes, o);
        pooled = std::max(pooled, pool);
        screenshots = std::max(screenshots, shots);
        opening = std::max(opening, std::size_t(loading));
    }
    void merge(const QueueMax& q) {
        note(q.pending, q.outcomes, q.pooled, q.screenshots, q.opening != 0);
    }
    nlohmann::ordered_json json() const {
        return {{"pending", pending}, {"outcomes", outcomes}, {"pooled", pooled}, {"screenshots", screenshots},
                {"opening", opening}};
    }
};

void noteQueues(Viewer& viewer, QueueMax& q) {
    auto note = [&](const auto& worker) {
        q.note(worker.pending, worker.outcomes, worker.pooled, viewer.screenshotsInFlight(), viewer.opening());
    };
    if (SceneMode* m = viewer.sceneMode()) note(m->workerQueues());
    else if (TerrainMode* t = viewer.terrainMode()) note(t->workerQueues());
}

// The digest of the result the active mode shows, continuing `h`: the scene's psi (its grid's
// node counts, then every value's bits), or the terrain's observer cell, the viewshed's states
// and its lowest visible altitudes (the shadow surface; empty when not computed).
std::uint64_t resultDigest(Viewer& viewer, std::uint64_t h) {
    if (SceneMode* m = viewer.sceneMode()) {
        if (const FrameResult* r = m->result()) {
            const bool three = r->dimension == 3;
            const std::vector<float>& v = three ? r->psi3.values : r->psi2.values;
            const std::int32_t n[3] = {three ? r->psi3.grid.n.x : r->psi2.grid.n.x,
                                       three ? r->psi3.grid.n.y : r->psi2.grid.n.y, three ? r->psi3.grid.n.z : 1};
            h = fnv1a(h, n, sizeof n);
            return fnv1a(h, v.data(), v.size() * sizeof(float));
        }
    } else if (TerrainMode* t = viewer.terrainMode()) {
        if (const TerrainFrame* f = t->frame()) {
            const std::int32_t head[4] = {f->viewshed.nx, f->viewshed.ny, f->cell.x, f->cell.y};
            h = fnv1a(h, head, sizeof head);
            h = fnv1a(h, f->viewshed.state.data(), f->viewshed.state.size() * sizeof(CellState));
            return fnv1a(h, f->viewshed.lowestVisible.data(), f->viewshed.lowestVisible.size() * sizeof(float));
        }
    }
    return h;
}

std::string hex64(std::uint64_t v) {
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
    return b;
}

// Opens a --bench-switch entry: a built-in view or a file.
void openSoakEntry(Viewer& viewer, const std::string& name) {
    static const std::pair<std::string_view, Viewer::BuiltIn> builtins[] = {
        {"builtin:scene3d", Viewer::BuiltIn::Scene3D},
        {"builtin:scene2d", Viewer::BuiltIn::Scene2D},
        {"builtin:terrain", Viewer::BuiltIn::Terrain},
        {"builtin:city", Viewer::BuiltIn::City}};
    for (const auto& [key, which] : builtins)
        if (name == key) return viewer.openBuiltIn(which);
    viewer.openFile(name);
}

// Opens a --bench-switch entry and waits until it is shown with its first frame; returns the
// milliseconds that took. InputError: it could not be opened (the soak stops).
double openAndWait(Viewer& viewer, const std::string& name) {
    const auto tl = std::chrono::steady_clock::now();
    openSoakEntry(viewer, name);
    viewer.waitUntilReady();
    if (!viewer.waitIdle()) throw std::runtime_error("bench: timed out waiting for " + name);
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tl).count();
}

// n frames of the active mode's drag (scenes on the fixed frame clock k / 60 s, the same in every
// visit); after(k, sample) follows each frame (k = n: the release). kind: "scene" or "terrain".
DragRun soakDrag(Viewer& viewer, int n, std::string& kind, const std::function<void(int, const FrameSample&)>& after) {
    DragRun r;
    if (SceneMode* sm = viewer.sceneMode()) {
        kind = "scene";
        const DragPath path = prepareSceneDrag(viewer);
        const int dim = sm->dimension();
        r = runDrag(
            viewer, n,
            [&](int k, InputController& in, InputContext& ctx) {
                sm->dynamics().setFixedTime(double(k) / 60.0);
                return sceneDragStep(viewer, path, dim, k, n, in, ctx);
            },
            after);
    } else {
        kind = "terrain";
        TerrainMode& tm = *viewer.terrainMode();
        const TerrainDrag d = prepareTerrainDrag(viewer);
        r = runDrag(
            viewer, n,
            [&](int k, InputController& in, InputContext& ctx) { return terrainDragStep(viewer, tm, d, k, n, in, ctx); },
            after);
    }
    if (!viewer.waitIdle()) throw std::runtime_error("bench: timed out waiting for the last frame of a drag");
    return r;
}

bool underAddressSanitizer() { return VANTAGE_ASAN != 0; }

// The soak: options.frames frames of the drag in segments of options.switchEvery, segment s on
// switchTo[s % size] opened anew (the drag script restarts with each segment, so every visit
// of a file makes the same moves and, the results not depending on the thread count or on
// timing, the same digest).
int runSoak(Viewer& viewer, GlWindow& window, const BenchOptions& options, std::ostream& out) {
    const int total = options.frames, every = options.switchEvery;
    const int segments = (total + every - 1) / every;
    nlohmann::ordered_json segs = nlohmann::ordered_json::array();
    std::optional<double> rssAt1000, trimmedAt1000, heapAt1000;
    std::uint64_t digestAll = kFnvOffset;
    QueueMax queuesAll;
    std::size_t resultsAll = 0;
    // The warm-up (--bench-warmup K): every file once, K frames each, nothing recorded but memory.
    nlohmann::ordered_json warm = nlohmann::ordered_json::array();
    if (options.warmup > 0)
        for (const std::string& name : options.switchTo) {
            const double loadMs = openAndWait(viewer, name);
            std::string kind;
            soakDrag(viewer, options.warmup, kind, [](int, const FrameSample&) {});
            warm.push_back({{"file", name},
                            {"mode", kind},
                            {"frames", options.warmup},
                            {"load_ms", loadMs},
                            {"rss_mb_end", residentMb()},
                            {"heap_mb_end", heapInUseMb()}});
        }
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpuNowMs();
    int first = 0;
    for (int seg = 0; seg < segments; ++seg) {
        const std::string& name = options.switchTo[std::size_t(seg) % options.switchTo.size()];
        const int n = std::min(every, total - first);
        const double rss0 = residentMb(), heap0 = heapInUseMb();
        const double loadMs = openAndWait(viewer, name);
        const double rssReady = residentMb();

        std::uint64_t digest = resultDigest(viewer, kFnvOffset);  // the load's frame
        std::size_t results = 1;
        QueueMax queues;
        double rssMax = rssReady;
        std::string kind;
        const DragRun r = soakDrag(viewer, n, kind, [&](int k, const FrameSample& fs) {
            if (fs.newResult) {
                digest = resultDigest(viewer, digest);
                ++results;
            }
            noteQueues(viewer, queues);
            if (k < n && first + k + 1 == 1000) {
                rssAt1000 = residentMb();
                trimmedAt1000 = trimmedResidentMb();
                heapAt1000 = heapInUseMb();
            }
            if (k % 50 == 0) rssMax = std::max(rssMax, residentMb());
        });
        const double rssEnd = residentMb(), heapEnd = heapInUseMb(), trimmedEnd = trimmedResidentMb();
        nlohmann::ordered_json j;
        j["index"] = seg;
        j["file"] = name;
        j["mode"] = kind;
        j["source"] = viewer.mode()->source();
        j["first_frame"] = first;
        j["frames"] = n;
        j["results"] = results;
        j["rejected_moves"] = r.rejected;
        j["load_ms"] = loadMs;
        j["frame_ms_p50"] = percentile(r.frameMs, 50);
        j["fps"] = r.totalMs > 0.0 ? 1000.0 * n / r.totalMs : 0.0;
        j["rss_mb_start"] = rss0;     // before the file was opened (the previous one still shown)
        j["rss_mb_ready"] = rssReady; // loaded, its first frame applied
        j["rss_mb_end"] = rssEnd;
        j["rss_mb_max"] = std::max(rssMax, rssEnd);
        j["rss_trimmed_mb_end"] = trimmedEnd;  // after malloc_trim (trimmedResidentMb)
        j["heap_mb_start"] = heap0;
        j["heap_mb_end"] = heapEnd;
        j["max_queue"] = queues.json();
        j["digest"] = hex64(digest);
        segs.push_back(std::move(j));
        digestAll = fnv1a(digestAll, &digest, sizeof digest);
        queuesAll.merge(queues);
        resultsAll += results;
        first += n;
    }
    const double wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double cpuMs = cpuNowMs() - cpu0;

    nlohmann::ordered_json j;
    j["mode"] = "soak";
    j["frames"] = total;
    j["switch_every"] = every;
    j["files"] = options.switchTo;
    j["warmup_frames"] = options.warmup;  // per file, before the frames counted here
    j["threads"] = options.threads;  // asked for (0: all hardware threads)
    j["hardware_threads"] = std::thread::hardware_concurrency();
    j["asan"] = underAddressSanitizer();  // RSS then includes the allocator's quarantine
    j["results"] = resultsAll;
    j["digest"] = hex64(digestAll);  // over the segments' digests, in order
    j["max_queue"] = queuesAll.json();
    const nlohmann::ordered_json& last = segs.back();
    if (rssAt1000) {
        j["rss_mb_at_1000"] = *rssAt1000;
        j["rss_trimmed_mb_at_1000"] = *trimmedAt1000;
        j["heap_mb_at_1000"] = *heapAt1000;
    }
    j["rss_mb_end"] = last["rss_mb_end"];
    j["rss_trimmed_mb_end"] = last["rss_trimmed_mb_end"];
    j["heap_mb_end"] = last["heap_mb_end"];
    if (rssAt1000) {  // 0.05: 5 % more at the end than at frame 1000
        j["rss_growth"] = double(last["rss_mb_end"]) / *rssAt1000 - 1.0;
        j["rss_trimmed_growth"] = double(last["rss_trimmed_mb_end"]) / *trimmedAt1000 - 1.0;
        j["heap_growth"] = *heapAt1000 > 0.0 ? double(last["heap_mb_end"]) / *heapAt1000 - 1.0 : 0.0;
    }
    j["wall_s"] = wallMs / 1000.0;
    j["fps"] = wallMs > 0.0 ? 1000.0 * total / wallMs : 0.0;  // loads included
    j["cpu_ms_per_frame"] = total > 0 ? cpuMs / total : 0.0;
    glm::ivec2 win = window.windowSize(), fb = window.framebufferSize();
    j["window"] = {win.x, win.y};
    j["framebuffer"] = {fb.x, fb.y};
    j["gl_renderer"] = window.glRenderer();
    if (!warm.empty()) j["warmup"] = std::move(warm);
    j["segments"] = std::move(segs);
    if (!options.out.empty()) writeFileAtomic(options.out, j.dump(2) + "\n");

    char line[512];
    std::snprintf(line, sizeof line,
                  "soak: %d frames, %d segments of %d, %zu results, digest %s; rss %.1f MB at frame 1000 -> %.1f MB at "
                  "the end (%+.2f %%; trimmed %.1f -> %.1f MB), heap %.1f -> %.1f MB; longest queues: pending %zu, "
                  "outcomes %zu, pooled %zu, screenshots %zu; %.1f s, %.1f fps\n",
                  total, segments, every, resultsAll, hex64(digestAll).c_str(), rssAt1000.value_or(0.0),
                  double(j["rss_mb_end"]), rssAt1000 ? 100.0 * double(j["rss_growth"]) : 0.0,
                  trimmedAt1000.value_or(0.0), double(j["rss_trimmed_mb_end"]), heapAt1000.value_or(0.0),
                  double(j["heap_mb_end"]), queuesAll.pending, queuesAll.outcomes, queuesAll.pooled,
                  queuesAll.screenshots, wallMs / 1000.0, double(j["fps"]));
    out << line;
    if (!options.out.empty()) out << "bench: wrote " << options.out << "\n";
    return 0;
}

}  // namespace

int runBench(Viewer& viewer, GlWindow& window, const BenchOptions& options, std::ostream& out) {
    if (!options.out.empty()) checkOutputDirectory(options.out);
    viewer.waitUntilReady();
    window.setVsync(false);
    if (!options.switchTo.empty()) return runSoak(viewer, window, options, out);
    if (viewer.terrainMode()) return runTerrainBench(viewer, window, options, out);
    SceneMode& mode = *viewer.sceneMode();
    const SceneModel& model = *mode.model();
    const int dim = model.dimension;
    const glm::dvec3 start = viewer.observer();
    const DragPath path = prepareSceneDrag(viewer);

    const int n = options.frames;
    int staticModeCount = 0;  // advected drag: the frames the tracker recomputed instead (autoStatic)
    bool counting = true;
    auto drag = [&](int k, InputController& in, InputContext& ctx) {
        if (const FrameResult* fr = mode.result(); counting && k > 0 && fr && fr->advected && fr->track.staticMode)
            ++staticModeCount;  // the previous frame's result
        return sceneDragStep(viewer, path, dim, k, n, in, ctx);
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
