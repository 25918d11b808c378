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
//
// SweepCellsCost2D/1025/K and SweepCellsCost3D/256/K (issue 12, "sharper shadow edges"): K = 1
// and K in one run, interleaved, best of 41 (2D) or 9 (3D) solves each, 1 thread: counters
// k1_ms, k_ms, ratio = k_ms / k1_ms, and K's errors as above.
//
//   build/bin/bench_visibility --benchmark_filter=SweepCellsCost
//
// Sweep2D / Sweep3D / Pde2D / Pde3D and SweepFloor3D time K = 1 (the paper's sweep), whatever
// kDefaultSweepCells is.
//
// SweepFloor3D/N (issue 12, "a faster sweep"): in one run, interleaved, best of 5 each: the
// streaming floor (two float arrays of N^3 read, one written: out = min(a, b), split evenly over
// the threads), the sweep (K = 1, method Sweep) and the frozen previous kernel
// (visibility_reference.h), with 1 and 2 threads. Counters in ms: floor_T, sweep_T, ref_T; ratios
// sweep_floor_T = sweep_T / floor_T, speedup = sweep_1 / sweep_2, new_ref_T = sweep_T / ref_T;
// identical = 1 when the sweep's psi equals the reference's byte for byte (both thread counts).
// Prints the CPU model, the load average and the peak resident memory (ru_maxrss) to stderr.
//
//   build/bin/bench_visibility --benchmark_filter=SweepFloor3D
//
// SweepMatchesReference: byte-for-byte comparison of the sweep with the reference on several 2D
// and 3D grids and observers, 1, 2 and 3 threads, methods sweep (K = 1) and pde; counter
// mismatches = (grid, observer, method, threads) cases that differ.
#include "engine/parallel.h"
#include "engine/visibility.h"
#include "visibility_reference.h"

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <string>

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
    SweepOptions so{method, threads};
    so.sweepCells = 1;  // the paper's sweep (K = 1); SweepCells* time the other K
    VisibilitySolver<D> solver(so);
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

// psi's errors against the exact field, in units of h: max_e_h, mean_e_h, the misclassified
// fraction (sign differs) and bad2h, the misclassified nodes more than 2h from the exact zero.
template <int D>
void setErrorCounters(benchmark::State& state, const Field<D>& psi, const Field<D>& ex, double h) {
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
    setErrorCounters(state, solver.psi(), ex, g.minSpacing());
}

// SweepCellsCost2D / 3D (N, K): K = 1 and K timed in one run, interleaved, best of `reps`
// solves each (1 thread), the ratio, and K's errors (as SweepCells): the cost budget of issue 12
// (K within 3x of K = 1).
template <int D>
void sweepCellsCost(benchmark::State& state) {
    const int N = int(state.range(0));
    const int K = int(state.range(1));
    auto g = Grid<D>::fromDomain(typename Grid<D>::Vec(0.0), typename Grid<D>::Vec(1.0), typename Grid<D>::IVec(N));
    const Occluders<D> occ = accuracyScene<D>();
    const auto o = accuracyObserver<D>();
    const Field<D> ex = exactVisibility<D>(g, occ, o, 0);
    const Field<D> phi = sampleLevelSet(g, occ);
    SweepOptions s1{VisibilityMethod::Sweep, 1}, sK{VisibilityMethod::Sweep, 1};
    s1.sweepCells = 1;
    sK.sweepCells = K;
    VisibilitySolver<D> one(s1), many(sK);
    one.solve(phi, o);
    many.solve(phi, o);
    const int reps = D == 2 ? 41 : 9;
    double t1 = 1e30, tK = 1e30;
    for (auto _ : state) {
        for (int r = 0; r < reps; ++r) {
            t1 = bestMs(t1, [&] {
                benchmark::DoNotOptimize(one.solve(phi, o).values.data());
                benchmark::ClobberMemory();
            });
            tK = bestMs(tK, [&] {
                benchmark::DoNotOptimize(many.solve(phi, o).values.data());
                benchmark::ClobberMemory();
            });
        }
    }
    state.counters["k1_ms"] = t1;
    state.counters["k_ms"] = tK;
    state.counters["ratio"] = tK / t1;
    setErrorCounters(state, many.psi(), ex, g.minSpacing());
}

