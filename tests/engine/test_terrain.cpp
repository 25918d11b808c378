// Tests of engine/terrain.h: the slope sweep and the exact R3 viewshed on synthetic terrains
// whose answers are known, and agreement with the brute-force R3 line of sight.
#include "engine/error.h"
#include "engine/terrain.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace vantage;

namespace {

Heightfield flat(int nx, int ny, float z = 100.0f, double cell = 10.0) {
    Heightfield h;
    h.nx = nx;
    h.ny = ny;
    h.cellX = h.cellY = cell;
    h.z.assign(h.count(), z);
    return h;
}

// Random smooth-ish terrain with sharp features: sums of bumps plus walls (a "city").
Heightfield randomTerrain(int nx, int ny, unsigned seed, bool walls) {
    Heightfield h = flat(nx, ny, 0.0f, 5.0);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (int b = 0; b < 12; ++b) {
        double cx = U(rng) * nx, cy = U(rng) * ny, r = 3 + U(rng) * nx / 4, a = U(rng) * 60;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                double q = ((i - cx) * (i - cx) + (j - cy) * (j - cy)) / (r * r);
                h.z[h.index(i, j)] += float(a * std::exp(-q));
            }
    }
    if (walls)
        for (int b = 0; b < 10; ++b) {
            int x0 = int(U(rng) * nx), y0 = int(U(rng) * ny);
            int w = 1 + int(U(rng) * 8), d = 1 + int(U(rng) * 8);
            float top = float(10 + U(rng) * 40);
            for (int j = y0; j < std::min(ny, y0 + d); ++j)
                for (int i = x0; i < std::min(nx, x0 + w); ++i) h.z[h.index(i, j)] += top;
        }
    return h;
}

std::size_t wrongVsR3(const Heightfield& h, const Viewshed& v, const ViewshedOptions& o) {
    std::size_t wrong = 0;
    for (int j = 0; j < h.ny; ++j)
        for (int i = 0; i < h.nx; ++i) {
            if (!h.valid(i, j)) continue;
            bool r3 = lineOfSightR3(h, v.observerCell, v.observerAltitude, {i, j}, o.targetHeight,
                                    o.curvatureCoefficient);
            wrong += r3 != (v.state[h.index(i, j)] == CellState::Visible);
        }
    return wrong;
}

}  // namespace

TEST_CASE("flat terrain without curvature is visible everywhere") {
    auto h = flat(64, 48);
    ViewshedOptions o;
    o.curvatureCoefficient = 0;
    for (auto m : {ViewshedMethod::Sweep, ViewshedMethod::Exact}) {
        o.method = m;
        auto v = computeViewshed(h, {20, 30}, o);
        CHECK(v.visibleCount == h.count());
        // Lowest visible altitude over flat ground seen from above: the ground itself.
        CHECK(v.lowestVisible[h.index(63, 0)] == doctest::Approx(100.0));
    }
}

TEST_CASE("a wall casts its exact shadow: lowest visible altitude is the sight line over the wall") {
    // Observer at column 10 (eye 2 m above a flat 100 m plain), a 10 m high wall on column 30.
    // Behind the wall the sight line over its top (column 30, height 110) at column c is
    // 102 + 8 (c - 10)/20: the height mode must give it exactly (no curvature), and cells are
    // hidden where the ground lies below it.
    auto h = flat(80, 41, 100.0f, 1.0);
    for (int j = 0; j < h.ny; ++j) h.z[h.index(30, j)] = 110.0f;
    ViewshedOptions o;
    o.curvatureCoefficient = 0;
    for (auto m : {ViewshedMethod::Sweep, ViewshedMethod::Exact}) {
        o.method = m;
        auto v = computeViewshed(h, {10, 20}, o);
        for (int c = 31; c < 80; ++c) {
            CAPTURE(c);
            CHECK(v.state[h.index(c, 20)] == CellState::Invisible);
            CHECK(v.lowestVisible[h.index(c, 20)] == doctest::Approx(102.0 + 8.0 * (c - 10) / 20.0));
        }
        CHECK(v.state[h.index(29, 20)] == CellState::Visible);
        CHECK(v.state[h.index(30, 20)] == CellState::Visible);  // the wall top itself
    }
}

TEST_CASE("earth curvature hides flat ground beyond the geometric horizon") {
    // Flat ground, eye 10 m up, cc = 1: ground targets are visible iff d <= sqrt(h D_earth / cc)
    // (~11.3 km), up to a cell of grid discretisation.
    auto h = flat(301, 3, 0.0f, 100.0);
    ViewshedOptions o;
    o.observerHeight = 10;
    o.curvatureCoefficient = 1.0;
    o.method = ViewshedMethod::Exact;
    auto v = computeViewshed(h, {0, 1}, o);
    double horizon = std::sqrt(10.0 * 12741994.0);
    for (int c = 2; c < 301; ++c) {
        double d = c * 100.0;
        if (std::abs(d - horizon) < 200) continue;
        CAPTURE(c);
        CHECK((v.state[h.index(c, 1)] == CellState::Visible) == (d < horizon));
    }
}

