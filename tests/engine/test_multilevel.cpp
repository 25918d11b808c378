// Tests of engine/multilevel.h, the multi-resolution algorithm of §2.3-2.4: the finest
// classification agrees with the single-level sweep at the same h wherever the single level is
// clear of the shadow boundary (|psi| > 2h), the surely visible / hidden classes of the coarse
// levels are never contradicted by the single level or the exact psi, the work grows like N^{d-1},
// results do not depend on the thread count, and bad options are InputErrors naming the option.
#include "engine/default_scene.h"
#include "engine/error.h"
#include "engine/io/scene.h"
#include "engine/multilevel.h"
#include "engine/visibility.h"
#include "tests/engine/input_error_of.h"
#include "tests/engine/raster_fixtures.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

using namespace vantage;

namespace {

Occluders<3> sphereBoxScene() {  // the sphere + box of the example scene, and a ball
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{{0.3, 0.5, 0.5}, 0.1});
    occ.primitives.push_back(Box<3>{{0.6, 0.2, 0.3}, {0.75, 0.45, 0.6}});
    occ.primitives.push_back(Ball<3>{{0.7, 0.8, 0.25}, 0.12});
    return occ;
}
// Well clear of the occluders (phi = 0.35): psi <= phi(x_o) everywhere, so Case 2 can only hold
// on cells with (E + half diagonal) < phi(x_o); an observer next to an occluder leaves the coarse
// levels inconclusive on the visible side (docs/multilevel.md).
const glm::dvec3 kObs3{0.1117, 0.4871, 0.8919};

Occluders<2> circlesScene() {
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{0.55, 0.5}, 0.15});
    occ.primitives.push_back(Ball<2>{{0.3, 0.8}, 0.07});
    occ.primitives.push_back(Box<2>{{0.25, 0.15}, {0.4, 0.3}});
    return occ;
}
const glm::dvec2 kObs2{0.1234, 0.4567};

// A terrain of 49 x 49 cells of 10 m: a hill, a ridge, a one-cell spike 70 m high (narrower than
// a coarse cell: the coarse levels must not miss its shadow) and a nodata hole; optionally three
// boxes standing on it (a mixed scene: the tiles above the terrain drop it, from the pyramid).
Occluders<3> terrainScene(bool boxes) {
    Heightfield h = testing::makeRaster(49, 49, 10.0, [](double x, double y) {
        double z = 90.0 * std::exp(-((x - 300) * (x - 300) + (y - 260) * (y - 260)) / (2 * 60.0 * 60.0));
        z += 40.0 * std::exp(-(x - 180) * (x - 180) / (2 * 15.0 * 15.0)) * (y > 120 && y < 400 ? 1.0 : 0.2);
        z += 6.0 * std::sin(x / 37.0) * std::cos(y / 23.0);
        if (std::abs(x - 250) < 1 && std::abs(y - 100) < 1) z += 70.0;
        return z;
    });
    h.z[h.index(40, 30)] = std::numeric_limits<float>::quiet_NaN();
    h.z[h.index(41, 30)] = std::numeric_limits<float>::quiet_NaN();
    Occluders<3> occ;
    HeightfieldOccluder hf;
    hf.field = std::make_shared<Heightfield>(h);
    occ.heightfields.push_back(hf);
    if (boxes) {
        occ.primitives.push_back(Box<3>{{60.0, 300.0, -10.0}, {90.0, 330.0, 45.0}});
        occ.primitives.push_back(Box<3>{{380.0, 150.0, -10.0}, {395.0, 200.0, 60.0}});
        occ.primitives.push_back(Ball<3>{{420.0, 400.0, 20.0}, 15.0});
    }
    return occ;
}
Grid3 terrainGrid() { return Grid3::fromDomain(glm::dvec3(0.0, 0.0, -10.0), glm::dvec3(480.0, 480.0, 190.0), glm::ivec3(97, 97, 41)); }
// 50-60 m above the ground: Case 2 needs E + the half diagonal below phi(x_o) (docs/multilevel.md).
const glm::dvec3 kTerrainObs{100.0, 240.0, 60.0};

struct Agreement {
    std::size_t compared = 0;    // nodes with |psi_single| > 2h
    std::size_t disagree = 0;    // of those, sign(multilevel) != sign(single)
    std::size_t nan = 0;         // psiAt not a number (must be 0 everywhere)
    std::size_t finestSolved = 0;
    std::size_t coarseWrong = 0; // nodes decided by a coarser level with a sign the single level
                                 // contradicts beyond 2h
};

