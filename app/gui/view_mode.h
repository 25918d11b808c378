// What the viewer shows is one active view mode: a scene (analytic occluders on a grid, 2D or
// 3D: scene_mode.h) or a terrain (an elevation raster and its viewshed: terrain_mode.h). A mode
// owns everything of its kind: the model and the last frame, its engine worker (the
// LatestWinsWorker of its job functions), the observer, its layers (view_layer.h), its panel
// sections, its keys, and how its view is homed and fitted. The viewer (viewer.h) holds the
// window, the loop, the panel host, the renderer and the screenshots, and talks to the mode
// only through this interface.
//
// Opening anything makes a new mode, which loads on its own worker while the current one stays
// on screen; the viewer switches when the new one is ready, or shows its error and keeps the
// current one (a bad file never replaces a good scene).
#pragma once

#include "app/gui/frame_stats.h"
#include "app/gui/input_controller.h"
#include "app/render/render_settings.h"
#include "app/render/renderer.h"
#include "app/render/view_layer.h"
#include "engine/pipeline.h"

#include <glm/glm.hpp>

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

namespace vantage::gui {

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

class ViewMode;

// What a mode's panel section may ask of the viewer.
struct ModeRequests {
    std::unique_ptr<ViewMode> replaceWith;  // open this mode instead (e.g. the scene on a new grid)
    bool keepCamera = false;                // ... keeping the camera
};

// What the viewer lends a mode: the timing history it reports its stages into.
struct ModeHost {
    TimingHistory* history = nullptr;
    const InputController* input = nullptr;  // whether the observer is being dragged (terrain: coarse solves)
};

// A load's progress for the panel: its stage in words and the part done (0 .. 1); an empty stage
// when the mode has none to report.
struct LoadProgress {
    std::string stage;
    double fraction = 0.0;
};

class ViewMode {
public:
    virtual ~ViewMode() = default;

    virtual std::string_view kind() const = 0;  // "scene" or "terrain"
    virtual std::string source() const = 0;     // what is shown: a file, or "the default terrain"

    // ---- engine ----
    // The first model and frame have arrived (until then the viewer keeps the previous mode).
    virtual bool ready() const = 0;
    // The load failed (ready() stays false); the message names the source.
    virtual const std::string& loadError() const = 0;
    virtual double loadingMs() const = 0;  // since the load was posted
    virtual LoadProgress loadProgress() const { return {}; }
    // A load or a solve is in flight, or a result waits to be applied (the loop then polls).
    virtual bool busy() const = 0;
    // Applies the results that have arrived (non-blocking).
    virtual void poll(FrameSample& sample) = 0;
    // Waits for the load (true once ready or failed).
    virtual bool waitLoaded(std::chrono::milliseconds timeout) = 0;
    // Waits for the last posted frame and applies it (true when nothing is left in flight).
    virtual bool waitFrame(std::chrono::milliseconds timeout, FrameSample& sample) = 0;
    // Solves again for the current observer (after its options changed).
    virtual void post() = 0;
    // The picture is older than the observer (a solve is in flight); solvingMs: its elapsed
    // time, expectedMs: the last solve's (for the panel's progress bar).
    virtual bool stale() const = 0;
    virtual double solvingMs() const = 0;
    virtual double expectedMs() const = 0;

    // ---- observer ----
    virtual glm::dvec3 observer() const = 0;  // world position of the vantage point (drawn)
    // Moves it if the position is valid for the mode and posts a solve; otherwise keeps it and
    // says why in observerStatus(). True if accepted.
    virtual bool moveObserver(const glm::dvec3& p) = 0;
    virtual const std::string& observerStatus() const = 0;
    virtual const std::string& engineError() const = 0;  // the last solve's error, if it failed

    // ---- view ----
    virtual void homeView(render::CameraState& camera, glm::ivec2 viewport) const = 0;
    virtual void fitView(render::CameraState& camera, glm::ivec2 viewport) const = 0;
    // Fills the mode's part of the input context (dimension, observer, picking, steps).
    virtual void fillInput(InputContext& ctx) = 0;
    // A key the mode handles itself (true if it did), before the camera/observer keys.
    virtual bool key(int glfwKey, bool shift) {
        (void)glfwKey, (void)shift;
        return false;
    }
    virtual render::LayerStack& layers() = 0;
    virtual render::ViewSetup viewSetup(const render::RenderSettings& settings) const = 0;
    // True if some layer is colour-mapped (the panel then shows the colour-map section).
    virtual bool usesColormap() const = 0;

    // ---- panel ----
    // The mode's own sections (everything but the file, layer, colour-map, timing, screenshot
    // and view sections, which the panel host draws).
    virtual void drawPanel(ModeRequests& requests) = 0;
};

}  // namespace vantage::gui
