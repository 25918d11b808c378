// The interactive application: one object holding the state of a viewing session (scene, frame
// result, observer, cameras, settings, timings) and the main loop, shaped like Dear ImGui's
// example_glfw_opengl3: poll events, pick up engine results, build the UI, render, swap; frames
// are skipped while the window is minimised or its framebuffer is 0 x 0.
//
// Frame pipeline: the engine runs on an EngineWorker thread. The UI thread posts the current
// observer (latest request wins), keeps drawing the last completed FrameResult, uploads a new
// one when it is ready and shows "solving..." with the elapsed time while the picture is older
// than the observer, so a slow solve never freezes the window.
//
// The same object serves `vantage render` (a hidden window, one frame into an offscreen FBO) and
// `vantage gui --bench-frames N` (a scripted drag through the same input and frame code).
#pragma once

#include "app/gui/engine_worker.h"
#include "app/gui/frame_stats.h"
#include "app/gui/gl_window.h"
#include "app/gui/input_controller.h"
#include "app/gui/panel.h"
#include "app/gui/screenshot.h"
#include "app/gui/terrain_worker.h"
#include "app/render/image.h"
#include "app/render/render_settings.h"
#include "app/render/scene_renderer.h"
#include "engine/pipeline.h"

#include <glm/glm.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vantage::gui {

// The built-in city runs in the viewer at h = 1/96 (97 x 97 x 49 nodes) unless --resolution says
// otherwise: the finest grid whose per-frame solve + meshing stays within the interactive budget
// on a 2-core machine (docs/app.md).
inline constexpr glm::ivec3 kViewerCityResolution{97, 97, 49};
Scene viewerDefaultScene();

// One frame's measurements (the benchmark collects them).
struct FrameSample {
    double frameMs = 0.0;   // whole frame: wait + upload + UI + render + swap
    double waitMs = 0.0;    // waiting for the engine result (benchmark only)
    double uploadMs = 0.0;
    double renderMs = 0.0;  // scene + UI drawing, up to glFinish
    bool newResult = false;
    FrameTimings engine;    // of the result uploaded this frame
    std::size_t shadowTriangles = 0;
};

struct ViewerOptions {
    bool panelVisible = true;
    bool fullShadowDetail = false;  // mesh the shadow surface on the full grid (pictures)
};

// A heightfield to open in terrain mode: `load` runs on the terrain worker (a file read or a
// generator), the observer defaults to the valid cell nearest the centre, the exaggeration to the
// raster's suggestedExaggeration (0).
struct TerrainSource {
    std::function<Dem()> load;
    std::string source;
    std::optional<glm::ivec2> observerCell;
    ViewshedOptions options;
    double exaggeration = 0.0;
};
TerrainSource defaultTerrainSource();  // engine/default_terrain.h, generated in memory
TerrainSource defaultCitySource();
// True for paths the viewer opens as scenes (.json); everything else is read as a raster.
bool isScenePath(const std::string& path);

class Viewer {
public:
    Viewer(GlWindow& window, Scene scene, const FrameRequest& request, const ViewerOptions& options = {});
    // Terrain mode from the start (`vantage gui DEM`, `vantage render DEM`).
    Viewer(GlWindow& window, TerrainSource terrain, const FrameRequest& request, const ViewerOptions& options = {});
    ~Viewer();
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;

    // Runs until the window is closed. Returns the exit code.
    int runInteractive();

    // Blocks until the initial scene and its first frame are ready (render, bench). Throws
    // InputError with the engine's message when the scene cannot be built.
    void waitUntilReady(std::chrono::milliseconds timeout = std::chrono::minutes(10));

    // One frame of the main loop. `script`, if set, runs where user input is handled (the
    // benchmark's scripted drag); with waitForEngine the frame waits for the result of the
    // request posted in it, so the sample measures the real per-frame engine cost.
    FrameSample frame(const std::function<void(InputController&, InputContext&)>& script = {},
                      bool waitForEngine = false);

    // Renders the current view into an offscreen image of `size` target pixels; pixelScale is
    // target pixels per window pixel (line widths, text, the UI). withUi: the last frame's
    // ImGui draw data on top.
    render::Image capture(glm::ivec2 size, float pixelScale, bool transparent, bool withUi);

    // The part of the window the scene is drawn in (right of the panel, or all of it when the
    // panel is hidden), in window coordinates, origin top-left.
    struct Rect {
        glm::ivec2 origin{0}, size{1};
    };
    Rect sceneRect() const { return sceneRectFor(window_.windowSize()); }
    Rect sceneRectFor(glm::ivec2 windowSize) const;
    void setPanelVisible(bool on) { panelVisible_ = on; }
    void setFullShadowDetail(bool full);

    // Camera control (render --camera, the benchmark).
    render::CameraState& camera() { return camera_; }
    void homeView();                       // for the window's aspect
    void homeViewFor(glm::ivec2 viewport);  // for a picture of this size
    void fitView();
    render::RenderSettings& settings() { return settings_; }

