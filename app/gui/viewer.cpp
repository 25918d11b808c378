#include "app/gui/viewer.h"

#include "app/cli/common.h"
#include "app/render/offscreen_target.h"
#include "engine/default_scene.h"
#include "engine/default_terrain.h"
#include "engine/error.h"
#include "engine/visibility.h"

#include <glad/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

namespace vantage::gui {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPi = 3.14159265358979323846;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Largest grid the interactive viewer accepts (the engine keeps several float fields per node,
// the GPU a copy of phi and psi).
constexpr std::size_t kMaxInteractiveNodes = std::size_t(1) << 25;

std::string pointText(const glm::dvec3& p, int dim) { return cli::formatPoint(p, dim); }

// Like OrbitCamera::fit (same direction), but framing the box's projected corners rather than
// its bounding sphere: the target moves so the projected box is centred, and the distance is
// the one at which the corners just fill |x| <= 0.8 (room for the colour bar), |y| <= 0.88.
void fitBoxTightly(OrbitCamera& cam, const glm::dvec3& lo, const glm::dvec3& hi, double aspect) {
    cam.fit(lo, hi, aspect);
    const double radius = 0.5 * glm::length(hi - lo);
    // Projected bounds of the corners in NDC (false if a corner is behind the eye).
    auto bounds = [&](const OrbitCamera& c, glm::dvec2& mn, glm::dvec2& mx) {
        OrbitCamera t = c;
        t.nearPlane = 1e-4 * c.distance;
        glm::dmat4 vp = t.projectionD(aspect) * t.viewD();
        mn = glm::dvec2(1e30);
        mx = glm::dvec2(-1e30);
        for (int k = 0; k < 8; ++k) {
            glm::dvec3 p(k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z);
            glm::dvec4 q = vp * glm::dvec4(p, 1.0);
            if (q.w <= 1e-12) return false;
            glm::dvec2 n(q.x / q.w, q.y / q.w);
            mn = glm::min(mn, n);
            mx = glm::max(mx, n);
        }
        return true;
    };
    auto fits = [&](double d) {
        OrbitCamera c = cam;
        c.distance = d;
        glm::dvec2 mn, mx;
        return bounds(c, mn, mx) && mn.x >= -0.8 && mx.x <= 0.8 && mn.y >= -0.88 && mx.y <= 0.88;
    };
    for (int iter = 0; iter < 4; ++iter) {
        double a = radius * 1e-3, b = cam.distance;
        for (int i = 0; i < 20 && !fits(b); ++i) b *= 1.25;
        for (int i = 0; i < 40; ++i) {
            double m = 0.5 * (a + b);
            (fits(m) ? b : a) = m;
        }
        cam.distance = b;
        // Centre the projected box: shift the target in the view plane.
        glm::dvec2 mn, mx;
        if (!bounds(cam, mn, mx)) break;
        glm::dvec2 c = 0.5 * (mn + mx);
        double halfH = cam.distance * std::tan(0.5 * cam.fovY), halfW = halfH * aspect;
        cam.target += cam.right() * (c.x * halfW) + cam.up() * (c.y * halfH);
    }
    const double reach = radius + glm::length(cam.target - 0.5 * (lo + hi));
    cam.nearPlane = std::max(0.5 * (cam.distance - reach), 1e-4 * cam.distance);
    cam.farPlane = 2.0 * (cam.distance + reach);
}

}  // namespace

Scene viewerDefaultScene() {
    Scene s = defaultScene();
    s.resolution = kViewerCityResolution;
    return s;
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

bool isScenePath(const std::string& path) {
    std::string ext = path.size() >= 5 ? path.substr(path.size() - 5) : "";
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".json";
}

Viewer::Viewer(GlWindow& window, Scene scene, const FrameRequest& request, const ViewerOptions& options)
    : window_(window), worker_([] { glfwPostEmptyEvent(); }), renderer_(std::make_unique<render::SceneRenderer>()),
      request_(request), panelVisible_(options.panelVisible), fullShadowDetail_(options.fullShadowDetail),
      terrainWorker_([] { glfwPostEmptyEvent(); }) {
    init();
    std::string what = scene.source;
    requestScene(std::move(scene), what, false);
}

Viewer::Viewer(GlWindow& window, TerrainSource terrain, const FrameRequest& request, const ViewerOptions& options)
    : window_(window), worker_([] { glfwPostEmptyEvent(); }), renderer_(std::make_unique<render::SceneRenderer>()),
      request_(request), panelVisible_(options.panelVisible), fullShadowDetail_(options.fullShadowDetail),
      terrainWorker_([] { glfwPostEmptyEvent(); }) {
    init();
    openTerrain(std::move(terrain));
}

void Viewer::init() {
    worker_.setFullShadowDetail(fullShadowDetail_);
    // The slice is drawn from the psi volume texture, so the pipeline need not extract it.
    request_.slice = false;
    glfwSetWindowUserPointer(window_.handle(), this);
    glfwSetDropCallback(window_.handle(), &Viewer::dropCallback);
    glRenderer_ = window_.glRenderer() + ", OpenGL " + window_.glVersion();
}

// ---- terrain mode ------------------------------------------------------------------------------

void Viewer::openTerrain(TerrainSource t) {
    viewshedOptions_ = t.options;
    pendingExaggeration_ = t.exaggeration;
    pendingTerrainId_ = terrainWorker_.requestLoad(std::move(t.load), t.source, t.observerCell, t.options);
    pendingSceneWhat_ = t.source;
    pendingSince_ = Clock::now();
}

void Viewer::applyTerrain(TerrainLoadOutcome o) {
    const bool current = o.id >= pendingTerrainId_;
    if (current) pendingTerrainId_ = 0;
    if (!o.error.empty() || !o.model || !o.first) {
        if (current) {
            std::string msg = o.error.empty() ? "unknown error" : o.error;
            if (msg.find(pendingSceneWhat_) == std::string::npos) msg = pendingSceneWhat_ + ": " + msg;
            sceneError_ = msg;
        }
        return;
    }
    try {
        renderer_->setTerrain(o.model->mesh, o.model->dem.field, o.model->range);
    } catch (const std::exception& e) {
        sceneError_ = o.model->source + ": " + e.what();
        if (!terrain_) terrainMode_ = false;
        else renderer_->setTerrain(terrain_->mesh, terrain_->dem.field, terrain_->range);
        return;
    }
    terrainMode_ = true;
    model_.reset();
    result_.reset();
    terrain_ = o.model;
    terrainFrame_ = o.first;
    terrainId_ = o.id;
    terrainPostedId_ = terrainResultId_ = o.id;
    observerCell_ = terrainFrame_->cell;
    viewshedOptions_ = terrainFrame_->options;
    settings_.terrain.exaggeration = pendingExaggeration_ > 0.0 ? pendingExaggeration_ : terrain_->suggestedExaggeration;
    renderer_->setTerrainFrame(terrainFrame_->viewshed);
    const Heightfield& f = terrain_->dem.field;
    renderer_->setObserverRadius(0.009 * std::hypot(f.nx * f.cellX, f.ny * f.cellY));
    updateTerrainObserver();
    homeView();
    sceneError_.clear();
    observerStatus_.clear();
    engineError_.clear();
    history_.push(Stage::Solve, terrainFrame_->solveMs);
    history_.push(Stage::Engine, terrainFrame_->solveMs);
    updateTitle();
}

bool Viewer::applyTerrainFrame(TerrainFrameOutcome o, FrameSample& sample) {
    if (o.modelId != terrainId_ || o.id < terrainResultId_) return false;
    terrainResultId_ = o.id;
    if (!o.frame) {
        engineError_ = o.error;
        return false;
    }
    auto t0 = Clock::now();
    renderer_->setTerrainFrame(o.frame->viewshed);
    sample.uploadMs = msSince(t0);
    terrainFrame_ = std::move(o.frame);
    engineError_.clear();
    sample.newResult = true;
    sample.engine.solveMs = terrainFrame_->solveMs;
    history_.push(Stage::Solve, terrainFrame_->solveMs);
    history_.push(Stage::Engine, terrainFrame_->solveMs);
    history_.push(Stage::Upload, sample.uploadMs);
    return true;
}

void Viewer::updateTerrainObserver() {
    if (!terrain_) return;
    const double e = settings_.terrain.exaggeration;
    const glm::dvec3 ground = cellCentreWorld(terrain_->dem.field, observerCell_, e);
    observer_ = ground + glm::dvec3(0.0, 0.0, viewshedOptions_.observerHeight * e);
    settings_.terrain.observerGround = ground;
    settings_.terrain.observerXY = glm::vec2(float(ground.x), float(ground.y));
}

void Viewer::setExaggeration(double e) {
    if (!(e > 0.0) || !std::isfinite(e)) return;
    settings_.terrain.exaggeration = e;
    updateTerrainObserver();
}

void Viewer::postTerrainFrame() {
    if (!terrain_) return;
    updateTerrainObserver();
    terrainPostedId_ = terrainWorker_.requestFrame(terrainId_, observerCell_, viewshedOptions_);
}

bool Viewer::tryMoveObserverCell(glm::ivec2 cell) {
    if (!terrain_) return false;
    const Heightfield& f = terrain_->dem.field;
    const std::string kept = "; the observer stays at cell " + std::to_string(observerCell_.x) + "," +
                             std::to_string(observerCell_.y);
    if (cell.x < 0 || cell.y < 0 || cell.x >= f.nx || cell.y >= f.ny) {
        observerStatus_ = "cell " + std::to_string(cell.x) + "," + std::to_string(cell.y) + " is outside the raster (" +
                          std::to_string(f.nx) + " x " + std::to_string(f.ny) + " cells)" + kept;
        return false;
    }
    if (!f.valid(cell.x, cell.y)) {
        observerStatus_ = "cell " + std::to_string(cell.x) + "," + std::to_string(cell.y) + " is nodata" + kept;
        return false;
    }
    observerStatus_.clear();
    if (cell == observerCell_) return true;
    observerCell_ = cell;
    postTerrainFrame();
    return true;
}

void Viewer::terrainBox(glm::dvec3& lo, glm::dvec3& hi) const {
    const Heightfield& f = terrain_->dem.field;
    const double e = settings_.terrain.exaggeration;
    lo = glm::dvec3(0.0, 0.0, terrain_->range.x * e);
    hi = glm::dvec3(f.nx * f.cellX, f.ny * f.cellY, std::max(terrain_->range.y * e, observer_.z));
}

Viewer::~Viewer() {
    glfwSetDropCallback(window_.handle(), nullptr);
    glfwSetWindowUserPointer(window_.handle(), nullptr);
}

void Viewer::dropCallback(GLFWwindow* w, int count, const char** paths) {
    auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
    if (!self) return;
    for (int i = 0; i < count; ++i)
        if (paths[i]) self->dropped_.emplace_back(paths[i]);
}

// ---- scene and frame requests ------------------------------------------------------------------

void Viewer::requestScene(Scene scene, const std::string& what, bool keepCamera) {
    std::size_t nodes = scene.nodeCount();
    if (nodes > kMaxInteractiveNodes) {
        sceneError_ = what + ": " + std::to_string(nodes) + " grid nodes are too many for the interactive viewer (at most " +
                      std::to_string(kMaxInteractiveNodes) + "); lower the resolution";
        return;
    }
    pendingSceneId_ = worker_.requestScene(std::move(scene), request_);
    pendingSceneWhat_ = what;
    pendingKeepCamera_ = keepCamera;
    pendingSince_ = Clock::now();
}

void Viewer::openFile(const std::string& path) {
    panel_.setFilePath(path);
    if (!isScenePath(path)) {
        TerrainSource t;
        t.load = [path] { return readDemOrHeightmap(path, 1.0, 1.0, 0); };  // decoded on all cores
        t.source = path;
        ViewshedOptions o = viewshedOptions_;
        t.options = o;
        openTerrain(std::move(t));
        return;
    }
    try {
        Scene s = loadScene(path);
        requestScene(std::move(s), path, false);
    } catch (const std::exception& e) {
        sceneError_ = e.what();  // the current scene stays
    }
}

void Viewer::setFullShadowDetail(bool full) {
    fullShadowDetail_ = full;
    worker_.setFullShadowDetail(full);
    postFrame();
}

void Viewer::postFrame() {
    if (terrainMode_) {
        postTerrainFrame();
        return;
    }
    if (!model_) return;
    request_.shadowSurface = settings_.shadowSurface;  // no meshing for a hidden layer
    postedId_ = worker_.requestFrame(sceneId_, observer_, request_);
}

bool Viewer::tryMoveObserver(const glm::dvec3& requested) {
    if (terrainMode_) {
        if (!terrain_) return false;
        auto cell = cellAtWorld(terrain_->dem.field, glm::dvec2(requested));
        if (!cell) {
            observerStatus_ = "that point is outside the raster; the observer stays at cell " +
                              std::to_string(observerCell_.x) + "," + std::to_string(observerCell_.y);
            return false;
        }
        return tryMoveObserverCell(*cell);
    }
    if (!model_) return false;
    const int dim = model_->dimension;
    glm::dvec3 p = requested;
    if (dim == 2) p.z = 0.0;
    bool finite = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
    bool inside = finite && (dim == 3 ? model_->phi3.grid.contains(p) : model_->phi2.grid.contains(glm::dvec2(p)));
    const std::string kept = "; the observer stays at " + pointText(observer_, dim);
    if (!inside) {
        glm::dvec3 lo = model_->scene.domainMin, hi = model_->scene.domainMax;
        observerStatus_ = "x_o = " + pointText(p, dim) + " is outside the domain " + pointText(lo, dim) + " .. " +
                          pointText(hi, dim) + kept;
        return false;
    }
    try {
        if (dim == 3) checkObserver<3>(model_->phi3, p);
        else checkObserver<2>(model_->phi2, glm::dvec2(p));
    } catch (const InputError& e) {
        observerStatus_ = std::string(e.what()) + kept;
        return false;
    }
    observer_ = p;
    observerStatus_.clear();
    postFrame();
    return true;
}

void Viewer::applyScene(SceneOutcome o) {
    const bool current = o.id >= pendingSceneId_;
    if (current) pendingSceneId_ = 0;
    if (!o.error.empty() || !o.model || !o.first) {
        // Keep everything as it is: the old model stays on the worker as well.
        if (current) {
            std::string msg = o.error.empty() ? "unknown error" : o.error;
            if (msg.rfind(pendingSceneWhat_, 0) != 0) msg = pendingSceneWhat_ + ": " + msg;
            sceneError_ = msg;
        }
        return;
    }
    terrainMode_ = false;
    terrain_.reset();
    terrainFrame_.reset();
    model_ = o.model;
    sceneId_ = o.id;
    renderer_->setScene(*model_, o.coarseOccluders.get());
    result_ = o.first;
    resultId_ = postedId_ = o.id;
    observer_ = result_->observer;
    renderer_->setFrame(*result_);
    if (!(current && pendingKeepCamera_)) homeView();
    sceneError_.clear();
    observerStatus_.clear();
    engineError_.clear();
    history_.push(Stage::Solve, result_->timings.solveMs);
    history_.push(Stage::Contours, result_->timings.contoursMs);
    history_.push(Stage::Meshing, result_->timings.meshingMs);
    history_.push(Stage::Engine, result_->timings.engineMs());
    updateTitle();
}

bool Viewer::applyFrame(FrameOutcome o, FrameSample& sample) {
    if (o.sceneId != sceneId_ || o.id < resultId_) return false;
    if (!o.result) {
        engineError_ = o.error;  // e.g. InputError for the observer: keep the last valid result
        resultId_ = o.id;
        return false;
    }
    auto t0 = Clock::now();
    renderer_->setFrame(*o.result);
    sample.uploadMs = msSince(t0);
    result_ = std::move(o.result);
    resultId_ = o.id;
    engineError_.clear();
    sample.newResult = true;
    sample.engine = result_->timings;
    sample.shadowTriangles = result_->shadowSurface.triangleCount();
    history_.push(Stage::Solve, result_->timings.solveMs);
    history_.push(Stage::Contours, result_->timings.contoursMs);
    history_.push(Stage::Meshing, result_->timings.meshingMs);
    history_.push(Stage::Engine, result_->timings.engineMs());
    history_.push(Stage::Upload, sample.uploadMs);
    return true;
}

void Viewer::pollEngine(FrameSample& sample) {
    if (auto s = worker_.takeScene()) applyScene(std::move(*s));
    if (auto f = worker_.takeFrame()) applyFrame(std::move(*f), sample);
    if (auto t = terrainWorker_.takeLoad()) applyTerrain(std::move(*t));
    if (auto f = terrainWorker_.takeFrame()) applyTerrainFrame(std::move(*f), sample);
}

void Viewer::waitUntilReady(std::chrono::milliseconds timeout) {
    if (pendingTerrainId_ != 0) {
        auto o = terrainWorker_.waitLoad(pendingTerrainId_, timeout);
        if (!o) throw std::runtime_error("timed out loading the terrain");
        applyTerrain(std::move(*o));
        if (!terrain_ || pendingTerrainId_ != 0 || !sceneError_.empty())
            throw InputError(sceneError_.empty() ? "the terrain could not be loaded" : sceneError_);
        return;
    }
    if (terrainMode_ && terrain_) return;
    if (pendingSceneId_ == 0) {
        if (model_) return;
        throw InputError(sceneError_.empty() ? "no scene" : sceneError_);
    }
    auto o = worker_.waitScene(pendingSceneId_, timeout);
    if (!o) throw std::runtime_error("timed out building the scene");
    applyScene(std::move(*o));
    if (!model_ || pendingSceneId_ != 0) throw InputError(sceneError_.empty() ? "the scene could not be built" : sceneError_);
    if (!sceneError_.empty()) throw InputError(sceneError_);
}

bool Viewer::waitIdle(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    auto left = [&] {
        return std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    };
    while (Clock::now() < deadline) {
        if (pendingTerrainId_ != 0) {
            if (auto o = terrainWorker_.waitLoad(pendingTerrainId_, left())) applyTerrain(std::move(*o));
            continue;
        }
        if (terrainMode_ && terrainPostedId_ > terrainResultId_) {
            FrameSample sample;
            if (auto f = terrainWorker_.waitFrame(terrainPostedId_, left())) applyTerrainFrame(std::move(*f), sample);
            else if (terrainWorker_.latestFrameDone() >= terrainPostedId_) terrainResultId_ = terrainPostedId_;
            continue;
        }
        if (pendingSceneId_ != 0) {
            if (auto o = worker_.waitScene(pendingSceneId_, left())) applyScene(std::move(*o));
            continue;
        }
        if (postedId_ > resultId_) {
            FrameSample sample;
            if (auto f = worker_.waitFrame(postedId_, left())) applyFrame(std::move(*f), sample);
            else if (worker_.status().latestFrameDone >= postedId_) resultId_ = postedId_;  // dropped
            continue;
        }
        return true;
    }
    return false;
}

void Viewer::finishScreenshots() {
    screenshotWriter_.waitAll();
    for (std::string& msg : screenshotWriter_.poll()) screenshotStatus_ = std::move(msg);
}

// ---- cameras -----------------------------------------------------------------------------------

Viewer::Rect Viewer::sceneRectFor(glm::ivec2 windowSize) const {
    windowSize = glm::max(windowSize, glm::ivec2(1));
    int x0 = panelVisible_ ? int(std::lround(Panel::width(float(windowSize.x)))) : 0;
    Rect r;
    r.origin = glm::ivec2(x0, 0);
    r.size = glm::max(glm::ivec2(windowSize.x - x0, windowSize.y), glm::ivec2(1));
    return r;
}

void Viewer::homeView() { homeViewFor(sceneRect().size); }

void Viewer::homeViewFor(glm::ivec2 viewport) {
    viewport = glm::max(viewport, glm::ivec2(1));
    if (terrainMode_ && terrain_) {
        // From the south, looking north (north up on the screen), 50 degrees down.
        OrbitCamera c;
        c.yaw = -kPi / 2;
        c.pitch = 0.87;
        glm::dvec3 lo, hi;
        terrainBox(lo, hi);
        fitBoxTightly(c, lo, hi, double(viewport.x) / double(viewport.y));
        camera_.orbit = c;
        return;
    }
    if (!model_) return;
    const Scene& s = model_->scene;
    if (model_->dimension == 3) {
        OrbitCamera c;
        c.yaw = -2.25;
        c.pitch = 0.62;
        fitBoxTightly(c, s.domainMin, s.domainMax, double(viewport.x) / double(viewport.y));
        camera_.orbit = c;
    } else {
        // Leave room for the colour bar at the right edge (the view stays centred).
        glm::ivec2 room(std::max(viewport.x - 220, viewport.x / 2), viewport.y);
        camera_.planar.fit(glm::dvec2(s.domainMin), glm::dvec2(s.domainMax), room);
    }
}

void Viewer::fitView() {
    if (terrainMode_ && terrain_) {
        glm::dvec3 lo, hi;
        terrainBox(lo, hi);
        glm::ivec2 vp = sceneRect().size;
        fitBoxTightly(camera_.orbit, lo, hi, double(vp.x) / double(vp.y));
        return;
    }
    if (!model_) return;
    const Scene& s = model_->scene;
    if (model_->dimension == 3) {
        glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
        const auto& pos = model_->occluderMesh.positions;
        for (std::size_t i = 0; i + 2 < pos.size(); i += 3)
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], double(pos[i + std::size_t(a)]));
                hi[a] = std::max(hi[a], double(pos[i + std::size_t(a)]));
            }
        lo = glm::min(lo, observer_);
        hi = glm::max(hi, observer_);
        if (!(hi.x > lo.x)) {
            lo = s.domainMin;
            hi = s.domainMax;
        }
        glm::ivec2 vp = sceneRect().size;
        fitBoxTightly(camera_.orbit, lo, hi, double(vp.x) / double(vp.y));
    } else {
        homeViewFor(sceneRect().size);
    }
}

