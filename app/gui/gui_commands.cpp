#include "app/gui/gui_commands.h"

#include "app/gui/bench.h"
#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "app/render/image.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/visibility.h"
#include "engine/io/raster_io.h"
#include "engine/terrain.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <memory>
#include <optional>
#include <cmath>
#include <ostream>
#include <vector>

namespace vantage::gui {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<double> parseNumbers(std::string_view option, std::string_view text, std::size_t minCount,
                                 std::size_t maxCount, const std::string& expected) {
    std::vector<double> v;
    std::size_t start = 0;
    for (;;) {
        std::size_t comma = text.find(',', start);
        std::string_view part = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
        while (!part.empty() && part.front() == ' ') part.remove_prefix(1);
        while (!part.empty() && part.back() == ' ') part.remove_suffix(1);
        double x = 0.0;
        if (!cli::parseNumber(part, x))
            throw InputError(std::string(option) + ": \"" + std::string(part) + "\" is not a finite number; expected " +
                             expected + ", got \"" + std::string(text) + "\"");
        v.push_back(x);
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    if (v.size() < minCount || v.size() > maxCount)
        throw InputError(std::string(option) + ": expected " + expected + ", got \"" + std::string(text) + "\"");
    return v;
}

// --camera for the loaded scene (after the home view, so omitted parts keep their defaults).
void applyCameraOption(Viewer& viewer, const std::string& text, glm::ivec2 viewport) {
    if (text.empty()) return;
    const SceneModel& m = *viewer.model();
    const Scene& s = m.scene;
    if (m.dimension == 3) {
        auto v = parseNumbers("--camera", text, 3, 6, "EX,EY,EZ (eye) or EX,EY,EZ,TX,TY,TZ (eye and target)");
        if (v.size() != 3 && v.size() != 6)
            throw InputError("--camera: expected EX,EY,EZ (eye) or EX,EY,EZ,TX,TY,TZ (eye and target), got \"" + text + "\"");
        glm::dvec3 eye(v[0], v[1], v[2]);
        glm::dvec3 target = v.size() == 6 ? glm::dvec3(v[3], v[4], v[5]) : 0.5 * (s.domainMin + s.domainMax);
        glm::dvec3 d = eye - target;
        double dist = glm::length(d);
        if (!(dist > 1e-9)) throw InputError("--camera: the eye must differ from the target, got \"" + text + "\"");
        OrbitCamera& cam = viewer.camera().orbit;
        cam.target = target;
        cam.distance = dist;
        cam.yaw = std::atan2(d.y, d.x);
        cam.pitch = std::clamp(std::asin(std::clamp(d.z / dist, -1.0, 1.0)), -kPi / 2 + 1e-3, kPi / 2 - 1e-3);
        double radius = 0.5 * glm::length(s.domainMax - s.domainMin) + glm::length(target - 0.5 * (s.domainMin + s.domainMax));
        cam.nearPlane = std::max(1e-4 * dist, std::max(dist - radius, 0.0) * 0.5);
        cam.farPlane = 2.0 * (dist + radius);
    } else {
        auto v = parseNumbers("--camera", text, 2, 3, "CX,CY (view centre) or CX,CY,WIDTH (and visible width)");
        PlanarView& pv = viewer.camera().planar;
        pv.center = glm::dvec2(v[0], v[1]);
        if (v.size() == 3) {
            if (!(v[2] > 0.0)) throw InputError("--camera: WIDTH must be positive, got \"" + text + "\"");
            pv.pixelsPerUnit = double(viewport.x) / v[2];
        }
    }
}

// --camera in terrain mode: eye EX,EY,EZ[,TX,TY,TZ] in the terrain's world frame (metres, x east,
// y north from the raster's south-west corner, z exaggerated height); default target: the centre.
void applyTerrainCamera(Viewer& viewer, const std::string& text) {
    if (text.empty()) return;
    auto v = parseNumbers("--camera", text, 3, 6, "EX,EY,EZ (eye) or EX,EY,EZ,TX,TY,TZ (eye and target)");
    if (v.size() != 3 && v.size() != 6)
        throw InputError("--camera: expected EX,EY,EZ (eye) or EX,EY,EZ,TX,TY,TZ (eye and target), got \"" + text + "\"");
    OrbitCamera& cam = viewer.camera().orbit;
    glm::dvec3 eye(v[0], v[1], v[2]);
    glm::dvec3 target = v.size() == 6 ? glm::dvec3(v[3], v[4], v[5]) : cam.target;
    glm::dvec3 d = eye - target;
    double dist = glm::length(d);
    if (!(dist > 1e-9)) throw InputError("--camera: the eye must differ from the target, got \"" + text + "\"");
    const double reach = cam.farPlane * 0.5;
    cam.target = target;
    cam.distance = dist;
    cam.yaw = std::atan2(d.y, d.x);
    cam.pitch = std::clamp(std::asin(std::clamp(d.z / dist, -1.0, 1.0)), -kPi / 2 + 1e-3, kPi / 2 - 1e-3);
    cam.nearPlane = std::max(1e-4 * dist, 1e-3 * reach);
    cam.farPlane = 2.0 * (dist + reach);
}

void addCommonViewerOptions(CLI::App& cmd, cli::SceneOptions& scene, std::string& size, TerrainCliOptions& t) {
    cli::addSceneOptions(cmd, scene, false);
    const std::string g = "Terrain (SCENE is a raster: .tif .hgt .asc .png ...)";
    cmd.add_option("--observer-cell", t.observerCell, "Observer's cell; row 0 is the raster's first (north) row")
        ->type_name("COL,ROW")
        ->group(g);
    cmd.add_option("--observer-height", t.observerHeight, "Eye height above the ground, metres")->capture_default_str()->group(g);
    cmd.add_option("--target-height", t.targetHeight, "Target height above the ground, metres")->capture_default_str()->group(g);
    cmd.add_option("--max-distance", t.maxDistance, "Metres; 0 = unlimited")->capture_default_str()->group(g);
    cmd.add_option("--curvature-coefficient", t.curvatureCoefficient, "Earth curvature coefficient; 0 = off")
        ->capture_default_str()
        ->group(g);
    cmd.add_option("--exaggeration", t.exaggeration, "Vertical exaggeration; 0 = automatic (1 unless the raster is flat)")
        ->capture_default_str()
        ->group(g);
    cmd.add_option("--size", size, "Window (gui) or image (render) size in pixels")->type_name("WxH")->capture_default_str();
}

// The built-in city at the viewer's resolution unless --resolution says otherwise.
cli::LoadedScene loadViewerScene(const cli::SceneOptions& opts) {
    cli::LoadedScene ls = cli::loadSceneWithOverrides(opts);
    if (opts.scenePath.empty() && opts.resolution.empty() && ls.scene.dimension == 3)
        ls.scene.resolution = kViewerCityResolution;
    return ls;
}

FrameRequest frameRequest(const cli::SceneOptions& scene) {
    FrameRequest r;
    r.method = parseMethod(scene.method);
    if (r.method == VisibilityMethod::Exact)
        throw InputError("--method: exact is too slow for the viewer; use sweep (Algorithm 2.1) or pde (Algorithm 2.4)");
    return r;
}

bool isTerrain(const cli::SceneOptions& s) { return !s.scenePath.empty() && !isScenePath(s.scenePath); }

void refuseTerrainOptions(const cli::SceneOptions& s, const TerrainCliOptions& t) {
    if (isTerrain(s)) return;
    if (!t.observerCell.empty()) throw InputError("--observer-cell: only for rasters (SCENE is a scene file or the default scene)");
    if (t.exaggeration != 0.0) throw InputError("--exaggeration: only for rasters");
}

// Reads the raster now (a bad file fails before any window opens) and checks the options.
TerrainSource terrainSource(const cli::SceneOptions& s, const TerrainCliOptions& t) {
    if (!s.resolution.empty()) throw InputError("--resolution: not for rasters (the viewshed uses every cell)");
    ViewshedOptions vo;
    vo.observerHeight = t.observerHeight;
    vo.targetHeight = t.targetHeight;
    vo.maxDistance = t.maxDistance;
    vo.curvatureCoefficient = t.curvatureCoefficient;
    try {
        vo.method = parseViewshedMethod(s.method);
    } catch (const InputError& e) {
        throw InputError(std::string("--method: ") + e.what() + " (rasters: sweep or exact)");
    }
    for (auto [name, v] : {std::pair{"--observer-height", t.observerHeight}, {"--target-height", t.targetHeight},
                           {"--max-distance", t.maxDistance}, {"--curvature-coefficient", t.curvatureCoefficient}})
        if (!std::isfinite(v)) throw InputError(std::string(name) + ": expected a finite number");
    if (t.maxDistance < 0.0) throw InputError("--max-distance: expected a distance >= 0");
    if (!(t.exaggeration >= 0.0) || !std::isfinite(t.exaggeration))
        throw InputError("--exaggeration: expected a positive number (0 = automatic)");
    auto dem = std::make_shared<Dem>(readDemOrHeightmap(s.scenePath, 1.0, 1.0, 0));
    TerrainSource src;
    src.source = s.scenePath;
    src.options = vo;
    src.exaggeration = t.exaggeration;
    const Heightfield& f = dem->field;
    std::optional<glm::ivec2> cell;
    if (!t.observerCell.empty()) {
        auto v = parseNumbers("--observer-cell", t.observerCell, 2, 2, "COL,ROW (whole numbers)");
        if (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
            throw InputError("--observer-cell: expected COL,ROW (whole numbers), got \"" + t.observerCell + "\"");
        cell = glm::ivec2(int(v[0]), int(v[1]));
        if (cell->x < 0 || cell->y < 0 || cell->x >= f.nx || cell->y >= f.ny)
            throw InputError("--observer-cell: " + t.observerCell + " is outside the raster (" + std::to_string(f.nx) +
                             " x " + std::to_string(f.ny) + " cells)");
    } else if (!s.observer.empty()) {
        auto v = parseNumbers("--observer", s.observer, 2, 2, "X,Y (georeferenced coordinates of the raster)");
        try {
            cell = cellOf(dem->info, f.nx, f.ny, v[0], v[1]);
        } catch (const InputError& e) {
            throw InputError(std::string("--observer: ") + e.what());
        }
    }
    if (cell && !f.valid(cell->x, cell->y))
        throw InputError("observer: cell " + std::to_string(cell->x) + "," + std::to_string(cell->y) + " is nodata");
    src.observerCell = cell;
    src.load = [dem] { return *dem; };
    return src;
}

int runGui(const GuiOptions& o, std::ostream& out) {
    glm::ivec2 size = parseSizeOption("--size", o.size);
    if (o.benchFrames < 0) throw InputError("--bench-frames: expected a positive number of frames");
    if (!o.benchOut.empty() && o.benchFrames <= 0) throw InputError("--bench-out needs --bench-frames N");
    if (!o.benchOut.empty()) checkOutputDirectory(o.benchOut);
    refuseTerrainOptions(o.scene, o.terrain);
    std::optional<TerrainSource> terrain;
    std::optional<cli::LoadedScene> ls;
    FrameRequest request;
    if (isTerrain(o.scene)) {
        terrain = terrainSource(o.scene, o.terrain);  // a bad file fails here, before any window
    } else {
        request = frameRequest(o.scene);
        ls = loadViewerScene(o.scene);
    }

    WindowOptions wo;
    wo.size = size;
    wo.visible = true;
    wo.vsync = o.benchFrames <= 0;
    GlWindow window(wo);
    std::unique_ptr<Viewer> owned = terrain ? std::make_unique<Viewer>(window, std::move(*terrain), request)
                                            : std::make_unique<Viewer>(window, std::move(ls->scene), request);
    Viewer& viewer = *owned;
    if (o.benchFrames > 0) {
        BenchOptions bo;
        bo.frames = o.benchFrames;
        bo.out = o.benchOut;
        return runBench(viewer, window, bo, out);
    }
    return viewer.runInteractive();
}

int runRender(const RenderOptions& o, std::ostream& out) {
    glm::ivec2 size = parseSizeOption("--size", o.size);
    if (o.screenshot.empty()) throw InputError("--screenshot: the output PNG is required");
    checkOutputDirectory(o.screenshot);
    refuseTerrainOptions(o.scene, o.terrain);
    std::optional<TerrainSource> terrain;
    std::optional<cli::LoadedScene> ls;
    FrameRequest request;
    std::string origin;
    if (isTerrain(o.scene)) {
        terrain = terrainSource(o.scene, o.terrain);
        if (!o.camera.empty()) {
            // (checked below, once the terrain is loaded)
        }
    } else {
        request = frameRequest(o.scene);
        ls = loadViewerScene(o.scene);
        origin = ls->observerOrigin;
    }

    WindowOptions wo;
    // The picture is drawn offscreen at --size; the hidden window only matters for the UI's
    // layout (--ui), which is laid out for the image size.
    wo.size = o.ui ? size : glm::ivec2(256, 256);
    wo.visible = false;
    wo.vsync = false;
    GlWindow window(wo);
    ViewerOptions vo;
    vo.panelVisible = o.ui;
    vo.fullShadowDetail = true;  // a single picture: time does not matter
    std::unique_ptr<Viewer> owned = terrain ? std::make_unique<Viewer>(window, std::move(*terrain), request, vo)
                                            : std::make_unique<Viewer>(window, std::move(ls->scene), request, vo);
    Viewer& viewer = *owned;
    try {
        viewer.waitUntilReady();
    } catch (const InputError& e) {
        std::string msg = e.what();
        if (origin == "--observer" && msg.find("observer") != std::string::npos) msg = "--observer: " + msg;
        throw InputError(msg);
    }
    // The camera is set for the image's aspect (the hidden window may be clamped by the server).
    viewer.homeViewFor(viewer.sceneRectFor(size).size);
    if (viewer.terrainMode()) {
        viewer.settings().terrain.shadowSurface = o.terrain.shadowSurface;
        viewer.settings().terrain.shadowMaxDepth = o.terrain.shadowMaxDepth;
        applyTerrainCamera(viewer, o.camera);
    }
    else applyCameraOption(viewer, o.camera, size);
    // A few frames so the UI (--ui) is laid out; the picture itself is the offscreen render below.
    int frames = o.ui ? 3 : 1;
    for (int i = 0; i < frames; ++i) viewer.frame({}, true);
    render::Image img = viewer.capture(size, 1.0f, o.transparent, o.ui);
    render::writePng(o.screenshot, img);
    out << "render: wrote " << o.screenshot << " (" << img.width << " x " << img.height << ")\n";
    return 0;
}

}  // namespace

glm::ivec2 parseSizeOption(std::string_view option, std::string_view text) {
    const std::string expected = "expected WxH with whole numbers of pixels from 1 to 16384, e.g. 1280x800, got \"" +
                                 std::string(text) + "\"";
    std::size_t x = text.find_first_of("xX");
    if (x == std::string_view::npos) throw InputError(std::string(option) + ": " + expected);
    glm::ivec2 v(0);
    std::string_view parts[2] = {text.substr(0, x), text.substr(x + 1)};
    for (int a = 0; a < 2; ++a) {
        std::string_view p = parts[a];
        auto [ptr, ec] = std::from_chars(p.data(), p.data() + p.size(), v[a]);
        if (p.empty() || ec != std::errc() || ptr != p.data() + p.size() || v[a] < 1 || v[a] > 16384)
            throw InputError(std::string(option) + ": " + expected);
    }
    return v;
}

void addGuiCommands(CLI::App& app, GuiCommands& cmds) {
    CLI::App* gui = app.add_subcommand("gui", "Open the interactive viewer (the default command)");
    addCommonViewerOptions(*gui, cmds.gui.scene, cmds.gui.size, cmds.gui.terrain);
    gui->add_option("--bench-frames", cmds.gui.benchFrames,
                    "Run N frames of a scripted observer drag, print timings and exit")
        ->type_name("N")
        ->check(CLI::Range(1, 1000000));
    gui->add_option("--bench-out", cmds.gui.benchOut, "Write the benchmark timings as JSON")->type_name("FILE.json");
    cmds.guiCommand = gui;

    CLI::App* render = app.add_subcommand("render", "Render one frame offscreen and write a PNG");
    addCommonViewerOptions(*render, cmds.render.scene, cmds.render.size, cmds.render.terrain);
    render->add_option("--camera", cmds.render.camera,
                       "3D: eye EX,EY,EZ[,TX,TY,TZ target] (default: the home view); 2D: centre CX,CY[,WIDTH]")
        ->type_name("EYE[,TARGET]");
    render->add_option("--screenshot", cmds.render.screenshot, "Output PNG")->type_name("OUT.png")->required();
    render->add_flag("--transparent", cmds.render.transparent, "Transparent background (alpha 0)");
    render->add_flag("--ui", cmds.render.ui, "Draw the panel into the picture too");
    render->add_flag("--shadow-surface", cmds.render.terrain.shadowSurface,
                     "Terrain: draw the shadow surface (lowest visible altitude over hidden cells)")
        ->group("Terrain (SCENE is a raster: .tif .hgt .asc .png ...)");
    render->add_option("--shadow-max-depth", cmds.render.terrain.shadowMaxDepth,
                       "Terrain: draw the shadow surface where it is at most this high above the ground (metres)")
        ->check(CLI::PositiveNumber)
        ->group("Terrain (SCENE is a raster: .tif .hgt .asc .png ...)");
    cmds.renderCommand = render;

    // `vantage` without a command opens the GUI; these let `vantage --bench-frames N` (and so
    // `./scripts/run --bench-frames N ...`) benchmark it without naming `gui`.
    app.add_option("--bench-frames", cmds.gui.benchFrames, "No command: benchmark the GUI (see `gui --help`)")
        ->type_name("N")
        ->check(CLI::Range(1, 1000000))
        ->group("GUI (no command)");
    app.add_option("--bench-out", cmds.gui.benchOut, "No command: benchmark JSON (see `gui --help`)")
        ->type_name("FILE.json")
        ->group("GUI (no command)");
    app.add_option("--size", cmds.gui.size, "No command: window size")->type_name("WxH")->group("GUI (no command)");
}

std::optional<int> runGuiCommands(const CLI::App& app, const GuiCommands& cmds, std::ostream& out, std::ostream&) {
    if (cmds.renderCommand && cmds.renderCommand->parsed()) return runRender(cmds.render, out);
    if (cmds.guiCommand && cmds.guiCommand->parsed()) return runGui(cmds.gui, out);
    if (app.get_subcommands().empty()) return runGui(cmds.gui, out);
    return std::nullopt;
}

}  // namespace vantage::gui
