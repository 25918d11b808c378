// Tests of engine/visibility.h: the sweep (Algorithm 2.1, eq. 2.3), the upwind PDE scheme
// (Algorithm 2.4, eq. 2.5) and the exact reference on analytic scenes.
#include "engine/error.h"
#include "engine/visibility.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace vantage;

namespace {

struct Errors {
    double meanAbsOverH = 0;    // mean |psi - psi_exact| / h
    double misclassified = 0;   // fraction of nodes with sign(psi) != sign(psi_exact)
    std::size_t badSigns = 0;   // sign errors where |psi_exact| > 3h
};

template <int D>
Errors compare(const Field<D>& psi, const Field<D>& exact) {
    REQUIRE(psi.values.size() == exact.values.size());
    const double h = exact.grid.minSpacing();
    Errors e;
    double sum = 0;
    std::size_t mis = 0;
    for (std::size_t i = 0; i < psi.values.size(); ++i) {
        sum += std::abs(double(psi[i]) - exact[i]);
        bool a = psi[i] >= 0, b = exact[i] >= 0;
        if (a != b) {
            ++mis;
            if (std::abs(exact[i]) > 3 * h) ++e.badSigns;
        }
    }
    e.meanAbsOverH = sum / psi.values.size() / h;
    e.misclassified = double(mis) / psi.values.size();
    return e;
}

Occluders<2> circlesScene() {
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{0.55, 0.5}, 0.15});
    occ.primitives.push_back(Ball<2>{{0.3, 0.8}, 0.07});
    occ.primitives.push_back(Box<2>{{0.25, 0.15}, {0.4, 0.3}});
    return occ;
}
const glm::dvec2 kObs2{0.1234, 0.4567};  // off the grid for every N used below

Occluders<3> spheresScene() {
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{{0.45, 0.5, 0.5}, 0.15});
    occ.primitives.push_back(Ball<3>{{0.3, 0.75, 0.3}, 0.08});
    return occ;
}
Occluders<3> issueScene() {  // the sphere + box of the issue's example scene
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{{0.3, 0.5, 0.5}, 0.1});
    occ.primitives.push_back(Box<3>{{0.6, 0.2, 0.3}, {0.75, 0.45, 0.6}});
    return occ;
}
const glm::dvec3 kObs3{0.1117, 0.4871, 0.5219};

template <int D>
Field<D> solveOn(const Grid<D>& g, const Occluders<D>& occ, const typename Grid<D>::Vec& o,
                 VisibilityMethod m, int threads = 2) {
    return computeVisibility(sampleLevelSet(g, occ), o, SweepOptions{m, threads});
}

}  // namespace

TEST_CASE("exact psi of one circle matches the closed form") {
    // Observer at the origin side of a circle centred at (0.5, 0.5), radius 0.2: a node straight
    // behind the circle has psi = -(radius) (the segment passes through the centre); a node in
    // front of it sees phi at the node itself as the minimum.
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{0.5, 0.5}, 0.2});
    auto g = Grid2::fromDomain({0, 0}, {1, 1}, {11, 11});
    glm::dvec2 o{0.0, 0.5};
    auto ex = exactVisibility(g, occ, o, 1);
    CHECK(ex[g.index(10, 5)] == doctest::Approx(-0.2).epsilon(1e-6));  // behind, through centre
    CHECK(ex[g.index(2, 5)] == doctest::Approx(0.1).epsilon(1e-6));    // in front: |0.2-0.5|-0.2
    // A node whose segment misses the circle: psi = distance of the segment to the centre - r.
    glm::dvec2 x = g.node({10, 0});
    glm::dvec2 ab = x - o, c{0.5, 0.5};
    double t = std::clamp(glm::dot(c - o, ab) / glm::dot(ab, ab), 0.0, 1.0);
    CHECK(ex[g.index(10, 0)] == doctest::Approx(glm::length(o + t * ab - c) - 0.2).epsilon(1e-6));
}

TEST_CASE("sweep 2D: no sign errors beyond 3h, mean error about 0.1h, pde more diffusive") {
    auto g = Grid2::fromDomain({0, 0}, {1, 1}, {257, 257});
    auto occ = circlesScene();
    auto ex = exactVisibility(g, occ, kObs2);
    auto sweep = compare(solveOn(g, occ, kObs2, VisibilityMethod::Sweep), ex);
    auto pde = compare(solveOn(g, occ, kObs2, VisibilityMethod::Pde), ex);
    MESSAGE("2D 257^2 sweep mean|e|/h=" << sweep.meanAbsOverH << " mis=" << sweep.misclassified
                                        << "; pde mean|e|/h=" << pde.meanAbsOverH
                                        << " mis=" << pde.misclassified);
    CHECK(sweep.badSigns == 0);
    CHECK(pde.badSigns == 0);
    CHECK(sweep.meanAbsOverH < 0.15);
    CHECK(pde.meanAbsOverH < 0.5);
    CHECK(pde.meanAbsOverH > sweep.meanAbsOverH);
}

