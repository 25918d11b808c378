// Tests of the exact method's visibility certificate (engine/terrain_exact_pyramid.h): the pyramid
// walk alone gives R3's verdict (lineOfSightR3) on every valid cell of grids built to defeat its
// shortcuts (terraces of ties, spikes, walls and holes of nodata, observers on edges and corners,
// curvature of either sign, cells that are not square), and the exact method that uses it after
// its first outward crossings equals R3 on every cell, for any thread count, on a sea horizon
// where nearly every re-checked cell goes through the pyramid.
#include "engine/terrain.h"
#include "engine/terrain_exact_pyramid.h"
#include "engine/terrain_sweep.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace vantage;

namespace {

Heightfield grid(int nx, int ny, double cx, double cy, float z = 0.0f) {
    Heightfield h;
    h.nx = nx;
    h.ny = ny;
    h.cellX = cx;
    h.cellY = cy;
    h.z.assign(h.count(), z);
    return h;
}

// Cells where the pyramid walk and lineOfSightR3 disagree.
std::size_t pyramidWrong(const Heightfield& h, glm::ivec2 o, double oh, double th, double cc, int threads = 0) {
    const std::vector<std::uint8_t> v = terrain_exact::pyramidVisibility(h, o, oh, th, cc, threads);
    const double zo = double(h.z[h.index(o.x, o.y)]) + oh;
    std::size_t wrong = 0;
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < h.nx; ++i) {
            if (!h.valid(i, j) || glm::ivec2(i, j) == o) continue;
            wrong += (v[h.index(i, j)] == 1) != lineOfSightR3(h, o, zo, {i, j}, th, cc);
        }
    return wrong;
}

std::size_t exactWrong(const Heightfield& h, const Viewshed& v, const ViewshedOptions& o) {
    std::size_t wrong = 0;
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < h.nx; ++i) {
            if (!h.valid(i, j) || v.state[h.index(i, j)] == CellState::OutOfRange) continue;
            wrong += (v.state[h.index(i, j)] == CellState::Visible) !=
                     lineOfSightR3(h, v.observerCell, v.observerAltitude, {i, j}, o.targetHeight, o.curvatureCoefficient);
        }
    return wrong;
}

// Observers: the middle, the four corners, the middle of each edge, one cell in from a corner.
std::vector<glm::ivec2> observers(const Heightfield& h) {
    const int X = h.nx - 1, Y = h.ny - 1;
    return {{X / 2, Y / 2}, {0, 0}, {X, 0}, {0, Y}, {X, Y}, {X / 2, 0}, {0, Y / 2}, {X, Y / 3}, {X / 3, Y}, {1, 1}};
}

}  // namespace

TEST_CASE("exact pyramid: terraces of integer heights (ties everywhere), every observer class, R3's verdict on every cell") {
    // Heights on a few levels with flat runs: sight lines graze terrace edges and land on
    // crossings exactly (P = 0 in the tie predicate), and whole blocks have bounds equal to the
    // target's slope, which must not be skipped.
    for (unsigned seed : {1u, 2u, 3u}) {
        Heightfield h = grid(45, 38, seed == 2 ? 30.0 : 1.0, seed == 3 ? 2.0 : (seed == 2 ? 30.0 : 1.0));
        std::mt19937 rng(seed);
        for (int j = 0; j < h.ny; ++j)
            for (int i = 0; i < h.nx; ++i) h.z[h.index(i, j)] = float(((i / 3 + j / 4) % 4) + (rng() % 7 == 0 ? 1 : 0));
        for (glm::ivec2 o : observers(h))
            for (double oh : {0.0, 1.0, 2.0})
                for (double th : {0.0, 1.0}) {
                    CAPTURE(seed);
                    CAPTURE(o.x);
                    CAPTURE(o.y);
                    CAPTURE(oh);
                    CAPTURE(th);
                    CHECK(pyramidWrong(h, o, oh, th, 0.0) == 0);
                }
    }
}