TEST_CASE("exact agrees with the brute-force R3 on every cell, sweep is close") {
    for (unsigned seed : {1u, 2u, 3u}) {
        for (bool walls : {false, true}) {
            auto h = randomTerrain(97, 83, seed, walls);
            ViewshedOptions o;
            o.observerHeight = 1.5 + seed;
            o.targetHeight = seed == 2 ? 1.0 : 0.0;
            o.curvatureCoefficient = seed == 3 ? 0.0 : 0.85714;
            glm::ivec2 obs{int(seed * 29) % 97, int(seed * 31) % 83};
            o.method = ViewshedMethod::Exact;
            o.exactHeights = true;
            auto exAlt = computeViewshed(h, obs, o);  // exact heights: every hidden cell re-walked too
            o.exactHeights = false;
            auto exAltCheap = computeViewshed(h, obs, o);  // the altitude, exact on the re-checked cells only
            o.lowestVisible = false;
            auto ex = computeViewshed(h, obs, o);  // visibility alone: only the uncertain verdicts re-checked
            o.lowestVisible = true;
            o.method = ViewshedMethod::Sweep;
            auto sw = computeViewshed(h, obs, o);
            std::size_t wrongExact = wrongVsR3(h, ex, o), wrongSweep = wrongVsR3(h, sw, o);
            MESSAGE("seed " << seed << std::string(walls ? " city" : " hills") << ": sweep wrong " << wrongSweep
                            << ", exact wrong " << wrongExact << ", exact re-checked "
                            << ex.exactChecks << " of " << h.count() << " (with the altitude " << exAlt.exactChecks
                            << ")");
            CHECK(wrongExact == 0);
            CHECK(wrongVsR3(h, exAlt, o) == 0);
            // Without exactHeights the altitude costs no extra re-checks (the viewer's and the
            // contours' case): the same cells as visibility alone, the same verdicts.
            CHECK(wrongVsR3(h, exAltCheap, o) == 0);
            CHECK(exAltCheap.exactChecks == ex.exactChecks);
            CHECK(exAlt.exactChecks > ex.exactChecks);
            CHECK(wrongSweep < h.count() / 20);
            CHECK(ex.exactChecks < h.count() / 2);
        }
    }
}

TEST_CASE("nodata never blocks and is never a target") {
    auto h = flat(50, 21, 100.0f, 1.0);
    for (int j = 0; j < h.ny; ++j) h.z[h.index(25, j)] = NAN;  // a nodata column
    h.z[h.index(26, 10)] = 200.0f;                             // a tower just behind it
    ViewshedOptions o;
    o.curvatureCoefficient = 0;
    for (auto m : {ViewshedMethod::Sweep, ViewshedMethod::Exact}) {
        o.method = m;
        auto v = computeViewshed(h, {5, 10}, o);
        CHECK(v.state[h.index(25, 10)] == CellState::NoData);
        CHECK(v.state[h.index(24, 10)] == CellState::Visible);
        CHECK(v.state[h.index(26, 10)] == CellState::Visible);
        CHECK(v.state[h.index(40, 10)] == CellState::Invisible);  // behind the tower
        CHECK(v.state[h.index(40, 0)] == CellState::Visible);     // nodata did not block this
        CHECK(std::isnan(v.lowestVisible[h.index(25, 3)]));
    }
}

TEST_CASE("max distance marks cells out of range") {
    auto h = flat(41, 41, 0.0f, 10.0);
    ViewshedOptions o;
    o.maxDistance = 100.0;
    auto v = computeViewshed(h, {20, 20}, o);
    CHECK(v.state[h.index(30, 20)] == CellState::Visible);       // exactly 100 m
    CHECK(v.state[h.index(31, 20)] == CellState::OutOfRange);
    CHECK(v.state[h.index(28, 28)] == CellState::OutOfRange);    // 113 m
    CHECK(v.visibleCount < h.count() / 2);
}

TEST_CASE("results do not depend on the thread count") {
    auto h = randomTerrain(151, 137, 7, true);
    ViewshedOptions o;
    for (auto m : {ViewshedMethod::Sweep, ViewshedMethod::Exact}) {
        o.method = m;
        o.threads = 1;
        auto ref = computeViewshed(h, {40, 90}, o);
        for (int t : {2, 3, 5}) {
            o.threads = t;
            auto v = computeViewshed(h, {40, 90}, o);
            CHECK(v.state == ref.state);
            CHECK(v.lowestVisible == ref.lowestVisible);
            CHECK(v.visibleCount == ref.visibleCount);
        }
    }
}

