// The scene mode: analytic occluders on a grid (a scene file, the built-in city or 2D scene), the
// visibility psi solved for the observer on the mode's worker (scene_jobs.h) whenever it moves,
// and its layers (scene_layers.h, marker_layer.h). See view_mode.h for the interface.
//
// The UI thread posts the current observer (latest request wins), keeps drawing the last
// completed frame, uploads a new one when it is ready and shows "solving..." while the picture
// is older than the observer, so a slow solve never freezes the window.
//
// Several observers (engine/multi_observer.h): the panel's "Add observer" (or Insert) places
// another one in free space near the current one; a press on any marker makes it the current
// one (its psi is the slice's, its contours the contour layers') and drags it; "remove" in the
// panel's list (or Delete) drops one. With more than one, every frame also sweeps the others
// (FrameRequest::otherObservers: K observers, K sweeps) and the layer "observers {seen by all /
// by none}" colours the nodes every observer sees and those none sees (on the psi slice in 3D,
// over the domain in 2D). With one observer nothing of this is there.
//
// They come from the command line too (`gui/render SCENE --observers FILE`: the file's first
// point is the scene's observer, the rest addObservers once the grid is loaded), and they survive
// the panel's "Resolve" (resolved(): the grid rebuilt): the new mode keeps every other observer
// still in the domain and in free space on the new grid, and says in observerStatus() which it
// dropped and why.
#pragma once

#include "app/gui/scene_dynamics.h"
#include "app/gui/scene_jobs.h"
#include "app/gui/view_mode.h"
#include "app/gui/worker_mode.h"
#include "app/render/contour_layers.h"
#include "app/render/cumulative_layers.h"
#include "app/render/field_texture.h"
#include "app/render/marker_layer.h"
#include "app/render/scene_layers.h"

#include <glm/glm.hpp>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vantage::gui {

// The built-in city runs in the viewer at h = 1/96 (97 x 97 x 49 nodes) unless --resolution says
// otherwise: the finest grid whose per-frame solve + meshing stays within the interactive budget
// on a 2-core machine (docs/app.md).
inline constexpr glm::ivec3 kViewerCityResolution{97, 97, 49};
Scene viewerDefaultScene();

// Largest grid the interactive viewer accepts (the engine keeps several float fields per node,
// the GPU a copy of psi).
inline constexpr std::size_t kMaxInteractiveNodes = std::size_t(1) << 25;

struct SceneModeOptions {
    FrameRequest request;           // method, threads
    bool fullShadowDetail = false;  // mesh the shadow boundary on the full grid (pictures)
};

class SceneMode : public WorkerMode<SceneJob, SceneJobResult> {
public:
    // Starts building the scene (a grid over kMaxInteractiveNodes fails at once, with loadError).
    // wake: called on the worker thread when a result is ready (glfwPostEmptyEvent).
    SceneMode(Scene scene, const SceneModeOptions& options, ModeHost host, std::function<void()> wake);
    ~SceneMode() override;

    std::string_view kind() const override { return "scene"; }
    bool ready() const override { return model_ && result_; }
    void post() override;

    glm::dvec3 observer() const override { return observer_; }
    bool moveObserver(const glm::dvec3& p) override;
    bool key(int glfwKey, bool shift) override;

    // ---- several observers ----
    // The observers besides the current one (in the order they were added).
    const std::vector<glm::dvec3>& otherObservers() const { return others_; }
    int observerCount() const { return 1 + int(others_.size()); }
    // Adds an observer at p (false, with observerStatus() saying why, when p is outside the
    // domain or inside an occluder).
    bool addObserver(const glm::dvec3& p);
    // Adds one in free space near the current observer (a few cells away; false if none found).
    bool addObserverNearby();
    // Adds several at once (`--observers FILE`: origins[i] = "FILE:LINE" of points[i]), each
    // checked against the sampled phi: InputError "<origin>: observer ... is inside an occluder
    // ..." for the first that cannot be one, and then none is added. Needs the model (ready()).
    void addObservers(const std::vector<glm::dvec3>& points, const std::vector<std::string>& origins);
    // Makes other observer k the current one (the current one takes its place in the list).
    void selectObserver(int k);
    void removeObserver(int k);  // drops other observer k
    bool removeCurrentObserver();  // the first other one becomes current; false with one observer
    render::CumulativeFieldLayer* observersLayer() { return observersLayer_; }  // null until added
    // The scene on another grid (the panel's "Resolve"; nodes per axis, 2D: z ignored), a new mode
    // to open in this one's place: the same scene, method and current observer, and the other
    // observers, which it checks against its own phi once loaded (those outside the domain or in
    // an occluder there are dropped, named in its observerStatus()). Null before the model is loaded.
    std::unique_ptr<SceneMode> resolved(glm::ivec3 resolution) const;

