// The interactive application: the window, the main loop, the panel host, the renderer and the
// screenshots, around one active view mode (view_mode.h: a scene or a terrain), which owns the
// model, the frames, the observer, the engine worker and the layers. The loop is shaped like Dear
// ImGui's example_glfw_opengl3: poll events, pick up engine results, build the UI, render, swap;
// frames are skipped while the window is minimised or its framebuffer is 0 x 0.
//
// Opening a file or a built-in scene makes a new mode, which loads on its own worker while the
// current one stays on screen: the viewer switches to it once it is ready, or shows its error and
// keeps the current one.
//
// The same object serves `vantage render` (a hidden window, one frame into an offscreen FBO) and
// `vantage gui --bench-frames N` (a scripted drag through the same input and frame code).
#pragma once

#include "app/cli/gui_options.h"
#include "app/gui/frame_stats.h"
#include "app/gui/gl_window.h"
#include "app/gui/input_controller.h"
#include "app/gui/panel.h"
#include "app/gui/scene_mode.h"
#include "app/gui/screenshot.h"
#include "app/gui/terrain_mode.h"
#include "app/gui/trajectory_tool.h"
#include "app/gui/view_mode.h"
#include "app/render/image.h"
#include "app/render/render_settings.h"
#include "app/render/renderer.h"

#include <glm/glm.hpp>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vantage::gui {

struct ViewerOptions {
    bool panelVisible = true;
    bool fullShadowDetail = false;  // mesh the shadow boundary on the full grid (pictures)
};

// True for paths the viewer opens as scenes (.json); everything else is read as a raster.
using cli::isScenePath;

class Viewer {
public:
    Viewer(GlWindow& window, Scene scene, const FrameRequest& request, const ViewerOptions& options = {});
    // Terrain mode from the start (`vantage gui DEM`, `vantage render DEM`).
    Viewer(GlWindow& window, TerrainSource terrain, const FrameRequest& request, const ViewerOptions& options = {});
    ~Viewer();
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;

    // Runs until the window is closed. Returns the exit code. `onReady`, if set, is called once,
    // after the first frame that draws a result with nothing pending (no solve, load or drag):
    // `gui --ready-out` writes the state there, for scripts that drive the window.
    int runInteractive(const std::function<void()>& onReady = {});

    // Blocks until the first mode and its first frame are ready (render, bench). Throws
    // InputError with the engine's message when it cannot be loaded.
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

    // The part of the window the view is drawn in (right of the panel, or all of it when the
    // panel is hidden), in window coordinates, origin top-left.
    struct Rect {
        glm::ivec2 origin{0}, size{1};
    };
    Rect sceneRect() const { return sceneRectFor(window_.windowSize()); }
    Rect sceneRectFor(glm::ivec2 windowSize) const;
    void setPanelVisible(bool on) { panelVisible_ = on; }
    bool panelVisible() const { return panelVisible_; }

    // Camera control (render --camera, the benchmark).
    render::CameraState& camera() { return camera_; }
    void homeView();                        // for the window's aspect
    void homeViewFor(glm::ivec2 viewport);  // for a picture of this size
    void fitView();
    render::RenderSettings& settings() { return settings_; }

    // The active mode (null until the first one is ready), and typed views of it.
    ViewMode* mode() { return active_.get(); }
    const ViewMode* mode() const { return active_.get(); }
    SceneMode* sceneMode() { return dynamic_cast<SceneMode*>(active_.get()); }
    TerrainMode* terrainMode() { return dynamic_cast<TerrainMode*>(active_.get()); }
    glm::dvec3 observer() const { return active_ ? active_->observer() : glm::dvec3(0.0); }
    const std::string& observerStatus() const;
    InputContext inputContext();
    // Moves the active mode's observer (validated there) and posts a solve. True if accepted.
    bool tryMoveObserver(const glm::dvec3& p);

    // Opens a scene file or a raster (drag-and-drop and the panel's file field end here). One that
    // cannot be read or built leaves the current mode untouched and shows the error.
    void openFile(const std::string& path);
    // Opens a mode: it replaces the active one once ready.
    void open(std::unique_ptr<ViewMode> mode, bool keepCamera = false);
    // Opens a built-in view (the panel's buttons): the 3D city, the 2D scene, the generated
    // terrain, the city raster. The viewer's request (its solver threads) goes with it.
    enum class BuiltIn { Scene3D, Scene2D, Terrain, City };
    void openBuiltIn(BuiltIn which);
    bool opening() const { return pending_ != nullptr; }  // a mode is loading
    const std::string& openError() const { return openError_; }
    // Blocks until the mode being opened (if any) and the posted frames are done and applied.
    bool waitIdle(std::chrono::milliseconds timeout = std::chrono::seconds(60));
    // Results applied and frames drawn since the start (the state report, tests).
    std::uint64_t resultsApplied() const { return resultsApplied_; }
    std::uint64_t framesDrawn() const { return framesDrawn_; }

    // Screenshots (F12 / the panel button): taken at the end of the next frame().
    void requestScreenshot() { screenshotRequested_ = true; }
    ScreenshotSettings& screenshotSettings() { return screenshot_; }
    const std::string& screenshotStatus() const { return screenshotStatus_; }
    std::size_t screenshotsInFlight() const { return screenshotWriter_.inFlight(); }
    void finishScreenshots();  // waits for the PNG writes in flight
    InputController& input() { return input_; }
    // Record / play back / save / load a trajectory, and its cumulative layers (trajectory_tool.h).
    TrajectoryTool& trajectory() { return trajectory_; }
    // The drop handler GLFW calls (public so tests can drop files: xdotool cannot).
    void drop(const std::vector<std::string>& paths);

private:
    static void dropCallback(struct GLFWwindow* w, int count, const char** paths);
    static void keyCallback(struct GLFWwindow* w, int key, int scancode, int action, int mods);
    struct KeyEvent {
        int key;
        bool shift, repeat;
    };
    std::vector<KeyEvent> keys_;  // presses and repeats since the last frame (keyCallback)
    void init();
    void pollModes(FrameSample& sample);
    void promote();
    void handleInput();
    void drawPanel();
    void takeScreenshot();
    void updateTitle();
    ModeHost host() { return ModeHost{&history_, &input_}; }
    std::function<void()> wake() const;

    GlWindow& window_;
    ViewerOptions options_;
    FrameRequest request_;
    std::unique_ptr<render::Renderer> renderer_;
    InputController input_;
    Panel panel_;
    render::RenderSettings settings_;
    render::CameraState camera_;
    ScreenshotSettings screenshot_;
    ScreenshotWriter screenshotWriter_;
    int screenshotCounter_ = 1;
    std::string screenshotStatus_;
    bool screenshotRequested_ = false;
    std::vector<std::string> dropped_;
    bool panelVisible_ = true;
    TimingHistory history_;
    std::string glRenderer_, openError_;
    std::uint64_t resultsApplied_ = 0, framesDrawn_ = 0;

    TrajectoryTool trajectory_;          // (declared before active_: outlives the layers it points to)
    std::unique_ptr<ViewMode> active_;   // what is shown
    std::unique_ptr<ViewMode> pending_;  // what is loading (replaces active_ when ready)
    bool pendingKeepCamera_ = false;
};

}  // namespace vantage::gui