InputContext Viewer::inputContext() {
    InputContext c;
    c.dimension = model_ ? model_->dimension : 3;
    c.camera = &camera_;
    c.observer = observer_;
    c.observerRadius = renderer_->observerRadius();
    c.discRadiusPixels = 9.0;
    c.viewport = sceneRect().size;
    c.model = model_.get();
    c.moveObserver = [this](const glm::dvec3& p) { return tryMoveObserver(p); };
    c.homeView = [this] { homeView(); };
    c.fitView = [this] { fitView(); };
    if (terrainMode_ && terrain_) {
        c.dimension = 3;
        c.model = nullptr;
        const Heightfield& f = terrain_->dem.field;
        c.step = std::min(f.cellX, f.cellY) * std::max(1, terrain_->mesh.stride);
        c.pickSurface = [this](const Ray& ray) -> std::optional<glm::dvec3> {
            if (!terrain_) return std::nullopt;
            auto hit = intersectHeightfield(terrain_->dem.field, ray, settings_.terrain.exaggeration);
            if (!hit) return std::nullopt;
            return hit->point;
        };
    }
    return c;
}

// ---- the frame ---------------------------------------------------------------------------------

void Viewer::handleInput() {
    ImGuiIO& io = ImGui::GetIO();
    InputContext ctx = inputContext();
    const Rect rect = sceneRect();
    if (ImGui::IsMousePosValid()) {
        glm::dvec2 mouse = glm::dvec2(io.MousePos.x, io.MousePos.y) - glm::dvec2(rect.origin);
        for (int b = 0; b < 3; ++b)
            if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse) input_.mouseDown(MouseButton(b), mouse, io.KeyShift, ctx);
        if (input_.active() && (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f)) input_.mouseMove(mouse, ctx);
        if (!io.WantCaptureMouse && io.MouseWheel != 0.0f) input_.scroll(io.MouseWheel, mouse, ctx);
    }
    for (int b = 0; b < 3; ++b)
        if (ImGui::IsMouseReleased(b)) input_.mouseUp(MouseButton(b), ctx);
    if (ImGui::IsKeyPressed(GLFW_KEY_F12, false)) screenshotRequested_ = true;
    if (!io.WantCaptureKeyboard && ImGui::IsKeyPressed(GLFW_KEY_TAB, false)) panelVisible_ = !panelVisible_;
    if (!io.WantCaptureKeyboard) {
        for (int k : {GLFW_KEY_LEFT, GLFW_KEY_RIGHT, GLFW_KEY_UP, GLFW_KEY_DOWN, GLFW_KEY_PAGE_UP, GLFW_KEY_PAGE_DOWN,
                      GLFW_KEY_W, GLFW_KEY_A, GLFW_KEY_S, GLFW_KEY_D, GLFW_KEY_Q, GLFW_KEY_E, GLFW_KEY_H, GLFW_KEY_F})
            if (ImGui::IsKeyPressed(k, true)) {
                const bool vertical = k == GLFW_KEY_PAGE_UP || k == GLFW_KEY_PAGE_DOWN || k == GLFW_KEY_E || k == GLFW_KEY_Q;
                if (terrainMode_ && vertical) {  // observer height, 1 m (shift: 10 m)
                    double dh = (io.KeyShift ? 10.0 : 1.0) * (k == GLFW_KEY_PAGE_UP || k == GLFW_KEY_E ? 1.0 : -1.0);
                    viewshedOptions_.observerHeight = std::max(0.0, viewshedOptions_.observerHeight + dh);
                    postTerrainFrame();
                    continue;
                }
                input_.key(k, io.KeyShift, ctx);
            }
    }
}