TEST_CASE("exact pyramid: spikes, walls with nodata holes, curvature of either sign, cells not square") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (int variant = 0; variant < 4; ++variant) {
        Heightfield h = grid(73, 61, variant == 1 ? 25.0 : 10.0, variant == 1 ? 40.0 : 10.0, 100.0f);
        // Gentle hills, then single-node spikes (a spike between the nodes of a block's corner
        // is what a bound taken over the wrong nodes would miss), then walls, then holes.
        for (int j = 0; j < h.ny; ++j)
            for (int i = 0; i < h.nx; ++i)
                h.z[h.index(i, j)] += float(20.0 * std::sin(i * 0.21) * std::cos(j * 0.17));
        for (int k = 0; k < 40; ++k) h.z[h.index(int(U(rng) * h.nx), int(U(rng) * h.ny))] += float(30 + U(rng) * 200);
        for (int k = 0; k < 6; ++k) {
            const int x0 = int(U(rng) * h.nx), y0 = int(U(rng) * h.ny), len = 5 + int(U(rng) * 20);
            const bool horizontal = U(rng) < 0.5;
            for (int s = 0; s < len; ++s) {
                const int i = horizontal ? std::min(h.nx - 1, x0 + s) : x0, j = horizontal ? y0 : std::min(h.ny - 1, y0 + s);
                h.z[h.index(i, j)] = 180.0f;
            }
        }
        for (int k = 0; k < 120; ++k) h.z[h.index(int(U(rng) * h.nx), int(U(rng) * h.ny))] = NAN;
        const double cc = variant == 2 ? -3000.0 : (variant == 3 ? 0.0 : 3000.0);  // curvature strong enough to matter here
        for (glm::ivec2 o : observers(h)) {
            if (!h.valid(o.x, o.y)) h.z[h.index(o.x, o.y)] = 100.0f;
            for (double oh : {1.0, 40.0}) {
                CAPTURE(variant);
                CAPTURE(o.x);
                CAPTURE(o.y);
                CAPTURE(oh);
                CHECK(pyramidWrong(h, o, oh, 0.0, cc) == 0);
                CHECK(pyramidWrong(h, o, oh, 5.0, cc) == 0);
            }
        }
    }
}

TEST_CASE("exact pyramid: a sea horizon (the bound meets the target's slope within 1e-6) and long visible rays") {
    // Flat sea with curvature, the observer 20 m up on the coast: crossing slopes rise toward
    // the horizon, so a visible target's steepest crossing is the last one, a hair below its own
    // slope, and the walk must certify hundreds of crossings behind it by bounds alone.
    Heightfield h = grid(401, 331, 100.0, 100.0, 0.0f);
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < 30; ++i) h.z[h.index(i, j)] = float(5 + (i * 7 + j * 3) % 11);  // the coast
    for (int k = 0; k < 9; ++k) h.z[h.index(60 + 37 * k, 40 + 29 * k)] = 35.0f;           // islands
    h.z[h.index(200, 160)] = NAN;
    for (glm::ivec2 o : {glm::ivec2(29, 165), glm::ivec2(0, 0), glm::ivec2(200, 330)}) {
        CAPTURE(o.x);
        CAPTURE(o.y);
        CHECK(pyramidWrong(h, o, 20.0, 0.0, 0.85714) == 0);
        CHECK(pyramidWrong(h, o, 20.0, 2.0, 0.85714, 3) == 0);
    }
}

TEST_CASE("exact method on a sea horizon: R3 on every cell, most re-checks through the pyramid, any thread count") {
    Heightfield h = grid(361, 301, 100.0, 100.0, 0.0f);
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < 20; ++i) h.z[h.index(i, j)] = float(3 + (i * 5 + j * 7) % 13);
    for (int k = 0; k < 7; ++k) h.z[h.index(90 + 31 * k, 30 + 37 * k)] = 25.0f;
    for (int j = 100; j < 110; ++j) h.z[h.index(150, j)] = NAN;
    ViewshedOptions o;
    o.method = ViewshedMethod::Exact;
    o.observerHeight = 20.0;
    o.lowestVisible = false;
    for (double md : {0.0, 15000.0}) {
        o.maxDistance = md;
        o.threads = 1;
        const Viewshed ref = computeViewshed(h, {19, 150}, o);
        CAPTURE(md);
        MESSAGE("sea, max distance " << md << ": " << ref.exactChecks << " re-checked, " << ref.visibleCount << " visible");
        CHECK(ref.exactChecks > 2000);  // the case does reach the pyramid walk
        CHECK(exactWrong(h, ref, o) == 0);
        for (int t : {2, 3}) {
            o.threads = t;
            const Viewshed v = computeViewshed(h, {19, 150}, o);
            CHECK(v.state == ref.state);
            CHECK(v.visibleCount == ref.visibleCount);
        }
    }
}