TEST_CASE("sweep 3D on the issue's sphere + box: no sign errors beyond 3h, mean about 0.1h") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(49));
    auto occ = issueScene();
    auto ex = exactVisibility(g, occ, kObs3);
    auto sweep = compare(solveOn(g, occ, kObs3, VisibilityMethod::Sweep), ex);
    auto pde = compare(solveOn(g, occ, kObs3, VisibilityMethod::Pde), ex);
    MESSAGE("3D 49^3 sweep mean|e|/h=" << sweep.meanAbsOverH << " mis=" << sweep.misclassified
                                       << "; pde mean|e|/h=" << pde.meanAbsOverH
                                       << " mis=" << pde.misclassified);
    CHECK(sweep.badSigns == 0);
    CHECK(pde.badSigns == 0);
    CHECK(sweep.meanAbsOverH < 0.15);
    CHECK(pde.meanAbsOverH < 0.5);
    CHECK(pde.meanAbsOverH > sweep.meanAbsOverH);
}

TEST_CASE("misclassified fraction roughly halves when h halves") {
    SUBCASE("2D circles and a box") {
        double prev = 0;
        for (int N : {65, 129, 257, 513}) {
            auto g = Grid2::fromDomain({0, 0}, {1, 1}, {N, N});
            auto e = compare(solveOn(g, circlesScene(), kObs2, VisibilityMethod::Sweep),
                             exactVisibility(g, circlesScene(), kObs2));
            MESSAGE("2D N=" << N << " misclassified " << e.misclassified);
            CHECK(e.badSigns == 0);
            if (prev > 0) {
                CHECK(e.misclassified < 0.7 * prev);
                CHECK(e.misclassified > 0.3 * prev);  // first order, as expected of linear interp
            }
            prev = e.misclassified;
        }
    }
    SUBCASE("3D spheres") {
        double prev = 0;
        for (int N : {33, 65, 129}) {
            auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(N));
            auto e = compare(solveOn(g, spheresScene(), kObs3, VisibilityMethod::Sweep),
                             exactVisibility(g, spheresScene(), kObs3));
            MESSAGE("3D N=" << N << " misclassified " << e.misclassified);
            CHECK(e.badSigns == 0);
            if (prev > 0) CHECK(e.misclassified < 0.7 * prev);
            prev = e.misclassified;
        }
    }
}

TEST_CASE("Lemma 2.2: psi is no steeper than phi") {
    // For a signed distance function L = 1; the discrete psi must satisfy
    // |psi_i - psi_j| <= L_h |x_i - x_j| for grid neighbours, where L_h is the discrete Lipschitz
    // constant of the sampled phi (measured the same way).
    auto check = [](const auto& phi, const auto& psi) {
        const auto& g = phi.grid;
        double lphi = 0, lpsi = 0;
        for (std::size_t idx = 0; idx < g.count(); ++idx) {
            auto c = g.coord(idx);
            for (int a = 0; a < int(c.length()); ++a) {
                if (c[a] + 1 >= g.n[a]) continue;
                std::size_t nb = idx + g.stride(a);
                lphi = std::max(lphi, std::abs(double(phi[idx]) - phi[nb]) / g.spacing[a]);
                lpsi = std::max(lpsi, std::abs(double(psi[idx]) - psi[nb]) / g.spacing[a]);
            }
        }
        MESSAGE("discrete Lipschitz: phi " << lphi << ", psi " << lpsi);
        CHECK(lphi <= 1.0 + 1e-5);
        CHECK(lpsi <= lphi + 1e-5);
    };
    auto g2 = Grid2::fromDomain({0, 0}, {1, 1}, {201, 201});
    auto phi2 = sampleLevelSet(g2, circlesScene());
    check(phi2, computeVisibility(phi2, kObs2));
    check(phi2, computeVisibility(phi2, kObs2, {VisibilityMethod::Pde, 2}));
    auto g3 = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(41));
    auto phi3 = sampleLevelSet(g3, issueScene());
    check(phi3, computeVisibility(phi3, kObs3));
    check(phi3, computeVisibility(phi3, kObs3, {VisibilityMethod::Pde, 2}));
}