    const SceneModel* model() const { return model_.get(); }
    const FrameResult* result() const { return result_.get(); }
    glm::dvec3 observer() const { return observer_; }
    const std::string& observerStatus() const { return observerStatus_; }
    const FrameRequest& request() const { return request_; }
    InputContext inputContext();
    // Moves the observer if the position is valid (inside the domain, outside the occluders)
    // and posts a solve; otherwise keeps it and says why in the panel. True if accepted.
    bool tryMoveObserver(const glm::dvec3& p);
    const render::SceneRenderer& renderer() const { return *renderer_; }

    // ---- terrain mode (a heightfield and its viewshed; see docs/app.md) ----
    bool terrainMode() const { return terrainMode_; }
    const TerrainModel* terrain() const { return terrain_.get(); }
    const TerrainFrame* terrainFrame() const { return terrainFrame_.get(); }
    glm::ivec2 observerCell() const { return observerCell_; }
    // Moves the observer to a cell if it is inside the raster and not nodata (else keeps it and
    // says why in the panel) and posts a viewshed. True if accepted.
    bool tryMoveObserverCell(glm::ivec2 cell);
    void openTerrain(TerrainSource source);
    double exaggeration() const { return settings_.terrain.exaggeration; }
    void setExaggeration(double e);
    ViewshedOptions& viewshedOptions() { return viewshedOptions_; }
    void postTerrainFrame();  // after changing viewshedOptions()

    // Loads a scene file (drag-and-drop and the panel's file field end here). A file that cannot
    // be read or parsed, or whose scene cannot be built, leaves the current scene untouched and
    // shows the error in the panel.
    void openFile(const std::string& path);
    const std::string& sceneError() const { return sceneError_; }
    const std::string& engineError() const { return engineError_; }
    // Blocks until the requested scene and frame (if any) are done and applied.
    bool waitIdle(std::chrono::milliseconds timeout = std::chrono::seconds(60));
    // Screenshots (F12 / the panel button): taken at the end of the next frame().
    void requestScreenshot() { screenshotRequested_ = true; }
    ScreenshotSettings& screenshotSettings() { return screenshot_; }
    const std::string& screenshotStatus() const { return screenshotStatus_; }
    void finishScreenshots();  // waits for the PNG writes in flight
    InputController& input() { return input_; }

private:
    static void dropCallback(struct GLFWwindow* w, int count, const char** paths);
    void pollEngine(FrameSample& sample);
    void applyScene(SceneOutcome outcome);
    bool applyFrame(FrameOutcome outcome, FrameSample& sample);
    void postFrame();
    void requestScene(Scene scene, const std::string& what, bool keepCamera);
    void handleInput();
    void drawPanel();
    void takeScreenshot();
    void updateTitle();
    void init();
    void applyTerrain(TerrainLoadOutcome outcome);
    bool applyTerrainFrame(TerrainFrameOutcome outcome, FrameSample& sample);
    void updateTerrainObserver();
    void terrainBox(glm::dvec3& lo, glm::dvec3& hi) const;

    GlWindow& window_;
    EngineWorker worker_;
    std::unique_ptr<render::SceneRenderer> renderer_;
    InputController input_;
    Panel panel_;
    render::RenderSettings settings_;
    render::CameraState camera_;
    FrameRequest request_;
    ScreenshotSettings screenshot_;
    ScreenshotWriter screenshotWriter_;
    int screenshotCounter_ = 1;
    std::string screenshotStatus_;
    bool screenshotRequested_ = false;

    std::shared_ptr<const SceneModel> model_;
    std::uint64_t sceneId_ = 0;
    std::shared_ptr<const FrameResult> result_;
    std::uint64_t resultId_ = 0, postedId_ = 0;
    glm::dvec3 observer_{0.0};
    std::string observerStatus_, engineError_, sceneError_;

    std::uint64_t pendingSceneId_ = 0;  // 0: none
    std::string pendingSceneWhat_;
    bool pendingKeepCamera_ = false;
    std::chrono::steady_clock::time_point pendingSince_{};
    std::vector<std::string> dropped_;

    bool panelVisible_ = true;
    bool fullShadowDetail_ = false;

    TerrainWorker terrainWorker_;
    std::shared_ptr<const TerrainModel> terrain_;
    std::shared_ptr<const TerrainFrame> terrainFrame_;
    std::uint64_t terrainId_ = 0, pendingTerrainId_ = 0, terrainPostedId_ = 0, terrainResultId_ = 0;
    double pendingExaggeration_ = 0.0;
    glm::ivec2 observerCell_{0};
    ViewshedOptions viewshedOptions_;
    bool terrainMode_ = false;
    TimingHistory history_;
    std::string glRenderer_;
};

}  // namespace vantage::gui
