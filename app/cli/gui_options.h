// The command lines of `gui` and `render` (and of `vantage` without a command, which opens the GUI):
//
//   vantage gui [SCENE] [--observer X,Y[,Z] | --observers FILE] [--resolution N] [--method sweep|pde]
//               [--size WxH] [--bench-frames N [--bench-out FILE.json]] [--state-out FILE.json]
//               [--threads T] [--bench-switch FILE,... [--bench-switch-every K] [--bench-warmup K]]
//   vantage render [SCENE] [--observer X,Y[,Z] | --observers FILE] [--camera ...] --screenshot OUT.png
//                  [--size WxH] [--transparent] [--ui] [--resolution N] [--method M]
//   SCENE: a scene file (.json) or a raster (.tif .hgt .asc .png ...: terrain mode, with the
//   --observer-cell/--observer-height/... options).
//
// GL-free (part of vantage_app_lib): the CLI11 option definitions and their checks, which give
// plain structs (GuiLaunch, RenderLaunch) that app/gui/gui_commands.cpp runs with a window. The
// checks throw InputError naming the option, before any window opens.
#pragma once

#include "app/cli/common.h"
#include "engine/pipeline.h"
#include "engine/io/raster_io.h"
#include "engine/terrain.h"

#include <glm/glm.hpp>

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace CLI {
class App;
}

