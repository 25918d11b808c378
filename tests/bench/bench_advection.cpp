// Benchmarks of the narrow-band advection (engine/advection.h), as the viewer runs it every frame:
// the band (bandCells 5) around a sphere of radius 0.3 in [0, 1]^3, an Advector reused, one step
// of a constant velocity with dt chosen for one CFL sub-step (3 stages), the direction alternating
// from one iteration to the next so that the field stays a distance function near the sphere.
//
//   build-bench/bin/bench_advection
//
// Counters: band_nodes, substeps, ns_per_node_stage (advect()'s own wall time, AdvectionStats::ms,
// over band nodes * 3 * substeps). Advect3DTube: the band of a plane inside the tube |phi| <= 5 h
// around the sphere (a horizon's band in the tracker). Advect2D: a circle's band on 1025^2.
// BuildNarrowBand3D: the band's construction over the whole grid.
#include "engine/advection.h"

#include <benchmark/benchmark.h>

#include <cmath>

using namespace vantage;

namespace {

template <int D>
Field<D> sphere(int n) {
    using Vec = typename Grid<D>::Vec;
    const Grid<D> g = Grid<D>::fromDomain(Vec(0.0), Vec(1.0), typename Grid<D>::IVec(n));
    Field<D> u(g);
    for (std::size_t p = 0; p < g.count(); ++p) u.values[p] = float(glm::length(g.node(g.coord(p)) - Vec(0.5)) - 0.3);
    return u;
}

// tube: the band of the plane {z = 0.5} inside the tube |phi| <= 5 h around the sphere (the
// shape of a horizon's band in the tracker: a tube around a curve on the surface), else the
// band around the sphere itself.
template <int D>
void advectBench(benchmark::State& state, bool tube = false) {
    using Vec = typename Grid<D>::Vec;
    Field<D> u = sphere<D>(int(state.range(0)));
    NarrowBand<D> band;
    if (tube) {
        const Field<D> phi = u;
        for (std::size_t p = 0; p < u.grid.count(); ++p) u.values[p] = float(u.grid.node(u.grid.coord(p))[D - 1] - 0.5);
        buildNarrowBand<D>(u, &phi, 5.0, band);
    } else {
        buildNarrowBand<D>(u, nullptr, 5.0, band);
    }
    AdvectionOptions options;
    options.threads = int(state.range(1));
    Advector<D> advector(options);
    Vec v;
    if constexpr (D == 3) v = Vec(0.6, -0.3, 0.2);
    else v = Vec(0.6, -0.3);
    const double h = u.grid.spacing.x;
    double rate = 0.0;
    for (int a = 0; a < D; ++a) rate += std::abs(v[a]) / h;
    const double dt = options.cfl / rate;
    double sign = 1.0;
    const BandVelocity<D> velocity = [&](double, const NarrowBand<D>&, std::vector<Vec>& out) {
        std::fill(out.begin(), out.end(), sign * v);
    };
    advector.advect(u, band, velocity, dt);  // warm: scratch allocated
    double stages = 0.0, ms = 0.0;
    for (auto _ : state) {
        sign = -sign;
        const AdvectionStats st = advector.advect(u, band, velocity, dt);
        stages += 3.0 * st.substeps;
        ms += st.ms;
        benchmark::DoNotOptimize(u.values.data());
        benchmark::ClobberMemory();
    }
    state.counters["band_nodes"] = double(band.size());
    state.counters["substeps"] = stages / 3.0 / double(state.iterations());
    // From AdvectionStats::ms (the whole advect() call, velocity callbacks included).
    state.counters["ns_per_node_stage"] = ms * 1e6 / (double(band.size()) * stages);
}

void Advect3D(benchmark::State& s) { advectBench<3>(s); }
void Advect2D(benchmark::State& s) { advectBench<2>(s); }
void Advect3DTube(benchmark::State& s) { advectBench<3>(s, true); }

void BuildNarrowBand3D(benchmark::State& state) {
    const Field3 u = sphere<3>(int(state.range(0)));
    NarrowBand<3> band;
    const int threads = int(state.range(1));
    buildNarrowBand<3>(u, nullptr, 5.0, band, threads);
    for (auto _ : state) {
        buildNarrowBand<3>(u, nullptr, 5.0, band, threads);
        benchmark::DoNotOptimize(band.nodes.data());
    }
    state.counters["band_nodes"] = double(band.size());
}

}  // namespace

BENCHMARK(Advect3D)->ArgsProduct({{97, 193}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Advect3DTube)->ArgsProduct({{97, 193}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Advect2D)->ArgsProduct({{1025}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BuildNarrowBand3D)->ArgsProduct({{97, 193}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
