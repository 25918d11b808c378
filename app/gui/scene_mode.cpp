#include "app/gui/scene_mode.h"

#include "app/common/format.h"
#include "app/gui/panel_widgets.h"
#include "app/gui/view_fit.h"
#include "engine/default_scene.h"
#include "engine/error.h"
#include "engine/format.h"
#include "engine/timing.h"
#include "engine/visibility.h"

#include <imgui.h>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace vantage::gui {

static_assert(kSceneLoad == kLoadLane && kSceneFrame == kFrameLane);

namespace {

constexpr std::uint8_t kObserverNoClass = 3;  // not drawn (cumulative_quad.frag discards it)

// The layer of several observers: seen by none (class 0), seen by all (class 2); the nodes seen by
// some but not all (class 1) are left out (kNoClass), so the psi slice shows through there.
render::FieldClassStyle observersStyle() {
    render::FieldClassStyle s;
    s.name = "observers {seen by all / by none}";
    s.description =
        "Several observers (Insert / the Observer section's \"add observer\"): the nodes every observer sees "
        "(teal) and those no observer sees (dark brown); the others, seen by some, are left clear. 3D: in the plane "
        "of the psi slice";
    // Colours no other layer uses (horizons are cyan, velocity arrows magenta, the trajectory's
    // classes violet / amber / green, psi blue-white-red).
    s.colors = {glm::vec3(0.36f, 0.18f, 0.06f), glm::vec3(0.5f), glm::vec3(0.0f, 0.62f, 0.56f)};
    s.labels = {"seen by none", "", "seen by all"};
    return s;
}

std::uint8_t observerClass(float count, float phi, std::size_t observers) {
    if (phi < 0.0f) return kObserverNoClass;  // inside an occluder
    if (!seenByAny(count)) return 0;
    return seenByAll(count, observers) ? 2 : kObserverNoClass;
}

template <int D>
glm::vec2 minMax(const Field<D>& f) {
    if (f.values.empty()) return {-1.0f, 1.0f};
    auto [lo, hi] = std::minmax_element(f.values.begin(), f.values.end());
    return {*lo, *hi};
}

}  // namespace

Scene viewerDefaultScene() {
    Scene s = defaultScene();
    s.resolution = kViewerCityResolution;
    return s;
}