template <int D>
Agreement agreement(const Grid<D>& g, const Occluders<D>& occ, const typename Grid<D>::Vec& obs,
                    MultilevelOptions mo) {
    const Field<D> single = computeVisibility(sampleLevelSet(g, occ), obs, SweepOptions{VisibilityMethod::Sweep, 2});
    MultilevelSolver<D> ml(mo);
    ml.solve(g, occ, obs);
    const double h = g.minSpacing();
    const int K = ml.stats().levels;
    Agreement r;
    for (std::size_t i = 0; i < g.count(); ++i) {
        const auto c = g.coord(i);
        const double v = ml.psiAt(g.node(c));
        if (std::isnan(v)) {
            ++r.nan;
            continue;
        }
        const bool fine = ml.levelOfNode(c) == K - 1 && !std::isnan(ml.finestPsi(c));
        r.finestSolved += fine;
        if (std::abs(single[i]) > 2 * h) {
            ++r.compared;
            const bool bad = (v >= 0) != (single[i] >= 0);
            r.disagree += bad;
            if (bad && !fine) ++r.coarseWrong;
        }
    }
    return r;
}

}  // namespace

TEST_CASE("multilevel: sphere/box scene 97^3 agrees with the single-level sweep where |psi| > 2h") {
    const auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(97));
    for (int K : {2, 3, 4}) {
        MultilevelOptions mo;
        mo.levels = K;
        mo.threads = 2;
        const Agreement a = agreement(g, sphereBoxScene(), kObs3, mo);
        CAPTURE(K);
        CHECK(a.nan == 0);
        CHECK(a.compared > g.count() / 2);
        CHECK(a.disagree == 0);
        // The point of it: most nodes were decided by a coarse level.
        CHECK(a.finestSolved < g.count() / 2);
    }
}

TEST_CASE("multilevel: default city agrees with the single-level sweep where |psi| > 2h") {
    const Scene s = defaultScene();
    const Grid3 g = s.grid<3>();
    for (int K : {2, 3}) {
        MultilevelOptions mo;
        mo.levels = K;
        mo.threads = 2;
        const Agreement a = agreement(g, s.occluders3, s.observerVec<3>(), mo);
        CAPTURE(K);
        CHECK(a.nan == 0);
        CHECK(a.compared > g.count() / 2);
        CHECK(a.disagree == 0);
    }
}

TEST_CASE("multilevel: 2D circles agree with the single-level sweep where |psi| > 2h") {
    const auto g = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(513));
    for (int K : {2, 4, 6}) {
        MultilevelOptions mo;
        mo.levels = K;
        const Agreement a = agreement(g, circlesScene(), kObs2, mo);
        CAPTURE(K);
        CHECK(a.nan == 0);
        CHECK(a.disagree == 0);
        if (K > 2) CHECK(a.finestSolved < g.count() / 3);
    }
}

TEST_CASE("multilevel: heightfield scenes agree with the single-level sweep where |psi| > 2h") {
    // phi on demand from the heightfield (the slope-normalised gap the single level samples before
    // redistancing; coarse levels clamped by the pyramid's distance bound), never on a grid.
    const Grid3 g = terrainGrid();
    for (bool boxes : {false, true})
        for (int K : {2, 3, 4}) {
            MultilevelOptions mo;
            mo.levels = K;
            mo.threads = 2;
            const Occluders<3> occ = terrainScene(boxes);
            REQUIRE(occ.phi(kTerrainObs) > 0.0);
            const Agreement a = agreement(g, occ, kTerrainObs, mo);
            CAPTURE(boxes);
            CAPTURE(K);
            MESSAGE(std::string(boxes ? "terrain + boxes" : "terrain") << " K = " << K << ": compared " << a.compared << " of "
                              << g.count() << ", finest solved " << a.finestSolved << ", disagree " << a.disagree);
            CHECK(a.nan == 0);
            CHECK(a.compared > g.count() / 2);
            CHECK(a.disagree == 0);
            if (K > 2) CHECK(a.finestSolved < g.count() / 2);
        }
}

TEST_CASE("multilevel: the shipped heightfield scene agrees with the single-level sweep where |psi| > 2h") {
    const std::filesystem::path file = std::filesystem::path(VANTAGE_SOURCE_DIR) / "assets/scenes/heightfield_terrain.json";
    Scene s = loadScene(file.string());
    s.resolution = {129, 129, 49};
    const Grid3 g = s.grid<3>();
    for (int K : {2, 3}) {
        MultilevelOptions mo;
        mo.levels = K;
        mo.threads = 2;
        const Agreement a = agreement(g, s.occluders3, s.observerVec<3>(), mo);
        CAPTURE(K);
        MESSAGE("shipped terrain K = " << K << ": compared " << a.compared << " of " << g.count() << ", finest solved "
                                       << a.finestSolved << ", disagree " << a.disagree);
        CHECK(a.nan == 0);
        // The observer stands 20 m (about one dz) above the ground and psi <= phi(x_o): no visible
        // node has psi > 2h, only the hidden ones are compared (46%).
        CHECK(a.compared > g.count() / 3);
        CHECK(a.disagree == 0);
    }
}