TEST_CASE("exact pyramid: on the sea horizon the walk decides few crossings exactly, far fewer than the rays have") {
    // The point of the pyramid: a visible target's long ray is certified by blocks, not crossing
    // by crossing (the R3 walk needs |dx| + |dy| - 2 crossings per visible cell).
    Heightfield h = grid(301, 251, 100.0, 100.0, 0.0f);
    const glm::ivec2 o(150, 125);
    terrain_exact::WalkCount count;
    const std::vector<std::uint8_t> v = terrain_exact::pyramidVisibility(h, o, 20.0, 0.0, 0.85714, 0, &count);
    long long rayCrossings = 0;
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < h.nx; ++i)
            if (v[h.index(i, j)] == 1) rayCrossings += std::max(0, std::abs(i - o.x) + std::abs(j - o.y) - 2);
    MESSAGE("sea: " << count.crossings << " crossings decided exactly, " << count.blocks << " blocks, against "
                    << rayCrossings << " crossings on the visible cells' rays");
    CHECK(count.crossings * 10 < rayCrossings);
    CHECK(pyramidWrong(h, o, 20.0, 0.0, 0.85714) == 0);
}

TEST_CASE("exact heights through the pyramid's branch and bound: R3's max crossing slope bit for bit on every cell") {
    // The altitude of a re-checked cell is float(max(z, zo + S d + c)) with S R3's max crossing
    // slope in double (terrain_sweep::maxCrossingSlopeR3, the full walk); long rays take the
    // pyramid's branch and bound, which must find the same double. Cells not re-checked are the
    // ground, which is the same formula's value there.
    Heightfield h = grid(181, 163, 30.0, 30.0, 0.0f);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < h.nx; ++i)
            h.z[h.index(i, j)] = i < 60 ? float(int(40 * std::sin(i * 0.11) * std::cos(j * 0.07)) + 40) : 0.0f;
    for (int k = 0; k < 30; ++k) h.z[h.index(int(U(rng) * h.nx), int(U(rng) * h.ny))] += float(20 + 60 * U(rng));
    for (int k = 0; k < 60; ++k) h.z[h.index(int(U(rng) * h.nx), int(U(rng) * h.ny))] = NAN;
    for (glm::ivec2 o : {glm::ivec2(59, 80), glm::ivec2(0, 162), glm::ivec2(120, 0)}) {
        if (!h.valid(o.x, o.y)) h.z[h.index(o.x, o.y)] = 10.0f;
        ViewshedOptions opt;
        opt.method = ViewshedMethod::Exact;
        opt.observerHeight = 15.0;
        opt.exactHeights = true;
        opt.shadowAltitude = true;
        const Viewshed v = computeViewshed(h, o, opt);
        const double ccOverD = opt.curvatureCoefficient / terrain_sweep::kEarthDiameter;
        std::size_t wrong = 0, cells = 0;
        for (int j = 0; j < h.ny; ++j)
            for (int i = 0; i < h.nx; ++i) {
                const std::size_t c = h.index(i, j);
                if (!h.valid(i, j) || glm::ivec2(i, j) == o) continue;
                const double dx = (i - o.x) * h.cellX, dy = (j - o.y) * h.cellY;
                const double d2 = dx * dx + dy * dy, d = std::sqrt(d2), curv = ccOverD * d2;
                const double s = terrain_sweep::maxCrossingSlopeR3(h, o, v.observerAltitude, {i, j}, ccOverD);
                const float want = std::isfinite(s) ? float(std::max(double(h.z[c]), v.observerAltitude + s * d + curv))
                                                    : h.z[c];
                ++cells;
                wrong += v.lowestVisible[c] != want;
            }
        CAPTURE(o.x);
        CAPTURE(o.y);
        MESSAGE("heights: " << v.exactChecks << " re-checked of " << cells);
        CHECK(wrong == 0);
        CHECK(v.exactChecks > cells / 4);
    }
}

namespace {

// Gentle relief (amplitude 0.005 cell sizes) on a plateau at `base` metres: near-ties everywhere
// (sight lines from just above the ground graze the relief), the slopes' float rounding set by
// |z| + |z_o| over distances of a few cells.
Heightfield plateau(double base, double cell, bool square) {
    Heightfield h = grid(121, 97, cell, square ? cell : 1.3 * cell);
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < h.nx; ++i)
            h.z[h.index(i, j)] = float(base + 0.005 * cell * std::sin(i * 0.3) * std::cos(j * 0.2));
    return h;
}

// The exact method's states alone, from `observerHeight` up, with curvature coefficient cc.
ViewshedOptions exactStates(double observerHeight, double cc) {
    ViewshedOptions opt;
    opt.method = ViewshedMethod::Exact;
    opt.observerHeight = observerHeight;
    opt.curvatureCoefficient = cc;
    opt.lowestVisible = false;
    return opt;
}

}  // namespace

