// Benchmarks of the advected contours (engine/tracking.h) against recomputing them (the static
// ContourSolver) on the same frames, in one run: the default city (the app's default scene, its
// own grid, the occluder mesh from buildSceneModel as the viewer passes it). The observer moves along a straight path, one frame per
// iteration (a drag at about 0.6 cells per frame). Issue #10: the frame, advection included,
// within 16 ms, and advection cheaper than recomputing.
//
//   build-bench/bin/bench_tracking
//
// Counters (ms, mean per frame): the stages of TrackStats; reseeds over the run; band sizes.
// Tracked: drift checked every frame for the horizons (its cost included), the terminators'
// full static check off (driftCheckEvery = 0), as the viewer runs it between checks.
#include "engine/advection.h"
#include "engine/contours.h"
#include "engine/default_scene.h"
#include "engine/pipeline.h"
#include "engine/tracking.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

using namespace vantage;

namespace {

constexpr long kPeriod = 40;  // frames out, then back

// 0.5 cells per frame, along the first of 64 headings (16 azimuths, 4 elevations) that stays a
// cell clear of the buildings for the whole path.
glm::dvec3 clearStep(const SceneModel& m, const glm::dvec3& start) {
    const double h = m.phi3.grid.minSpacing();
    for (int k = 0; k < 64; ++k) {
        const double a = 2.0 * 3.14159265358979 * (k % 16) / 16.0, e = 0.25 * (k / 16);
        const glm::dvec3 step = 0.5 * h * glm::dvec3(std::cos(a) * std::cos(e), std::sin(a) * std::cos(e), std::sin(e));
        bool clear = true;
        for (long f = 0; f <= kPeriod && clear; ++f) {
            const glm::dvec3 p = start + double(f) * step;
            clear = m.phi3.grid.contains(p) && m.phi3.sample(p) > h;
        }
        if (clear) return step;
    }
    return glm::dvec3(0.0);
}

// The default city at the viewer's resolution (app/gui/scene_mode.h: kViewerCityResolution).
Scene viewerCity() {
    Scene s = defaultScene();
    s.resolution = glm::ivec3(97, 97, 49);
    return s;
}

struct City {
    SceneModel model = buildSceneModel(viewerCity());
    glm::dvec3 start = model.scene.observer;
    glm::dvec3 step = clearStep(model, start);
};

City& city() {
    static City c;
    return c;
}

// The observer at frame f, back and forth along the path (stays in free space on the city).
glm::dvec3 pathPoint(const City& c, long f) {
    const long k = f % (2 * kPeriod), s = k < kPeriod ? k : 2 * kPeriod - k;
    return c.start + double(s) * c.step;
}

void trackedCity(benchmark::State& state) {
    City& c = city();
    TrackOptions o;
    o.contours.sweep.threads = int(state.range(0));
    o.advection.threads = int(state.range(0));
    o.driftCheckEvery = 0;
    ContourTracker<3> tracker(o);
    tracker.start(c.model.phi3, c.start, 0.0, &c.model.occluderMesh);
    long f = 0;
    TrackStats sum;
    for (auto _ : state) {
        ++f;
        tracker.advance(pathPoint(c, f), double(f) / 60.0);
        const TrackStats& s = tracker.stats();
        sum.advectMs += s.advectMs, sum.generatorMs += s.generatorMs, sum.psiMs += s.psiMs;
        sum.extractMs += s.extractMs, sum.checkMs += s.checkMs, sum.staticMs += s.staticMs;
        sum.bandNodes += s.bandNodes, sum.tildeBandNodes += s.tildeBandNodes;
    }
    const double it = double(state.iterations());
    state.counters["advect_ms"] = sum.advectMs / it;
    state.counters["generators_ms"] = sum.generatorMs / it;
    state.counters["psi_ms"] = sum.psiMs / it;
    state.counters["extract_ms"] = sum.extractMs / it;
    state.counters["check_ms"] = sum.checkMs / it;
    state.counters["reseed_ms"] = sum.staticMs / it;
    state.counters["band"] = double(sum.bandNodes) / it;
    state.counters["band_tilde"] = double(sum.tildeBandNodes) / it;
    state.counters["reseeds"] = double(tracker.reseeds().size() - 1);
    state.counters["frames"] = double(f);
    state.counters["substeps"] = double(tracker.stats().substeps);
}

// The reference in the same run: the static contours recomputed every frame on the same path.
void staticCity(benchmark::State& state) {
    City& c = city();
    ContourOptions o;
    o.sweep.threads = int(state.range(0));
    ContourSolver<3> solver(o);
    solver.solve(c.model.phi3, c.start, &c.model.occluderMesh);
    long f = 0;
    for (auto _ : state) {
        ++f;
        benchmark::DoNotOptimize(&solver.solve(c.model.phi3, pathPoint(c, f), &c.model.occluderMesh));
    }
}

// The single sweep of phi (what every frame pays anyway) on the same path.
void sweepCity(benchmark::State& state) {
    City& c = city();
    VisibilitySolver<3> solver({VisibilityMethod::Sweep, int(state.range(0))});
    long f = 0;
    for (auto _ : state) {
        ++f;
        benchmark::DoNotOptimize(solver.solve(c.model.phi3, pathPoint(c, f)).values.data());
    }
}

// The advection kernel's floor on the city: the bands of the tracker at the smallest band it
// allows (bandCells 2) after its first advected frame, hbar and psi~ advected on them with a
// constant velocity (no law to evaluate, no generators, no band building, no extraction) and the
// same CFL sub-step count as that frame, so the kernel alone (WENO5 + TVD RK3 over the band
// nodes). active_floor_ms: the same with only the band nodes whose velocity the laws do not set to
// zero (a singular node's update is u_t = 0: a kernel could skip it), the least an advected frame
// with this scheme can cost before the sweep of psi (SweepCity) it also needs. Compare with
// StaticCity, the whole recompute, in the same run.
void kernelFloorCity(benchmark::State& state) {
    City& c = city();
    TrackOptions o;
    o.contours.sweep.threads = int(state.range(0));
    o.advection.threads = int(state.range(0));
    o.driftCheckEvery = 0;
    o.bandCells = 2.0;
    ContourTracker<3> tracker(o);
    tracker.start(c.model.phi3, c.start, 0.0, &c.model.occluderMesh);
    const double dt = 1.0 / 60.0;
    tracker.advance(pathPoint(c, 1), dt);
    const TrackStats frame = tracker.stats();
    const NarrowBand<3> bandH = tracker.horizonBand(), bandT = tracker.terminatorBand();
    Field<3> uH = tracker.hbar(), uT = tracker.psiTilde();
    // sum_a |v_a| / h = n - 1/2 CFL units over dt: the advector takes exactly n sub-steps.
    const int n = std::max(frame.substeps, 1);
    const double h = c.model.phi3.grid.minSpacing();
    const double speed = (n - 0.5) * o.advection.cfl * h / (std::sqrt(3.0) * dt);
    Advector<3> advector(o.advection);
    double sign = 1.0, msH = 0.0, msT = 0.0;
    int substeps = 0;
    for (auto _ : state) {
        const glm::dvec3 v = sign * speed / std::sqrt(3.0) * glm::dvec3(1.0);
        const BandVelocity<3> constant = [&](double, const NarrowBand<3>&, std::vector<glm::dvec3>& out) {
            std::fill(out.begin(), out.end(), v);
        };
        const AdvectionStats a = advector.advect(uH, bandH, constant, dt);
        const AdvectionStats b = advector.advect(uT, bandT, constant, dt);
        msH += a.ms, msT += b.ms;
        substeps = std::max(a.substeps, b.substeps);
        sign = -sign;
    }
    const double it = double(state.iterations());
    const auto active = [](std::size_t nodes, std::size_t singular) {
        return nodes ? double(nodes - std::min(nodes, singular)) / double(nodes) : 0.0;
    };
    state.counters["substeps"] = substeps;
    state.counters["band"] = double(bandH.size());
    state.counters["band_tilde"] = double(bandT.size());
    state.counters["floor_ms"] = (msH + msT) / it;
    state.counters["active_floor_ms"] =
        (msH * active(frame.bandNodes, frame.singularHorizon) + msT * active(frame.tildeBandNodes, frame.singularTerminator)) / it;
    state.counters["tracked_frame_ms"] = frame.totalMs;
}

void TrackedCity(benchmark::State& s) { trackedCity(s); }
void KernelFloorCity(benchmark::State& s) { kernelFloorCity(s); }
void StaticCity(benchmark::State& s) { staticCity(s); }
void SweepCity(benchmark::State& s) { sweepCity(s); }

}  // namespace

BENCHMARK(SweepCity)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(80);
BENCHMARK(StaticCity)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(80);
BENCHMARK(KernelFloorCity)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(40);
BENCHMARK(TrackedCity)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(80);

BENCHMARK_MAIN();