SceneMode::SceneMode(Scene scene, const SceneModeOptions& options, ModeHost host, std::function<void()> wake)
    : WorkerMode(scene.source, host, makeSceneWorker(wake)), dimension_(scene.dimension), options_(options),
      observer_(scene.observer), wake_(std::move(wake)) {
    // Layers in drawing order within each pass (view_layer.h).
    using render::LayerPass;
    using render::SegmentsLayer;
    if (dimension_ == 3) {
        occluders_ = &layers_.add<render::OccludersLayer>();
        slice_ = &layers_.add<render::PsiSliceLayer>();
        marker_ = &layers_.add<render::ObserverMarkerLayer>(render::ObserverMarkerLayer::Shape::Sphere,
                                                             glm::vec3(0.1f, 0.8f, 0.2f));
        box_ = &layers_.add<SegmentsLayer>("domain box", "The grid's domain", LayerPass::Opaque,
                                           SegmentsLayer::Options{{0.25f, 0.28f, 0.33f, 0.55f}, 1.25f});
        contourLayers_ = std::make_unique<render::ContourLayers>(layers_, false);
        dynamics_ = std::make_unique<SceneDynamics>(layers_, false, wake_);
        shadow_ = &layers_.add<render::ShadowBoundaryLayer>();
        // Blue as the paper's Figs. 9-10, deeper and more violet than the occluders' blue.
        shadowTilde_ = &layers_.add<render::ShadowBoundaryLayer>(
            "shadow surface {psi~ = 0}",
            "The visibility boundary of the carved occluders phi~ = max(phi, -hbar) (§3.1.2): it leaves each "
            "body at its horizon and cuts the occluders behind at the terminators",
            render::ShadowBoundaryLayer::Options{0.4f, glm::vec3(0.30f, 0.22f, 0.95f), false});
        shadowTilde_->visible = false;
    } else {
        field_ = &layers_.add<render::Field2DViewLayer>();
        outlines_ = &layers_.add<SegmentsLayer>("occluder outlines {phi = 0}", "The occluders' boundaries",
                                                LayerPass::Opaque, SegmentsLayer::Options{{0.05f, 0.1f, 0.25f, 1.0f}, 2.0f});
        contours_ = &layers_.add<SegmentsLayer>(
            "visibility contours {psi = 0}", "The boundary of the visible region: lit occluder sides and shadow edges",
            LayerPass::Opaque, SegmentsLayer::Options{{0.88f, 0.16f, 0.12f, 1.0f}, 2.5f});
        shadowTildeLines_ = &layers_.add<SegmentsLayer>(
            "shadow lines {psi~ = 0}",
            "The visibility boundary of the carved occluders phi~ = max(phi, -hbar) (§3.1.2): from each horizon "
            "through the occluders behind, which it cuts at the terminators",
            LayerPass::Opaque, SegmentsLayer::Options{{0.30f, 0.22f, 0.95f, 0.9f}, 2.0f});
        shadowTildeLines_->visible = false;
        contourLayers_ = std::make_unique<render::ContourLayers>(layers_, true);
        dynamics_ = std::make_unique<SceneDynamics>(layers_, true, wake_);
        marker_ = &layers_.add<render::ObserverMarkerLayer>(render::ObserverMarkerLayer::Shape::Disc,
                                                             glm::vec3(0.1f, 0.8f, 0.2f));
    }
    layers_.add<render::ColorBarViewLayer>([this]() -> std::string {
        if (!result_) return {};
        if (slice_) return slice_->visible ? "psi" : "";
        if (!field_->visible || field_->options.mode == 2) return {};
        return field_->options.mode == 1 ? "phi" : "psi";
    });

    const std::size_t nodes = scene.nodeCount();
    if (nodes > kMaxInteractiveNodes) {
        loadError_ = source_ + ": " + std::to_string(nodes) + " grid nodes are too many for the interactive viewer (at most " +
                     std::to_string(kMaxInteractiveNodes) + "); lower the resolution";
        return;
    }
    SceneJob job;
    job.scene = std::make_shared<const Scene>(std::move(scene));
    job.request = frameRequest();
    posted_ = job.request;
    postLoad(std::move(job));
}

SceneMode::~SceneMode() = default;

FrameRequest SceneMode::frameRequest() const {
    FrameRequest r = options_.request;
    r.shadowBoundary = !shadow_ || shadow_->visible;  // no meshing for a hidden layer
    r.shadowStride = options_.fullShadowDetail || (shadow_ && shadow_->options.fullGrid) ? 1 : 0;
    // §3.1: the horizons and terminators (one more sweep) only while a layer shows them.
    r.shadowTilde = shadowTilde_ ? shadowTilde_->visible : shadowTildeLines_->visible;
    r.contours = contourLayers_->anyShown() || r.shadowTilde;
    dynamics_->fillRequest(r);  // advect, the frame's time, the static overlay
    r.otherObservers = others_;  // several observers: one more sweep each
    return r;
}

// ---- results -----------------------------------------------------------------------------------

void SceneMode::applyModel(const SceneJobResult& r) {
    model_ = r.model;
    const SceneModel& m = *model_;
    if (m.dimension == 3) {
        occluders_->setMesh(m.occluderMesh, &m.coarseOccluderMesh, m.phi3.grid.minSpacing());
        phiMinMax_ = minMax(m.phi3);
        box_->upload(render::boxSegments(glm::vec3(m.scene.domainMin), glm::vec3(m.scene.domainMax)));
        slice_->setDomain(glm::vec3(m.scene.domainMin), glm::vec3(m.scene.domainMax));
        const double diag = glm::length(m.scene.domainMax - m.scene.domainMin);
        marker_->setRadius(std::max(0.016 * diag, 1.5 * m.phi3.grid.minSpacing()));
    } else {
        phi_.upload(m.phi2);
        phiMinMax_ = minMax(m.phi2);
        outlines_->upload(render::polylineSegments(m.occluderOutline));
        field_->setDomain(glm::vec2(m.scene.domainMin), glm::vec2(m.scene.domainMax));
    }
    resolutionEdit_ = m.scene.resolution;
}

