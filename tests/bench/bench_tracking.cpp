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
#include "engine/contours.h"
#include "engine/default_scene.h"
#include "engine/pipeline.h"
#include "engine/tracking.h"

#include <benchmark/benchmark.h>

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

void TrackedCity(benchmark::State& s) { trackedCity(s); }
void StaticCity(benchmark::State& s) { staticCity(s); }
void SweepCity(benchmark::State& s) { sweepCity(s); }

}  // namespace

BENCHMARK(SweepCity)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(80);
BENCHMARK(StaticCity)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(80);
BENCHMARK(TrackedCity)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(80);

BENCHMARK_MAIN();