void Viewer::drawPanel() {
    PanelInfo info;
    info.model = model_.get();
    info.result = result_.get();
    info.observer = observer_;
    EngineWorker::Status st = worker_.status();
    info.loading = pendingSceneId_ != 0;
    info.loadingMs = info.loading ? msSince(pendingSince_) : 0.0;
    info.loadingWhat = pendingSceneWhat_;
    info.stale = !info.loading && postedId_ > resultId_;
    info.solvingMs = st.busy ? st.elapsedMs : 0.0;
    info.expectedMs = history_.last(Stage::Engine);
    info.sceneError = sceneError_;
    info.observerStatus = observerStatus_;
    info.engineError = engineError_;
    info.screenshotStatus = screenshotStatus_;
    info.history = &history_;
    info.occluderTriangles = renderer_->occluderTriangles();
    info.shadowTriangles = renderer_->shadowTriangles();
    info.range = renderer_->range(settings_);
    info.glRenderer = glRenderer_;
    if (terrainMode_ && terrain_) {
        info.terrain = terrain_.get();
        info.terrainFrame = terrainFrame_.get();
        info.observerCell = observerCell_;
        info.stale = !info.loading && terrainPostedId_ > terrainResultId_;
        double ms = 0.0;
        terrainWorker_.busy(&ms);
        info.solvingMs = ms;
    }
    info.loading = info.loading || pendingTerrainId_ != 0;
    PanelEdit edit{&settings_, &request_, &screenshot_, &input_.dragMode};
    edit.viewshed = &viewshedOptions_;
    bool fullShadow = fullShadowDetail_;
    edit.fullShadowDetail = &fullShadow;

    PanelActions act = panel_.draw(info, edit);
    if (!terrainMode_ && settings_.shadowSurface != request_.shadowSurface) act.requestChanged = true;
    if (fullShadow != fullShadowDetail_) setFullShadowDetail(fullShadow);
    if (act.requestChanged) postFrame();
    if (act.observer) tryMoveObserver(*act.observer);
    if (act.openFile) openFile(*act.openFile);
    if (act.loadDefault3D) requestScene(viewerDefaultScene(), "the default 3D scene", false);
    if (act.loadDefault2D) requestScene(defaultScene2D(), "the default 2D scene", false);
    if (act.loadDefaultTerrain) openTerrain(defaultTerrainSource());
    if (act.loadDefaultCity) openTerrain(defaultCitySource());
    if (terrainMode_) {
        if (act.exaggeration) setExaggeration(*act.exaggeration);
        if (act.observerCell) tryMoveObserverCell(*act.observerCell);
        if (act.viewshedChanged) postTerrainFrame();
    }
    if (act.resolution && model_) {
        Scene s = model_->scene;
        s.resolution = *act.resolution;
        s.observer = observer_;
        requestScene(std::move(s), "the new grid", true);
    }
    if (act.screenshot) screenshotRequested_ = true;
    if (act.homeView) homeView();
    if (act.fitView) fitView();
}