TEST_CASE("psi <= phi and psi <= phi(observer) everywhere") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(40));
    auto phi = sampleLevelSet(g, issueScene());
    for (auto m : {VisibilityMethod::Sweep, VisibilityMethod::Pde}) {
        auto psi = computeVisibility(phi, kObs3, {m, 2});
        float phiObs = float(phi.sample(kObs3));
        std::size_t bad = 0;
        for (std::size_t i = 0; i < g.count(); ++i)
            bad += !(psi[i] <= phi[i]) || !(psi[i] <= phiObs + 1e-6f);
        CHECK(bad == 0);
    }
}

TEST_CASE("results are bit-identical for any thread count") {
    auto g3 = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {37, 41, 29});
    auto phi3 = sampleLevelSet(g3, issueScene());
    auto g2 = Grid2::fromDomain({0, 0}, {1, 1}, {301, 277});
    auto phi2 = sampleLevelSet(g2, circlesScene());
    for (auto m : {VisibilityMethod::Sweep, VisibilityMethod::Pde}) {
        auto ref3 = computeVisibility(phi3, kObs3, {m, 1});
        auto ref2 = computeVisibility(phi2, kObs2, {m, 1});
        for (int t : {2, 3, 4, 7}) {
            CHECK(computeVisibility(phi3, kObs3, {m, t}).values == ref3.values);
            CHECK(computeVisibility(phi2, kObs2, {m, t}).values == ref2.values);
        }
    }
}

TEST_CASE("a reused solver gives the same answer as a fresh solve") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(33));
    auto phi = sampleLevelSet(g, issueScene());
    VisibilitySolver<3> solver;
    glm::dvec3 path[] = {{0.1, 0.5, 0.5}, {0.9, 0.9, 0.1}, {0.5, 0.1, 0.95}, {0.1117, 0.4871, 0.5219}};
    for (auto o : path) CHECK(solver.solve(phi, o).values == computeVisibility(phi, o).values);
    // A different grid size reallocates.
    auto g2 = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(21, 30, 17));
    auto phi2 = sampleLevelSet(g2, issueScene());
    CHECK(solver.solve(phi2, kObs3).values == computeVisibility(phi2, kObs3).values);
    CHECK(solver.psi().grid.n == g2.n);
}

TEST_CASE("observer anywhere: on a node, on a face, at a corner, anisotropic grid") {
    // Against the exact reference, the sweep must not make sign errors beyond 3h wherever the
    // observer is: the cell/strip/slab handling around it is exercised by each position.
    auto occ = issueScene();
    auto g = Grid3::fromDomain({0, 0, 0}, {1, 1.2, 0.8}, {41, 45, 29});  // anisotropic h
    const glm::dvec3 positions[] = {
        g.node({4, 22, 14}),             // exactly on a node
        {0.1, g.node({0, 10, 0}).y, 0.4},  // on a cell face
        {0.0, 0.0, 0.0},                 // domain corner
        {1.0, 1.2, 0.8},                 // opposite corner
        {0.5, 0.02, 0.79},               // near two faces
    };
    for (const auto& o : positions) {
        CAPTURE(o.x);
        CAPTURE(o.y);
        CAPTURE(o.z);
        auto ex = exactVisibility(g, occ, o);
        auto e = compare(solveOn(g, occ, o, VisibilityMethod::Sweep), ex);
        CHECK(e.badSigns == 0);
        CHECK(e.meanAbsOverH < 0.2);
        auto p = compare(solveOn(g, occ, o, VisibilityMethod::Pde), ex);
        CHECK(p.badSigns == 0);
    }
    auto g2 = Grid2::fromDomain({-1, 0}, {2, 1}, {151, 61});
    for (glm::dvec2 o : {glm::dvec2{-1, 0}, glm::dvec2{0.1, 0.4567}, g2.node({20, 30})}) {
        auto occ2 = circlesScene();
        auto e = compare(solveOn(g2, occ2, o, VisibilityMethod::Sweep), exactVisibility(g2, occ2, o));
        CHECK(e.badSigns == 0);
        CHECK(e.meanAbsOverH < 0.2);
    }
}

TEST_CASE("a box casts the exact shadow wedge") {
    // Observer on the axis of a square: nodes behind the square inside the wedge spanned by its
    // corners are hidden, nodes outside the wedge by more than 3h are visible.
    Occluders<2> occ;
    occ.primitives.push_back(Box<2>{{0.4, 0.4}, {0.6, 0.6}});
    auto g = Grid2::fromDomain({0, 0}, {1, 1}, {201, 201});
    glm::dvec2 o{0.1003, 0.5};
    auto psi = solveOn(g, occ, o, VisibilityMethod::Sweep);
    std::size_t wrong = 0, checked = 0;
    for (int j = 0; j < 201; ++j)
        for (int i = 130; i < 201; ++i) {  // x >= 0.65, behind the box
            glm::dvec2 x = g.node({i, j});
            // Wedge through the silhouette corners (0.4, 0.4), (0.4, 0.6):
            // |y - 0.5| <= 0.1 (x - o.x) / (0.4 - o.x).
            double half = 0.1 * (x.x - o.x) / (0.4 - o.x);
            double margin = half - std::abs(x.y - 0.5);
            if (std::abs(margin) < 3 * g.spacing[0]) continue;
            ++checked;
            wrong += (margin > 0) != (psi[g.index(i, j)] < 0);
        }
    CHECK(checked > 5000);
    CHECK(wrong == 0);
}