void SceneMode::upload(const FrameResult& f, FrameSample& sample) {
    const auto t0 = SteadyClock::now();
    if (f.dimension == 3) {
        psi_.upload(f.psi3);
        psiMinMax_ = minMax(f.psi3);
        shadow_->upload(f.shadowBoundary);
        shadowTilde_->upload(f.shadowTilde);
        if (f.haveContours) contourLayers_->upload(f.contours3);
        else contourLayers_->clear();
        occluders_->setHaveFrame(true);
        slice_->setHaveFrame(true);
        dynamics_->upload(f, model_->phi3.grid.minSpacing(), 0.0);
    } else {
        psi_.upload(f.psi2);
        psiMinMax_ = minMax(f.psi2);
        contours_->upload(render::polylineSegments(f.visibleContours));
        shadowTildeLines_->upload(render::polylineSegments(f.shadowTildeLines));
        if (f.haveContours) {
            const Scene& s = model_->scene;
            const double diag = glm::length(glm::dvec2(s.domainMax - s.domainMin));
            contourLayers_->upload(f.contours2, std::max(0.008 * diag, 1.5 * f.psi2.grid.minSpacing()));
        } else {
            contourLayers_->clear();
        }
        const Scene& sc = model_->scene;
        dynamics_->upload(f, f.psi2.grid.minSpacing(),
                          std::max(0.008 * glm::length(glm::dvec2(sc.domainMax - sc.domainMin)), 1.5 * f.psi2.grid.minSpacing()));
    }
    marker_->setPosition(f.observer);
    uploadObserverClasses(f);
    sample.uploadMs = msSince(t0);
    sample.newResult = true;
    sample.engine = f.timings;
    sample.shadowTriangles = f.shadowBoundary.triangleCount();
    if (TimingHistory* h = host_.history) {
        h->push(Stage::Solve, f.timings.solveMs);
        h->push(Stage::Contours, f.timings.contoursMs + f.timings.horizonsMs);
        h->push(Stage::Meshing, f.timings.meshingMs);
        h->push(Stage::Engine, f.timings.engineMs());
        h->push(Stage::Upload, sample.uploadMs);
    }
}

void SceneMode::apply(const Outcome& o, FrameSample& sample) {
    if (o.lane == kSceneLoad) {
        if (!o.result) {
            failLoad(source_, o.error);
            return;
        }
        applyModel(*o.result);
        result_ = o.result;
        observer_ = result_->frame.observer;
        advance(o);
        upload(result_->frame, sample);
        applyCarriedObservers();
        return;
    }
    if (!advance(o)) return;
    if (!o.result) {
        engineError_ = o.error;  // e.g. InputError for the observer: keep the last valid result
        return;
    }
    if (o.result->model != model_) return;
    result_ = o.result;
    engineError_.clear();
    upload(result_->frame, sample);
}

void SceneMode::poll(FrameSample& sample) {
    WorkerMode::poll(sample);
    // The shadow boundary is meshed only while its layer is shown: solve again when that changes.
    // So are the horizons and terminators, and {psi~ = 0}.
    if (model_) {
        const FrameRequest r = frameRequest();
        if (r.shadowBoundary != posted_.shadowBoundary || r.shadowStride != posted_.shadowStride ||
            r.contours != posted_.contours || r.shadowTilde != posted_.shadowTilde ||
            r.advect != posted_.advect || r.staticOverlay != posted_.staticOverlay)
            post();
        dynamics_->tick(model_->scene);
        // The slice moved: the seen-by-all / none classes are cut in its new plane.
        if (observersLayer_ && slice_ && result_ &&
            (slice_->options.axis != observersAxis_ || slice_->options.fraction != observersFraction_))
            uploadObserverClasses(result_->frame);
    }
}

