#include "app/gui/terrain_mode.h"

#include "app/gui/panel_widgets.h"
#include "app/gui/view_fit.h"
#include "engine/default_terrain.h"
#include "engine/error.h"
#include "engine/timing.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vantage::gui {

static_assert(kTerrainLoad == kLoadLane && kTerrainFrame == kFrameLane);

namespace {
constexpr double kPi = 3.14159265358979323846;

}

std::string viewshedLevelText(int factor) {
    if (factor <= 1) return "viewshed: full resolution";
    return "viewshed: 1/" + std::to_string(factor) + " resolution while dragging (full when you pause)";
}

TerrainSource defaultTerrainSource() {
    TerrainSource t;
    t.load = [] { return defaultTerrain(); };
    t.source = "the default terrain";
    t.observerCell = defaultTerrainObserver();
    return t;
}

TerrainSource defaultCitySource() {
    TerrainSource t;
    t.load = [] { return defaultCity(); };
    t.source = "the default city";
    t.observerCell = defaultCityObserver();
    return t;
}

TerrainSource terrainFileSource(const std::string& path, const ViewshedOptions& options) {
    TerrainSource t;
    t.load = [path] { return readDemOrHeightmap(path, 1.0, 1.0, 0); };  // decoded on all cores
    t.source = path;
    t.options = options;
    return t;
}

TerrainMode::TerrainMode(TerrainSource t, ModeHost host, std::function<void()> wake)
    : WorkerMode(t.source, host, makeTerrainWorker(std::move(wake))), options_(t.options),
      requestedExaggeration_(t.exaggeration), dragPauseMs_(t.dragPauseMs),
      progress_(std::make_shared<TerrainLoadProgress>()) {
    layers_.add<render::TerrainSurfaceLayer>(gpu_, style_);
    marker_ = &layers_.add<render::ObserverMarkerLayer>(render::ObserverMarkerLayer::Shape::Mast, style_.observerColor);
    contourLayers_ = std::make_unique<render::ContourLayers>(layers_, false, 2.25f);
    lowest_ = &layers_.add<render::LowestVisibleLayer>(gpu_, style_);
    TerrainJob job;
    job.load = std::move(t.load);
    job.source = t.source;
    job.observerCell = t.observerCell;
    job.options = t.options;
    job.dragCellBudget = t.dragCellBudget;
    job.progress = progress_;
    fillJob(job);
    postLoad(std::move(job));
}

LoadProgress TerrainMode::loadProgress() const {
    if (ready() || !loadError_.empty()) return {};
    const int stage = progress_->stage.load(std::memory_order_relaxed);
    if (stage != seenStage_) {
        seenStage_ = stage;
        stageSince_ = SteadyClock::now();
    }
    // Within a stage the bar creeps towards the next one (the reader reports no progress of its
    // own): half the way in 2 s.
    const double a = terrainLoadStageStart(stage), b = terrainLoadStageStart(stage + 1);
    LoadProgress p;
    p.stage = terrainLoadStageName(stage);
    p.fraction = a + (b - a) * (1.0 - std::exp2(-msSince(stageSince_) / 2000.0));
    return p;
}

void TerrainMode::fillJob(TerrainJob& job) {
    // The lines only while a layer shows them (their extraction is extra work every frame).
    job.contours = contourLayers_->anyShown();
    job.hiddenHorizons = contourLayers_->hiddenHorizons->visible;
    job.minLineCells = double(minLineCells_);
    postedContours_ = job.contours;
    postedHidden_ = job.hiddenHorizons;
}

void TerrainMode::poll(FrameSample& sample) {
    WorkerMode::poll(sample);
    if (!model_) return;
    if (postedFactor_ > 1 && dragPaused()) postSolve(false);  // the drag paused or ended: full resolution
    else if (contourLayers_->anyShown() != postedContours_ || contourLayers_->hiddenHorizons->visible != postedHidden_)
        postSolve(postedFactor_ > 1);
}

bool TerrainMode::observerDragged() const { return host_.input && host_.input->draggingObserver(); }

bool TerrainMode::dragPaused() const {
    if (!observerDragged()) return true;
    // Not while the coarse solve of the last move is in flight, and counted from when it was
    // shown (a frame that waited for it is no pause). Frames slower than the pause (a slow
    // renderer) space the moves out: a pause is then twice the last interval between moves.
    if (stale()) return false;
    const auto since = std::max(lastDragMove_, coarseShown_);
    return msSince(since) > std::max(dragPauseMs_, 2.0 * std::min(dragMoveIntervalMs_, 1000.0));
}

