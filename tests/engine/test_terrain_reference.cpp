// The engine's slope sweep (method sweep; the exact method's re-check is not part of the frozen
// kernel) against the frozen copy of the kernel it replaced
// (tests/bench/terrain_sweep_reference.h, issue 12): every output (states, lowest visible
// altitude, shadow altitude, visible count, exact re-checks) byte for byte the same, for 1, 2, 3,
// 4 and 6 grid lines (K >= 2: a side's two quadrants swept together, or one alone), with and
// without the optional outputs and a max distance, observers in the middle, on edges and corners
// and next to nodata, on 1, 2, 3 and 5 threads: on the real DEMs of ../shared/data/dems
// (skipped, with a message, when they are absent) and on synthetic rasters (walls, nodata,
// quadrants with fewer rows than the kernel interleaves).
#include "engine/io/raster_io.h"
#include "engine/sanitizer.h"
#include "engine/terrain.h"

#include "tests/bench/terrain_sweep_reference.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

using namespace vantage;

namespace {

template <class V>
bool sameBytes(const V& a, const V& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

// One comparison: the engine (a fresh solver and a reused one) against the reference.
void checkSame(const Heightfield& h, glm::ivec2 o, const ViewshedOptions& opt, ViewshedSolver& solver,
               const std::string& what) {
    Viewshed want;
    ref::sweepViewshed(h, o, opt, want);
    Viewshed got = computeViewshed(h, o, opt), again;
    solver.solve(h, o, opt, again);
    for (const Viewshed* v : {&got, &again}) {
        INFO(what, " method ", int(opt.method), " lines ", opt.sweepLines, " threads ", opt.threads, " alt ",
             opt.lowestVisible, " shadow ", opt.shadowAltitude, " maxDistance ", opt.maxDistance);
        CHECK(sameBytes(v->state, want.state));
        CHECK(sameBytes(v->lowestVisible, want.lowestVisible));
        CHECK(sameBytes(v->shadowAltitude, want.shadowAltitude));
        CHECK(v->visibleCount == want.visibleCount);
        CHECK(v->exactChecks == want.exactChecks);
    }
}

Heightfield randomTerrain(int nx, int ny, unsigned seed, bool walls, bool holes) {
    Heightfield h;
    h.nx = nx;
    h.ny = ny;
    h.cellX = 5.0;
    h.cellY = 7.0;
    h.z.assign(h.count(), 0.0f);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (int b = 0; b < 12; ++b) {
        const double cx = U(rng) * nx, cy = U(rng) * ny, r = 3 + U(rng) * nx / 4, a = U(rng) * 60;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i)
                h.z[h.index(i, j)] += float(a * std::exp(-((i - cx) * (i - cx) + (j - cy) * (j - cy)) / (r * r)));
    }
    if (walls)
        for (int b = 0; b < 10; ++b) {
            const int x0 = int(U(rng) * nx), y0 = int(U(rng) * ny), w = 1 + int(U(rng) * 8), d = 1 + int(U(rng) * 8);
            const float top = float(10 + U(rng) * 40);
            for (int j = y0; j < std::min(ny, y0 + d); ++j)
                for (int i = x0; i < std::min(nx, x0 + w); ++i) h.z[h.index(i, j)] += top;
        }
    if (holes)
        for (std::size_t c = 0; c < h.count(); ++c)
            if (U(rng) < 0.03) h.z[c] = std::numeric_limits<float>::quiet_NaN();
    return h;
}

glm::ivec2 nearestValid(const Heightfield& f, int c0, int r0) {
    for (int rad = 0; rad < std::max(f.nx, f.ny); ++rad)
        for (int dr = -rad; dr <= rad; ++dr)
            for (int dc = -rad; dc <= rad; ++dc) {
                if (std::max(std::abs(dr), std::abs(dc)) != rad) continue;
                const int c = c0 + dc, r = r0 + dr;
                if (c >= 0 && r >= 0 && c < f.nx && r < f.ny && f.valid(c, r)) return {c, r};
            }
    return {c0, r0};
}

}  // namespace