TEST_CASE("exact method on high plateaus of small cells: the bracket's float rounding bound, R3 on every cell, exact heights") {
    // At z ~ 4000 m the float slopes of crossings a metre away err by ~1e-4 (u (|z| + |z_o|) / d),
    // ten times the fixed tolerance 1e-5 the method once had alone. With relief, the verdict of
    // a cell left out must be the bracket's, not the float S's (S strays out of the bracket by
    // its roundings: the method got up to 47 cells of these grids wrong that way).
    for (double base : {4000.0, 8000.0})
        for (double cell : {0.25, 1.0})
            for (bool square : {false, true}) {
                const Heightfield h = plateau(base, cell, square);
                const glm::ivec2 o(60, 48);
                for (double oh : {0.001, 1.5})
                    for (double cc : {0.0, 0.85714}) {
                        const ViewshedOptions opt = exactStates(oh, cc);
                        CAPTURE(base);
                        CAPTURE(cell);
                        CAPTURE(square);
                        CAPTURE(oh);
                        CAPTURE(cc);
                        const Viewshed v = computeViewshed(h, o, opt);
                        CHECK(exactWrong(h, v, opt) == 0);
                    }
            }
    // A flat plateau (heights exact in float) with curvature, a sea horizon at 4000 and 8000 m a
    // few cells away: the bracket is as narrow as the data (S_lo ~ S_hi), the targets near the
    // horizon tie with it to float resolution, and the observer's altitude in float (z_o to a
    // unit of 2^-24 |z_o|: ~2e-4 m at 4000 m) moves the slopes more than 1e-5. Without the
    // rounding bound (slopeErr) hundreds of cells are wrong here.
    for (double base : {4000.0, 8000.0})
        for (double cell : {0.25, 1.0})
            for (double cc : {3000.0, 300.0, 0.85714})
                for (double oh : {0.001, 0.01}) {
                    Heightfield h = grid(101, 83, cell, 1.3 * cell, float(base));
                    const ViewshedOptions opt = exactStates(oh, cc);
                    CAPTURE(base);
                    CAPTURE(cell);
                    CAPTURE(cc);
                    CAPTURE(oh);
                    const Viewshed v = computeViewshed(h, {50, 41}, opt);
                    CHECK(exactWrong(h, v, opt) == 0);
                }
    // Exact heights (viewshed --mode height --method exact): R3's altitude on every cell.
    const Heightfield h = plateau(4000.0, 0.25, false);
    const glm::ivec2 o(60, 48);
    ViewshedOptions opt;
    opt.method = ViewshedMethod::Exact;
    opt.observerHeight = 0.001;
    opt.exactHeights = true;
    const Viewshed v = computeViewshed(h, o, opt);
    CHECK(exactWrong(h, v, opt) == 0);
    const double ccOverD = opt.curvatureCoefficient / terrain_sweep::kEarthDiameter;
    std::size_t wrong = 0;
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < h.nx; ++i) {
            if (glm::ivec2(i, j) == o) continue;
            const std::size_t c = h.index(i, j);
            const double dx = (i - o.x) * h.cellX, dy = (j - o.y) * h.cellY;
            const double d2 = dx * dx + dy * dy, d = std::sqrt(d2), curv = ccOverD * d2;
            const double s = terrain_sweep::maxCrossingSlopeR3(h, o, v.observerAltitude, {i, j}, ccOverD);
            const float want = std::isfinite(s) ? float(std::max(double(h.z[c]), v.observerAltitude + s * d + curv)) : h.z[c];
            wrong += v.lowestVisible[c] != want;
        }
    CHECK(wrong == 0);
}

TEST_CASE("exact method: a 30 m grid seen from 1 mm up, where the old heuristic bracket exceeded R3's S (by 4.6e-7)") {
    // The bracket was once a heuristic (the node slopes at the cell's own crossing distance):
    // here its S_lo at cell (67, 49) exceeded R3's max crossing slope by 4.6e-7 (|S| = 1.2e-3),
    // 140 times its rounding bound, and only an empirical slack of 1e-5 (1 + |S|) sent the
    // (visible) cell to the re-check. The bracket is now a proof (terrain_sweep.h: every ray
    // through the crossed segment) with rounding bounds alone, and must get this cell right.
    const Heightfield h = plateau(0.0, 30.0, true);
    for (double cc : {0.0, 0.85714}) {
        const ViewshedOptions opt = exactStates(0.001, cc);
        CAPTURE(cc);
        const Viewshed v = computeViewshed(h, {60, 48}, opt);
        CHECK(exactWrong(h, v, opt) == 0);
    }
}