void SceneMode::post() {
    if (!model_) return;
    SceneJob job;
    job.model = model_;
    job.observer = observer_;
    job.request = frameRequest();
    dynamics_->posted(model_, observer_);  // now and then the emergence times too
    posted_ = job.request;
    postFrame(std::move(job));
}

void SceneMode::setFullShadowDetail(bool full) {
    options_.fullShadowDetail = full;
    post();
}

// ---- observer ----------------------------------------------------------------------------------

bool SceneMode::moveObserver(const glm::dvec3& requested) {
    if (!model_) return false;
    const int dim = model_->dimension;
    const double h = dim == 3 ? model_->phi3.grid.minSpacing() : model_->phi2.grid.minSpacing();
    glm::dvec3 p = requested;
    if (dim == 2) p.z = 0.0;
    try {
        if (dim == 3) checkObserver<3>(model_->phi3, p);
        else checkObserver<2>(model_->phi2, glm::dvec2(p));
    } catch (const InputError& e) {
        observerStatus_ = std::string(e.what()) + "; the observer stays at " + formatPoint(observer_, dim, decimalsForSpacing(h));
        return false;
    }
    observer_ = p;
    observerStatus_.clear();
    marker_->setPosition(observer_);
    dynamics_->observerMoved(p);  // the drag velocity
    post();
    return true;
}

// ---- several observers -------------------------------------------------------------------------

bool SceneMode::key(int k, bool /*shift*/) {
    if (k == GLFW_KEY_INSERT) {
        addObserverNearby();  // (a refusal is said in the Observer section)
        return true;
    }
    if (k == GLFW_KEY_DELETE) {
        removeCurrentObserver();
        return true;
    }
    return false;
}

bool SceneMode::addObserver(const glm::dvec3& requested) {
    if (!model_) return false;
    const int dim = model_->dimension;
    glm::dvec3 p = requested;
    if (dim == 2) p.z = 0.0;
    try {
        if (dim == 3) checkObserver<3>(model_->phi3, p);
        else checkObserver<2>(model_->phi2, glm::dvec2(p));
    } catch (const InputError& e) {
        observerStatus_ = std::string(e.what()) + "; no observer added";
        return false;
    }
    observerStatus_.clear();
    others_.push_back(p);
    othersChanged();
    return true;
}

bool SceneMode::addObserverNearby() {
    if (!model_) return false;
    const int dim = model_->dimension;
    const double h = dim == 3 ? model_->phi3.grid.minSpacing() : model_->phi2.grid.minSpacing();
    const Scene& s = model_->scene;
    const double diag = glm::length(s.domainMax - s.domainMin);
    // Rings of candidates around the current observer, nearest first: a few marker radii away
    // (so the new marker is seen apart), in the horizontal directions, then up and down.
    for (double r : {0.08 * diag, 0.15 * diag, 0.25 * diag, 0.04 * diag, 6.0 * h})
        for (int dir = 0; dir < 10; ++dir) {
            glm::dvec3 d(0.0);
            if (dir < 8) d = glm::dvec3(std::cos(dir * 0.785398163), std::sin(dir * 0.785398163), 0.0);
            else if (dim == 3) d = glm::dvec3(0.0, 0.0, dir == 8 ? 1.0 : -1.0);
            else continue;
            const glm::dvec3 p = observer_ + r * d;
            bool free = true;
            try {
                if (dim == 3) checkObserver<3>(model_->phi3, p);
                else checkObserver<2>(model_->phi2, glm::dvec2(p));
                // A little clear of the occluders, so it does not sit on a wall.
                const double phi = dim == 3 ? model_->phi3.sample(p) : model_->phi2.sample(glm::dvec2(p));
                free = phi > 1.5 * h;
            } catch (const InputError&) {
                free = false;
            }
            bool apart = true;
            for (const auto& o : others_) apart = apart && glm::length(o - p) > 0.5 * r;
            if (free && apart) return addObserver(p);
        }
    observerStatus_ = "no free space found near the current observer for another one";
    return false;
}

