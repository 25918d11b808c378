// The ImGui panel: scene info and file field, grid resolution, method, observer (editable) and
// drag mode, layer toggles, colour map and range, per-stage timings with a history plot, and
// screenshots. It edits the settings it is given in place and returns what the viewer must do.
#pragma once

#include "app/gui/frame_stats.h"
#include "app/gui/input_controller.h"
#include "app/gui/screenshot.h"
#include "app/gui/terrain_worker.h"
#include "app/render/render_settings.h"
#include "engine/pipeline.h"

#include <glm/glm.hpp>

#include <optional>
#include <string>

namespace vantage::gui {

// What the panel shows (read-only).
struct PanelInfo {
    const SceneModel* model = nullptr;
    const FrameResult* result = nullptr;
    glm::dvec3 observer{0.0};
    bool loading = false;       // a scene is being built
    double loadingMs = 0.0;
    std::string loadingWhat;
    bool stale = false;         // the picture is older than the observer (a solve is running)
    double solvingMs = 0.0;
    double expectedMs = 0.0;    // last engine time, for the progress estimate
    std::string sceneError, observerStatus, engineError, screenshotStatus;
    const TimingHistory* history = nullptr;
    std::size_t occluderTriangles = 0, shadowTriangles = 0;
    glm::vec2 range{0.0f};
    std::string glRenderer;
    // Terrain mode (null otherwise): the terrain, its last viewshed, the observer's cell.
    const TerrainModel* terrain = nullptr;
    const TerrainFrame* terrainFrame = nullptr;
    glm::ivec2 observerCell{0};
};

// What the panel may change in place.
struct PanelEdit {
    render::RenderSettings* settings = nullptr;
    FrameRequest* request = nullptr;
    ScreenshotSettings* screenshot = nullptr;
    DragMode* dragMode = nullptr;
    bool* fullShadowDetail = nullptr;
    ViewshedOptions* viewshed = nullptr;  // terrain mode
};

struct PanelActions {
    bool requestChanged = false;               // method changed: solve again
    std::optional<glm::dvec3> observer;        // typed in
    std::optional<std::string> openFile;
    bool loadDefault3D = false, loadDefault2D = false;
    std::optional<glm::ivec3> resolution;
    bool screenshot = false;
    bool homeView = false, fitView = false;
    // Terrain mode.
    bool loadDefaultTerrain = false, loadDefaultCity = false;
    bool viewshedChanged = false;           // options edited: solve again
    std::optional<glm::ivec2> observerCell; // typed in
    std::optional<double> exaggeration;
};

// The panel is docked at the left edge, full height; the 3D/2D view takes the rest.
class Panel {
public:
    PanelActions draw(const PanelInfo& info, const PanelEdit& edit);
    // Its width in window coordinates for a window this wide.
    static float width(float windowWidth);
    void setFilePath(const std::string& path) { path_ = path; }

private:
    std::string path_;
    glm::ivec3 resolution_{0};
    const SceneModel* resolutionFor_ = nullptr;
    float observerEdit_[3] = {0.0f, 0.0f, 0.0f};
    bool editingObserver_ = false;
    int cellEdit_[2] = {0, 0};
    bool editingCell_ = false;
};

}  // namespace vantage::gui
