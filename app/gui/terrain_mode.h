// The terrain mode: an elevation raster (a DEM file, the default terrain or city), its viewshed
// recomputed on the mode's worker (terrain_jobs.h) whenever the observer moves, and its layers
// (terrain_layers.h, marker_layer.h). See view_mode.h for the interface.
//
// The observer stands on a cell: dragging moves the marker over the terrain (the first hit of
// the pick ray), the arrows move it one mesh cell, PgUp / PgDn change its height above the
// ground. The vertical exaggeration scales the drawing only (a shader uniform), never the
// viewshed.
//
// Drags over big rasters (issue 13): while the input says the marker is being dragged, a raster
// with a drag level (terrain_jobs.h: more cells than TerrainSource::dragCellBudget) is solved on
// that level, so a frame's solve stays within the frame budget; once the drag pauses (no move
// for dragPauseMs after the last coarse result was shown, or twice the last interval between
// moves when frames are slower than that) or ends, the full raster is solved. The panel says which one is shown (viewshedLevelText).
#pragma once

#include "app/gui/terrain_jobs.h"
#include "app/gui/view_mode.h"
#include "app/gui/worker_mode.h"
#include "app/render/contour_layers.h"
#include "app/render/marker_layer.h"
#include "app/render/terrain_layers.h"
#include "engine/timing.h"

#include <glm/glm.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace vantage::gui {

// A heightfield to open in terrain mode: `load` runs on the worker (a file read or a generator),
// the observer defaults to the valid cell nearest the centre, the exaggeration to the raster's
// suggestedExaggeration (0).
struct TerrainSource {
    std::function<Dem()> load;
    std::string source;
    std::optional<glm::ivec2> observerCell;
    ViewshedOptions options;
    double exaggeration = 0.0;
    std::size_t dragCellBudget = kDragCellBudget;  // cells a drag solves on at most (terrain_jobs.h)
    double dragPauseMs = 150.0;                     // no move this long: the drag has paused
};

// The panel's line about the viewshed shown: "viewshed: full resolution" (factor 1) or
// "viewshed: 1/k resolution while dragging (full when you pause)".
std::string viewshedLevelText(int factor);
TerrainSource defaultTerrainSource();  // engine/default_terrain.h, generated in memory
TerrainSource defaultCitySource();
TerrainSource terrainFileSource(const std::string& path, const ViewshedOptions& options);  // decoded on all cores

class TerrainMode : public WorkerMode<TerrainJob, TerrainJobResult> {
public:
    TerrainMode(TerrainSource source, ModeHost host, std::function<void()> wake);
    ~TerrainMode() override;

    std::string_view kind() const override { return "terrain"; }
    bool ready() const override { return model_ && frame_; }
    LoadProgress loadProgress() const override;
    void post() override;

    glm::dvec3 observer() const override { return eye_; }
    bool moveObserver(const glm::dvec3& p) override;

    void homeView(render::CameraState& camera, glm::ivec2 viewport) const override;
    void fitView(render::CameraState& camera, glm::ivec2 viewport) const override;
    void fillInput(InputContext& ctx) override;
    bool key(int glfwKey, bool shift) override;
    render::LayerStack& layers() override { return layers_; }
    render::ViewSetup viewSetup(const render::RenderSettings& settings) const override;
    bool usesColormap() const override { return false; }
    void drawPanel(ModeRequests& requests) override;

    // ---- the terrain's own (the command line, the benchmark, tests) ----
    const TerrainModel* model() const { return model_.get(); }
    const TerrainFrame* frame() const { return frame_ ? &frame_->frame : nullptr; }
    glm::ivec2 observerCell() const { return cell_; }
    // Moves the observer to a cell if it is inside the raster and not nodata (else keeps it and
    // says why) and posts a viewshed. True if accepted.
    bool moveObserverCell(glm::ivec2 cell);
    double exaggeration() const { return style_.exaggeration; }
    void setExaggeration(double e);
    ViewshedOptions& viewshedOptions() { return options_; }  // post() after changing them
    render::LowestVisibleLayer& lowestVisibleLayer() { return *lowest_; }
    render::TerrainStyle& style() { return style_; }
    render::ContourLayers& contourLayers() { return *contourLayers_; }
    // The level of the last posted solve (1: full raster) and of the viewshed shown.
    int postedFactor() const { return postedFactor_; }
    int shownFactor() const { return frame_ ? frame_->frame.factor : 1; }
    bool observerDragged() const;  // the input is dragging the marker

private:
    void apply(const Outcome& o, FrameSample& sample) override;
    void poll(FrameSample& sample) override;
    void fillJob(TerrainJob& job);
    void postSolve(bool coarse);
    bool dragPaused() const;
    void updateEye();
    void box(glm::dvec3& lo, glm::dvec3& hi) const;

    ViewshedOptions options_;
    double requestedExaggeration_ = 0.0;
    std::shared_ptr<const TerrainModel> model_;
    std::shared_ptr<const TerrainJobResult> frame_;
    glm::ivec2 cell_{0};
    glm::dvec3 eye_{0.0};
    int cellEdit_[2] = {0, 0};
    bool editingCell_ = false;

    render::TerrainStyle style_;
    render::TerrainLayer gpu_;
    render::LayerStack layers_;
    render::LowestVisibleLayer* lowest_ = nullptr;
    render::ObserverMarkerLayer* marker_ = nullptr;
    std::unique_ptr<render::ContourLayers> contourLayers_;  // horizon and terminator lines
    bool postedContours_ = false, postedHidden_ = false;     // what the last job asked for
    // Lines shorter than this are not drawn: on a DEM, single cells seen through a gap make
    // one-cell rings by the hundred (the panel's slider; 0 shows all).
    float minLineCells_ = 3.0f;

    // Drags (see the top).
    double dragPauseMs_ = 150.0;
    int postedFactor_ = 1;
    SteadyClock::time_point lastDragMove_{}, coarseShown_{};
    double dragMoveIntervalMs_ = 0.0;  // between the last two moves of the drag
    // The load's stage (shared with the job), and when the UI saw it change.
    std::shared_ptr<TerrainLoadProgress> progress_;
    mutable int seenStage_ = -1;
    mutable SteadyClock::time_point stageSince_{};
};

}  // namespace vantage::gui