void SceneMode::addObservers(const std::vector<glm::dvec3>& points, const std::vector<std::string>& origins) {
    if (!model_) throw InputError("observers: the scene is not loaded yet");
    const int dim = model_->dimension;
    std::vector<glm::dvec3> checked;
    checked.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        glm::dvec3 p = points[i];
        if (dim == 2) p.z = 0.0;
        try {
            if (dim == 3) checkObserver<3>(model_->phi3, p);
            else checkObserver<2>(model_->phi2, glm::dvec2(p));
        } catch (const InputError& e) {
            throw InputError((i < origins.size() ? origins[i] : "observer " + std::to_string(i + 2)) + ": " + e.what(),
                             e.field);
        }
        checked.push_back(p);
    }
    if (checked.empty()) return;
    others_.insert(others_.end(), checked.begin(), checked.end());
    observerStatus_.clear();
    othersChanged();
}

std::unique_ptr<SceneMode> SceneMode::resolved(glm::ivec3 resolution) const {
    if (!model_) return nullptr;
    const Scene& s = model_->scene;
    Scene next = s;
    next.resolution = resolution;
    if (dimension_ == 2) next.resolution.z = 1;
    next.observer = observer_;
    next.source = s.source;
    auto mode = std::make_unique<SceneMode>(std::move(next), options_, host_, wake_);
    mode->carried_ = others_;  // checked against the new grid's phi once it is loaded
    return mode;
}

// The other observers of the mode this one was resolved() from, on this grid: those still in the
// domain and in free space (phi >= 0 at the point, the check of addObserver) are kept in order,
// the others dropped and named in the Observer section's status.
void SceneMode::applyCarriedObservers() {
    if (carried_.empty() || !model_) return;
    const int dim = model_->dimension;
    const double h = dim == 3 ? model_->phi3.grid.minSpacing() : model_->phi2.grid.minSpacing();
    std::string dropped;
    std::size_t droppedCount = 0;
    for (std::size_t k = 0; k < carried_.size(); ++k) {
        const glm::dvec3& p = carried_[k];
        try {
            if (dim == 3) checkObserver<3>(model_->phi3, p);
            else checkObserver<2>(model_->phi2, glm::dvec2(p));
            others_.push_back(p);
        } catch (const InputError& e) {
            // "observer 3 (x, y, z) is inside an occluder (phi = ... < 0)": numbered as the panel's
            // list was before (the current one is 1).
            std::string why = e.reason;
            if (const std::size_t cut = why.find("; move it"); cut != std::string::npos) why.erase(cut);
            if (why.rfind("observer ", 0) == 0) why.erase(0, 9);
            dropped += (droppedCount ? "; " : "") + ("observer " + std::to_string(k + 2) + " " + why);
            ++droppedCount;
        }
    }
    const std::size_t total = carried_.size();
    carried_.clear();
    if (droppedCount > 0)
        observerStatus_ = common::format("Resolve at h = %.4g: kept %zu of %zu other observers; dropped %s", h, total - droppedCount,
                                 total, dropped.c_str());
    if (!others_.empty()) othersChanged();
}

void SceneMode::selectObserver(int k) {
    if (k < 0 || k >= int(others_.size())) return;
    std::swap(observer_, others_[std::size_t(k)]);
    marker_->setPosition(observer_);
    othersChanged();
}

void SceneMode::removeObserver(int k) {
    if (k < 0 || k >= int(others_.size())) return;
    others_.erase(others_.begin() + k);
    othersChanged();
}

bool SceneMode::removeCurrentObserver() {
    if (others_.empty()) return false;
    observer_ = others_.front();
    others_.erase(others_.begin());
    marker_->setPosition(observer_);
    othersChanged();
    return true;
}

