// Cost of the terrain's horizon and terminator lines (engine/terrain_contours.h) against the
// viewshed alone, in the same run, on N48W125_south_utm10n_30m.tif (4.78 M cells; issue 9 asks
// for contours <= 2x the viewshed). Solvers are reused across iterations, as in the viewer.
//
//   build/bin/bench_terrain_contours [--benchmark_filter=...]
//
// Cases: the observer of bench_viewshed's "N48W125 oz2" (a georeferenced point, 2 m) and
// "N48W125 oz20" (20 m at 0.3, 0.6 of the raster). For each: the viewshed alone (as the viewer
// asks for it: lowest visible altitude on; and visibility only), the contours with the same
// viewshed options, the contours with hidden horizons, and the exact method for both. Counters:
// lines and the contour solve's own split (viewshed_ms, extract_ms) of the last iteration.
// Ratio/...: the two alternated in one loop (best and median of each, and their ratios), the
// figure to read on a shared machine.
#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "engine/terrain_contours.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

using namespace vantage;

namespace {

struct Input {
    Dem dem;
    glm::ivec2 obs[2];
    double height[2] = {2.0, 20.0};
};

const Input* input() {
    static std::unique_ptr<Input> in = [] {
        const std::string path = std::string(VANTAGE_SHARED_DIR) + "/data/dems/N48W125_south_utm10n_30m.tif";
        if (!std::filesystem::exists(path)) return std::unique_ptr<Input>();
        auto p = std::make_unique<Input>();
        p->dem = readDem(path, 0);
        const Heightfield& f = p->dem.field;
        p->obs[0] = cellOf(p->dem.info, f.nx, f.ny, 388485, 5345295);
        // Nearest valid cell to (0.3, 0.6) of the raster, as bench_viewshed.
        const glm::ivec2 c0(int(0.3 * f.nx), int(0.6 * f.ny));
        glm::ivec2 c = c0;
        for (int rad = 0; rad < std::max(f.nx, f.ny) && !f.valid(c.x, c.y); ++rad)
            for (int dr = -rad; dr <= rad && !f.valid(c.x, c.y); ++dr)
                for (int dc = -rad; dc <= rad; ++dc) {
                    const glm::ivec2 q = c0 + glm::ivec2(dc, dr);
                    if (std::max(std::abs(dc), std::abs(dr)) != rad || q.x < 0 || q.y < 0 || q.x >= f.nx || q.y >= f.ny) continue;
                    if (f.valid(q.x, q.y)) {
                        c = q;
                        break;
                    }
                }
        p->obs[1] = c;
        return p;
    }();
    return in.get();
}

ViewshedOptions viewshedOptions(int which, bool exact, bool lowestVisible) {
    ViewshedOptions o;
    o.observerHeight = input()->height[which];
    o.method = exact ? ViewshedMethod::Exact : ViewshedMethod::Sweep;
    o.lowestVisible = lowestVisible;
    return o;
}

// Args: case (0: oz2, 1: oz20), exact (0/1), lowest visible (0/1).
void ViewshedAlone(benchmark::State& state) {
    const Input* in = input();
    if (!in) {
        state.SkipWithError("N48W125_south_utm10n_30m.tif not found");
        return;
    }
    const int which = int(state.range(0));
    const ViewshedOptions o = viewshedOptions(which, state.range(1) != 0, state.range(2) != 0);
    ViewshedSolver solver;
    Viewshed v;
    for (auto _ : state) {
        solver.solve(in->dem.field, in->obs[which], o, v);
        benchmark::DoNotOptimize(v.visibleCount);
    }
    state.counters["visible"] = double(v.visibleCount);
}

// Args: case, exact, lowest visible, hidden horizons (0/1).
void Contours(benchmark::State& state) {
    const Input* in = input();
    if (!in) {
        state.SkipWithError("N48W125_south_utm10n_30m.tif not found");
        return;
    }
    const int which = int(state.range(0));
    TerrainContourOptions o;
    o.viewshed = viewshedOptions(which, state.range(1) != 0, state.range(2) != 0);
    o.hiddenHorizons = state.range(3) != 0;
    TerrainContourSolver solver;
    TerrainContours tc;
    for (auto _ : state) {
        solver.solve(in->dem.field, in->obs[which], o, tc);
        benchmark::DoNotOptimize(tc.lines.data());
    }
    std::size_t points = 0;
    for (const auto& l : tc.lines) points += l.points.size();
    state.counters["lines"] = double(tc.lines.size());
    state.counters["points"] = double(points);
    state.counters["viewshed_ms"] = tc.viewshedMs;
    state.counters["extract_ms"] = tc.extractMs;
}

// Args: case, exact, lowest visible. Each iteration times the viewshed alone and then the
// contours with the same options, alternating, so that both see the same load on a shared
// machine; counters: the best and the median of each, and the ratios.
void Ratio(benchmark::State& state) {
    const Input* in = input();
    if (!in) {
        state.SkipWithError("N48W125_south_utm10n_30m.tif not found");
        return;
    }
    const int which = int(state.range(0));
    TerrainContourOptions o;
    o.viewshed = viewshedOptions(which, state.range(1) != 0, state.range(2) != 0);
    ViewshedSolver vs;
    Viewshed v;
    TerrainContourSolver cs;
    TerrainContours tc;
    std::vector<double> a, b;
    for (auto _ : state) {
        auto t0 = std::chrono::steady_clock::now();
        vs.solve(in->dem.field, in->obs[which], o.viewshed, v);
        auto t1 = std::chrono::steady_clock::now();
        cs.solve(in->dem.field, in->obs[which], o, tc);
        auto t2 = std::chrono::steady_clock::now();
        a.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        b.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
    auto median = [](std::vector<double> x) {
        std::sort(x.begin(), x.end());
        return x.empty() ? 0.0 : x[x.size() / 2];
    };
    const double aMin = *std::min_element(a.begin(), a.end()), bMin = *std::min_element(b.begin(), b.end());
    state.counters["viewshed_best_ms"] = aMin;
    state.counters["contours_best_ms"] = bMin;
    state.counters["ratio_best"] = bMin / aMin;
    state.counters["viewshed_median_ms"] = median(a);
    state.counters["contours_median_ms"] = median(b);
    state.counters["ratio_median"] = median(b) / median(a);
}

}  // namespace

BENCHMARK(Ratio)->ArgsProduct({{0, 1}, {0}, {0, 1}})->Iterations(40)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Ratio)->ArgsProduct({{0}, {1}, {0}})->Iterations(10)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(ViewshedAlone)->ArgsProduct({{0, 1}, {0, 1}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Contours)->ArgsProduct({{0, 1}, {0, 1}, {0, 1}, {0}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Contours)->ArgsProduct({{0, 1}, {0}, {1}, {1}})->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