FrameSample Viewer::frame(const std::function<void(InputController&, InputContext&)>& script, bool waitForEngine) {
    FrameSample sample;
    const auto t0 = Clock::now();

    if (!dropped_.empty()) {
        std::string path = dropped_.back();  // several files dropped at once: the last one wins
        dropped_.clear();
        openFile(path);
    }
    for (std::string& msg : screenshotWriter_.poll()) screenshotStatus_ = std::move(msg);

    if (script) {
        InputContext ctx = inputContext();
        script(input_, ctx);
    }
    if (waitForEngine && terrainMode_ && terrainPostedId_ > terrainResultId_) {
        auto tw = Clock::now();
        if (auto f = terrainWorker_.waitFrame(terrainPostedId_, std::chrono::seconds(120)))
            applyTerrainFrame(std::move(*f), sample);
        sample.waitMs = msSince(tw);
    }
    if (waitForEngine && postedId_ > resultId_) {
        auto tw = Clock::now();
        if (auto f = worker_.waitFrame(postedId_, std::chrono::seconds(120))) applyFrame(std::move(*f), sample);
        sample.waitMs = msSince(tw);
    }
    pollEngine(sample);

    window_.beginImGuiFrame();
    if (!script) handleInput();
    if (panelVisible_) drawPanel();
    window_.endImGuiFrame();

    const auto tr = Clock::now();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glm::ivec2 fb = window_.framebufferSize(), win = glm::max(window_.windowSize(), glm::ivec2(1));
    float ratio = float(fb.x) / float(win.x);
    const Rect rect = sceneRect();
    glm::ivec2 origin(int(std::lround(rect.origin.x * ratio)), 0);
    renderer_->render(settings_, camera_, observer_, origin, glm::max(fb - origin, glm::ivec2(1)), ratio, true);
    window_.drawImGui();
    glFinish();
    sample.renderMs = msSince(tr);
    history_.push(Stage::Render, sample.renderMs);

    if (screenshotRequested_) {
        screenshotRequested_ = false;
        takeScreenshot();
    }
    window_.swapBuffers();
    sample.frameMs = msSince(t0);
    history_.push(Stage::Frame, sample.frameMs);  // the frame's work (idle waits between frames excluded)
    return sample;
}