TEST_CASE("terrain sweep = the frozen reference kernel, byte for byte: synthetic rasters, every observer class") {
    ViewshedSolver solver;
    // Sizes: ordinary, one or two rows or columns on a side of the observer, fewer rows than
    // the kernel interleaves, wider than a chunk (257 > 256 positions).
    const int sizes[][2] = {{61, 47}, {3, 9}, {9, 3}, {2, 2}, {1, 40}, {40, 1}, {300, 5}, {6, 300}, {13, 11}};
    unsigned seed = 1;
    for (const auto& sz : sizes) {
        const Heightfield h = randomTerrain(sz[0], sz[1], seed, true, seed % 2 == 0);
        ++seed;
        const glm::ivec2 obs[] = {{h.nx / 2, h.ny / 2}, {0, 0}, {h.nx - 1, h.ny - 1}, {h.nx - 1, 0}, {1, h.ny - 2},
                                  {h.nx / 3, 1}};
        for (glm::ivec2 o0 : obs) {
            const glm::ivec2 o = nearestValid(h, std::clamp(o0.x, 0, h.nx - 1), std::clamp(o0.y, 0, h.ny - 1));
            for (int lines : {1, 2, 3, 4, 6}) {
                ViewshedOptions opt;
                opt.observerHeight = 1.5;
                opt.targetHeight = 0.5;
                opt.sweepLines = lines;
                opt.lowestVisible = (lines + o.x) % 2 == 0;
                opt.shadowAltitude = (lines + o.y) % 2 == 1;
                opt.threads = 1 + (o.x + o.y + lines) % 3;
                checkSame(h, o, opt, solver, "synthetic " + std::to_string(h.nx) + "x" + std::to_string(h.ny));
            }
        }
    }
}

TEST_CASE("terrain sweep = the frozen reference kernel, byte for byte: real DEMs, 1/2/3/5 threads") {
    const std::string dir = std::string(VANTAGE_SHARED_DIR) + "/data/dems";
    const char* files[] = {"n43_utm17.tif", "r_volcano_northup_10m.tif", "dsm.tif", "Kilauea_utm.tif",
                           "srtm_bigtujunga30m_utm11.tif", "N42E001_filled_utm31n_90m.tif",
                           "N48W125_south_utm10n_30m.tif"};
    if (!std::filesystem::exists(dir + "/" + files[0])) {
        MESSAGE("skipped: the shared DEMs are not in " << dir << " (they are not part of a fresh clone)");
        return;
    }
    ViewshedSolver solver;
    int n = 0;
    for (const char* file : files) {
        const std::string path = dir + "/" + file;
        if (!std::filesystem::exists(path)) {
            MESSAGE("skipped: " << path << " not found");
            continue;
        }
        const Dem dem = readDem(path);
        const Heightfield& h = dem.field;
        const bool big = h.count() > 2000000;
        if (big && kAddressSanitizer) {
            // Under the sanitizers this raster took most of the pass's ~2 minutes: the Release
            // pass compares it; the others here take the same code paths.
            MESSAGE("skipped under the sanitizers (the Release pass compares it): " << path);
            continue;
        }
        const glm::ivec2 obs[] = {nearestValid(h, h.nx / 2, h.ny / 2), nearestValid(h, h.nx / 5, 4 * h.ny / 5),
                                  nearestValid(h, 0, h.ny / 3)};
        for (glm::ivec2 o : obs) {
            for (int lines : {1, 2, 3, 4, 6}) {
                for (int threads : {1, 2, 3, 5}) {
                    if (big && threads > 2) continue;  // (the 4.8 M-cell raster: fewer runs)
                    if (lines != 1 && lines != 4 && (threads == 2 || threads == 5)) continue;  // (likewise)
                    // Under the sanitizers one thread count, 3 (shares of unequal size): the
                    // pass took 82 s on the six rasters with all four.
                    if (kAddressSanitizer && threads != 3) continue;
                    ViewshedOptions opt;
                    opt.observerHeight = 2.0 + 10.0 * (n % 3);
                    opt.curvatureCoefficient = 0.85714;
                    opt.sweepLines = lines;
                    opt.threads = threads;
                    opt.maxDistance = n % 4 == 1 ? 0.3 * h.nx * h.cellX : 0.0;
                    checkSame(h, o, opt, solver, file);  // the states alone (the default)
                    ++n;
                }
                ViewshedOptions heights;  // and with the altitudes
                heights.sweepLines = lines;
                heights.threads = 2;
                heights.lowestVisible = true;
                heights.shadowAltitude = lines == 1;
                checkSame(h, o, heights, solver, file);
            }
        }
    }
}