    void homeView(render::CameraState& camera, glm::ivec2 viewport) const override;
    void fitView(render::CameraState& camera, glm::ivec2 viewport) const override;
    void fillInput(InputContext& ctx) override;
    render::LayerStack& layers() override { return layers_; }
    render::ViewSetup viewSetup(const render::RenderSettings& settings) const override;
    bool usesColormap() const override { return true; }
    void drawPanel(ModeRequests& requests) override;

    // ---- the scene's own (the command line, the benchmark, tests) ----
    const SceneModel* model() const { return model_.get(); }
    const FrameResult* result() const { return result_ ? &result_->frame : nullptr; }
    int dimension() const { return dimension_; }
    FrameRequest& request() { return options_.request; }
    void setFullShadowDetail(bool full);
    const render::OccludersLayer* occluders() const { return occluders_; }
    const render::ShadowBoundaryLayer* shadowBoundary() const { return shadow_; }
    render::ContourLayers& contourLayers() { return *contourLayers_; }
    render::ShadowBoundaryLayer* shadowTilde() { return shadowTilde_; }      // 3D
    render::SegmentsLayer* shadowTildeLines() { return shadowTildeLines_; }  // 2D
    render::PsiSliceLayer* slice() { return slice_; }
    SceneDynamics& dynamics() { return *dynamics_; }  // advection, velocity arrows, emergence (§3.2-3.6)

private:
    void apply(const Outcome& o, FrameSample& sample) override;
    void poll(FrameSample& sample) override;
    void applyModel(const SceneJobResult& r);
    void upload(const FrameResult& f, FrameSample& sample);
    FrameRequest frameRequest() const;
    void othersChanged();                          // markers, layer, a new frame
    void applyCarriedObservers();                  // the others kept through resolved()
    void uploadObserverClasses(const FrameResult& f);  // the seen-by-all / none layer

    int dimension_ = 3;
    SceneModeOptions options_;
    std::shared_ptr<const SceneModel> model_;
    std::shared_ptr<const SceneJobResult> result_;
    glm::dvec3 observer_{0.0};
    std::function<void()> wake_;
    FrameRequest posted_;  // the last request sent
    float observerEdit_[3] = {0.0f, 0.0f, 0.0f};
    bool editingObserver_ = false;
    glm::ivec3 resolutionEdit_{0};
    DragMode dragMode_ = DragMode::CameraPlane;

    // GPU side (UI thread): the fields the layers sample, and the layers.
    render::FieldTexture psi_, phi_;
    glm::vec2 psiMinMax_{-1.0f, 1.0f}, phiMinMax_{-1.0f, 1.0f};
    render::LayerStack layers_;
    render::OccludersLayer* occluders_ = nullptr;
    render::PsiSliceLayer* slice_ = nullptr;
    render::ShadowBoundaryLayer* shadow_ = nullptr;
    render::SegmentsLayer* box_ = nullptr;
    render::Field2DViewLayer* field_ = nullptr;
    render::SegmentsLayer* outlines_ = nullptr;
    render::SegmentsLayer* contours_ = nullptr;
    render::ObserverMarkerLayer* marker_ = nullptr;
    std::unique_ptr<render::ContourLayers> contourLayers_;  // horizons, terminators (§3.1)
    render::ShadowBoundaryLayer* shadowTilde_ = nullptr;    // 3D {psi~ = 0}
    render::SegmentsLayer* shadowTildeLines_ = nullptr;     // 2D {psi~ = 0}
    std::unique_ptr<SceneDynamics> dynamics_;               // issue #10: advected contours and their layers
    std::vector<glm::dvec3> others_;                        // issue #11: the other observers
    std::vector<glm::dvec3> carried_;                       // others of the mode resolved() from, until loaded
    render::CumulativeFieldLayer* observersLayer_ = nullptr;  // seen by all / by none (with others)
    int observersAxis_ = -1;                                // the slice its classes were cut at
    float observersFraction_ = -1.0f;
};

}  // namespace vantage::gui