TEST_CASE("constant phi stays constant for observers tied between axes") {
    // Observers on a lattice of tenths put nodes at exactly equal distances along two or three
    // axes (ties in the dominant-axis choice); psi must equal phi = 1 everywhere, whatever the
    // rounding of the interpolation weights.
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(33));
    Field3 phi(g, 1.0f);
    VisibilitySolver<3> sweep, pde({VisibilityMethod::Pde, 0});
    std::size_t bad = 0;
    for (int a = 0; a <= 10; a += 1)
        for (int b = 0; b <= 10; b += 3)
            for (int c = 0; c <= 10; c += 2) {
                glm::dvec3 o{a / 10.0, b / 10.0, c / 10.0};
                for (auto* s : {&sweep, &pde}) {
                    const auto& psi = s->solve(phi, o);
                    auto [lo, hi] = std::minmax_element(psi.values.begin(), psi.values.end());
                    bad += std::abs(*lo - 1.0f) > 1e-5f || std::abs(*hi - 1.0f) > 1e-5f;
                }
            }
    CHECK(bad == 0);
    auto g2 = Grid2::fromDomain({0, 0}, {1, 1}, {41, 41});
    Field2 phi2(g2, 1.0f);
    VisibilitySolver<2> s2;
    for (int a = 0; a <= 10; ++a)
        for (int b = 0; b <= 10; ++b) {
            const auto& psi = s2.solve(phi2, {a / 10.0, b / 10.0});
            auto [lo, hi] = std::minmax_element(psi.values.begin(), psi.values.end());
            bad += std::abs(*lo - 1.0f) > 1e-5f || std::abs(*hi - 1.0f) > 1e-5f;
        }
    CHECK(bad == 0);
}

TEST_CASE("an empty scene is visible everywhere") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(17));
    auto phi = sampleLevelSet(g, Occluders<3>{});
    auto psi = computeVisibility(phi, kObs3);
    CHECK(hiddenFraction(psi) == 0.0);
}

TEST_CASE("bad observers are clear errors") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(17));
    auto phi = sampleLevelSet(g, issueScene());
    VisibilitySolver<3> solver;
    CHECK_THROWS_WITH_AS(solver.solve(phi, {1.5, 0.5, 0.5}), doctest::Contains("outside the domain"),
                         InputError);
    CHECK_THROWS_WITH_AS(solver.solve(phi, {0.3, 0.5, 0.5}), doctest::Contains("inside an occluder"),
                         InputError);
    CHECK_THROWS_WITH_AS(solver.solve(phi, {NAN, 0.5, 0.5}), doctest::Contains("not a finite"),
                         InputError);
    CHECK_THROWS_AS(exactVisibility(g, issueScene(), glm::dvec3{0.3, 0.5, 0.5}), InputError);
    CHECK_THROWS_AS(exactVisibility(g, issueScene(), glm::dvec3{-0.1, 0.5, 0.5}), InputError);
    CHECK_THROWS_AS(parseMethod("raytrace"), InputError);
    CHECK(parseMethod("pde") == VisibilityMethod::Pde);
    CHECK(methodName(VisibilityMethod::Sweep) == "sweep");
}

// ---- SweepOptions::sweepCells: the ray followed back K cells exactly before psi is interpolated.

namespace {

struct CellErrors {
    double maxOverH = 0, meanOverH = 0, misclassified = 0;
    std::size_t badSigns2h = 0;  // sign errors where |psi_exact| > 2h
};

template <int D>
CellErrors compareCells(const Field<D>& psi, const Field<D>& exact) {
    REQUIRE(psi.values.size() == exact.values.size());
    const double h = exact.grid.minSpacing();
    CellErrors e;
    double sum = 0;
    std::size_t mis = 0;
    for (std::size_t i = 0; i < psi.values.size(); ++i) {
        const double d = std::abs(double(psi[i]) - exact[i]);
        e.maxOverH = std::max(e.maxOverH, d / h);
        sum += d;
        if ((psi[i] >= 0) != (exact[i] >= 0)) {
            ++mis;
            e.badSigns2h += std::abs(exact[i]) > 2 * h;
        }
    }
    e.meanOverH = sum / double(psi.values.size()) / h;
    e.misclassified = double(mis) / double(psi.values.size());
    return e;
}

template <int D>
Field<D> solveCells(const Field<D>& phi, const typename Grid<D>::Vec& o, int K, int threads = 1) {
    SweepOptions so{VisibilityMethod::Sweep, threads};
    so.sweepCells = K;
    return computeVisibility(phi, o, so);
}

Occluders<2> threeCircles() {
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{0.5, 0.5}, 0.12});
    occ.primitives.push_back(Ball<2>{{0.3, 0.78}, 0.06});
    occ.primitives.push_back(Ball<2>{{0.72, 0.22}, 0.09});
    return occ;
}

}  // namespace

