// The `gui` and `render` commands (and `vantage` without a command, which opens the GUI):
//
//   vantage gui [SCENE.json] [--observer X,Y[,Z]] [--resolution N] [--method sweep|pde]
//               [--size WxH] [--bench-frames N [--bench-out FILE.json]]
//   vantage render [SCENE.json] [--observer X,Y[,Z]] [--camera ...] --screenshot OUT.png
//                  [--size WxH] [--transparent] [--ui] [--resolution N] [--method M]
//
// main.cpp calls addGuiCommands() with the other commands and runGuiCommands() in its dispatch.
#pragma once

#include "app/cli/common.h"

#include <iosfwd>
#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace vantage::gui {

// Terrain mode (SCENE is a raster: anything but .json).
struct TerrainCliOptions {
    std::string observerCell;    // "COL,ROW"
    double observerHeight = 2.0;
    double targetHeight = 0.0;
    double maxDistance = 0.0;
    double curvatureCoefficient = 0.85714;
    double exaggeration = 0.0;   // 0: automatic
    bool shadowSurface = false;  // render: draw the shadow surface
    float shadowMaxDepth = 30.0f;  // ... up to this height above the ground (metres)
};

struct GuiOptions {
    cli::SceneOptions scene;
    TerrainCliOptions terrain;
    std::string size = "1280x800";
    int benchFrames = 0;
    std::string benchOut;
};

struct RenderOptions {
    cli::SceneOptions scene;
    TerrainCliOptions terrain;
    std::string camera;      // 3D: EX,EY,EZ[,TX,TY,TZ]; 2D: CX,CY[,WIDTH]
    std::string screenshot;  // output PNG
    std::string size = "1280x800";
    bool transparent = false;
    bool ui = false;
};

struct GuiCommands {
    GuiOptions gui;
    RenderOptions render;
    CLI::App* guiCommand = nullptr;
    CLI::App* renderCommand = nullptr;
};

void addGuiCommands(CLI::App& app, GuiCommands& cmds);

// Runs `gui` or `render` if one was given, or the GUI when no command was given at all; nullopt
// when another command was selected. Throws InputError for bad input (nothing written then).
std::optional<int> runGuiCommands(const CLI::App& app, const GuiCommands& cmds, std::ostream& out, std::ostream& err);

// "WxH" -> size; throws InputError naming the option.
glm::ivec2 parseSizeOption(std::string_view option, std::string_view text);

}  // namespace vantage::gui