int Viewer::runInteractive() {
    while (!window_.shouldClose()) {
        // Busy (dragging, solving, loading): poll; otherwise sleep until an event (the worker
        // posts an empty event when a result is ready) or 50 ms (ImGui's hover states).
        bool busy = input_.active() || postedId_ > resultId_ || pendingSceneId_ != 0 || screenshotWriter_.pending() ||
                    pendingTerrainId_ != 0 || terrainPostedId_ > terrainResultId_;
        if (busy) glfwPollEvents();
        else glfwWaitEventsTimeout(0.05);
        if (window_.minimized()) {
            glfwWaitEventsTimeout(0.1);
            continue;
        }
        frame();
    }
    return 0;
}

// ---- pictures ----------------------------------------------------------------------------------

render::Image Viewer::capture(glm::ivec2 size, float pixelScale, bool transparent, bool withUi) {
    render::OffscreenTarget target(size, 4);
    target.bind();
    render::RenderSettings s = settings_;
    s.transparentBackground = transparent;
    // With the UI: the window's layout (scene right of the panel); without: the whole picture.
    glm::ivec2 origin(0);
    if (withUi && panelVisible_) origin.x = int(std::lround(sceneRect().origin.x * pixelScale));
    renderer_->render(s, camera_, observer_, origin, glm::max(size - origin, glm::ivec2(1)), pixelScale);
    if (withUi) {
        ImDrawData* dd = ImGui::GetDrawData();
        if (dd && dd->Valid) {
            ImVec2 keep = dd->FramebufferScale;
            dd->FramebufferScale = ImVec2(pixelScale, pixelScale);
            window_.drawImGui();
            dd->FramebufferScale = keep;
        }
    }
    render::Image img = target.read();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glm::ivec2 fb = window_.framebufferSize();
    glViewport(0, 0, fb.x, fb.y);
    if (transparent) render::unpremultiply(img);
    return img;
}

void Viewer::takeScreenshot() {
    glm::ivec2 fb = glm::max(window_.framebufferSize(), glm::ivec2(1)), win = glm::max(window_.windowSize(), glm::ivec2(1));
    int scale = std::clamp(screenshot_.scale, 1, 8);
    float ratio = float(fb.x) / float(win.x);
    try {
        render::Image img = capture(fb * scale, ratio * float(scale), screenshot_.transparent, screenshot_.includeUi);
        std::string path = nextScreenshotPath(screenshot_.directory, screenshotCounter_);
        screenshotStatus_ = "writing " + path + " (" + std::to_string(img.width) + " x " + std::to_string(img.height) + ")";
        screenshotWriter_.write(path, std::move(img));
    } catch (const std::exception& e) {
        screenshotStatus_ = std::string("screenshot failed: ") + e.what();
    }
}

void Viewer::updateTitle() {
    std::string title = "Vantage";
    if (terrainMode_ && terrain_) title += " - " + terrain_->source;
    else if (model_) title += " - " + model_->scene.source;
    glfwSetWindowTitle(window_.handle(), title.c_str());
}

}  // namespace vantage::gui
