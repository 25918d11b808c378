// Runs the `gui` and `render` commands (and `vantage` without a command, which opens the GUI).
// Their command lines (options, checks) are app/cli/gui_options.h; this part opens the window,
// builds the Viewer from the checked options and runs it.
//
// main.cpp calls addGuiCommands() with the other commands and runGuiCommands() in its dispatch.
//
// `vantage gui --state-out FILE.json` writes, when the window closes (or the benchmark ends), what
// the viewer shows, for scripts and the tests that drive the real window (tests/app/test_mouse_gl.cpp):
//   {"mode": "scene"|"terrain", "source": ..., "observer": [x, y, z], "observer_cell": [col, row]
//    (terrain), "result_observer": [x, y, z] (scene: the observer of the result drawn) or
//    "result_cell": [col, row] (terrain), "hidden_fraction" | "visible_cells", "frames": frames
//    drawn, "scene_rect": [x, y, w, h] (the scene's part of the window; x = 0: the panel is hidden),
//    "observer_pixel": [x, y] (where the marker is drawn, window pixels from the top-left),
//    "camera": {"yaw", "pitch", "distance", "target", "planar_center", "pixels_per_unit"},
//    "observer_status", "engine_error", "scene_error", "screenshot_status",
//    "observers": [[x, y, z], ...] (every observer, the current one first: the order of an
//    --observers file; one entry with a single observer), "observers_seen": {"observers": K,
//    "fraction_all", "fraction_any", "fraction_none"} (scene, only when the result drawn counted
//    K > 1 observers: engine/multi_observer.h)}
// `--ready-out FILE.json` writes the same JSON once, after the first frame that draws a result with
// nothing pending (no solve, load or drag): a script driving the window waits for that file
// rather than guessing how long the first solve takes.
#pragma once

#include "app/cli/gui_options.h"

#include <iosfwd>
#include <optional>

namespace CLI {
class App;
}

namespace vantage::gui {

using cli::GuiCommands;
using cli::GuiOptions;
using cli::parseSizeOption;
using cli::RenderOptions;
using cli::TerrainCliOptions;

using cli::addGuiCommands;

// Runs `gui` or `render` if one was given, or the GUI when no command was given at all; nullopt
// when another command was selected. Throws InputError for bad input (nothing written then).
std::optional<int> runGuiCommands(const CLI::App& app, const GuiCommands& cmds, std::ostream& out, std::ostream& err);

}  // namespace vantage::gui