// The streaming floor: out[i] = min(a[i], b[i]) over n floats, cut evenly over `threads`
// threads (started per call, as the solve starts its own).
void streamFloor(const float* a, const float* b, float* out, std::size_t n, int threads) {
    parallel::runThreads(threads, [&](int tid) {
        const std::size_t lo = n * tid / threads, hi = n * (tid + 1) / threads;
        for (std::size_t i = lo; i < hi; ++i) out[i] = std::min(a[i], b[i]);
    });
}

template <class F>
double bestMs(double best, F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    return std::min(best, std::chrono::duration<double, std::milli>(t1 - t0).count());
}

std::string cpuModel() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "?";
}

std::string loadAverage() {
    std::ifstream in("/proc/loadavg");
    std::string a, b, c;
    in >> a >> b >> c;
    return a + " " + b + " " + c;
}

void SweepFloor3D(benchmark::State& state) {
    const int N = int(state.range(0));
    auto g = Grid<3>::fromDomain(Grid<3>::Vec(0.0), Grid<3>::Vec(1.0), Grid<3>::IVec(N));
    Field<3> phi = sampleLevelSet(g, benchScene<3>());
    const Grid<3>::Vec o{0.1117, 0.4871, 0.5219};
    std::vector<float> b(phi.values.size()), out(phi.values.size());
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = float(i % 1024);
    SweepOptions o1{VisibilityMethod::Sweep, 1}, o2{VisibilityMethod::Sweep, 2};
    o1.sweepCells = o2.sweepCells = 1;  // the frozen kernel is K = 1
    VisibilitySolver<3> s1(o1), s2(o2);
    Field<3> r = ref::sweep<3>(phi, o, SweepOptions{VisibilityMethod::Sweep, 1});  // pages touched
    s1.solve(phi, o);
    s2.solve(phi, o);
    const double inf = 1e30;
    double floorT[3] = {inf, inf, inf}, sweepT[3] = {inf, inf, inf}, refT[3] = {inf, inf, inf};
    bool identical = true;
    for (auto _ : state) {
        for (int rep = 0; rep < 5; ++rep) {
            for (int T = 1; T <= 2; ++T) {
                VisibilitySolver<3>& s = T == 1 ? s1 : s2;
                floorT[T] = bestMs(floorT[T], [&] {
                    streamFloor(phi.values.data(), b.data(), out.data(), out.size(), T);
                    benchmark::ClobberMemory();
                });
                sweepT[T] = bestMs(sweepT[T], [&] {
                    benchmark::DoNotOptimize(s.solve(phi, o).values.data());
                    benchmark::ClobberMemory();
                });
                refT[T] = bestMs(refT[T], [&] {
                    ref::sweepInto<3>(phi, o, SweepOptions{VisibilityMethod::Sweep, T}, r);
                    benchmark::ClobberMemory();
                });
                identical &= std::memcmp(r.values.data(), s.psi().values.data(), r.values.size() * sizeof(float)) == 0;
            }
        }
    }
    for (int T = 1; T <= 2; ++T) {
        const std::string t = std::to_string(T);
        state.counters["floor_" + t] = floorT[T];
        state.counters["sweep_" + t] = sweepT[T];
        state.counters["ref_" + t] = refT[T];
        state.counters["sweep_floor_" + t] = sweepT[T] / floorT[T];
        state.counters["new_ref_" + t] = sweepT[T] / refT[T];
    }
    state.counters["speedup"] = sweepT[1] / sweepT[2];
    state.counters["identical"] = identical ? 1.0 : 0.0;
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::fprintf(stderr,
                 "SweepFloor3D/%d: cpu %s; load average %s; peak RSS %.0f MiB\n"
                 "  2 threads: sweep %.2f ms, floor %.2f ms, ratio %.2f (reference kernel %.2f ms, %.2fx the floor)\n"
                 "  1 thread:  sweep %.2f ms, floor %.2f ms, ratio %.2f (reference kernel %.2f ms)\n"
                 "  speedup 1 -> 2 threads %.2f (reference %.2f); identical to the reference: %s\n",
                 N, cpuModel().c_str(), loadAverage().c_str(), double(ru.ru_maxrss) / 1024.0, sweepT[2], floorT[2],
                 sweepT[2] / floorT[2], refT[2], refT[2] / floorT[2], sweepT[1], floorT[1], sweepT[1] / floorT[1],
                 refT[1], sweepT[1] / sweepT[2], refT[1] / refT[2], identical ? "yes" : "NO");
}