TEST_CASE("sweep cells: K = 1 is the default sweep, options are checked") {
    auto g = Grid2::fromDomain({0, 0}, {1, 1}, {129, 129});
    auto phi = sampleLevelSet(g, circlesScene());
    SweepOptions def{VisibilityMethod::Sweep, 2};
    CHECK(def.sweepCells == kDefaultSweepCells);
    if (kDefaultSweepCells == 1) CHECK(solveCells(phi, kObs2, 1).values == computeVisibility(phi, kObs2, def).values);
    SweepOptions bad{VisibilityMethod::Sweep, 1};
    bad.sweepCells = 0;
    CHECK_THROWS_WITH_AS(checkOptions(bad), doctest::Contains("sweepCells: expected 1 to 64 cells, got 0"), InputError);
    bad.sweepCells = kMaxSweepCells + 1;
    CHECK_THROWS_AS(VisibilitySolver<2>(bad).solve(phi, kObs2), InputError);
    // The pde method ignores it.
    SweepOptions pde{VisibilityMethod::Pde, 2};
    auto ref = computeVisibility(phi, kObs2, pde);
    pde.sweepCells = 5;
    CHECK(computeVisibility(phi, kObs2, pde).values == ref.values);
}

TEST_CASE("sweep cells: bit-identical for any thread count, every K") {
    auto g3 = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {37, 41, 29});
    auto phi3 = sampleLevelSet(g3, issueScene());
    auto g2 = Grid2::fromDomain({0, 0}, {1, 1}, {301, 277});
    auto phi2 = sampleLevelSet(g2, circlesScene());
    for (int K : {2, 5, 8, 64}) {
        CAPTURE(K);
        auto ref3 = solveCells(phi3, kObs3, K, 1);
        auto ref2 = solveCells(phi2, kObs2, K, 1);
        for (int t : {2, 3, 7}) {
            CHECK(solveCells(phi3, kObs3, K, t).values == ref3.values);
            CHECK(solveCells(phi2, kObs2, K, t).values == ref2.values);
        }
    }
    // Observers near the +x end (most rows walk toward -x), the kink test and the walk on
    // flagged nodes both ways along the rows; larger grids, where many nodes are flagged.
    auto g3b = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {97, 89, 83});
    auto phi3b = sampleLevelSet(g3b, spheresScene());
    auto g2b = Grid2::fromDomain({0, 0}, {1, 1}, {513, 509});
    auto phi2b = sampleLevelSet(g2b, circlesScene());
    for (int K : {3, 8}) {
        CAPTURE(K);
        for (const glm::dvec3 o : {glm::dvec3{0.9, 0.1, 0.6}, kObs3}) {
            auto ref = solveCells(phi3b, o, K, 1);
            for (int t : {2, 3}) CHECK(solveCells(phi3b, o, K, t).values == ref.values);
        }
        for (const glm::dvec2 o : {glm::dvec2{0.97, 0.02}, glm::dvec2{0.9, 0.55}}) {
            auto ref = solveCells(phi2b, o, K, 1);
            for (int t : {2, 3, 5}) CHECK(solveCells(phi2b, o, K, t).values == ref.values);
        }
    }
}