void SceneMode::othersChanged() {
    marker_->setOthers(others_);
    if (!others_.empty() && !observersLayer_) {  // the layer exists once there are several observers
        observersLayer_ = &layers_.insertBefore<render::CumulativeFieldLayer>(layers_.findKey("observer"),
                                                                              observersStyle());
        observersLayer_->options.alpha = 0.85f;
    }
    post();
}

void SceneMode::uploadObserverClasses(const FrameResult& f) {
    if (!observersLayer_ || !model_) return;
    const SceneModel& m = *model_;
    const std::size_t k = std::size_t(f.observers);
    if (f.dimension == 2) {
        const Field2& count = f.seenCount2;
        if (count.values.empty() || m.phi2.values.size() != count.values.size()) return observersLayer_->clear();
        observersLayer_->setGridClasses(count.grid, [&](std::size_t i) { return observerClass(count[i], m.phi2[i], k); });
        return;
    }
    // 3D: the grid plane nearest to the psi slice, drawn in the slice's plane (as the trajectory's
    // cumulative layer).
    const Field3& count = f.seenCount3;
    if (count.values.empty() || !slice_ || m.phi3.values.size() != count.values.size())
        return observersLayer_->clear();
    observersAxis_ = slice_->options.axis;
    observersFraction_ = slice_->options.fraction;
    observersLayer_->setSliceClasses(count.grid, std::clamp(slice_->options.axis, 0, 2),
                                     std::clamp(slice_->options.fraction, 0.0f, 1.0f), glm::vec3(m.scene.domainMin),
                                     glm::vec3(m.scene.domainMax),
                                     [&](std::size_t idx) { return observerClass(count[idx], m.phi3[idx], k); });
}

// ---- view --------------------------------------------------------------------------------------

void SceneMode::homeView(render::CameraState& camera, glm::ivec2 viewport) const {
    if (!model_) return;
    viewport = glm::max(viewport, glm::ivec2(1));
    const Scene& s = model_->scene;
    if (model_->dimension == 3) {
        OrbitCamera c;
        c.yaw = -2.25;
        c.pitch = 0.62;
        fitBoxTightly(c, s.domainMin, s.domainMax, double(viewport.x) / double(viewport.y));
        camera.orbit = c;
    } else {
        // Leave room for the colour bar at the right edge (the view stays centred).
        glm::ivec2 room(std::max(viewport.x - 220, viewport.x / 2), viewport.y);
        camera.planar.fit(glm::dvec2(s.domainMin), glm::dvec2(s.domainMax), room);
    }
}

void SceneMode::fitView(render::CameraState& camera, glm::ivec2 viewport) const {
    if (!model_) return;
    if (model_->dimension != 3) {
        homeView(camera, viewport);
        return;
    }
    viewport = glm::max(viewport, glm::ivec2(1));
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
        lo = model_->scene.domainMin;
        hi = model_->scene.domainMax;
    }
    fitBoxTightly(camera.orbit, lo, hi, double(viewport.x) / double(viewport.y));
}

void SceneMode::fillInput(InputContext& c) {
    c.dimension = dimension_;
    c.observer = observer_;
    c.observerRadius = marker_->radius();
    c.discRadiusPixels = render::ObserverMarkerLayer::kDiscRadiusPixels;
    c.model = model_.get();
    c.dragMode = dragMode_;
    c.otherObservers = others_;
    c.selectObserver = [this](int k) { selectObserver(k); };
}

render::ViewSetup SceneMode::viewSetup(const render::RenderSettings& s) const {
    render::ViewSetup v;
    v.planar = dimension_ == 2;
    v.psi = &psi_;
    v.phi = &phi_;
    const bool showsPhi = field_ && field_->options.mode == 1;
    const glm::vec2 mm = result_ && !showsPhi ? psiMinMax_ : phiMinMax_;
    v.range = s.autoRange || !(s.range.y > s.range.x) ? render::autoColorRange(mm, s.colormap) : s.range;
    return v;
}

// ---- panel -------------------------------------------------------------------------------------