// Byte-for-byte comparison with the frozen reference kernel on several grids and observers.
template <int D>
int mismatches(const typename Grid<D>::IVec& n, const std::vector<typename Grid<D>::Vec>& observers) {
    auto g = Grid<D>::fromDomain(typename Grid<D>::Vec(0.0), typename Grid<D>::Vec(1.0), n);
    Field<D> phi = sampleLevelSet(g, benchScene<D>());
    int bad = 0;
    for (const auto& o : observers) {
        for (VisibilityMethod m : {VisibilityMethod::Sweep, VisibilityMethod::Pde})
            for (int T = 1; T <= 3; ++T) {
                SweepOptions so{m, T};
                so.sweepCells = 1;  // the frozen kernel is K = 1
                Field<D> a = computeVisibility<D>(phi, o, so);
                Field<D> r = ref::sweep<D>(phi, o, SweepOptions{m, T});
                bad += std::memcmp(a.values.data(), r.values.data(), a.values.size() * sizeof(float)) != 0;
            }
    }
    return bad;
}

void SweepMatchesReference(benchmark::State& state) {
    int bad = 0, cases = 0;
    for (auto _ : state) {
        const std::vector<Grid<3>::Vec> o3{{0.1117, 0.4871, 0.5219}, {0.5, 0.5, 0.5}, {0.02, 0.97, 0.03},
                                           {0.9, 0.1, 0.6}};
        const std::vector<Grid<2>::Vec> o2{{0.1234, 0.4567}, {0.5, 0.9}, {0.97, 0.02}};
        bad += mismatches<3>({37, 41, 29}, o3);
        bad += mismatches<3>({97, 97, 97}, o3);
        bad += mismatches<3>({256, 256, 256}, {o3[0], o3[3]});
        bad += mismatches<3>({200, 64, 130}, o3);
        bad += mismatches<2>({301, 277}, o2);
        bad += mismatches<2>({1025, 1025}, o2);
        cases = 6 * (4 + 4 + 2 + 4 + 3 + 3);
    }
    state.counters["cases"] = cases;
    state.counters["mismatches"] = bad;
    std::fprintf(stderr, "SweepMatchesReference: %d of %d (grid, observer, method, threads) cases differ\n", bad, cases);
}

void SweepCells2D(benchmark::State& s) { sweepCellsBench<2>(s); }
void SweepCellsCost2D(benchmark::State& s) { sweepCellsCost<2>(s); }
void SweepCellsCost3D(benchmark::State& s) { sweepCellsCost<3>(s); }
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

BENCHMARK(SweepCellsCost2D)
    ->ArgsProduct({{1025}, {2, 4, 6, 8, 12}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(SweepCellsCost3D)
    ->ArgsProduct({{256}, {2, 3, 4, 6, 8}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK(SweepFloor3D)->Arg(256)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(SweepMatchesReference)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