TEST_CASE("sweep cells: psi <= phi, psi <= phi(observer), constant phi stays constant") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(33));
    auto phi = sampleLevelSet(g, issueScene());
    const float phiObs = float(phi.sample(kObs3));
    Field3 one(Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(25)), 1.0f);
    auto g2 = Grid2::fromDomain({0, 0}, {1, 1}, {41, 41});
    Field2 one2(g2, 1.0f);
    for (int K : {2, 4, 7}) {
        CAPTURE(K);
        auto psi = solveCells(phi, kObs3, K);
        std::size_t bad = 0;
        for (std::size_t i = 0; i < g.count(); ++i) bad += !(psi[i] <= phi[i]) || !(psi[i] <= phiObs + 1e-6f);
        CHECK(bad == 0);
        // Observers on a lattice of tenths: ties between axes, nodes on the crossings.
        for (int a = 0; a <= 10; a += 3)
            for (int b = 0; b <= 10; b += 5)
                for (int c = 0; c <= 10; c += 3) {
                    auto p3 = solveCells(one, glm::dvec3{a / 10.0, b / 10.0, c / 10.0}, K);
                    auto [lo, hi] = std::minmax_element(p3.values.begin(), p3.values.end());
                    bad += std::abs(*lo - 1.0f) > 1e-5f || std::abs(*hi - 1.0f) > 1e-5f;
                    auto p2 = solveCells(one2, glm::dvec2{a / 10.0, c / 10.0}, K);
                    auto [lo2, hi2] = std::minmax_element(p2.values.begin(), p2.values.end());
                    bad += std::abs(*lo2 - 1.0f) > 1e-5f || std::abs(*hi2 - 1.0f) > 1e-5f;
                }
        CHECK(bad == 0);
    }
}

TEST_CASE("sweep cells 2D at N = 1025: max |e| <= 2h with K = 8, mean no worse than K = 1, no sign error beyond 2h") {
    auto g = Grid2::fromDomain({0, 0}, {1, 1}, {1025, 1025});
    struct Case {
        Occluders<2> occ;
        glm::dvec2 o;
    };
    const Case cases[] = {{circlesScene(), kObs2}, {threeCircles(), g.node({123, 477})}};  // off / on a node
    for (const Case& c : cases) {
        auto phi = sampleLevelSet(g, c.occ);
        auto ex = exactVisibility(g, c.occ, c.o);
        auto e1 = compareCells(solveCells(phi, c.o, 1), ex);
        auto e8 = compareCells(solveCells(phi, c.o, 8), ex);
        MESSAGE("2D 1025^2 K=1 max|e|/h=" << e1.maxOverH << " mean=" << e1.meanOverH << " mis=" << e1.misclassified
                                         << "; K=8 max|e|/h=" << e8.maxOverH << " mean=" << e8.meanOverH
                                         << " mis=" << e8.misclassified);
        CHECK(e1.maxOverH > 2.0);  // the smearing the option removes
        CHECK(e8.maxOverH <= 2.0);
        CHECK(e8.meanOverH <= e1.meanOverH);
        CHECK(e8.misclassified <= e1.misclassified);
        CHECK(e8.misclassified <= 0.6 * e1.misclassified);  // the sign band (visibility.cpp)
        CHECK(e8.badSigns2h == 0);
        CHECK(e1.badSigns2h == 0);
    }
}

TEST_CASE("sweep cells 3D at 129^3 with K = 8: max |e| <= 2h, mean and misclassified below K = 1") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(129));
    for (const auto& [occ, o] : {std::pair{spheresScene(), kObs3}, std::pair{issueScene(), glm::dvec3{0.9, 0.1, 0.6}}}) {
        auto phi = sampleLevelSet(g, occ);
        auto ex = exactVisibility(g, occ, o);
        auto e1 = compareCells(solveCells(phi, o, 1), ex);
        auto eK = compareCells(solveCells(phi, o, 8), ex);
        MESSAGE("3D 129^3 K=1 max|e|/h=" << e1.maxOverH << " mean=" << e1.meanOverH << " mis=" << e1.misclassified
                                        << "; K=8 max|e|/h=" << eK.maxOverH
                                        << " mean=" << eK.meanOverH << " mis=" << eK.misclassified);
        CHECK(eK.maxOverH <= 2.0);
        CHECK(eK.maxOverH < e1.maxOverH);
        CHECK(eK.meanOverH <= e1.meanOverH);
        CHECK(eK.misclassified <= 0.8 * e1.misclassified);
        CHECK(eK.badSigns2h == 0);
    }
}

TEST_CASE("sweep cells 3D (sphere + box, two spheres): max |e| falls with K, mean no worse than K = 1") {
    auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(97));
    for (const auto& occ : {issueScene(), spheresScene()}) {
        auto phi = sampleLevelSet(g, occ);
        auto ex = exactVisibility(g, occ, kObs3);
        auto e1 = compareCells(solveCells(phi, kObs3, 1), ex);
        auto e4 = compareCells(solveCells(phi, kObs3, 4), ex);
        MESSAGE("3D 97^3 K=1 max|e|/h=" << e1.maxOverH << " mean=" << e1.meanOverH << " mis=" << e1.misclassified
                                       << "; K=4 max|e|/h=" << e4.maxOverH << " mean=" << e4.meanOverH
                                       << " mis=" << e4.misclassified);
        CHECK(e4.maxOverH <= 2.0);
        CHECK(e4.maxOverH < e1.maxOverH);
        CHECK(e4.meanOverH <= e1.meanOverH);
        CHECK(e4.misclassified <= e1.misclassified);
        CHECK(e4.badSigns2h == 0);
    }
}