void SceneMode::drawPanel(ModeRequests& requests) {
    const SceneModel* m = model_.get();
    if (!m) return;
    const int dim = m->dimension;
    if (ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) {
        const Scene& s = m->scene;
        ImGui::TextWrapped("%s", s.source.c_str());
        if (!s.description.empty()) wrappedColored(kDimColor, s.description);
        if (dim == 3)
            ImGui::Text("3D, %d x %d x %d nodes, h = %.4g", m->phi3.grid.n.x, m->phi3.grid.n.y, m->phi3.grid.n.z,
                        m->phi3.grid.minSpacing());
        else
            ImGui::Text("2D, %d x %d nodes, h = %.4g", m->phi2.grid.n.x, m->phi2.grid.n.y, m->phi2.grid.minSpacing());
        ImGui::Text("%zu occluders", s.occluderCount());
        if (!s.rays.straight()) {
            // engine/pipeline.h: psi by the bending-ray sweep; §3's contours are laws of straight rays.
            if (s.rays.type == RayField::Type::Arc)
                ImGui::Text("rays: arcs of curvature %.4g", s.rays.curvature);
            else
                ImGui::Text("rays: index n0 = %.4g, |grad n| = %.4g", s.rays.n0, glm::length(s.rays.gradient));
            wrappedColored(kDimColor, "bent rays: psi by the bending-ray sweep; horizons, terminators and "
                                      "several observers are for straight rays (off)");
        }
        if (s.occluders3.grouping.enabled() || s.occluders2.grouping.enabled())
            ImGui::Text("grouped by scale S = %.4g (paper, section 2.5)",
                        dim == 3 ? s.occluders3.grouping.scale : s.occluders2.grouping.scale);
        if (dim == 3)
            ImGui::Text("mesh: %zu occluder, %zu shadow triangles", occluders_->triangleCount(), shadow_->triangleCount());
        ImGui::Text("scene built in %.0f ms", m->buildMs);
        ImGui::SetNextItemWidth(-80.0f);
        if (dim == 3) ImGui::InputInt3("##res", &resolutionEdit_.x);
        else ImGui::InputInt2("##res", &resolutionEdit_.x);
        ImGui::SameLine();
        if (ImGui::Button("Resolve")) {
            requests.replaceWith = resolved(resolutionEdit_);  // the other observers kept where still valid
            requests.keepCamera = true;
        }
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("Rebuild the scene on this grid (nodes per axis); the other observers are kept where "
                              "they are still in free space");
    }
    if (ImGui::CollapsingHeader("Observer", ImGuiTreeNodeFlags_DefaultOpen)) {
        if (!editingObserver_)
            for (int a = 0; a < 3; ++a) observerEdit_[a] = float(observer_[a]);
        if (dim == 3) ImGui::InputFloat3("x_o", observerEdit_, "%.4f");
        else ImGui::InputFloat2("x_o", observerEdit_, "%.4f");
        editingObserver_ = ImGui::IsItemActive();
        if (ImGui::IsItemDeactivatedAfterEdit())
            moveObserver(glm::dvec3(observerEdit_[0], observerEdit_[1], dim == 3 ? observerEdit_[2] : 0.0f));
        if (dim == 3) {
            ImGui::TextUnformatted("drag:");
            ImGui::SameLine();
            if (ImGui::RadioButton("facing camera", dragMode_ == DragMode::CameraPlane)) dragMode_ = DragMode::CameraPlane;
            ImGui::SameLine();
            if (ImGui::RadioButton("along surface", dragMode_ == DragMode::Surface)) dragMode_ = DragMode::Surface;
        }
        if (stale()) solvingProgress(solvingMs(), expectedMs());
        if (!observerStatus_.empty()) wrappedColored(kWarnColor, observerStatus_);
        if (!engineError_.empty()) wrappedColored(kErrorColor, engineError_);
        wrappedColored(kDimColor, dim == 3 ? "drag the green sphere; arrows/WASD move, PgUp/PgDn height, shift x10"
                                           : "drag the green disc; arrows/WASD move, shift x10");
        // Several observers: the list (current first), add / select / remove, and what they see.
        const int decimals = decimalsForSpacing(dim == 3 ? m->phi3.grid.minSpacing() : m->phi2.grid.minSpacing());
        if (ImGui::Button("add observer")) addObserverNearby();
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Another observer in free space near the current one (Insert)");
        if (!others_.empty()) {
            ImGui::SameLine();
            if (ImGui::Button("remove current")) removeCurrentObserver();
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("Drop the current observer; the next one becomes current (Delete)");
            ImGui::Text("%d observers; 1 (current): %s", observerCount(), formatPoint(observer_, dim, decimals).c_str());
            int remove = -1, select = -1;
            for (std::size_t k = 0; k < others_.size(); ++k) {
                ImGui::PushID(int(k));
                if (ImGui::SmallButton("x")) remove = int(k);
                if (ImGui::IsItemHovered()) ImGui::SetTooltip("remove this observer");
                ImGui::SameLine();
                if (ImGui::SmallButton("select")) select = int(k);
                ImGui::SameLine();
                ImGui::Text("%zu: %s", k + 2, formatPoint(others_[k], dim, decimals).c_str());
                ImGui::PopID();
            }
            if (remove >= 0) removeObserver(remove);
            else if (select >= 0) selectObserver(select);
            if (result_ && result_->frame.observers > 1) {
                const MultiObserverStats& ms = result_->frame.multi;
                ImGui::Text("seen by all %.1f %%, any %.1f %%, none %.1f %%", 100.0 * ms.fractionAll,
                            100.0 * ms.fractionAny, 100.0 * ms.fractionNone);
                if (ImGui::IsItemHovered())
                    ImGui::SetTooltip("Of the grid's nodes: seen by every observer, by at least one, by none");
                ImGui::Text("%d sweeps: %.1f ms", result_->frame.observers,
                            result_->frame.timings.solveMs + result_->frame.timings.observersMs);
            }
            wrappedColored(kDimColor, "click a marker to make it current and drag it");
        }
    }
    if (ImGui::CollapsingHeader("Visibility", ImGuiTreeNodeFlags_DefaultOpen)) {
        int method = options_.request.method == VisibilityMethod::Pde ? 1 : 0;
        if (ImGui::Combo("method", &method, "sweep (Alg. 2.1)\0pde (Alg. 2.4)\0\0")) {
            options_.request.method = method == 1 ? VisibilityMethod::Pde : VisibilityMethod::Sweep;
            post();
        }
        if (result_) ImGui::Text("hidden: %.1f %% of the nodes (psi < 0)", 100.0 * result_->frame.hiddenFraction);
        if (result_ && result_->frame.haveContours) {
            const FrameResult& f = result_->frame;
            const char* unit = dim == 3 ? "curves" : "points";
            auto counts = [unit](const char* what, const auto& list) {
                std::size_t visible = 0;
                for (const auto& c : list) visible += c.visible ? 1u : 0u;
                ImGui::Text("%s: %zu %s (%zu visible)", what, list.size(), unit, visible);
            };
            if (dim == 3) {
                counts("horizons", f.contours3.horizons);
                counts("terminators", f.contours3.terminators);
            } else {
                counts("horizons", f.contours2.horizons);
                counts("terminators", f.contours2.terminators);
            }
            ImGui::Text("contours: %.1f ms", f.timings.horizonsMs);
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("hbar (eq. 3.1), phi~, the sweep of phi~ and the extraction, beyond the solve of psi");
        }
        float ortho = float(options_.request.orthogonalizeCells);
        ImGui::SetNextItemWidth(120.0f);
        if (ImGui::SliderFloat("orthogonalise", &ortho, 0.0f, 6.0f, ortho > 0.0f ? "%.1f cells" : "off")) {
            options_.request.orthogonalizeCells = double(ortho);
            post();
        }
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("Pseudo-time of §3.1.2: evolve psi~ so that {psi~ = 0} meets the occluders at right\n"
                              "angles within this many cells of the terminators (0: off)");
    }
    dynamics_->drawPanel(result_ ? &result_->frame : nullptr, dim);
}

}  // namespace vantage::gui