namespace vantage::cli {

// ---- as given on the command line -------------------------------------------------------------

// Terrain mode (SCENE is a raster: anything but .json).
struct TerrainCliOptions {
    std::string observerCell;    // "COL,ROW"
    double observerHeight = 2.0;
    double targetHeight = 0.0;
    double maxDistance = 0.0;
    double curvatureCoefficient = 0.85714;
    double exaggeration = 0.0;   // 0: automatic
    bool lowestVisible = false;  // --shadow-surface: draw the lowest visible altitude over hidden cells
    float lowestVisibleMaxDepth = 30.0f;  // ... up to this height above the ground (metres)
};

struct GuiOptions {
    SceneOptions scene;
    TerrainCliOptions terrain;
    std::string size = "1280x800";
    std::vector<std::string> show, hide;  // layer keys (render::layerKey)
    int benchFrames = 0;
    std::string benchOut;
    // Soak (issue #13): --bench-switch A,B,... opens each file (or built-in, kBenchBuiltins) in
    // turn, cycling, every --bench-switch-every frames of the --bench-frames drag.
    std::vector<std::string> benchSwitch;
    int benchSwitchEvery = 0;  // 0: not given (1000 with --bench-switch)
    int benchWarmup = 0;       // --bench-warmup K: each --bench-switch file once for K frames first
    int threads = 0;           // --threads T: the engine's solver threads (0: all hardware threads)
    std::string stateOut;  // JSON written when the window closes (see app/gui/gui_commands.h)
    std::string readyOut;  // the same JSON, written once the first result has been drawn
    std::string trajectory;  // --trajectory FILE: loaded into the trajectory tools (app/gui/trajectory_tool.h)
    std::string observers;   // --observers FILE: several observers (scenes; app/cli/observers_cli.h)
};

struct RenderOptions {
    SceneOptions scene;
    TerrainCliOptions terrain;
    std::string camera;      // 3D: EX,EY,EZ[,TX,TY,TZ]; 2D: CX,CY[,WIDTH]
    std::string screenshot;  // output PNG
    std::string size = "1280x800";
    std::vector<std::string> show, hide;  // layer keys (render::layerKey)
    bool transparent = false;
    bool ui = false;
    std::string trajectory;  // --trajectory FILE: played through, the cumulative layers shown
    // Advection (issue #10): --observer-path X0,Y0[,Z0]:X1,Y1[,Z1] --frames N moves the observer
    // over N frames (the contours advected) before the picture.
    std::string observerPath;
    int pathFrames = 0;
    std::string observers;  // --observers FILE: several observers (scenes; app/cli/observers_cli.h)
};

struct GuiCommands {
    GuiOptions gui;
    RenderOptions render;
    CLI::App* guiCommand = nullptr;
    CLI::App* renderCommand = nullptr;
};

// Declares `gui`, `render` and the no-command GUI options (--bench-frames, --bench-out, --size,
// --state-out on `vantage` itself).
void addGuiCommands(CLI::App& app, GuiCommands& cmds);

enum class ViewerCommand { None, Gui, Render };
// Render or gui if one was given; Gui when no command was given at all; None for another command.
ViewerCommand selectedViewerCommand(const CLI::App& app, const GuiCommands& cmds);

// ---- checked ----------------------------------------------------------------------------------

// A raster opened in terrain mode, read and checked (a bad file or observer fails here).
struct TerrainLaunch {
    std::string source;                      // the path
    // The raster; null when `gui` reads it in the window (a large GeoTIFF: its header and the
    // observer's cell were checked, the cells are read by the viewer's load job, with progress).
    std::shared_ptr<const Dem> dem;
    std::optional<glm::ivec2> observerCell;  // from --observer-cell or --observer X,Y; else the viewer's default
    ViewshedOptions options;
    double exaggeration = 0.0;               // 0: automatic
};

struct GuiLaunch {
    glm::ivec2 size{1280, 800};
    int benchFrames = 0;  // > 0: the benchmark instead of the interactive loop
    std::string benchOut, stateOut, readyOut;
    std::vector<std::string> benchSwitch;  // --bench-switch (checked: files that exist, or kBenchBuiltins)
    int benchSwitchEvery = 0;              // > 0 with benchSwitch
    int benchWarmup = 0;                   // with benchSwitch
    int threads = 0;                       // in request.threads and terrain->options.threads too
    std::string trajectory;  // --trajectory (read once the view is loaded: its format is the view's)
    std::vector<std::string> show, hide;  // layers to switch on / off (checked against the view's layers)
    std::optional<TerrainLaunch> terrain;  // terrain mode; otherwise a scene (loaded by the runner)
    SceneOptions scene;
    FrameRequest request;  // scene mode
    std::string observers;  // --observers FILE (scenes): read with the scene (applyViewerObservers)
};

struct RenderLaunch {
    glm::ivec2 size{1280, 800};
    std::string screenshot, camera;
    std::string trajectory;  // --trajectory
    bool transparent = false, ui = false;
    std::vector<std::string> show, hide;
    bool lowestVisible = false;  // terrain: --shadow-surface
    float lowestVisibleMaxDepth = 30.0f;
    std::optional<TerrainLaunch> terrain;
    SceneOptions scene;
    FrameRequest request;
    std::optional<std::pair<glm::dvec3, glm::dvec3>> observerPath;  // --observer-path (2D: z = 0)
    int pathFrames = 0;                                             // --frames (>= 1 with a path)
    std::string observers;  // --observers FILE (scenes): read with the scene (applyViewerObservers)
};

// Throw InputError naming the option (nothing written, no window opened).
GuiLaunch checkGuiOptions(const GuiOptions& o);
RenderLaunch checkRenderOptions(const RenderOptions& o);

// The names --bench-switch takes besides files: the viewer's built-in views (the panel's buttons).
inline constexpr std::string_view kBenchBuiltins[] = {"builtin:scene3d", "builtin:scene2d", "builtin:terrain",
                                                      "builtin:city"};

// True for paths the viewer opens as scenes (.json, any case); everything else is a raster.
bool isScenePath(const std::string& path);

// "WxH" -> size (1..16384 per axis); throws InputError naming the option.
glm::ivec2 parseSizeOption(std::string_view option, std::string_view text);

// --camera of a 3D view (scene or terrain): EX,EY,EZ (eye) or EX,EY,EZ,TX,TY,TZ (eye and target).
struct OrbitCameraOption {
    glm::dvec3 eye{0.0};
    std::optional<glm::dvec3> target;
};
OrbitCameraOption parseOrbitCameraOption(const std::string& text);
// --camera of a 2D view: CX,CY (view centre) or CX,CY,WIDTH (and the visible width, > 0).
struct PlanarCameraOption {
    glm::dvec2 center{0.0};
    std::optional<double> width;
};
PlanarCameraOption parsePlanarCameraOption(const std::string& text);

}  // namespace vantage::cli