TEST_CASE("exact method: with the bracket a proof, a flat sea seen from 20 m is settled without re-checks inside the horizon") {
    // Flat ground: every crossing's slope rises with distance up to the horizon, so each cell's
    // target slope exceeds S by only about slope'(d) h (about 2e-6 at 12 km, 45 m cells): the old bracket's
    // slack (1e-5 (1 + |S|)) sent nearly every cell beyond 3 km to the re-check. The proven
    // bracket is as narrow as its distance ranges allow; all cells are visible (the grid's far
    // corner, 12.7 km, is inside the 17 km horizon) and the re-checks are a small fraction.
    Heightfield h = grid(401, 401, 45.0, 45.0, 0.0f);
    for (double cc : {0.85714, 0.0}) {
        const ViewshedOptions opt = exactStates(20.0, cc);
        CAPTURE(cc);
        const Viewshed v = computeViewshed(h, {200, 200}, opt);
        CHECK(v.visibleCount == h.count());
        CHECK(v.exactChecks < h.count() / 100);
        CHECK(exactWrong(h, v, opt) == 0);
    }
}

TEST_CASE("exact method on rough random terrain with nodata: R3 on every cell for every observer class, curvature of either sign") {
    // The bracket's recurrences (the two upwind segments, the other grid line's crossing, the
    // axes, the diagonal, the cells next to the observer) on ground that changes from node to
    // node, with holes of nodata (crossings through them never block, never count in S_lo).
    for (unsigned seed : {7u, 8u}) {
        Heightfield h = grid(53, 41, 10.0, seed == 7 ? 10.0 : 13.0);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<float> U(0.0f, 40.0f);
        for (float& z : h.z) z = U(rng);
        for (int k = 0; k < 60; ++k) h.z[rng() % h.z.size()] = std::numeric_limits<float>::quiet_NaN();
        for (glm::ivec2 o : observers(h)) {
            if (!h.valid(o.x, o.y)) h.z[h.index(o.x, o.y)] = 10.0f;
            for (double oh : {0.0, 5.0, 60.0})
                for (double cc : {0.85714, -2000.0, 5000.0}) {
                    const ViewshedOptions opt = exactStates(oh, cc);
                    CAPTURE(seed);
                    CAPTURE(o.x);
                    CAPTURE(o.y);
                    CAPTURE(oh);
                    CAPTURE(cc);
                    const Viewshed v = computeViewshed(h, o, opt);
                    CHECK(exactWrong(h, v, opt) == 0);
                }
        }
    }
}

TEST_CASE("exact method: blockers next to a low observer settle the cells they hide (the near-observer bound), R3 on every cell") {
    // Flat ground seen from 2 m with a few 30 m spikes 2 to 4 cells from the observer: each hides
    // a narrow wedge. L, a min over the sweep's tree, goes around a spike (the tree's paths from
    // a cell in the wedge also pass beside it), so the bracket alone re-checks the hidden cells;
    // the bound along rays from the observer (SlopeSweep::nearBounds) settles them.
    Heightfield h = grid(161, 161, 30.0, 30.0, 0.0f);
    const glm::ivec2 o(80, 80);
    for (glm::ivec2 s : {glm::ivec2(82, 81), glm::ivec2(77, 83), glm::ivec2(80, 77), glm::ivec2(84, 80), glm::ivec2(79, 79)})
        h.z[h.index(s.x, s.y)] = 30.0f;
    for (double cc : {0.85714, 0.0}) {
        ViewshedOptions opt = exactStates(2.0, cc);
        CAPTURE(cc);
        const Viewshed v = computeViewshed(h, o, opt);
        CHECK(exactWrong(h, v, opt) == 0);
        const std::size_t hidden = h.count() - v.visibleCount;
        CHECK(hidden > h.count() / 10);
        // Without the bound 21,414 cells were re-checked here (most hidden ones and visible ones
        // whose H, a max over the tree, holds a spike); with it 8,595, mostly visible ones.
        CHECK(v.exactChecks < hidden * 3 / 4);
        opt.lowestVisible = true;  // the altitude run (rowSegment's bracket): the same cells
        const Viewshed alt = computeViewshed(h, o, opt);
        CHECK(alt.visibleCount == v.visibleCount);
        CHECK(alt.exactChecks == v.exactChecks);
    }
}
