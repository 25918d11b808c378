#include "app/cli/gui_options.h"

#include "app/cli/observers_cli.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/mesh_source.h"  // isMeshFile
#include "engine/io/raster_io.h"
#include "engine/io/raster_stream.h"
#include "engine/visibility.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <system_error>
#include <utility>

namespace vantage::cli {

namespace {

const std::string kTerrainGroup = "Terrain (SCENE is a raster: .tif .hgt .asc .png ...)";
const std::string kOrbitExpected = "EX,EY,EZ (eye) or EX,EY,EZ,TX,TY,TZ (eye and target)";

void addCommonViewerOptions(CLI::App& cmd, SceneOptions& scene, std::string& size, TerrainCliOptions& t) {
    addSceneOptions(cmd, scene, false);
    cmd.add_option("--observer-cell", t.observerCell, "Observer's cell; row 0 is the raster's first (north) row")
        ->type_name("COL,ROW")
        ->group(kTerrainGroup);
    cmd.add_option("--observer-height", t.observerHeight, "Eye height above the ground, metres")
        ->capture_default_str()
        ->group(kTerrainGroup);
    cmd.add_option("--target-height", t.targetHeight, "Target height above the ground, metres")
        ->capture_default_str()
        ->group(kTerrainGroup);
    cmd.add_option("--max-distance", t.maxDistance, "Metres; 0 = unlimited")->capture_default_str()->group(kTerrainGroup);
    cmd.add_option("--curvature-coefficient", t.curvatureCoefficient, "Earth curvature coefficient; 0 = off")
        ->capture_default_str()
        ->group(kTerrainGroup);
    cmd.add_option("--exaggeration", t.exaggeration, "Vertical exaggeration; 0 = automatic (1 unless the raster is flat)")
        ->capture_default_str()
        ->group(kTerrainGroup);
    cmd.add_option("--size", size, "Window (gui) or image (render) size in pixels")->type_name("WxH")->capture_default_str();
}

// A raster: not a scene file and not a mesh file (.obj .ply .stl .off: loadScene makes the scene
// around the mesh, as the viewer does for a dropped one).
bool isTerrain(const SceneOptions& s) {
    return !s.scenePath.empty() && !isScenePath(s.scenePath) && !isMeshFile(s.scenePath);
}

// --observers: several observers are a scene mode's (the terrain mode has one; a raster's
// cumulative viewshed is `vantage viewshed DEM --observers FILE`).
void refuseObserversOnTerrain(const SceneOptions& s, const std::string& observers) {
    if (isTerrain(s) && !observers.empty())
        throw InputError("--observers: only for scenes (the viewer's terrain mode has one observer; for a raster's "
                         "cumulative viewshed use `vantage viewshed DEM --observers FILE`)");
}

void refuseTerrainOptions(const SceneOptions& s, const TerrainCliOptions& t) {
    if (isTerrain(s)) return;
    if (!t.observerCell.empty()) throw InputError("--observer-cell: only for rasters (SCENE is a scene file or the default scene)");
    if (t.exaggeration != 0.0) throw InputError("--exaggeration: only for rasters");
}

FrameRequest frameRequest(const SceneOptions& scene) {
    FrameRequest r;
    r.method = parseMethod(scene.method);
    if (r.method == VisibilityMethod::Exact)
        throw InputError("--method: exact is too slow for the viewer; use sweep (Algorithm 2.1) or pde (Algorithm 2.4)");
    return r;
}

// Rasters of more cells than this are read by the viewer's load job when `gui` opens them, so
// that the window shows the reading's progress (about 0.3 s of decoding and more).
constexpr std::size_t kReadInWindowCells = std::size_t(4) << 20;

// Reads the raster now (a bad file fails before any window opens) and checks the options. With
// `readLargeInWindow` (gui), a GeoTIFF the streaming reader takes and of more than
// kReadInWindowCells cells is only opened: its header (size, georeferencing) and the observer's
// cell (inside, and its ground not nodata: one block row decoded) are checked here, and the
// cells are read in the window, with the panel's progress bar (TerrainLaunch::dem null).
TerrainLaunch checkTerrain(const SceneOptions& s, const TerrainCliOptions& t, bool readLargeInWindow) {
    if (!s.resolution.empty()) throw InputError("--resolution: not for rasters (the viewshed uses every cell)");
    if (!s.groupScale.empty()) throw InputError("--group-scale: not for rasters (it groups a scene's occluders)");
    ViewshedOptions vo;
    vo.observerHeight = t.observerHeight;
    vo.targetHeight = t.targetHeight;
    vo.maxDistance = t.maxDistance;
    vo.curvatureCoefficient = t.curvatureCoefficient;
    try {
        vo.method = parseViewshedMethod(s.method);
    } catch (const InputError& e) {
        throw InputError(std::string("--method: ") + e.reason + " (rasters: sweep or exact)");
    }
    checkViewshedOptions(vo);  // the engine's checks, named by the options here
    if (!(t.exaggeration >= 0.0) || !std::isfinite(t.exaggeration))
        throw InputError("--exaggeration: expected a positive number (0 = automatic)");
    TerrainLaunch launch;
    launch.source = s.scenePath;
    launch.options = vo;
    launch.exaggeration = t.exaggeration;
    std::unique_ptr<GeoTiffRowSource> header;
    if (readLargeInWindow) {
        header = GeoTiffRowSource::open(s.scenePath);  // nullptr: not one the streaming reader takes
        if (header && std::size_t(header->width()) * std::size_t(header->height()) <= kReadInWindowCells) header.reset();
    }
    std::shared_ptr<const Dem> dem;
    if (!header) dem = std::make_shared<const Dem>(readDemOrHeightmap(s.scenePath, 1.0, 1.0, 0));
    const Dem& d = header ? header->header() : *dem;  // the header's field has no heights
    const Heightfield& f = d.field;
    std::optional<glm::ivec2> cell;
    if (!t.observerCell.empty()) {
        cell = parseCellOption("--observer-cell", t.observerCell);
    } else if (!s.observer.empty()) {
        auto v = parseNumberList("--observer", s.observer, 2, 2, "X,Y (georeferenced coordinates of the raster)");
        try {
            cell = cellOf(d.info, f.nx, f.ny, v[0], v[1]);
        } catch (const InputError& e) {
            throw InputError(std::string("--observer: ") + e.what());
        }
    }
    if (cell) {
        try {
            if (header) {  // the ground under the observer: one block row decoded
                float ground = 0.0f;
                const bool inside = cell->x >= 0 && cell->y >= 0 && cell->x < f.nx && cell->y < f.ny;
                if (inside) header->readRows(cell->y, 1, cell->x, 1, &ground, 1);
                checkObserverCell(f.nx, f.ny, *cell, ground);
            } else {
                checkObserverCell(f, *cell);  // the engine's check; the option named here
            }
        } catch (const StreamReadError&) {
            throw;  // a block that does not decode: the file's error, not the option's
        } catch (const InputError& e) {
            throw InputError(std::string(t.observerCell.empty() ? "--observer" : "--observer-cell") + ": " + e.what(),
                             e.field);
        }
    }
    launch.observerCell = cell;
    launch.dem = std::move(dem);
    return launch;
}

// --bench-switch A,B,...: each a built-in name or a file that exists (read when it is opened: a
// file that then fails to load ends the soak with its error); --bench-switch-every K needs it.
void checkBenchSwitch(const GuiOptions& o) {
    if (o.benchSwitchEvery != 0 && o.benchSwitch.empty())
        throw InputError("--bench-switch-every needs --bench-switch FILE,...");
    if (o.benchWarmup != 0 && o.benchSwitch.empty()) throw InputError("--bench-warmup needs --bench-switch FILE,...");
    if (o.benchSwitch.empty()) return;
    if (o.benchFrames <= 0) throw InputError("--bench-switch needs --bench-frames N");
    std::string builtins;
    for (std::string_view b : kBenchBuiltins) builtins += (builtins.empty() ? "" : ", ") + std::string(b);
    for (const std::string& name : o.benchSwitch) {
        if (std::find(std::begin(kBenchBuiltins), std::end(kBenchBuiltins), name) != std::end(kBenchBuiltins)) continue;
        std::error_code ec;
        if (name.empty() || !std::filesystem::is_regular_file(name, ec))
            throw InputError("--bench-switch: no file \"" + name + "\" (a scene .json, a mesh, a raster, or one of " +
                             builtins + ")");
    }
}

}  // namespace

bool isScenePath(const std::string& path) {
    std::string ext = path.size() >= 5 ? path.substr(path.size() - 5) : "";
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".json";
}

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

OrbitCameraOption parseOrbitCameraOption(const std::string& text) {
    auto v = parseNumberList("--camera", text, 3, 6, kOrbitExpected);
    if (v.size() != 3 && v.size() != 6) throw InputError("--camera: expected " + kOrbitExpected + ", got \"" + text + "\"");
    OrbitCameraOption c;
    c.eye = glm::dvec3(v[0], v[1], v[2]);
    if (v.size() == 6) c.target = glm::dvec3(v[3], v[4], v[5]);
    return c;
}

PlanarCameraOption parsePlanarCameraOption(const std::string& text) {
    auto v = parseNumberList("--camera", text, 2, 3, "CX,CY (view centre) or CX,CY,WIDTH (and visible width)");
    PlanarCameraOption c;
    c.center = glm::dvec2(v[0], v[1]);
    if (v.size() == 3) {
        if (!(v[2] > 0.0)) throw InputError("--camera: WIDTH must be positive, got \"" + text + "\"");
        c.width = v[2];
    }
    return c;
}

GuiLaunch checkGuiOptions(const GuiOptions& o) {
    GuiLaunch g;
    g.size = parseSizeOption("--size", o.size);
    if (o.benchFrames < 0) throw InputError("--bench-frames: expected a positive number of frames");
    if (!o.benchOut.empty() && o.benchFrames <= 0) throw InputError("--bench-out needs --bench-frames N");
    if (!o.benchOut.empty()) checkOutputDirectory(o.benchOut);
    if (!o.stateOut.empty()) checkOutputDirectory(o.stateOut);
    if (!o.readyOut.empty()) checkOutputDirectory(o.readyOut);
    if (!o.readyOut.empty() && o.benchFrames > 0) throw InputError("--ready-out is for the interactive window, not --bench-frames");
    refuseTerrainOptions(o.scene, o.terrain);
    checkBenchSwitch(o);
    g.benchSwitch = o.benchSwitch;
    g.benchSwitchEvery = o.benchSwitch.empty() ? 0 : (o.benchSwitchEvery > 0 ? o.benchSwitchEvery : 1000);
    g.benchWarmup = o.benchWarmup;
    if (o.threads < 0) throw InputError("--threads: expected 0 (all hardware threads) or a positive number");
    g.threads = o.threads;
    g.benchFrames = o.benchFrames;
    g.show = o.show;
    g.hide = o.hide;
    g.benchOut = o.benchOut;
    g.stateOut = o.stateOut;
    g.readyOut = o.readyOut;
    g.trajectory = o.trajectory;
    g.scene = o.scene;
    refuseObserversOnTerrain(o.scene, o.observers);
    g.observers = o.observers;
    if (isTerrain(o.scene)) g.terrain = checkTerrain(o.scene, o.terrain, true);
    else g.request = frameRequest(o.scene);
    // The scene mode's solves, and the terrain mode's (also of the rasters opened later: the
    // viewer carries request.threads over to them).
    g.request.threads = g.threads;
    if (g.terrain) g.terrain->options.threads = g.threads;
    return g;
}

// --observer-path X0,Y0[,Z0]:X1,Y1[,Z1] (both ends with the same count) and --frames N.
void checkObserverPath(const RenderOptions& o, RenderLaunch& r) {
    if (o.observerPath.empty()) {
        if (o.pathFrames != 0) throw InputError("--frames needs --observer-path");
        return;
    }
    if (isTerrain(o.scene)) throw InputError("--observer-path: only for scenes (not rasters)");
    const std::string expected = "X0,Y0[,Z0]:X1,Y1[,Z1] (from and to)";
    const std::size_t colon = o.observerPath.find(':');
    if (colon == std::string::npos)
        throw InputError("--observer-path: expected " + expected + ", got \"" + o.observerPath + "\"");
    auto a = parseNumberList("--observer-path", o.observerPath.substr(0, colon), 2, 3, expected);
    auto b = parseNumberList("--observer-path", o.observerPath.substr(colon + 1), 2, 3, expected);
    if (a.size() != b.size())
        throw InputError("--observer-path: both ends need the same number of coordinates, got \"" + o.observerPath + "\"");
    if (o.pathFrames < 1) throw InputError("--frames: expected a positive number of frames with --observer-path");
    auto vec = [](const std::vector<double>& v) { return glm::dvec3(v[0], v[1], v.size() == 3 ? v[2] : 0.0); };
    r.observerPath = std::make_pair(vec(a), vec(b));
    r.pathFrames = o.pathFrames;
}

RenderLaunch checkRenderOptions(const RenderOptions& o) {
    RenderLaunch r;
    r.size = parseSizeOption("--size", o.size);
    if (o.screenshot.empty()) throw InputError("--screenshot: the output PNG is required");
    checkOutputDirectory(o.screenshot);
    refuseTerrainOptions(o.scene, o.terrain);
    r.screenshot = o.screenshot;
    r.camera = o.camera;
    r.trajectory = o.trajectory;
    r.transparent = o.transparent;
    r.ui = o.ui;
    r.show = o.show;
    r.hide = o.hide;
    r.lowestVisible = o.terrain.lowestVisible;
    r.lowestVisibleMaxDepth = o.terrain.lowestVisibleMaxDepth;
    r.scene = o.scene;
    checkObserverPath(o, r);
    refuseObserversOnTerrain(o.scene, o.observers);
    r.observers = o.observers;
    if (isTerrain(o.scene)) r.terrain = checkTerrain(o.scene, o.terrain, false);
    else r.request = frameRequest(o.scene);
    return r;
}

void addGuiCommands(CLI::App& app, GuiCommands& cmds) {
    CLI::App* gui = app.add_subcommand("gui", "Open the interactive viewer (the default command)");
    addCommonViewerOptions(*gui, cmds.gui.scene, cmds.gui.size, cmds.gui.terrain);
    gui->add_option("--bench-frames", cmds.gui.benchFrames,
                    "Run N frames of a scripted observer drag, print timings and exit")
        ->type_name("N")
        ->check(CLI::Range(1, 1000000));
    gui->add_option("--bench-out", cmds.gui.benchOut, "Write the benchmark timings as JSON")->type_name("FILE.json");
    gui->add_option("--bench-switch", cmds.gui.benchSwitch,
                    "Soak: open these files in turn (scenes .json, meshes, rasters, or builtin:scene3d, "
                    "builtin:scene2d, builtin:terrain, builtin:city), cycling, one per --bench-switch-every frames "
                    "of the drag; the JSON gets per-segment memory, queue lengths and result digests")
        ->type_name("FILE,...")
        ->delimiter(',');
    gui->add_option("--bench-switch-every", cmds.gui.benchSwitchEvery, "Soak: frames per file (default 1000)")
        ->type_name("K")
        ->check(CLI::Range(1, 1000000));
    gui->add_option("--bench-warmup", cmds.gui.benchWarmup,
                    "Soak: first open every --bench-switch file once and drag K frames (not counted in the frames, "
                    "digests or memory figures), so that later visits are compared after every file's first-use "
                    "allocations (caches, the GL driver's buffers)")
        ->type_name("K")
        ->check(CLI::Range(1, 1000000));
    gui->add_option("--threads", cmds.gui.threads,
                    "Engine solver threads (0: all hardware threads); results do not depend on it")
        ->type_name("T")
        ->check(CLI::Range(0, 1024));
    gui->add_option("--state-out", cmds.gui.stateOut,
                    "When the window closes, write the viewer's state as JSON (observer, its cell, the result "
                    "drawn, frames, camera; for scripts and tests)")
        ->type_name("FILE.json");
    gui->add_option("--ready-out", cmds.gui.readyOut,
                    "Once the first result has been drawn and nothing is pending, write the same JSON as "
                    "--state-out (scripts driving the window wait for this file)")
        ->type_name("FILE.json");
    cmds.guiCommand = gui;
    const char* showHelp = "Layers to show, by short name (lower case, '-' for spaces, e.g. shadow-surface, "
                           "hidden-horizons, slice-through-psi; `render --show help` lists them)";
    const char* hideHelp = "Layers to hide, by short name (e.g. visible-terminators, domain-box)";
    gui->add_option("--show", cmds.gui.show, showHelp)->type_name("LAYER,...")->delimiter(',');
    gui->add_option("--hide", cmds.gui.hide, hideHelp)->type_name("LAYER,...")->delimiter(',');
    const char* trajectoryHelp = "Load a trajectory (one \"t x y [z]\" per line; terrain: \"t X Y [height]\", "
                                 "georeferenced) into the Trajectory section";
    gui->add_option("--trajectory", cmds.gui.trajectory, trajectoryHelp)->type_name("FILE");
    const char* observersHelp = "Scenes: several observers, one point per line (the format of solve --observers): the "
                                "first is the current observer, the others the Observer section's list (layer observers: "
                                "seen by all / by none)";
    addObserversOption(*gui, cmds.gui.observers, observersHelp);

    CLI::App* render = app.add_subcommand("render", "Render one frame offscreen and write a PNG");
    addCommonViewerOptions(*render, cmds.render.scene, cmds.render.size, cmds.render.terrain);
    render->add_option("--camera", cmds.render.camera,
                       "3D: eye EX,EY,EZ[,TX,TY,TZ target] (default: the home view); 2D: centre CX,CY[,WIDTH]")
        ->type_name("EYE[,TARGET]");
    render->add_option("--screenshot", cmds.render.screenshot, "Output PNG")->type_name("OUT.png")->required();
    render->add_flag("--transparent", cmds.render.transparent, "Transparent background (alpha 0)");
    render->add_option("--show", cmds.render.show, showHelp)->type_name("LAYER,...")->delimiter(',');
    render->add_option("--hide", cmds.render.hide, hideHelp)->type_name("LAYER,...")->delimiter(',');
    render->add_flag("--ui", cmds.render.ui, "Draw the panel into the picture too");
    render->add_option("--trajectory", cmds.render.trajectory,
                       "Play a trajectory through (one \"t x y [z]\" per line; terrain: \"t X Y [height]\") and "
                       "show its cumulative visibility (layer cumulative: hidden always / sometimes / always visible)")
        ->type_name("FILE");
    render->add_flag("--shadow-surface", cmds.render.terrain.lowestVisible,
                     "Terrain: draw the shadow surface (lowest visible altitude over hidden cells)")
        ->group(kTerrainGroup);
    render->add_option("--shadow-max-depth", cmds.render.terrain.lowestVisibleMaxDepth,
                       "Terrain: draw the shadow surface where it is at most this high above the ground (metres)")
        ->check(CLI::PositiveNumber)
        ->group(kTerrainGroup);
    render->add_option("--observer-path", cmds.render.observerPath,
                       "Scenes: move the observer from the first point to the second over --frames N frames "
                       "(the contours advected frame by frame) before the picture")
        ->type_name("X0,Y0[,Z0]:X1,Y1[,Z1]");
    render->add_option("--frames", cmds.render.pathFrames, "Frames of --observer-path")
        ->type_name("N")
        ->check(CLI::Range(1, 100000));
    addObserversOption(*render, cmds.render.observers, observersHelp);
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

ViewerCommand selectedViewerCommand(const CLI::App& app, const GuiCommands& cmds) {
    if (cmds.renderCommand && cmds.renderCommand->parsed()) return ViewerCommand::Render;
    if (cmds.guiCommand && cmds.guiCommand->parsed()) return ViewerCommand::Gui;
    if (app.get_subcommands().empty()) return ViewerCommand::Gui;
    return ViewerCommand::None;
}

}  // namespace vantage::cli
