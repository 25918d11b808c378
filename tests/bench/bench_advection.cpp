// Benchmarks of the narrow-band advection (engine/advection.h), as the viewer runs it every frame:
// the band (bandCells 5) around a sphere of radius 0.3 in [0, 1]^3, an Advector reused, one step
// of a constant velocity with dt chosen for one CFL sub-step (3 stages), the direction alternating
// from one iteration to the next so that the field stays a distance function near the sphere.
//
//   build-bench/bin/bench_advection
//
// Counters: band_nodes, substeps, ns_per_node_stage (wall time / (band nodes * 3 * substeps)).
// BuildNarrowBand: the band's construction over the whole grid (ns_per_grid_node).
#include "engine/advection.h"

#include <benchmark/benchmark.h>

#include <cmath>

using namespace vantage;

namespace {

Field3 sphere(int n) {
    const Grid3 g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(n));
    Field3 u(g);
    for (std::size_t p = 0; p < g.count(); ++p) u.values[p] = float(glm::length(g.node(g.coord(p)) - glm::dvec3(0.5)) - 0.3);
    return u;
}

void Advect3D(benchmark::State& state) {
    Field3 u = sphere(int(state.range(0)));
    NarrowBand<3> band;
    buildNarrowBand<3>(u, nullptr, 5.0, band);
    AdvectionOptions options;
    options.threads = int(state.range(1));
    Advector<3> advector(options);
    const glm::dvec3 v(0.6, -0.3, 0.2);
    const double h = u.grid.spacing.x;
    const double dt = options.cfl * h / (std::abs(v.x) + std::abs(v.y) + std::abs(v.z));
    double sign = 1.0;
    const BandVelocity<3> velocity = [&](double, const NarrowBand<3>&, std::vector<glm::dvec3>& out) {
        std::fill(out.begin(), out.end(), sign * v);
    };
    advector.advect(u, band, velocity, dt);  // warm: scratch allocated
    double stages = 0.0;
    for (auto _ : state) {
        sign = -sign;
        const AdvectionStats st = advector.advect(u, band, velocity, dt);
        stages += 3.0 * st.substeps;
        benchmark::DoNotOptimize(u.values.data());
        benchmark::ClobberMemory();
    }
    state.counters["band_nodes"] = double(band.size());
    state.counters["substeps"] = stages / 3.0 / double(state.iterations());
    state.counters["ns_per_node_stage"] = benchmark::Counter(
        double(band.size()) * stages * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BuildNarrowBand3D(benchmark::State& state) {
    const Field3 u = sphere(int(state.range(0)));
    NarrowBand<3> band;
    const int threads = int(state.range(1));
    buildNarrowBand<3>(u, nullptr, 5.0, band, threads);
    for (auto _ : state) {
        buildNarrowBand<3>(u, nullptr, 5.0, band, threads);
        benchmark::DoNotOptimize(band.nodes.data());
    }
    state.counters["band_nodes"] = double(band.size());
    state.counters["ns_per_grid_node"] = benchmark::Counter(double(u.grid.count()) * double(state.iterations()) * 1e-9,
                                                            benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(Advect3D)->ArgsProduct({{97, 193}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BuildNarrowBand3D)->ArgsProduct({{97, 193}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