TerrainMode::~TerrainMode() = default;

// ---- results -----------------------------------------------------------------------------------

void TerrainMode::apply(const Outcome& o, FrameSample& sample) {
    if (o.lane == kTerrainLoad) {
        if (!o.result) {
            failLoad(source_, o.error);
            return;
        }
        const TerrainModel& m = *o.result->model;
        try {
            gpu_.setTerrain(m.mesh, m.dem.field, m.range);  // throws when the raster exceeds the GL limits
        } catch (const std::exception& e) {
            loadError_ = m.source + ": " + e.what();
            return;
        }
        model_ = o.result->model;
        const Heightfield& f = model_->dem.field;
        style_.exaggeration = requestedExaggeration_ > 0.0 ? requestedExaggeration_ : model_->suggestedExaggeration;
        contourLayers_->setZScale(float(style_.exaggeration));
        marker_->setRadius(0.009 * std::hypot(f.nx * f.cellX, f.ny * f.cellY));
        advance(o);
    } else {
        if (!advance(o)) return;
        if (!o.result) {
            engineError_ = o.error;
            return;
        }
        if (o.result->model != model_) return;
    }
    const auto t0 = SteadyClock::now();
    frame_ = o.result;
    if (frame_->frame.factor > 1) coarseShown_ = t0;
    gpu_.setViewshed(frame_->frame.viewshed, frame_->frame.factor);
    if (frame_->frame.haveLines) contourLayers_->upload(frame_->frame.lines, model_->dem.field);
    else contourLayers_->clear();
    sample.uploadMs = msSince(t0);
    if (o.lane == kTerrainLoad) {
        cell_ = frame_->frame.cell;
        options_ = frame_->frame.options;
        updateEye();
    }
    engineError_.clear();
    sample.newResult = true;
    sample.engine.solveMs = frame_->frame.solveMs;
    sample.engine.horizonsMs = frame_->frame.linesMs;
    if (TimingHistory* h = host_.history) {
        h->push(Stage::Solve, frame_->frame.solveMs);
        h->push(Stage::Contours, frame_->frame.linesMs);
        h->push(Stage::Engine, frame_->frame.solveMs + frame_->frame.linesMs);
        h->push(Stage::Upload, sample.uploadMs);
    }
}

void TerrainMode::post() {
    if (!model_) return;
    const bool dragged = observerDragged();
    if (dragged) {  // a move (or an option change) while the marker is dragged
        const auto now = SteadyClock::now();
        dragMoveIntervalMs_ = postedFactor_ > 1 ? msSince(lastDragMove_) : 0.0;
        lastDragMove_ = now;
    }
    postSolve(dragged);
}

void TerrainMode::postSolve(bool coarse) {
    updateEye();
    TerrainJob job;
    job.model = model_;
    job.cell = cell_;
    job.options = options_;
    job.coarse = coarse && model_->dragFactor > 1;
    postedFactor_ = job.coarse ? model_->dragFactor : 1;
    fillJob(job);
    postFrame(std::move(job));
}

// ---- observer ----------------------------------------------------------------------------------

void TerrainMode::updateEye() {
    if (!model_) return;
    const double e = style_.exaggeration;
    const glm::dvec3 ground = cellCentreWorld(model_->dem.field, cell_, e);
    eye_ = ground + glm::dvec3(0.0, 0.0, options_.observerHeight * e);
    style_.observerGround = ground;
    style_.observerXY = glm::vec2(float(ground.x), float(ground.y));
    marker_->setPosition(eye_, ground);
}

void TerrainMode::setExaggeration(double e) {
    if (!(e > 0.0) || !std::isfinite(e)) return;
    style_.exaggeration = e;
    contourLayers_->setZScale(float(e));
    updateEye();
}

bool TerrainMode::moveObserverCell(glm::ivec2 cell) {
    if (!model_) return false;
    try {
        checkObserverCell(model_->dem.field, cell);
    } catch (const InputError& e) {
        observerStatus_ = std::string(e.what()) + "; the observer stays at cell " + std::to_string(cell_.x) + "," +
                          std::to_string(cell_.y);
        return false;
    }
    observerStatus_.clear();
    if (cell == cell_) return true;
    cell_ = cell;
    post();
    return true;
}

bool TerrainMode::moveObserver(const glm::dvec3& requested) {
    if (!model_) return false;
    auto cell = cellAtWorld(model_->dem.field, glm::dvec2(requested));
    if (!cell) {
        observerStatus_ = "that point is outside the raster; the observer stays at cell " + std::to_string(cell_.x) +
                          "," + std::to_string(cell_.y);
        return false;
    }
    return moveObserverCell(*cell);
}

