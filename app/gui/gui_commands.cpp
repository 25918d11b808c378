#include "app/gui/gui_commands.h"

#include "app/cli/observers_cli.h"
#include "app/gui/bench.h"
#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "app/render/image.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"

#include <imgui.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

namespace vantage::gui {

namespace {

constexpr double kPi = 3.14159265358979323846;

// --camera for the loaded scene (after the home view, so omitted parts keep their defaults).
void applyCameraOption(Viewer& viewer, const std::string& text, glm::ivec2 viewport) {
    if (text.empty()) return;
    const SceneModel& m = *viewer.sceneMode()->model();
    const Scene& s = m.scene;
    if (m.dimension == 3) {
        cli::OrbitCameraOption c = cli::parseOrbitCameraOption(text);
        glm::dvec3 eye = c.eye;
        glm::dvec3 target = c.target ? *c.target : 0.5 * (s.domainMin + s.domainMax);
        glm::dvec3 d = eye - target;
        double dist = glm::length(d);
        if (!(dist > 1e-9)) throw InputError("--camera: the eye must differ from the target, got \"" + text + "\"");
        OrbitCamera& cam = viewer.camera().orbit;
        cam.target = target;
        cam.distance = dist;
        cam.yaw = std::atan2(d.y, d.x);
        cam.pitch = std::clamp(std::asin(std::clamp(d.z / dist, -1.0, 1.0)), -kPi / 2 + 1e-3, kPi / 2 - 1e-3);
        double radius = 0.5 * glm::length(s.domainMax - s.domainMin) + glm::length(target - 0.5 * (s.domainMin + s.domainMax));
        cam.nearPlane = std::max(1e-4 * dist, std::max(dist - radius, 0.0) * 0.5);
        cam.farPlane = 2.0 * (dist + radius);
    } else {
        cli::PlanarCameraOption c = cli::parsePlanarCameraOption(text);
        PlanarView& pv = viewer.camera().planar;
        pv.center = c.center;
        if (c.width) pv.pixelsPerUnit = double(viewport.x) / *c.width;
    }
}

// --camera in terrain mode: eye EX,EY,EZ[,TX,TY,TZ] in the terrain's world frame (metres, x east,
// y north from the raster's south-west corner, z exaggerated height); default target: the centre.
void applyTerrainCamera(Viewer& viewer, const std::string& text) {
    if (text.empty()) return;
    cli::OrbitCameraOption c = cli::parseOrbitCameraOption(text);
    OrbitCamera& cam = viewer.camera().orbit;
    glm::dvec3 eye = c.eye;
    glm::dvec3 target = c.target ? *c.target : cam.target;
    glm::dvec3 d = eye - target;
    double dist = glm::length(d);
    if (!(dist > 1e-9)) throw InputError("--camera: the eye must differ from the target, got \"" + text + "\"");
    const double reach = cam.farPlane * 0.5;
    cam.target = target;
    cam.distance = dist;
    cam.yaw = std::atan2(d.y, d.x);
    cam.pitch = std::clamp(std::asin(std::clamp(d.z / dist, -1.0, 1.0)), -kPi / 2 + 1e-3, kPi / 2 - 1e-3);
    cam.nearPlane = std::max(1e-4 * dist, 1e-3 * reach);
    cam.farPlane = 2.0 * (dist + reach);
}

// The built-in city at the viewer's resolution unless --resolution says otherwise.
cli::LoadedScene loadViewerScene(const cli::SceneOptions& opts) {
    cli::LoadedScene ls = cli::loadSceneWithOverrides(opts);
    if (opts.scenePath.empty() && opts.resolution.empty() && ls.scene.dimension == 3)
        ls.scene.resolution = kViewerCityResolution;
    return ls;
}

TerrainSource terrainSource(const cli::TerrainLaunch& t) {
    // Read already, or (dem null: a large raster) read by the load job as a dropped file is.
    TerrainSource src = t.dem ? TerrainSource{} : terrainFileSource(t.source, t.options);
    src.source = t.source;
    src.options = t.options;
    src.exaggeration = t.exaggeration;
    src.observerCell = t.observerCell;
    if (t.dem) src.load = [dem = t.dem] { return *dem; };
    return src;
}

nlohmann::json jsonVec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

// --observers FILE: waits for the scene (an error about its observer, the file's first point,
// named by that line), then the file's other points join the scene mode, checked against its
// sampled phi (SceneMode::addObservers: "FILE:LINE: ..." errors, exit 1).
void startObservers(Viewer& viewer, const cli::ViewerObservers& observers, const std::string& firstOrigin) {
    try {
        viewer.waitUntilReady();
    } catch (const InputError& e) {
        const std::string msg = e.what();
        throw InputError(msg.find("observer") != std::string::npos ? firstOrigin + ": " + msg : msg);
    }
    viewer.sceneMode()->addObservers(observers.others, observers.origins);
}

// Where the observer is drawn, in window pixels (origin top-left): the inverse of pickRay (3D) or
// PlanarView::toPixel (2D) in the scene's part of the window. Lets a script press on the marker.
glm::dvec2 observerPixel(Viewer& viewer) {
    const Viewer::Rect rect = viewer.sceneRect();
    const glm::dvec3 p = viewer.observer();
    const render::CameraState& cam = viewer.camera();
    const bool planar = viewer.sceneMode() && viewer.sceneMode()->dimension() == 2;
    if (planar) return glm::dvec2(rect.origin) + cam.planar.toPixel(glm::dvec2(p), rect.size);
    const OrbitCamera& o = cam.orbit;
    const glm::dvec3 v = p - o.eye();
    const double depth = glm::dot(v, o.forward());
    const double w = std::max(rect.size.x, 1), h = std::max(rect.size.y, 1);
    const double ty = std::tan(o.fovY / 2), tx = ty * (w / h);
    const double ndcX = glm::dot(v, o.right()) / depth / tx, ndcY = glm::dot(v, o.up()) / depth / ty;
    return glm::dvec2(rect.origin) + glm::dvec2(0.5 * (ndcX + 1.0) * w, 0.5 * (1.0 - ndcY) * h);
}

// --state-out: what the viewer shows when the window closes (format: gui_commands.h).
void writeState(const std::string& path, Viewer& viewer) {
    nlohmann::json j;
    TerrainMode* terrain = viewer.terrainMode();
    j["mode"] = terrain ? "terrain" : "scene";
    j["observer"] = jsonVec(viewer.observer());
    if (terrain) {
        if (const TerrainModel* t = terrain->model()) j["source"] = t->source;
        j["observer_cell"] = {terrain->observerCell().x, terrain->observerCell().y};
        if (const TerrainFrame* f = terrain->frame()) {
            j["result_cell"] = {f->cell.x, f->cell.y};
            j["visible_cells"] = f->viewshed.visibleCount;
        }
    } else if (SceneMode* scene = viewer.sceneMode()) {
        if (const SceneModel* m = scene->model()) {
            j["source"] = m->scene.source;
            j["dimension"] = m->dimension;
        }
        if (const FrameResult* r = scene->result()) {
            j["result_observer"] = jsonVec(r->observer);
            j["hidden_fraction"] = r->hiddenFraction;
            if (r->observers > 1)  // several observers: what the result drawn counted
                j["observers_seen"] = {{"observers", r->observers},
                                       {"fraction_all", r->multi.fractionAll},
                                       {"fraction_any", r->multi.fractionAny},
                                       {"fraction_none", r->multi.fractionNone}};
        }
    }
    // Every observer, the current one first (the order of an --observers file).
    j["observers"] = nlohmann::json::array({jsonVec(viewer.observer())});
    if (SceneMode* scene = viewer.sceneMode())
        for (const glm::dvec3& o : scene->otherObservers()) j["observers"].push_back(jsonVec(o));
    j["frames"] = ImGui::GetFrameCount();  // ImGui frames begun: one per frame drawn
    j["results_applied"] = viewer.resultsApplied();  // engine results uploaded (loads and frames)
    const Viewer::Rect rect = viewer.sceneRect();
    j["scene_rect"] = {rect.origin.x, rect.origin.y, rect.size.x, rect.size.y};  // x 0: the panel is hidden
    const glm::dvec2 px = observerPixel(viewer);
    j["observer_pixel"] = {px.x, px.y};
    const render::CameraState& cam = viewer.camera();
    j["camera"] = {{"yaw", cam.orbit.yaw},
                   {"pitch", cam.orbit.pitch},
                   {"distance", cam.orbit.distance},
                   {"target", jsonVec(cam.orbit.target)},
                   {"planar_center", {cam.planar.center.x, cam.planar.center.y}},
                   {"pixels_per_unit", cam.planar.pixelsPerUnit}};
    j["observer_status"] = viewer.observerStatus();
    j["engine_error"] = viewer.mode() ? viewer.mode()->engineError() : std::string();
    j["scene_error"] = viewer.openError();
    j["screenshot_status"] = viewer.screenshotStatus();
    writeFileAtomic(path, j.dump(2) + "\n");
}

// --show / --hide: switch layers of the active mode on or off by their short names
// (render::layerKey); an unknown name is an error that lists the view's layers. The name "help"
// prints that list on `out` and returns false (the caller then stops without a picture).
bool applyLayerChoices(Viewer& viewer, const std::vector<std::string>& show, const std::vector<std::string>& hide,
                       std::ostream& out) {
    ViewMode* mode = viewer.mode();
    if (!mode || (show.empty() && hide.empty())) return true;
    render::LayerStack& layers = mode->layers();
    std::string names;
    for (const auto& l : layers.all()) names += (names.empty() ? "" : ", ") + render::layerKey(l->name());
    for (const auto* keys : {&show, &hide})
        if (std::find(keys->begin(), keys->end(), "help") != keys->end()) {
            out << "layers of this view (--show / --hide): " << names << "\n";
            return false;
        }
    auto apply = [&](const char* option, const std::vector<std::string>& keys, bool on) {
        for (const std::string& k : keys) {
            render::ViewLayer* l = layers.findKey(k);
            if (!l) throw InputError(std::string(option) + ": no layer '" + k + "' in this view; its layers are: " + names);
            l->visible = on;
        }
    };
    apply("--show", show, true);
    apply("--hide", hide, false);
    return true;
}

int runGui(const GuiOptions& o, std::ostream& out) {
    cli::GuiLaunch g = cli::checkGuiOptions(o);  // a bad option or file fails here, before any window
    std::optional<cli::LoadedScene> ls;
    if (!g.terrain) ls = loadViewerScene(g.scene);
    std::optional<cli::ViewerObservers> observers;  // --observers: read and checked before the window
    if (ls && !g.observers.empty()) observers = cli::applyViewerObservers(*ls, g.observers);
    const std::string firstObserverOrigin = ls ? ls->observerOrigin : std::string();

    WindowOptions wo;
    wo.size = g.size;
    wo.visible = true;
    wo.vsync = g.benchFrames <= 0;
    GlWindow window(wo);
    std::unique_ptr<Viewer> owned = g.terrain ? std::make_unique<Viewer>(window, terrainSource(*g.terrain), g.request)
                                              : std::make_unique<Viewer>(window, std::move(ls->scene), g.request);
    Viewer& viewer = *owned;
    if (observers) startObservers(viewer, *observers, firstObserverOrigin);
    if (!g.show.empty() || !g.hide.empty() || !g.trajectory.empty()) {
        viewer.waitUntilReady();
        if (!applyLayerChoices(viewer, g.show, g.hide, out)) return 0;
        if (!g.trajectory.empty()) viewer.trajectory().load(g.trajectory);  // FILE:LINE errors end here
    }
    int rc = 0;
    if (g.benchFrames > 0) {
        BenchOptions bo;
        bo.frames = g.benchFrames;
        bo.out = g.benchOut;
        bo.switchTo = g.benchSwitch;
        bo.switchEvery = g.benchSwitchEvery;
        bo.warmup = g.benchWarmup;
        bo.threads = g.threads;
        rc = runBench(viewer, window, bo, out);
    } else {
        std::function<void()> onReady;
        if (!g.readyOut.empty()) onReady = [&] { writeState(g.readyOut, viewer); };
        rc = viewer.runInteractive(onReady);
    }
    if (!g.stateOut.empty()) {
        viewer.finishScreenshots();  // the screenshot status says whether the last one was written
        writeState(g.stateOut, viewer);
    }
    return rc;
}

int runRender(const RenderOptions& o, std::ostream& out) {
    cli::RenderLaunch r = cli::checkRenderOptions(o);
    std::optional<cli::LoadedScene> ls;
    std::string origin;
    std::optional<cli::ViewerObservers> observers;  // --observers: read and checked before the window
    if (!r.terrain) {
        ls = loadViewerScene(r.scene);
        if (!r.observers.empty()) observers = cli::applyViewerObservers(*ls, r.observers);
        origin = ls->observerOrigin;
    }

    WindowOptions wo;
    // The picture is drawn offscreen at --size; the hidden window only matters for the UI's
    // layout (--ui), which is laid out for the image size.
    wo.size = r.ui ? r.size : glm::ivec2(256, 256);
    wo.visible = false;
    wo.vsync = false;
    GlWindow window(wo);
    ViewerOptions vo;
    vo.panelVisible = r.ui;
    vo.fullShadowDetail = true;  // a single picture: time does not matter
    std::unique_ptr<Viewer> owned = r.terrain ? std::make_unique<Viewer>(window, terrainSource(*r.terrain), r.request, vo)
                                              : std::make_unique<Viewer>(window, std::move(ls->scene), r.request, vo);
    Viewer& viewer = *owned;
    if (observers) startObservers(viewer, *observers, origin);
    try {
        viewer.waitUntilReady();
    } catch (const InputError& e) {
        std::string msg = e.what();
        if (origin == "--observer" && msg.find("observer") != std::string::npos) msg = "--observer: " + msg;
        throw InputError(msg);
    }
    // The camera is set for the image's aspect (the hidden window may be clamped by the server).
    viewer.homeViewFor(viewer.sceneRectFor(r.size).size);
    if (TerrainMode* t = viewer.terrainMode()) {
        t->lowestVisibleLayer().visible = r.lowestVisible;
        t->style().lowestMaxDepth = r.lowestVisibleMaxDepth;
        applyTerrainCamera(viewer, r.camera);
    } else {
        applyCameraOption(viewer, r.camera, r.size);
    }
    if (!applyLayerChoices(viewer, r.show, r.hide, out)) return 0;
    // A few frames so the UI (--ui) is laid out; the picture itself is the offscreen render below.
    // The first one also solves again when the layers shown need other results (contours).
    int frames = r.ui ? 3 : 1;
    for (int i = 0; i < frames; ++i) viewer.frame({}, true);
    viewer.waitIdle();
    if (r.observerPath) {  // --observer-path: the contours advected over the frames (scene_dynamics.h)
        runObserverPath(viewer, r.observerPath->first, r.observerPath->second, r.pathFrames);
        viewer.frame({}, true);  // the last result uploaded, the UI laid out for it
        viewer.waitIdle();
    }
    if (!r.trajectory.empty()) {
        // --trajectory: every sample's frame solved and accumulated, the cumulative layers shown;
        // the last frame's own lines and surfaces would clutter them (unless --show asks).
        for (const char* key : {"visible-horizons", "visible-terminators", "visibility-contours", "shadow-boundary",
                                "contour-velocities", "emergence-times", "re-seed-notes", "colour-bar"})
            if (std::find(r.show.begin(), r.show.end(), key) == r.show.end())
                if (render::ViewLayer* l = viewer.mode()->layers().findKey(key)) l->visible = false;
        viewer.trajectory().load(r.trajectory);
        viewer.trajectory().playThrough([&] { viewer.waitIdle(); }, r.trajectory);
        viewer.frame({}, true);
        viewer.waitIdle();
    }
    render::Image img = viewer.capture(r.size, 1.0f, r.transparent, r.ui);
    render::writePng(r.screenshot, img);
    out << "render: wrote " << r.screenshot << " (" << img.width << " x " << img.height << ")\n";
    return 0;
}

}  // namespace

std::optional<int> runGuiCommands(const CLI::App& app, const GuiCommands& cmds, std::ostream& out, std::ostream&) {
    switch (cli::selectedViewerCommand(app, cmds)) {
        case cli::ViewerCommand::Render: return runRender(cmds.render, out);
        case cli::ViewerCommand::Gui: return runGui(cmds.gui, out);
        case cli::ViewerCommand::None: break;
    }
    return std::nullopt;
}

}  // namespace vantage::gui