TEST_CASE("ViewshedSolver: repeated solves equal the one-off call, buffers reused, altitude optional") {
    auto h = randomTerrain(151, 137, 11, true);
    auto small = randomTerrain(40, 70, 12, false);
    ViewshedSolver solver;
    Viewshed v;
    // Centre, corners (one quadrant only), edges, then another raster size and back.
    const std::vector<std::pair<const Heightfield*, glm::ivec2>> runs = {
        {&h, {75, 68}}, {&h, {0, 0}}, {&h, {150, 136}}, {&h, {150, 0}}, {&h, {0, 100}},
        {&small, {20, 35}}, {&small, {39, 0}}, {&h, {3, 135}}};
    for (auto m : {ViewshedMethod::Sweep, ViewshedMethod::Exact})
        for (int threads : {1, 2, 7})
            for (const auto& run : runs) {
                const Heightfield* dem = run.first;   // not a structured binding: clang 14 cannot
                const glm::ivec2 obs = run.second;    // CAPTURE one
                CAPTURE(obs.x);
                CAPTURE(obs.y);
                CAPTURE(threads);
                ViewshedOptions o;
                o.method = m;
                o.threads = threads;
                ViewshedOptions one = o;
                one.threads = 1;
                const Viewshed ref = computeViewshed(*dem, obs, one);
                solver.solve(*dem, obs, o, v);
                CHECK(v.state == ref.state);
                CHECK(v.lowestVisible == ref.lowestVisible);
                CHECK(v.visibleCount == ref.visibleCount);
                o.lowestVisible = false;
                solver.solve(*dem, obs, o, v);
                CHECK(v.state == ref.state);
                CHECK(v.visibleCount == ref.visibleCount);
                CHECK(v.lowestVisible.empty());
            }
}

TEST_CASE("exact: the lowest visible altitude is R3's on the re-checked cells, more often than the sweep's") {
    // Bisection-free check with the brute-force R3: a cell's lowest visible altitude a is right
    // iff a target just above a is visible and one just below is hidden. The exact method walks
    // every crossing of the cells it re-checks (the uncertain ones, near shadow edges), so it is
    // exact there and keeps the sweep's estimate elsewhere: it must be right on more hidden cells
    // than the sweep, and on visible cells (target height 0) the altitude is the ground itself.
    auto h = randomTerrain(97, 83, 5, true);
    ViewshedOptions o;
    o.curvatureCoefficient = 0.0;
    const glm::ivec2 obs{30, 40};
    auto rightOn = [&](const Viewshed& v, std::size_t& hidden) {
        std::size_t right = 0;
        hidden = 0;
        for (int j = 0; j < h.ny; ++j)
            for (int i = 0; i < h.nx; ++i) {
                const std::size_t c = h.index(i, j);
                const double ground = h.z[c], a = v.lowestVisible[c];
                if (v.state[c] == CellState::Visible) {
                    CHECK(a == doctest::Approx(ground));
                    continue;
                }
                if (v.state[c] != CellState::Invisible) continue;
                ++hidden;
                const double eps = 1e-3 * (1.0 + std::abs(a));
                const bool above = lineOfSightR3(h, obs, v.observerAltitude, {i, j}, a + eps - ground, 0.0);
                const bool below = lineOfSightR3(h, obs, v.observerAltitude, {i, j}, a - eps - ground, 0.0);
                right += above && !below;
            }
        return right;
    };
    o.method = ViewshedMethod::Sweep;
    std::size_t hiddenSweep = 0, hiddenExact = 0;
    const std::size_t rightSweep = rightOn(computeViewshed(h, obs, o), hiddenSweep);
    o.method = ViewshedMethod::Exact;
    const Viewshed ex = computeViewshed(h, obs, o);
    const std::size_t rightExact = rightOn(ex, hiddenExact);
    MESSAGE("lowest visible altitude right (R3) on hidden cells: sweep " << rightSweep << " of " << hiddenSweep
                                                                          << ", exact " << rightExact << " of "
                                                                          << hiddenExact << " (" << ex.exactChecks
                                                                          << " re-checked)");
    CHECK(hiddenExact > 500);
    CHECK(rightExact > rightSweep);
}