TEST_CASE("sweep cells: convergence of the misclassified fraction and of max |e| / h") {
    // K = 8 in 2D (N = 129 .. 1025), K = 4 in 3D (N = 33 .. 129): the misclassified fraction
    // falls at least as fast as with K = 1 (first order, about /2 per halving of h), and max |e|
    // grows more slowly than h^-0.5 (K = 1) from one halving to the next.
    SUBCASE("2D") {
        double prev1 = 0, prevK = 0, prevMaxK = 0;
        for (int N : {129, 257, 513, 1025}) {
            auto g = Grid2::fromDomain({0, 0}, {1, 1}, {N, N});
            auto phi = sampleLevelSet(g, circlesScene());
            auto ex = exactVisibility(g, circlesScene(), kObs2);
            auto e1 = compareCells(solveCells(phi, kObs2, 1), ex);
            auto eK = compareCells(solveCells(phi, kObs2, 8), ex);
            MESSAGE("2D N=" << N << " K=1 mis " << e1.misclassified << " max " << e1.maxOverH << "; K=8 mis "
                            << eK.misclassified << " max " << eK.maxOverH);
            CHECK(eK.badSigns2h == 0);
            CHECK(eK.misclassified < e1.misclassified);
            if (prevK > 0) {
                CHECK(eK.misclassified < 0.7 * prevK);
                CHECK(eK.misclassified / prevK <= e1.misclassified / prev1 + 0.05);
                CHECK(eK.maxOverH < 1.45 * prevMaxK);
            }
            prev1 = e1.misclassified;
            prevK = eK.misclassified;
            prevMaxK = eK.maxOverH;
        }
    }
    SUBCASE("3D") {
        double prev1 = 0, prevK = 0;
        for (int N : {33, 65, 129}) {
            auto g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(N));
            auto phi = sampleLevelSet(g, spheresScene());
            auto ex = exactVisibility(g, spheresScene(), kObs3);
            auto e1 = compareCells(solveCells(phi, kObs3, 1), ex);
            auto eK = compareCells(solveCells(phi, kObs3, 4), ex);
            MESSAGE("3D N=" << N << " K=1 mis " << e1.misclassified << " max " << e1.maxOverH << "; K=4 mis "
                            << eK.misclassified << " max " << eK.maxOverH);
            CHECK(eK.badSigns2h == 0);
            if (prevK > 0) {
                CHECK(eK.misclassified < 0.6 * prevK);
                CHECK(eK.misclassified / prevK <= e1.misclassified / prev1 + 0.05);
            }
            prev1 = e1.misclassified;
            prevK = eK.misclassified;
        }
    }
}

TEST_CASE("sweep cells: observer on a node, on a face, at a corner, anisotropic grid") {
    // The strips, slabs and the nodes within K cells of the observer (updateStretch) against
    // the exact psi wherever the observer is.
    auto occ = issueScene();
    auto g = Grid3::fromDomain({0, 0, 0}, {1, 1.2, 0.8}, {41, 45, 29});  // anisotropic h
    auto phi = sampleLevelSet(g, occ);
    const glm::dvec3 positions[] = {g.node({4, 22, 14}), {0.1, g.node({0, 10, 0}).y, 0.4}, {0.0, 0.0, 0.0},
                                    {1.0, 1.2, 0.8}, {0.5, 0.02, 0.79}};
    for (const auto& o : positions) {
        CAPTURE(o.x);
        CAPTURE(o.y);
        CAPTURE(o.z);
        auto ex = exactVisibility(g, occ, o);
        auto e1 = compareCells(solveCells(phi, o, 1), ex);
        for (int K : {3, 6}) {
            CAPTURE(K);
            auto e = compareCells(solveCells(phi, o, K), ex);
            CHECK(e.badSigns2h == 0);
            CHECK(e.meanOverH <= e1.meanOverH);
            CHECK(e.maxOverH <= 2.0);
        }
    }
    auto g2 = Grid2::fromDomain({-1, 0}, {2, 1}, {151, 61});
    auto phi2 = sampleLevelSet(g2, circlesScene());
    for (glm::dvec2 o : {glm::dvec2{-1, 0}, glm::dvec2{0.1, 0.4567}, g2.node({20, 30}), glm::dvec2{2, 1}}) {
        auto ex = exactVisibility(g2, circlesScene(), o);
        auto e1 = compareCells(solveCells(phi2, o, 1), ex);
        auto e = compareCells(solveCells(phi2, o, 5), ex);
        CHECK(e.badSigns2h == 0);
        CHECK(e.meanOverH <= e1.meanOverH);
        CHECK(e.maxOverH <= 2.0);
    }
}

