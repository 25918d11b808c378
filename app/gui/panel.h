// The ImGui panel host, docked at the left edge, full height: the file field and the built-in
// scenes, the active mode's own sections (ViewMode::drawPanel), the list of the layers the mode
// registered (a checkbox each, its options below), the colour map, per-stage timings with a
// history plot, screenshots and the view. It edits the settings it is given in place and returns
// what the viewer must do.
#pragma once

#include "app/gui/frame_stats.h"
#include "app/gui/screenshot.h"
#include "app/gui/view_mode.h"
#include "app/render/render_settings.h"

#include <functional>
#include <optional>
#include <string>

namespace vantage::gui {

// What the panel shows (read-only).
struct PanelInfo {
    ViewMode* mode = nullptr;        // the active mode (null until the first one is ready)
    bool loading = false;            // a new mode is loading
    double loadingMs = 0.0;
    std::string loadingWhat;
    LoadProgress loadingProgress;    // its stage, if the mode reports one
    std::string openError;           // the last open that failed
    std::string screenshotStatus;
    const TimingHistory* history = nullptr;
    std::string glRenderer;
    std::function<void()> extraSections;  // drawn after the mode's own (the trajectory tools)
};

// What the panel may change in place.
struct PanelEdit {
    render::RenderSettings* settings = nullptr;
    ScreenshotSettings* screenshot = nullptr;
};

struct PanelActions {
    std::optional<std::string> openFile;
    bool loadDefault3D = false, loadDefault2D = false, loadDefaultTerrain = false, loadDefaultCity = false;
    bool screenshot = false;
    bool homeView = false, fitView = false;
    ModeRequests mode;  // from the mode's own sections
};

class Panel {
public:
    PanelActions draw(const PanelInfo& info, const PanelEdit& edit);
    // Its width in window coordinates for a window this wide.
    static float width(float windowWidth);
    void setFilePath(const std::string& path) { path_ = path; }

private:
    std::string path_;
};

}  // namespace vantage::gui
