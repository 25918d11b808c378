// Benchmarks of the multi-resolution algorithm (engine/multilevel.h, §2.4) against the single-level
// sweep, on the default city, on assets/scenes/sphere_box.json's scene and on the shipped terrain
// (assets/scenes/heightfield_terrain.json, a heightfield occluder) seen from 344 m above the
// ground (observer 5100, 5100, 700), grids N^3.
//
//   build-bench/bin/bench_multilevel                          # everything (a few minutes)
//   build-bench/bin/bench_multilevel --benchmark_filter=Multilevel
//
//   Multilevel{City,SphereBox,Terrain}/N   the whole hierarchy, phi evaluated on demand (N = 128 .. 1024);
//                                  counters: levels, nodes_touched, finest_nodes, stored_values,
//                                  touched_per_N2 (nodes_touched / N^2: flat for N^2 growth).
//   Single{City,SphereBox,Terrain}/N       the single level: sampleLevelSet (phi on every node) + the sweep
//                                  (N = 128 .. 512); counter sweep_ms (the sweep alone).
//   Agreement{City,SphereBox,Terrain}/N    one run of both (N = 256, 512): compared = nodes with single-level |psi| > 2h,
//                                  disagree = those where the multilevel sign differs (must be 0).
//
// Peak memory is a property of a whole process, so it is measured by separate `vantage solve
// --stats` runs (peak_rss_mb): scripts/bench_multilevel.sh, which also fits cost against N.
#include "engine/default_scene.h"
#include "engine/io/scene.h"
#include "engine/multilevel.h"
#include "engine/timing.h"
#include "engine/visibility.h"

#include <benchmark/benchmark.h>

#include <cmath>

using namespace vantage;

namespace {

struct BenchScene {
    Occluders<3> occ;
    Grid3 grid;
    glm::dvec3 observer;
};

BenchScene city(int N) {
    const Scene s = defaultScene();
    return {s.occluders3, Grid3::fromDomain(s.domainMin, s.domainMax, glm::ivec3(N)), s.observer};
}

BenchScene sphereBox(int N) {  // assets/scenes/sphere_box.json
    BenchScene b;
    b.occ.primitives.push_back(Ball<3>{{0.5, 0.5, 0.5}, 0.2});
    b.occ.primitives.push_back(Box<3>{{0.1, 0.1, 0.0}, {0.3, 0.2, 0.4}});
    b.grid = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(N));
    b.observer = {0.1, 0.5, 0.5};
    return b;
}

BenchScene terrain(int N) {  // assets/scenes/heightfield_terrain.json, the observer raised to z = 700
    static const Scene s = loadScene(std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/heightfield_terrain.json");
    Scene t = s;
    t.resolution = glm::ivec3(N);
    return {t.occluders3, t.grid<3>(), glm::dvec3(5100.0, 5100.0, 700.0)};
}

void multilevel(benchmark::State& state, BenchScene (*make)(int)) {
    const int N = int(state.range(0));
    const BenchScene b = make(N);
    MultilevelSolver<3> solver;
    for (auto _ : state) {
        const MultilevelStats& st = solver.solve(b.grid, b.occ, b.observer);
        benchmark::DoNotOptimize(&st);
    }
    const MultilevelStats& st = solver.stats();
    state.counters["levels"] = st.levels;
    state.counters["nodes_touched"] = double(st.nodesTouched);
    state.counters["finest_nodes"] = double(st.perLevel.back().nodesTouched);
    state.counters["stored_values"] = double(st.storedValues);
    state.counters["touched_per_N2"] = double(st.nodesTouched) / (double(N) * N);
}

void single(benchmark::State& state, BenchScene (*make)(int)) {
    const int N = int(state.range(0));
    const BenchScene b = make(N);
    VisibilitySolver<3> solver;
    double sweepMs = 0.0;
    for (auto _ : state) {
        Field<3> phi = sampleLevelSet(b.grid, b.occ);
        auto t0 = SteadyClock::now();
        benchmark::DoNotOptimize(solver.solve(phi, b.observer).values.data());
        sweepMs = msSince(t0);
    }
    state.counters["sweep_ms"] = sweepMs;
}

void agreement(benchmark::State& state, BenchScene (*make)(int)) {
    const int N = int(state.range(0));
    const BenchScene b = make(N);
    std::size_t compared = 0, disagree = 0;
    for (auto _ : state) {
        const Field<3> psi = computeVisibility(sampleLevelSet(b.grid, b.occ), b.observer);
        MultilevelSolver<3> ml;
        ml.solve(b.grid, b.occ, b.observer);
        const double h = b.grid.minSpacing();
        compared = disagree = 0;
        for (std::size_t i = 0; i < b.grid.count(); ++i) {
            if (!(std::abs(psi[i]) > 2 * h)) continue;
            ++compared;
            disagree += (ml.psiAt(b.grid.node(b.grid.coord(i))) >= 0.0) != (psi[i] >= 0.0f);
        }
    }
    state.counters["compared"] = double(compared);
    state.counters["disagree"] = double(disagree);
}

void MultilevelCity(benchmark::State& s) { multilevel(s, city); }
void MultilevelSphereBox(benchmark::State& s) { multilevel(s, sphereBox); }
void SingleCity(benchmark::State& s) { single(s, city); }
void SingleSphereBox(benchmark::State& s) { single(s, sphereBox); }
void AgreementCity(benchmark::State& s) { agreement(s, city); }
void AgreementSphereBox(benchmark::State& s) { agreement(s, sphereBox); }
void MultilevelTerrain(benchmark::State& s) { multilevel(s, terrain); }
void SingleTerrain(benchmark::State& s) { single(s, terrain); }
void AgreementTerrain(benchmark::State& s) { agreement(s, terrain); }

}  // namespace

BENCHMARK(MultilevelCity)->Arg(128)->Arg(256)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(MultilevelSphereBox)->Arg(128)->Arg(256)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(SingleCity)->Arg(128)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(SingleSphereBox)->Arg(128)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(AgreementCity)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(AgreementSphereBox)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(MultilevelTerrain)->Arg(128)->Arg(256)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(SingleTerrain)->Arg(128)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(AgreementTerrain)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->Iterations(1);