namespace {

// psi of node c by eq. (2.3) with the upwind point of App. A.1 recomputed from the solved psi
// (the generic update of engine/visibility.cpp, written out here in double precision): the value
// the sweep must have stored at c, up to the rounding of the last float conversion.
double upwindValue3(const Field<3>& phi, const Field<3>& psi, const glm::dvec3& oIdx, float phiObs, const int* c) {
    const Grid3& g = phi.grid;
    double d[3], ad[3];
    for (int a = 0; a < 3; ++a) {
        d[a] = c[a] - oIdx[a];
        ad[a] = std::abs(d[a]);
    }
    int A = 0;
    for (int a = 1; a < 3; ++a)
        if (ad[a] > ad[A]) A = a;
    const double here = phi[g.index(c[0], c[1], c[2])];
    if (ad[A] <= 1.0) return std::min(here, double(phiObs));
    const double s = 1.0 / ad[A];
    const int b = A == 0 ? 1 : 0, e = 3 - A - b;
    const double wb = std::min(1.0, s * ad[b]), we = std::min(1.0, s * ad[e]);
    auto at = [&](int db, int de) {
        int n[3] = {c[0], c[1], c[2]};
        n[A] -= d[A] > 0 ? 1 : -1;
        n[b] -= d[b] > 0 ? db : -db;
        n[e] -= d[e] > 0 ? de : -de;
        for (int a = 0; a < 3; ++a) n[a] = std::clamp(n[a], 0, g.n[a] - 1);  // zero weights only
        return double(psi[g.index(n[0], n[1], n[2])]);
    };
    const double val = (1 - wb) * (1 - we) * at(0, 0) + wb * (1 - we) * at(1, 0) + (1 - wb) * we * at(0, 1) +
                       wb * we * at(1, 1);
    return std::min(here, val);
}

}  // namespace

TEST_CASE("3D sweep: the regions around the observer satisfy eq. (2.3), and any thread count gives the same bits") {
    // The cell, the columns and the slabs around the observer (the x-near ones run on a compact
    // copy of the slab, the octants as chains of layers): at every node with a near axis psi is
    // the generic update of its upwind face, and the bits do not depend on the thread count.
    auto occ = issueScene();
    auto g = Grid3::fromDomain({0, 0, 0}, {1, 1.2, 0.8}, {41, 45, 29});
    const glm::dvec3 positions[] = {
        g.node({4, 22, 14}), {0.0, 0.0, 0.0}, {1.0, 1.2, 0.8}, {0.5, 0.02, 0.79}, {0.013, 0.6, 0.41},
        {0.999, 0.3, 0.05}, kObs3,
    };
    auto phi = sampleLevelSet(g, occ);
    for (const auto& o : positions) {
        CAPTURE(o.x);
        CAPTURE(o.y);
        CAPTURE(o.z);
        for (auto m : {VisibilityMethod::Sweep, VisibilityMethod::Pde}) {
            auto ref = computeVisibility(phi, o, {m, 1});
            for (int t : {2, 3, 5}) CHECK(computeVisibility(phi, o, {m, t}).values == ref.values);
        }
        SweepOptions paper{VisibilityMethod::Sweep, 2};
        paper.sweepCells = 1;  // eq. (2.3) as in the paper (K >= 2 walks some of these nodes)
        auto psi = computeVisibility(phi, o, paper);
        const glm::dvec3 q = g.toIndex(o);
        glm::dvec3 oIdx;
        int cell[3];
        for (int a = 0; a < 3; ++a) {
            oIdx[a] = std::clamp(q[a], 0.0, double(g.n[a] - 1));
            cell[a] = std::min(int(std::floor(oIdx[a])), g.n[a] - 2);
        }
        const float phiObs = float(phi.sample(o));
        std::size_t checked = 0, off = 0;
        for (int k = 0; k < g.n[2]; ++k)
            for (int j = 0; j < g.n[1]; ++j)
                for (int i = 0; i < g.n[0]; ++i) {
                    const int c[3] = {i, j, k};
                    bool nearAxis = false;
                    for (int a = 0; a < 3; ++a) nearAxis |= c[a] == cell[a] || c[a] == cell[a] + 1;
                    if (!nearAxis) continue;
                    const double want = upwindValue3(phi, psi, oIdx, phiObs, c);
                    ++checked;
                    off += std::abs(double(psi[g.index(i, j, k)]) - want) > 1e-6 * std::max(1.0, std::abs(want));
                }
        CHECK(checked > 0);
        CHECK(off == 0);
    }
}
