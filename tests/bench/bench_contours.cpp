// Benchmarks of the horizons and terminators (engine/contours.h): 3D 128^3 and 2D 1024^2, as the
// viewer runs them (the ContourSolver reused, the mesh of {phi = 0} cached after the first solve):
// hbar and phi~, the sweeps of phi and phi~, the extraction and chaining of the curves. The single
// sweep of the same grid (VisibilitySolver) runs in the same binary as the reference. Issue #9's
// target: 3D 128^3 contours <= 12 ms on 2 cores.
//
//   build-bench/bin/bench_contours
//
// Counters: the per-stage times of ContourTimings (ms, mean over the iterations).
#include "engine/contours.h"

#include <benchmark/benchmark.h>

using namespace vantage;

namespace {

template <int D>
Occluders<D> benchScene() {
    Occluders<D> occ;
    if constexpr (D == 3) {
        occ.primitives.push_back(Ball<3>{{0.4, 0.5, 0.5}, 0.07});    // casts its shadow on the next
        occ.primitives.push_back(Ball<3>{{0.78, 0.52, 0.49}, 0.2});
        occ.primitives.push_back(Ball<3>{{0.3, 0.8, 0.25}, 0.12});
    } else {
        occ.primitives.push_back(Ball<2>{{0.4, 0.5}, 0.07});
        occ.primitives.push_back(Ball<2>{{0.78, 0.52}, 0.2});
        occ.primitives.push_back(Ball<2>{{0.3, 0.8}, 0.12});
    }
    return occ;
}

template <int D>
typename Grid<D>::Vec benchObserver() {
    if constexpr (D == 3) return {0.08, 0.49, 0.51};
    else return {0.08, 0.49};
}

template <int D>
Field<D> benchPhi(int n) {
    auto g = Grid<D>::fromDomain(typename Grid<D>::Vec(0.0), typename Grid<D>::Vec(1.0), typename Grid<D>::IVec(n));
    return sampleLevelSet(g, benchScene<D>());
}

template <int D>
void contoursBench(benchmark::State& state) {
    const Field<D> phi = benchPhi<D>(int(state.range(0)));
    ContourOptions options;
    options.sweep.threads = int(state.range(1));
    ContourSolver<D> solver(options);
    const auto o = benchObserver<D>();
    solver.solve(phi, o);  // warm: buffers allocated, surface meshed and cached
    ContourTimings sum;
    for (auto _ : state) {
        benchmark::DoNotOptimize(&solver.solve(phi, o));
        benchmark::ClobberMemory();
        const ContourTimings& t = solver.timings();
        sum.hbarMs += t.hbarMs, sum.solveMs += t.solveMs, sum.solveTildeMs += t.solveTildeMs, sum.extractMs += t.extractMs;
    }
    const double it = double(state.iterations());
    state.counters["hbar_ms"] = sum.hbarMs / it;
    state.counters["sweep_ms"] = sum.solveMs / it;
    state.counters["sweep_tilde_ms"] = sum.solveTildeMs / it;
    state.counters["extract_ms"] = sum.extractMs / it;
    if constexpr (D == 3) {
        state.counters["horizon_curves"] = double(solver.contours().horizons.size());
        state.counters["terminator_curves"] = double(solver.contours().terminators.size());
        state.counters["surface_triangles"] = double(solver.surface().triangleCount());
    } else {
        state.counters["horizons"] = double(solver.contours().horizons.size());
        state.counters["terminators"] = double(solver.contours().terminators.size());
    }
}

// The reference: one sweep of phi on the same grid, same threads.
template <int D>
void sweepBench(benchmark::State& state) {
    const Field<D> phi = benchPhi<D>(int(state.range(0)));
    VisibilitySolver<D> solver({VisibilityMethod::Sweep, int(state.range(1))});
    const auto o = benchObserver<D>();
    solver.solve(phi, o);
    for (auto _ : state) {
        benchmark::DoNotOptimize(solver.solve(phi, o).values.data());
        benchmark::ClobberMemory();
    }
}

// The {psi~ = 0} shadow surface on the full grid (what the viewer adds when it draws it).
void shadowTildeBench(benchmark::State& state) {
    const Field3 phi = benchPhi<3>(int(state.range(0)));
    ContourSolver<3> solver;
    solver.solve(phi, benchObserver<3>());
    for (auto _ : state) {
        MeshBuffers m = shadowSurfaceTilde(solver.psiTilde(), solver.phiTilde(), phi);
        benchmark::DoNotOptimize(m.positions.data());
    }
}

void Contours3D(benchmark::State& s) { contoursBench<3>(s); }
void Contours2D(benchmark::State& s) { contoursBench<2>(s); }
void SingleSweep3D(benchmark::State& s) { sweepBench<3>(s); }
void SingleSweep2D(benchmark::State& s) { sweepBench<2>(s); }
void ShadowSurfaceTilde3D(benchmark::State& s) { shadowTildeBench(s); }

}  // namespace

BENCHMARK(SingleSweep3D)->ArgsProduct({{128}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Contours3D)->ArgsProduct({{128}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(SingleSweep2D)->ArgsProduct({{1024}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Contours2D)->ArgsProduct({{1024}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(ShadowSurfaceTilde3D)->Args({128})->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
