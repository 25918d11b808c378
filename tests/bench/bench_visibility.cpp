// Benchmarks of the visibility solve (engine/visibility.h): 2D 1024^2 and 4096^2, 3D 128^3 and
// 256^3, sweep and pde, 1 and 2 threads. The solver is reused across iterations, as in the app.
//
//   build/bin/bench_visibility --benchmark_filter=Sweep
//
// Reports time per solve and ns_per_cell (linear growth in the number of cells shows as a constant
// ns_per_cell across sizes).
//
// SweepCells2D / SweepCells3D (arguments N, K = SweepOptions::sweepCells, threads): the sweep with
// the ray followed back K cells, timed, and its errors against the exact psi on the analytic
// scenes of tests/engine/test_visibility.cpp (2D: two circles and a box, observer off the grid;
// 3D: two spheres), as counters: max_e_h = max |psi - psi_exact| / h, mean_e_h, mis = fraction
// of nodes with the wrong sign, bad2h = sign errors where |psi_exact| > 2h. The exact field is
// computed once per N (not timed).
//
//   build/bin/bench_visibility --benchmark_filter=SweepCells
#include "engine/visibility.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>

using namespace vantage;

namespace {

template <int D>
Occluders<D> benchScene() {
    Occluders<D> occ;
    if constexpr (D == 3) {
        occ.primitives.push_back(Ball<3>{{0.3, 0.5, 0.5}, 0.1});
        occ.primitives.push_back(Box<3>{{0.6, 0.2, 0.3}, {0.75, 0.45, 0.6}});
        occ.primitives.push_back(Ball<3>{{0.7, 0.8, 0.25}, 0.12});
    } else {
        occ.primitives.push_back(Ball<2>{{0.5, 0.5}, 0.15});
        occ.primitives.push_back(Box<2>{{0.2, 0.7}, {0.35, 0.8}});
        occ.primitives.push_back(Ball<2>{{0.8, 0.2}, 0.08});
    }
    return occ;
}

template <int D>
void solveBench(benchmark::State& state, VisibilityMethod method) {
    const int N = int(state.range(0));
    const int threads = int(state.range(1));
    typename Grid<D>::IVec n(N);
    auto g = Grid<D>::fromDomain(typename Grid<D>::Vec(0.0), typename Grid<D>::Vec(1.0), n);
    Field<D> phi = sampleLevelSet(g, benchScene<D>());
    typename Grid<D>::Vec o;
    if constexpr (D == 3) o = {0.1117, 0.4871, 0.5219};
    else o = {0.1234, 0.4567};
    VisibilitySolver<D> solver({method, threads});
    solver.solve(phi, o);  // warm: buffers allocated, pages touched
    for (auto _ : state) {
        benchmark::DoNotOptimize(solver.solve(phi, o).values.data());
        benchmark::ClobberMemory();
    }
    state.counters["cells"] = double(g.count());
    // time / (cells * iterations), in ns: (cells * 1e-9 per iteration per second), inverted.
    state.counters["ns_per_cell"] = benchmark::Counter(
        double(g.count()) * 1e-9,
        benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

template <int D>
Occluders<D> accuracyScene() {
    Occluders<D> occ;
    if constexpr (D == 2) {
        occ.primitives.push_back(Ball<2>{{0.55, 0.5}, 0.15});
        occ.primitives.push_back(Ball<2>{{0.3, 0.8}, 0.07});
        occ.primitives.push_back(Box<2>{{0.25, 0.15}, {0.4, 0.3}});
    } else {
        occ.primitives.push_back(Ball<3>{{0.45, 0.5, 0.5}, 0.15});
        occ.primitives.push_back(Ball<3>{{0.3, 0.75, 0.3}, 0.08});
    }
    return occ;
}

template <int D>
typename Grid<D>::Vec accuracyObserver() {
    if constexpr (D == 3) return {0.1117, 0.4871, 0.5219};
    else return {0.1234, 0.4567};
}

template <int D>
void sweepCellsBench(benchmark::State& state) {
    const int N = int(state.range(0));
    const int K = int(state.range(1));
    const int threads = int(state.range(2));
    auto g = Grid<D>::fromDomain(typename Grid<D>::Vec(0.0), typename Grid<D>::Vec(1.0), typename Grid<D>::IVec(N));
    const Occluders<D> occ = accuracyScene<D>();
    const auto o = accuracyObserver<D>();
    static std::map<int, Field<D>> exactByN;
    auto it = exactByN.find(N);
    if (it == exactByN.end()) it = exactByN.emplace(N, exactVisibility<D>(g, occ, o, threads)).first;
    const Field<D>& ex = it->second;
    Field<D> phi = sampleLevelSet(g, occ);
    SweepOptions so{VisibilityMethod::Sweep, threads};
    so.sweepCells = K;
    VisibilitySolver<D> solver(so);
    solver.solve(phi, o);
    for (auto _ : state) {
        benchmark::DoNotOptimize(solver.solve(phi, o).values.data());
        benchmark::ClobberMemory();
    }
    const Field<D>& psi = solver.psi();
    const double h = g.minSpacing();
    double maxE = 0, sum = 0;
    std::size_t mis = 0, bad = 0;
    for (std::size_t i = 0; i < psi.values.size(); ++i) {
        const double e = std::abs(double(psi[i]) - double(ex[i]));
        maxE = std::max(maxE, e);
        sum += e;
        if ((psi[i] >= 0) != (ex[i] >= 0)) {
            ++mis;
            bad += std::abs(double(ex[i])) > 2 * h;
        }
    }
    state.counters["max_e_h"] = maxE / h;
    state.counters["mean_e_h"] = sum / double(psi.values.size()) / h;
    state.counters["mis"] = double(mis) / double(psi.values.size());
    state.counters["bad2h"] = double(bad);
}

void SweepCells2D(benchmark::State& s) { sweepCellsBench<2>(s); }
void SweepCells3D(benchmark::State& s) { sweepCellsBench<3>(s); }

void Sweep2D(benchmark::State& s) { solveBench<2>(s, VisibilityMethod::Sweep); }
void Sweep3D(benchmark::State& s) { solveBench<3>(s, VisibilityMethod::Sweep); }
void Pde2D(benchmark::State& s) { solveBench<2>(s, VisibilityMethod::Pde); }
void Pde3D(benchmark::State& s) { solveBench<3>(s, VisibilityMethod::Pde); }

}  // namespace

BENCHMARK(Sweep2D)->ArgsProduct({{1024, 4096}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Sweep3D)->ArgsProduct({{128, 256}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Pde2D)->ArgsProduct({{1024, 4096}, {2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Pde3D)->ArgsProduct({{128, 256}, {2}})->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK(SweepCells2D)
    ->ArgsProduct({{129, 257, 513, 1025}, {1, 2, 3, 4, 6, 8}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(SweepCells3D)
    ->ArgsProduct({{64, 128, 256}, {1, 2, 3, 4, 6, 8}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
