#include "app/gui/scene_dynamics.h"

#include "app/gui/panel_widgets.h"
#include "app/gui/viewer.h"
#include "engine/emergence.h"
#include "engine/error.h"
#include "engine/format.h"

#include <imgui.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <variant>

namespace vantage::gui {

namespace {

// Where an occluder's label goes: above a ball's centre / a box's top centre (2D: the centre).
template <int D>
glm::dvec3 anchorOf(const Primitive<D>& prim) {
    glm::dvec3 a(0.0);
    std::visit(
        [&](const auto& s) {
            using S = std::decay_t<decltype(s)>;
            if constexpr (std::is_same_v<S, Ball<D>>) {
                for (int i = 0; i < D; ++i) a[i] = s.center[i];
                if (D == 3) a.z += s.radius;
            } else {
                for (int i = 0; i < D; ++i) a[i] = 0.5 * (s.min[i] + s.max[i]);
                if (D == 3) a.z = s.max[D - 1];
            }
        },
        prim);
    return a;
}

std::string cellsText(double cells) {
    if (cells < 0.0) return "not measured";
    if (!std::isfinite(cells)) return "a contour missing";
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.2f cells", cells);
    return buf;
}

template <int D>
void estimate(const EmergenceJob& job, EmergenceResult& out) {
    using Vec = typename Grid<D>::Vec;
    EmergenceOptions o;
    o.lookAhead = kEmergenceLookAheadS;
    o.steps = kEmergenceSteps;
    o.samplesPerOccluder = kEmergenceSamples;
    o.threads = 1;  // beside the frames' solves, not in their way
    for (const Emergence<D>& e :
         estimateEmergence<D>(job.model->scene.occluders<D>(), Vec(job.observer), Vec(job.velocity), job.t0, o)) {
        EmergenceEstimate x;
        x.occluder = e.occluder;
        x.time = e.time;
        x.firstOrderTime = e.firstOrderTime;
        for (int a = 0; a < D; ++a) x.point[a] = e.point[a];
        out.estimates.push_back(x);
    }
}

}  // namespace

EmergenceResult estimateEmergenceFor(const EmergenceJob& job) {
    EmergenceResult out;
    const auto t0 = SteadyClock::now();
    if (job.model->dimension == 2) estimate<2>(job, out);
    else estimate<3>(job, out);
    out.velocity = job.velocity;
    out.t0 = job.t0;
    out.ms = msSince(t0);
    return out;
}

SceneDynamics::SceneDynamics(render::LayerStack& stack, bool planar, std::function<void()> wake)
    : layers_(stack, planar),
      worker_(std::make_unique<LatestWinsWorker<EmergenceJob, EmergenceResult>>(
          1, std::vector<int>{},
          [](int, EmergenceJob& job, EmergenceResult& out) {
              out = estimateEmergenceFor(job);
              return true;
          },
          std::move(wake))) {}

SceneDynamics::~SceneDynamics() = default;

double SceneDynamics::now() const {
    if (fixedTime_) return *fixedTime_;
    return std::chrono::duration<double>(SteadyClock::now() - start_).count();
}

void SceneDynamics::observerMoved(const glm::dvec3& p) {
    const double t = now();
    if (haveMove_ && t > lastMoveT_) {
        const glm::dvec3 v = (p - lastPos_) / (t - lastMoveT_);
        // The previous estimate counts half, unless the observer had stopped.
        velocity_ = glm::length(velocity_) > 0.0 && t - lastMoveT_ < kStillAfterS ? 0.5 * (velocity_ + v) : v;
    }
    haveMove_ = true;
    lastPos_ = p;
    lastMoveT_ = t;
}

void SceneDynamics::fillRequest(FrameRequest& r) const {
    r.advect = advect;
    r.time = now();
    r.staticOverlay = advect && layers_.staticContours->visible;
    r.reseedEmergence = reseedEmergence_;
    r.track.autoStatic = autoStatic;
}

void SceneDynamics::posted(const std::shared_ptr<const SceneModel>& model, const glm::dvec3& observer) {
    reseedEmergence_ = false;  // asked of this frame (fillRequest)
    if (!layers_.emergence->visible || !model) return;
    const double speed = glm::length(velocity_);
    if (!(speed > 0.0)) return;
    const double t = now();
    if (t - askedAt_ < kEmergenceEveryS) return;
    const double askedSpeed = glm::length(askedVelocity_);
    const bool changed = !asked_ || glm::length(velocity_ - askedVelocity_) > 0.25 * std::max(askedSpeed, 1e-12);
    if (!changed) return;
    askedId_ = worker_->post(0, EmergenceJob{model, observer, velocity_, t});
    askedVelocity_ = velocity_;
    askedAt_ = t;
    asked_ = true;
}

bool SceneDynamics::waitEmergence(std::chrono::milliseconds timeout) {
    if (askedId_ == 0 || worker_->done(0, askedId_)) {
        if (auto o = worker_->take(0)) applyEmergence(*o);
        return true;
    }
    auto o = worker_->wait(0, askedId_, timeout);
    if (!o) return false;
    applyEmergence(*o);
    return true;
}

void SceneDynamics::applyEmergence(const LatestWinsWorker<EmergenceJob, EmergenceResult>::Outcome& o) {
    ++estimatesApplied_;
    if (!o.result) {  // e.g. an observer in a thin gap: the labels go, the error is shown
        emergence_.clear();
        emergenceError_ = o.error;
        return;
    }
    emergence_ = o.result->estimates;
    emerged_.assign(emergence_.size(), false);
    emergenceVelocity_ = o.result->velocity;
    emergenceMs_ = o.result->ms;
    emergenceError_.clear();
}

void SceneDynamics::upload(const FrameResult& f, double cell, double ring) {
    if (!f.haveContours) {
        layers_.clear();
        return;
    }
    if (f.dimension == 3) layers_.uploadVelocities(f.contours3, f.velocities3, cell);
    else layers_.uploadVelocities(f.contours2, f.velocities2, cell, 2.5 * ring);
    if (f.haveStatic) {
        if (f.dimension == 3) layers_.uploadStatic(f.staticContours3);
        else layers_.uploadStatic(f.staticContours2, 1.6 * ring);
    } else {
        layers_.staticContours->upload({});
    }
    if (f.advected && f.track.reseeded && f.reseedCause != "start") {
        char buf[160];
        const double drift = std::max(f.track.driftHorizonCells, f.track.driftTerminatorCells);
        if (drift >= 0.0 && !std::isfinite(drift))
            std::snprintf(buf, sizeof buf, "contours re-initialised (%s: a contour was missing)", f.reseedCause.c_str());
        else if (drift >= 0.0)
            std::snprintf(buf, sizeof buf, "contours re-initialised (%s, drift %.2f cells)", f.reseedCause.c_str(), drift);
        else
            std::snprintf(buf, sizeof buf, "contours re-initialised (%s)", f.reseedCause.c_str());
        note_ = buf;
        noteAt_ = SteadyClock::now();
    }
}

void SceneDynamics::tick(const Scene& scene) {
    if (auto o = worker_->take(0)) applyEmergence(*o);
    const double t = now();
    if (haveMove_ && t - lastMoveT_ >= kStillAfterS) velocity_ = glm::dvec3(0.0);
    if (!(glm::length(velocity_) > 0.0)) {
        emergence_.clear();  // still: nothing is predicted
        asked_ = false;
    }
    std::vector<render::LabelsLayer::Label> labels;
    for (std::size_t i = 0; i < emergence_.size(); ++i) {
        const EmergenceEstimate& e = emergence_[i];
        if (!std::isfinite(e.time) || e.occluder < 0) continue;
        const double left = e.time - t;
        if (left <= 0.0 && i < emerged_.size() && !emerged_[i]) {
            emerged_[i] = true;
            reseedEmergence_ = true;  // §3.6: the next frame starts from the static answer
        }
        if (left < -0.5) continue;  // emerged (the next estimate will say what is still hidden)
        glm::dvec3 at(0.0);
        if (scene.dimension == 3) {
            const auto& prims = scene.occluders<3>().primitives;
            if (std::size_t(e.occluder) >= prims.size()) continue;
            at = anchorOf<3>(prims[std::size_t(e.occluder)]);
        } else {
            const auto& prims = scene.occluders<2>().primitives;
            if (std::size_t(e.occluder) >= prims.size()) continue;
            at = anchorOf<2>(prims[std::size_t(e.occluder)]);
        }
        char buf[64];
        if (left > 0.05) std::snprintf(buf, sizeof buf, "emerges in %.1f s", left);
        else std::snprintf(buf, sizeof buf, "emerging");
        labels.push_back({buf, at, true, glm::vec4(1.0f, 0.93f, 0.55f, 1.0f)});
    }
    layers_.emergence->set(std::move(labels));
    std::vector<render::LabelsLayer::Label> notes;
    if (!note_.empty() && std::chrono::duration<double>(SteadyClock::now() - noteAt_).count() < kNoteS)
        notes.push_back({note_, glm::dvec3(0.0), false, glm::vec4(1.0f, 0.8f, 0.35f, 1.0f)});
    layers_.notes->set(std::move(notes));
}

void SceneDynamics::drawPanel(const FrameResult* f, int dimension) {
    if (!ImGui::CollapsingHeader("Dynamics", ImGuiTreeNodeFlags_DefaultOpen)) return;
    ImGui::Checkbox("advect the contours", &advect);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("While the observer moves, move the horizons and terminators by their motion laws\n"
                          "(eq. 3.3 / 3.4, 3.6; WENO5 + TVD RK3 on narrow bands, §3.4) instead of recomputing\n"
                          "them; re-initialised from the static answer when they drift or jump");
    ImGui::Checkbox("recompute while cheaper", &autoStatic);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("When the tracker's drift check finds the advected frames costlier than the static\n"
                          "solve, recompute the contours for a while, then advect again (TrackOptions::autoStatic)");
    const double speed = glm::length(velocity_);
    ImGui::Text("drag velocity: %.3g per s", speed);
    if (!f || !f->haveContours) {
        wrappedColored(kDimColor, "no contour layer shown: nothing to advect");
        return;
    }
    if (!f->advected) {
        wrappedColored(kDimColor, "contours recomputed every frame (advection off)");
        return;
    }
    const TrackStats& st = f->track;
    if (st.reseeded) ImGui::Text("frame %d: re-seeded (%s)", st.frame, f->reseedCause.c_str());
    else if (st.staticMode && st.staticOutrun)
        ImGui::Text("frame %d: recomputed (shadows too fast to advect)", st.frame);
    else if (st.staticMode) ImGui::Text("frame %d: recomputed (cheaper than advecting)", st.frame);
    else ImGui::Text("frame %d: advected, %d sub-steps", st.frame, st.substeps);
    if (st.advectedFrameMs >= 0.0 && st.staticFrameMs >= 0.0)
        ImGui::TextColored(kDimColor, "  last check: advected %.1f ms / frame, static %.1f ms", st.advectedFrameMs,
                           st.staticFrameMs);
    ImGui::Text("drift: horizons %s", cellsText(st.driftHorizonCells).c_str());
    ImGui::Text("       terminators %s", cellsText(st.driftTerminatorCells).c_str());
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("Distance of the advected contours from the static ones (Hausdorff, grid cells),\n"
                          "measured by the tracker; re-seeded past the tolerance");
    if (f->haveStatic) ImGui::Text("static overlay vs advected: %s", cellsText(f->staticDriftCells).c_str());
    ImGui::Text("re-initialisations: %d", f->reseedCount);
    if (f->haveLastReseed)
        ImGui::Text("  last: %s, frame %d (t = %.2f s)", f->lastReseedCause.c_str(), f->lastReseed.frame, f->lastReseed.t);
    const FrameTimings& tm = f->timings;
    ImGui::Text("advect %.1f ms, sweep %.1f ms, rest %.1f ms", tm.advectMs, tm.solveMs, tm.horizonsMs);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("advection of hbar and psi~ and the generator field; the sweep of phi (psi);\n"
                          "extraction, drift checks, re-seeds and {psi~ = 0}");
    if (f->haveStatic) ImGui::Text("static overlay solve %.1f ms", tm.staticMs);
    if (st.singularHorizon + st.singularTerminator > 0)
        ImGui::TextColored(kDimColor, "singular band nodes: %zu horizon, %zu terminator", st.singularHorizon,
                           st.singularTerminator);
    if (!emergenceError_.empty()) wrappedColored(kWarnColor, "emergence: " + emergenceError_);
    if (speed > 0.0 && !emergence_.empty()) {
        int shown = 0;
        for (const EmergenceEstimate& e : emergence_) {
            if (!std::isfinite(e.time)) continue;
            if (shown++ == 6) {
                ImGui::TextColored(kDimColor, "  ...");
                break;
            }
            ImGui::Text("occluder %d emerges in %.1f s (first order %.1f s)", e.occluder, e.time - now(),
                        std::isfinite(e.firstOrderTime) ? e.firstOrderTime - now() : -1.0);
        }
        ImGui::TextColored(kDimColor, "%zu hidden occluders, %d emerge within %.0f s (%.0f ms)", emergence_.size(),
                           shown, kEmergenceLookAheadS, emergenceMs_);
    }
    (void)dimension;
}

void runObserverPath(Viewer& viewer, const glm::dvec3& a, const glm::dvec3& b, int frames) {
    SceneMode* mode = viewer.sceneMode();
    if (!mode) throw InputError("--observer-path: only for scenes (not rasters)");
    SceneDynamics& d = mode->dynamics();
    for (int k = 0; k <= frames; ++k) {
        const glm::dvec3 p = a + (b - a) * (double(k) / double(std::max(frames, 1)));
        d.setFixedTime(double(k) / 60.0);
        if (!viewer.tryMoveObserver(p))
            throw InputError("--observer-path: frame " + std::to_string(k) + ": " + viewer.observerStatus());
        if (!viewer.waitIdle()) throw InputError("--observer-path: frame " + std::to_string(k) + " timed out");
        if (!mode->engineError().empty())
            throw InputError("--observer-path: frame " + std::to_string(k) + ": " + mode->engineError());
        viewer.frame({}, true);
    }
    d.waitEmergence(std::chrono::seconds(60));  // the picture shows the last estimate asked for
}

}  // namespace vantage::gui