bool TerrainMode::key(int k, bool shift) {
    const bool up = k == GLFW_KEY_PAGE_UP || k == GLFW_KEY_E, down = k == GLFW_KEY_PAGE_DOWN || k == GLFW_KEY_Q;
    if (!up && !down) return false;
    // The observer's height above the ground: 1 m (shift: 10 m).
    const double dh = (shift ? 10.0 : 1.0) * (up ? 1.0 : -1.0);
    options_.observerHeight = std::max(0.0, options_.observerHeight + dh);
    post();
    return true;
}

// ---- view --------------------------------------------------------------------------------------

void TerrainMode::box(glm::dvec3& lo, glm::dvec3& hi) const {
    const Heightfield& f = model_->dem.field;
    const double e = style_.exaggeration;
    lo = glm::dvec3(0.0, 0.0, model_->range.x * e);
    hi = glm::dvec3(f.nx * f.cellX, f.ny * f.cellY, std::max(model_->range.y * e, eye_.z));
}

void TerrainMode::homeView(render::CameraState& camera, glm::ivec2 viewport) const {
    if (!model_) return;
    viewport = glm::max(viewport, glm::ivec2(1));
    // From the south, looking north (north up on the screen), 50 degrees down.
    OrbitCamera c;
    c.yaw = -kPi / 2;
    c.pitch = 0.87;
    glm::dvec3 lo, hi;
    box(lo, hi);
    fitBoxTightly(c, lo, hi, double(viewport.x) / double(viewport.y));
    camera.orbit = c;
}

void TerrainMode::fitView(render::CameraState& camera, glm::ivec2 viewport) const {
    if (!model_) return;
    viewport = glm::max(viewport, glm::ivec2(1));
    glm::dvec3 lo, hi;
    box(lo, hi);
    fitBoxTightly(camera.orbit, lo, hi, double(viewport.x) / double(viewport.y));
}

void TerrainMode::fillInput(InputContext& c) {
    c.dimension = 3;
    c.observer = eye_;
    c.observerRadius = marker_->radius();
    c.model = nullptr;
    if (!model_) return;
    const Heightfield& f = model_->dem.field;
    c.step = std::min(f.cellX, f.cellY) * std::max(1, model_->mesh.stride);
    c.pickSurface = [this](const Ray& ray) -> std::optional<glm::dvec3> {
        if (!model_) return std::nullopt;
        auto hit = intersectHeightfield(model_->dem.field, ray, style_.exaggeration, &model_->range);
        if (!hit) return std::nullopt;
        return hit->point;
    };
}

render::ViewSetup TerrainMode::viewSetup(const render::RenderSettings&) const { return {}; }

// ---- panel -------------------------------------------------------------------------------------