TEST_CASE("multilevel: the surely visible / hidden cells of coarse levels agree with the exact psi") {
    // Nodes the finest level did not solve take the class of a conclusive coarse cell (Cases 1-2):
    // compared with the exact psi (min of the analytic phi on the segment) wherever |psi| > 2h.
    const auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(65));
    const Occluders<3> occ = sphereBoxScene();
    const Field<3> exact = exactVisibility<3>(g, occ, kObs3, 2);
    MultilevelOptions mo;
    mo.levels = 4;
    MultilevelSolver<3> ml(mo);
    ml.solve(g, occ, kObs3);
    std::size_t coarse = 0, wrong = 0;
    const double h = g.minSpacing();
    for (std::size_t i = 0; i < g.count(); ++i) {
        const auto c = g.coord(i);
        if (!std::isnan(ml.finestPsi(c))) continue;
        ++coarse;
        if (std::abs(exact[i]) > 2 * h && (ml.psiAt(g.node(c)) >= 0) != (exact[i] >= 0)) ++wrong;
    }
    CHECK(coarse > g.count() / 2);
    CHECK(wrong == 0);
}

TEST_CASE("multilevel: nodes touched grow like N^2, not N^3") {
    // Same coarsest grid (16 cells), one more level per doubling of N: the finest level's band is
    // a neighbourhood of surfaces, so its node count grows about 4x per doubling (8x for N^3).
    const Occluders<3> occ = sphereBoxScene();
    std::size_t prevFinest = 0, prevTotal = 0;
    for (int k = 0; k < 3; ++k) {
        const int N = (64 << k) + 1;
        const auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(N));
        MultilevelOptions mo;
        mo.levels = 3 + k;
        MultilevelSolver<3> ml(mo);
        const MultilevelStats& st = ml.solve(g, occ, kObs3);
        REQUIRE(int(st.perLevel.size()) == mo.levels);
        const std::size_t finest = st.perLevel.back().nodesTouched;
        MESSAGE("N = " << N << ": finest level " << finest << " nodes, all levels " << st.nodesTouched
                       << " of " << g.count());
        if (k > 0) {
            const double rf = double(finest) / double(prevFinest), rt = double(st.nodesTouched) / double(prevTotal);
            CHECK(rf < 5.5);
            CHECK(rt < 5.5);
        }
        prevFinest = finest;
        prevTotal = st.nodesTouched;
    }
}

TEST_CASE("multilevel: results do not depend on the thread count, K = 1 is the single-level sweep") {
    const auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(49));
    const Occluders<3> occ = sphereBoxScene();
    MultilevelOptions a, b;
    a.levels = b.levels = 3;
    a.threads = 1;
    b.threads = 2;
    MultilevelSolver<3> sa(a), sb(b);
    sa.solve(g, occ, kObs3);
    sb.solve(g, occ, kObs3);
    std::size_t diff = 0;
    for (std::size_t i = 0; i < g.count(); ++i) {
        const auto p = g.node(g.coord(i));
        const double x = sa.psiAt(p), y = sb.psiAt(p);
        diff += !(x == y);
    }
    CHECK(diff == 0);

    // One level: the whole grid swept with the single-level update (the generic one of the
    // sweep; the sweep's octant kernels round in float, hence the tolerance).
    MultilevelOptions one;
    one.levels = 1;
    MultilevelSolver<3> s1(one);
    s1.solve(g, occ, kObs3);
    const Field<3> single = computeVisibility(sampleLevelSet(g, occ), kObs3);
    double maxDiff = 0.0;
    for (std::size_t i = 0; i < g.count(); ++i)
        maxDiff = std::max(maxDiff, std::abs(double(s1.finestPsi(g.coord(i))) - single[i]));
    CHECK(maxDiff < 1e-5);
}

TEST_CASE("multilevel: bad options and inputs are InputErrors naming them") {
    using vantage::testing::inputErrorOf;
    const auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(33));
    MultilevelOptions mo;
    mo.levels = 7;  // 32 cells: at most 6 levels
    InputError e = inputErrorOf([&] { MultilevelSolver<3>(mo).solve(g, sphereBoxScene(), kObs3); });
    CHECK(e.field == "levels");
    CHECK(std::string(e.what()).find("1 .. 6") != std::string::npos);
    mo.levels = -1;
    CHECK(inputErrorOf([&] { checkOptions<3>(mo, g); }).field == "levels");
    mo.levels = 0;
    mo.errorFactor = std::nan("");
    CHECK(inputErrorOf([&] { checkOptions<3>(mo, g); }).field == "errorFactor");
    mo.errorFactor = 2.0;
    CHECK(inputErrorOf([&] { MultilevelSolver<3>(mo).solve(g, sphereBoxScene(), glm::dvec3(0.3, 0.5, 0.5)); }).field ==
          "observer");
    CHECK(defaultLevels(g) == 2);
    CHECK(maxLevels(g) == 6);
    // Meshes have no cheap phi on demand (docs/multilevel.md): refused, naming the method.
    Occluders<3> withMesh = sphereBoxScene();
    withMesh.meshes.push_back(MeshOccluder::fromTriangles(
        {{0.6, 0.6, 0.6}, {0.8, 0.6, 0.6}, {0.6, 0.8, 0.6}, {0.6, 0.6, 0.8}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}));
    mo.levels = 0;
    e = inputErrorOf([&] { MultilevelSolver<3>(mo).solve(g, withMesh, kObs3); });
    CHECK(e.field == "method");
    CHECK(std::string(e.what()).find("mesh") != std::string::npos);
}