TEST_CASE("sweep with more grid lines crossed exactly: fewer wrong cells, thread-independent, 1 = the classic sweep") {
    // eq. (2.3) taken k lines at a time interpolates S once every k lines: the error (which comes
    // from that interpolation alone) must drop as k grows, on hills and on cities.
    std::size_t total[4] = {0, 0, 0, 0};
    for (unsigned seed : {1u, 2u, 3u}) {
        for (bool walls : {false, true}) {
            auto h = randomTerrain(97, 83, seed, walls);
            ViewshedOptions o;
            o.observerHeight = 1.5 + seed;
            o.curvatureCoefficient = seed == 3 ? 0.0 : 0.85714;
            const glm::ivec2 obs{int(seed * 29) % 97, int(seed * 31) % 83};
            for (int lines = 1; lines <= 4; ++lines) {
                o.sweepLines = lines;
                o.threads = 1;
                const Viewshed ref = computeViewshed(h, obs, o);
                total[lines - 1] += wrongVsR3(h, ref, o);
                for (int threads : {2, 5}) {
                    o.threads = threads;
                    const Viewshed v = computeViewshed(h, obs, o);
                    CHECK(v.state == ref.state);
                    CHECK(v.lowestVisible == ref.lowestVisible);
                }
            }
        }
    }
    MESSAGE("wrong cells against R3, 6 terrains, sweep with 1 / 2 / 3 / 4 lines: " << total[0] << " / " << total[1]
                                                                                   << " / " << total[2] << " / "
                                                                                   << total[3]);
    CHECK(total[1] < total[0]);
    CHECK(total[2] < total[1]);
    CHECK(total[3] < total[0] / 2);
    ViewshedOptions bad;
    bad.sweepLines = 0;
    try {
        computeViewshed(flat(5, 5), {2, 2}, bad);
        FAIL("sweepLines = 0 was accepted");
    } catch (const InputError& e) {
        CHECK(e.field == "sweepLines");
    }
}

TEST_CASE("sweep with more lines than a quadrant has rows: completes, the same for any thread count") {
    // A quadrant of fewer rows than sweepLines once made the row scheduler wait on the row itself
    // (engine/terrain.cpp, claimLag). Small rasters, observers on and next to the edges; each solve
    // must return, agree across thread counts, and classify every valid cell.
    for (int lines : {2, 4, 8, 64}) {
        for (glm::ivec2 size : {glm::ivec2{2, 2}, glm::ivec2{3, 5}, glm::ivec2{7, 3}, glm::ivec2{12, 9}}) {
            auto h = randomTerrain(size.x, size.y, unsigned(lines + size.x), true);
            for (glm::ivec2 obs : {glm::ivec2{0, 0}, glm::ivec2{size.x - 1, 1}, glm::ivec2{size.x / 2, size.y - 1}}) {
                CAPTURE(lines);
                CAPTURE(size.x);
                CAPTURE(size.y);
                ViewshedOptions o;
                o.sweepLines = lines;
                o.threads = 1;
                const Viewshed ref = computeViewshed(h, obs, o);
                std::size_t classified = 0;
                for (CellState st : ref.state) classified += st == CellState::Visible || st == CellState::Invisible;
                CHECK(classified == h.count());
                for (int threads : {2, 3, 5}) {
                    o.threads = threads;
                    const Viewshed v = computeViewshed(h, obs, o);
                    CHECK(v.state == ref.state);
                    CHECK(v.lowestVisible == ref.lowestVisible);
                }
            }
        }
    }
}

TEST_CASE("cumulative viewshed counts observers") {
    auto h = flat(30, 30, 0.0f, 10.0);
    for (int j = 0; j < 30; ++j) h.z[h.index(15, j)] = 50.0f;  // a wall splitting the map
    ViewshedOptions o;
    o.curvatureCoefficient = 0;
    auto counts = cumulativeViewshed(h, {{{5, 15}, 2.0}, {{25, 15}, 2.0}}, o);
    CHECK(counts[h.index(2, 15)] == 1);    // only the west observer
    CHECK(counts[h.index(28, 15)] == 1);   // only the east one
    CHECK(counts[h.index(15, 15)] == 2);   // the wall top: both
}

TEST_CASE("bad observers and options are clear errors") {
    auto h = flat(10, 10);
    h.z[h.index(3, 3)] = NAN;
    ViewshedOptions o;
    CHECK_THROWS_WITH_AS(computeViewshed(h, {10, 2}, o), doctest::Contains("outside the raster"),
                         InputError);
    CHECK_THROWS_WITH_AS(computeViewshed(h, {-1, 2}, o), doctest::Contains("outside the raster"),
                         InputError);
    CHECK_THROWS_WITH_AS(computeViewshed(h, {3, 3}, o), doctest::Contains("nodata"), InputError);
    o.observerHeight = NAN;
    try {
        computeViewshed(h, {1, 1}, o);
        FAIL("a NaN observer height was accepted");
    } catch (const InputError& e) {
        CHECK(e.field == "observerHeight");
    }
    o.observerHeight = 2;
    o.maxDistance = -5;
    CHECK_THROWS_AS(computeViewshed(h, {1, 1}, o), InputError);
    CHECK_THROWS_AS(parseViewshedMethod("fast"), InputError);
    Heightfield empty;
    CHECK_THROWS_AS(computeViewshed(empty, {0, 0}, ViewshedOptions{}), InputError);
}