void TerrainMode::drawPanel(ModeRequests&) {
    if (!model_) return;
    const TerrainModel& t = *model_;
    const Heightfield& f = t.dem.field;
    if (ImGui::CollapsingHeader("Terrain", ImGuiTreeNodeFlags_DefaultOpen)) {
        ImGui::TextWrapped("%s", t.source.c_str());
        ImGui::Text("%d x %d cells of %.4g x %.4g m", f.nx, f.ny, f.cellX, f.cellY);
        ImGui::Text("heights %.1f .. %.1f m, %zu valid cells", t.range.x, t.range.y, t.validCells);
        ImGui::Text("mesh: %zu triangles (%zu walls), stride %d", t.mesh.mesh.triangleCount(), t.mesh.wallTriangles,
                    t.mesh.stride);
        if (t.mesh.stride > 1) wrappedColored(kDimColor, "display mesh decimated; the viewshed uses every cell");
        if (t.dragFactor > 1)
            ImGui::TextColored(kDimColor, "drag level: 1/%d (%d x %d cells)", t.dragFactor, t.dragField.nx, t.dragField.ny);
        char loaded[128];
        std::snprintf(loaded, sizeof loaded, "loaded in %.2f s (read %.2f, mesh %.2f, drag level %.2f)",
                      t.buildMs / 1000.0, t.readMs / 1000.0, t.meshMs / 1000.0, t.levelMs / 1000.0);
        wrappedColored(kDimColor, loaded);
        float e = float(style_.exaggeration);
        if (ImGui::SliderFloat("exaggeration", &e, 0.1f, 50.0f, "%.2f x", ImGuiSliderFlags_Logarithmic))
            setExaggeration(e);
        ImGui::SameLine();
        if (ImGui::SmallButton("auto")) setExaggeration(t.suggestedExaggeration);
    }
    if (ImGui::CollapsingHeader("Viewshed", ImGuiTreeNodeFlags_DefaultOpen)) {
        ViewshedOptions& o = options_;
        bool changed = false;
        if (!editingCell_) {
            cellEdit_[0] = cell_.x;
            cellEdit_[1] = cell_.y;
        }
        ImGui::InputInt2("observer cell", cellEdit_);
        editingCell_ = ImGui::IsItemActive();
        if (ImGui::IsItemDeactivatedAfterEdit()) moveObserverCell(glm::ivec2(cellEdit_[0], cellEdit_[1]));
        const float ground = f.z[f.index(cell_.x, cell_.y)];
        ImGui::Text("ground %.1f m, eye %.1f m", double(ground), double(ground) + o.observerHeight);
        auto number = [&](const char* label, double& v, double lo, double hi, const char* fmt) {
            float x = float(v);
            if (ImGui::DragFloat(label, &x, float(std::max(0.1, 0.005 * (hi - lo))), float(lo), float(hi), fmt)) {
                v = double(x);
                changed = true;
            }
        };
        number("observer height", o.observerHeight, 0.0, 500.0, "%.1f m");
        number("target height", o.targetHeight, 0.0, 500.0, "%.1f m");
        number("max distance", o.maxDistance, 0.0, 200000.0, o.maxDistance > 0 ? "%.0f m" : "unlimited");
        bool curvature = o.curvatureCoefficient != 0.0;
        if (ImGui::Checkbox("earth curvature", &curvature)) {
            o.curvatureCoefficient = curvature ? 0.85714 : 0.0;
            changed = true;
        }
        ImGui::SameLine();
        int method = o.method == ViewshedMethod::Exact ? 1 : 0;
        ImGui::SetNextItemWidth(100.0f);
        if (ImGui::Combo("method", &method, "sweep\0exact\0\0")) {
            o.method = method == 1 ? ViewshedMethod::Exact : ViewshedMethod::Sweep;
            changed = true;
        }
        if (o.method == ViewshedMethod::Sweep) {
            ImGui::SetNextItemWidth(-1.0f);
            if (ImGui::SliderInt("##lines", &o.sweepLines, 1, 4, "%d grid line(s) exact per step")) {
                o.sweepLines = std::clamp(o.sweepLines, 1, 64);
                changed = true;
            }
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("Grid lines crossed exactly before the swept slope is interpolated: more lines, "
                                  "fewer wrong cells, a slower sweep (1 is vectorised)");
        }
        if (changed) post();
        if (frame_) {
            const Viewshed& v = frame_->frame.viewshed;
            const int k = frame_->frame.factor;
            const std::size_t valid = k > 1 ? t.dragValidCells : t.validCells;
            const std::string level = viewshedLevelText(k);
            if (k > 1) wrappedColored(kWarnColor, level);
            else ImGui::TextUnformatted(level.c_str());
            ImGui::Text("visible: %zu%s cells (%.1f %% of the valid ones)", v.visibleCount, k > 1 ? " coarse" : "",
                        100.0 * double(v.visibleCount) / double(std::max<std::size_t>(valid, 1)));
            ImGui::Text("solved in %.1f ms (%d x %d cells)", frame_->frame.solveMs, v.nx, v.ny);
            if (frame_->frame.haveLines) {
                std::size_t horizons = 0, terminators = 0;
                for (const TerrainLine& l : frame_->frame.lines)
                    (l.kind == TerrainLineKind::Horizon ? horizons : terminators) += 1;
                ImGui::Text("%zu horizon, %zu terminator lines (%.1f ms)", horizons, terminators,
                            frame_->frame.linesMs);
            }
            ImGui::SetNextItemWidth(120.0f);
            if (ImGui::SliderFloat("shortest line", &minLineCells_, 0.0f, 20.0f, "%.0f cells")) post();
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("Horizon and terminator lines shorter than this are left out (0: all)");
        }
        if (stale()) solvingProgress(solvingMs(), expectedMs());
        if (!observerStatus_.empty()) wrappedColored(kWarnColor, observerStatus_);
        if (!engineError_.empty()) wrappedColored(kErrorColor, engineError_);
        wrappedColored(kDimColor, "drag the orange marker over the terrain; arrows/WASD move it one mesh cell "
                                  "(shift x10), PgUp/PgDn the eye height 1 m (shift 10 m)");
    }
}

}  // namespace vantage::gui
