// The scene mode's side of the contours' dynamics (paper §3.2-3.6, issue #10): while the user
// drags the observer, the horizons and terminators are advected from frame to frame by their
// motion laws (FrameRequest::advect, engine/pipeline.h) instead of recomputed.
//
//   the frame clock  each request carries the time of the observer's move (seconds on the steady
//                    clock since the mode started, or a fixed time set by `render
//                    --observer-path`), so the engine's tracker sees the drag's real velocity;
//   drag velocity    from consecutive accepted moves ((p - p_prev) / (t - t_prev), averaged with
//                    the previous estimate); zero once the observer has been still for
//                    kStillAfterS (the emergence labels then go away);
//   emergence        the hidden occluders' predicted emergence times (engine/emergence.h) on a
//                    worker of their own (one thread, latest request wins, so a slow estimate
//                    never delays a frame), asked for when the velocity has changed by more than
//                    a quarter (or turned) since the last estimate, at most every
//                    kEmergenceEveryS, and shown as a countdown next to each occluder; when a
//                    predicted time passes, the next frame re-seeds the advected contours
//                    (FrameRequest::reseedEmergence: advection cannot create the contours of a
//                    body that had none, §3.6);
//   layers           dynamics_layers.h: velocity arrows, the static contours (the engine solves
//                    them only while their layer is shown), the emergence labels, the re-seed
//                    notes (kNoteS on screen);
//   panel            the "Dynamics" section: advection on/off, this frame (advected or re-seeded
//                    and why, sub-steps, the drift in cells), the re-initialisations (count, the
//                    last one's cause), the drift from the static overlay, the velocity, timings,
//                    the emergence list.
#pragma once

#include "app/gui/latest_wins_worker.h"
#include "app/render/dynamics_layers.h"
#include "engine/pipeline.h"
#include "engine/timing.h"

#include <glm/glm.hpp>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vantage::gui {

class Viewer;

inline constexpr double kStillAfterS = 0.3;       // no move for this long: the velocity is zero
inline constexpr double kEmergenceEveryS = 0.25;  // at most one estimate per this long
inline constexpr double kNoteS = 2.0;             // a re-seed note stays this long

// One hidden occluder's predicted emergence (engine/emergence.h, Emergence<D> in world coordinates).
struct EmergenceEstimate {
    int occluder = -1;          // index into the scene's occluders (primitives)
    double time = 0.0;          // absolute (the frame clock); +inf: hidden up to the look-ahead
    double firstOrderTime = 0.0;
    glm::dvec3 point{0.0};      // the surface sample that emerges first
};

// The estimates' settings in the viewer.
inline constexpr double kEmergenceLookAheadS = 10.0;  // seconds ahead
inline constexpr int kEmergenceSamples = 128;         // surface samples per occluder
inline constexpr int kEmergenceSteps = 80;            // march steps over the look-ahead

struct EmergenceJob {
    std::shared_ptr<const SceneModel> model;
    glm::dvec3 observer{0.0}, velocity{0.0};  // world units per second
    double t0 = 0.0;
};
struct EmergenceResult {
    std::vector<EmergenceEstimate> estimates;  // one per occluder hidden at t0
    glm::dvec3 velocity{0.0};
    double t0 = 0.0, ms = 0.0;
};
// The estimates of a job (what the worker runs; public for tests). InputError as estimateEmergence.
EmergenceResult estimateEmergenceFor(const EmergenceJob& job);

class SceneDynamics {
public:
    // wake: called on the emergence worker's thread when an estimate is ready.
    SceneDynamics(render::LayerStack& stack, bool planar, std::function<void()> wake = {});
    ~SceneDynamics();

    bool advect = true;      // advect the contours (FrameRequest::advect) while they are shown
    bool autoStatic = true;  // ... but recompute them while that measures cheaper (TrackOptions::autoStatic)

    // The frame clock: seconds since the mode started, or the fixed time (render's path).
    double now() const;
    void setFixedTime(std::optional<double> t) { fixedTime_ = t; }

    // An accepted observer move to p (now()).
    void observerMoved(const glm::dvec3& p);
    glm::dvec3 velocity() const { return velocity_; }

    // The dynamics part of a frame request (advect, time, staticOverlay).
    void fillRequest(FrameRequest& r) const;
    // A frame was posted for `observer` on `model`: asks for an emergence estimate when due.
    void posted(const std::shared_ptr<const SceneModel>& model, const glm::dvec3& observer);
    // Blocks until the last estimate asked for has arrived (tests); true if none is in flight.
    bool waitEmergence(std::chrono::milliseconds timeout);

    // A frame result uploaded: the layers, the note. cell: the grid spacing; ring: the 2D rings' radius.
    void upload(const FrameResult& f, double cell, double ring);
    // Every UI frame: the still observer, the labels' countdown, the note's expiry. occluders:
    // where each label goes (the scene's primitives), 2D or 3D.
    void tick(const Scene& scene);

    void drawPanel(const FrameResult* f, int dimension);

    render::DynamicsLayers& layers() { return layers_; }
    const std::vector<EmergenceEstimate>& emergence() const { return emergence_; }
    int estimatesApplied() const { return estimatesApplied_; }

private:
    void applyEmergence(const LatestWinsWorker<EmergenceJob, EmergenceResult>::Outcome& o);
    render::DynamicsLayers layers_;
    std::unique_ptr<LatestWinsWorker<EmergenceJob, EmergenceResult>> worker_;
    std::uint64_t askedId_ = 0;
    SteadyClock::time_point start_ = SteadyClock::now();
    std::optional<double> fixedTime_;
    bool haveMove_ = false;
    glm::dvec3 lastPos_{0.0}, velocity_{0.0};
    double lastMoveT_ = 0.0;
    // emergence: what was asked, what came back
    glm::dvec3 askedVelocity_{0.0};
    double askedAt_ = -1e300;
    bool asked_ = false;
    std::vector<EmergenceEstimate> emergence_;
    std::vector<bool> emerged_;          // per estimate: its time has passed (the re-seed was asked)
    bool reseedEmergence_ = false;       // ask the next frame to re-seed (cause emergence)
    glm::dvec3 emergenceVelocity_{0.0};
    double emergenceMs_ = 0.0;
    std::string emergenceError_;
    int estimatesApplied_ = 0;
    // the re-seed note (real time, so a fixed clock does not keep it forever)
    std::string note_;
    SteadyClock::time_point noteAt_{};
};

// `render --observer-path A:B --frames N`: moves the observer from a to b over `frames` frames
// (frame k at a + k/N (b - a), time k/60 s), each solved (advected) and uploaded before the next,
// so the picture shows the advected contours after N frames (and the last emergence estimate). InputError naming the option for a
// position that is refused.
void runObserverPath(Viewer& viewer, const glm::dvec3& a, const glm::dvec3& b, int frames);

}  // namespace vantage::gui
