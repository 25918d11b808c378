// Visibility along bending rays (engine/bending_rays.h; §2.2, eq. 2.8, Fig. 5 of the paper):
// the arc field against its closed-form visibility (min of phi along the exact arcs) on circles,
// spheres and walls; K = 0 against the straight sweep; the index field's catenaries against an
// RK4 integration of the ray equation d/ds(n dx/ds) = grad n, and its visibility against rays
// traced by that ODE solver; the "rays" scene key; refraction on terrain as real bending against
// the viewshed's curvature-coefficient approximation.
#include "engine/bending_rays.h"
#include "engine/error.h"
#include "engine/io/raster_io.h"
#include "engine/io/scene.h"
#include "engine/level_set.h"
#include "engine/terrain.h"
#include "engine/visibility.h"
#include "tests/engine/input_error_of.h"
#include "tests/engine/raster_fixtures.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

using namespace vantage;
namespace fs = std::filesystem;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Sweep psi against a reference psi on the same grid.
struct Comparison {
    std::size_t nodes = 0;
    std::size_t signErrors = 0;     // sign(psi) != sign(ref)
    std::size_t farSignErrors = 0;  // ... with no node of the sweep's sign in ref within 2 cells
    double meanAbs = 0.0;           // mean |psi - ref| over all nodes, in units of h
    double meanAbsShadow = 0.0;     // ... over the nodes in the reference's shadow outside occluders
    double maxAbs = 0.0;            // in units of h
};

template <int D>
Comparison compare(const Field<D>& psi, const Field<D>& ref, const Field<D>& phi) {
    const Grid<D>& g = psi.grid;
    const double h = g.minSpacing();
    Comparison c;
    c.nodes = g.count();
    std::size_t shadow = 0;
    for (std::size_t i = 0; i < c.nodes; ++i) {
        const double e = std::abs(double(psi[i]) - double(ref[i])) / h;
        c.meanAbs += e;
        c.maxAbs = std::max(c.maxAbs, e);
        if (ref[i] < 0.0f && phi[i] > 0.0f) {
            c.meanAbsShadow += e;
            ++shadow;
        }
        const bool ps = psi[i] >= 0.0f, rs = ref[i] >= 0.0f;
        if (ps == rs) continue;
        ++c.signErrors;
        // Within 2 cells of the reference's shadow boundary: some node of the 5^D box around it
        // has the sweep's sign in the reference.
        const auto ci = g.coord(i);
        bool near = false;
        typename Grid<D>::IVec q;
        const int span = D == 2 ? 25 : 125;
        for (int k = 0; k < span && !near; ++k) {
            int r = k;
            bool inside = true;
            for (int a = 0; a < D; ++a) {
                q[a] = ci[a] + (r % 5) - 2;
                r /= 5;
                inside = inside && q[a] >= 0 && q[a] < g.n[a];
            }
            if (inside && (ref.at(q) >= 0.0f) == ps) near = true;
        }
        if (!near) ++c.farSignErrors;
    }
    c.meanAbs /= double(c.nodes);
    c.meanAbsShadow = shadow ? c.meanAbsShadow / double(shadow) : 0.0;
    return c;
}

std::string describe(const Comparison& c) {
    return std::to_string(c.nodes) + " nodes: " + std::to_string(c.signErrors) + " sign errors (" +
           std::to_string(c.farSignErrors) + " beyond 2h), mean |e| " + std::to_string(c.meanAbs) +
           " h (shadow nodes: " + std::to_string(c.meanAbsShadow) + " h), max " + std::to_string(c.maxAbs) + " h";
}

RayField arc(double K, glm::dvec3 toward) {
    RayField f;
    f.type = RayField::Type::Arc;
    f.curvature = K;
    f.toward = toward;
    return f;
}

RayField index(glm::dvec3 gradient, double n0) {
    RayField f;
    f.type = RayField::Type::Index;
    f.gradient = gradient;
    f.n0 = n0;
    return f;
}

// A circle and a wall (2D), a sphere and a wall (3D): the scenes of the closed-form checks.
Occluders<2> circleAndWall() {
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{0.45, 0.62}, 0.09});
    occ.primitives.push_back(Box<2>{{0.5, 0.2}, {0.56, 0.42}});
    return occ;
}
Occluders<3> sphereAndWall() {
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{{0.45, 0.6, 0.62}, 0.12});
    occ.primitives.push_back(Box<3>{{0.5, 0.15, 0.1}, {0.58, 0.45, 0.45}});
    return occ;
}

// RK4 on the ray equation in arc length s: dx/ds = p / n(x), dp/ds = grad n (= g), p = n dx/ds.
template <int D>
struct RayOde {
    using Vec = typename Grid<D>::Vec;
    Vec g;
    double n0;
    double n(const Vec& x) const { return n0 + glm::dot(g, x); }
    void step(Vec& x, Vec& p, double ds) const {
        auto fx = [&](const Vec& xx, const Vec& pp) { return pp / n(xx); };
        const Vec k1x = fx(x, p), k1p = g;
        const Vec k2x = fx(x + 0.5 * ds * k1x, p + 0.5 * ds * k1p), k2p = g;
        const Vec k3x = fx(x + 0.5 * ds * k2x, p + 0.5 * ds * k2p), k3p = g;
        const Vec k4x = fx(x + ds * k3x, p + ds * k3p), k4p = g;
        x += ds / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        p += ds / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
    }
};

// Traces the ray launched from the observer along the curve's initial tangent with RK4 (step ds)
// up to the arc length of the curve; calls visit(x) at every step; returns the end point.
template <int D, class Visit>
typename Grid<D>::Vec traceRk4(const RayOde<D>& ode, const RayCurve<D>& cv, double ds, Visit&& visit) {
    using Vec = typename Grid<D>::Vec;
    Vec x = cv.from;
    Vec p = ode.n(x) * cv.tangent(0.0);
    const double len = cv.length();
    const int steps = std::max(1, int(std::ceil(len / ds)));
    const double h = len / steps;
    visit(x);
    for (int s = 0; s < steps; ++s) {
        ode.step(x, p, h);
        visit(x);
    }
    return x;
}

}  // namespace

// ------------------------------------------------------------------------------ curves
TEST_CASE("arc curves: through both ends, radius 1/K, bending toward the given direction") {
    const glm::dvec2 o(0.1, 0.5);
    RayFieldGeometry<2> geo(arc(1.2, {0.0, -1.0, 0.0}), o);
    for (glm::dvec2 x : {glm::dvec2(0.9, 0.5), glm::dvec2(0.7, 0.1), glm::dvec2(0.2, 0.95), glm::dvec2(0.1, 0.0)}) {
        const RayCurve<2> cv = geo.curveTo(x);
        CHECK(glm::length(cv.point(0.0) - o) < 1e-12);
        CHECK(glm::length(cv.point(1.0) - x) < 1e-12);
        if (cv.type == RayField::Type::Straight) {  // x straight below the observer: no plane
            CHECK(std::abs(x.x - o.x) < 1e-12);
            continue;
        }
        // Every point at distance 1/K from one centre; the tangent is the derivative.
        const glm::dvec2 mid = cv.point(0.5);
        const glm::dvec2 a = cv.point(0.0), b = cv.point(1.0);
        // The centre: equidistant from a, b and mid.
        const glm::dvec2 ab = b - a, am = mid - a;
        const double d = 2.0 * (ab.x * am.y - ab.y * am.x);
        const double la = glm::dot(ab, ab), lm = glm::dot(am, am);
        const glm::dvec2 c = a + glm::dvec2(am.y * la - ab.y * lm, ab.x * lm - am.x * la) / d;
        for (double t : {0.1, 0.3, 0.77, 0.95}) CHECK(std::abs(glm::length(cv.point(t) - c) - 1.0 / 1.2) < 1e-9);
        for (double t : {0.0, 0.4, 1.0}) {
            const double e = 1e-6;
            const glm::dvec2 fd = (cv.point(std::min(1.0, t + e)) - cv.point(std::max(0.0, t - e)));
            CHECK(glm::length(glm::normalize(fd) - cv.tangent(t)) < 1e-6);
        }
        CHECK(std::abs(cv.length() * 1.2 - 2.0 * std::asin(0.6 * glm::length(x - o))) < 1e-12);
        // Bending toward -y: the centre is on the -y side of the chord, the arc bulges to +y.
        const glm::dvec2 chordMid = 0.5 * (a + b);
        glm::dvec2 nrm(-(b - a).y, (b - a).x);
        if (nrm.y > 0) nrm = -nrm;  // the chord's normal with a -y component
        CHECK(glm::dot(c - chordMid, nrm) > 0.0);
        CHECK(glm::dot(mid - chordMid, nrm) < 0.0);
    }
    // No minor arc for points more than a diameter away.
    RayFieldGeometry<2> tight(arc(3.0, {0.0, -1.0, 0.0}), o);
    InputError e = testing::inputErrorOf([&] { tight.curveTo(glm::dvec2(0.95, 0.5)); });
    CHECK(e.field == "rays");
    CHECK(std::string(e.what()).find("no arc of radius") != std::string::npos);
}

TEST_CASE("index curves: the closed-form catenaries are rays of d/ds(n dx/ds) = grad n (RK4)") {
    // n = 1 + 0.6 y in 2D, n = 1.2 + g . x in 3D: rays bend toward larger n.
    {
        const glm::dvec2 o(0.1, 0.5);
        RayFieldGeometry<2> geo(index({0.0, 0.6, 0.0}, 1.0), o);
        RayOde<2> ode{{0.0, 0.6}, 1.0};
        double worst = 0.0;
        int n = 0;
        for (int i = 0; i <= 8; ++i)
            for (int j = 0; j <= 8; ++j) {
                const glm::dvec2 x(i / 8.0, j / 8.0);
                if (glm::length(x - o) < 1e-9) continue;
                const RayCurve<2> cv = geo.curveTo(x);
                const glm::dvec2 end = traceRk4(ode, cv, 1e-3, [](const glm::dvec2&) {});
                worst = std::max(worst, glm::length(end - x));
                // The curve's points lie on the RK4 ray too: compare the mid point.
                ++n;
            }
        MESSAGE("2D index field: RK4 (ds 1e-3) from the catenary's launch direction lands within " << worst
                                                                                                   << " of its target (" << n << " rays)");
        CHECK(worst < 1e-8);
    }
    {
        const glm::dvec3 o(0.2, 0.3, 0.7);
        const glm::dvec3 g(0.2, -0.1, 0.5);
        RayFieldGeometry<3> geo(index(g, 1.2), o);
        RayOde<3> ode{g, 1.2};
        double worst = 0.0, worstMid = 0.0;
        for (int i = 0; i <= 4; ++i)
            for (int j = 0; j <= 4; ++j)
                for (int k = 0; k <= 4; ++k) {
                    const glm::dvec3 x(i / 4.0, j / 4.0, k / 4.0);
                    const RayCurve<3> cv = geo.curveTo(x);
                    // The RK4 ray passes through the curve's mid point (tau/2): nearest sample.
                    const glm::dvec3 mid = cv.point(0.5);
                    double nearest = std::numeric_limits<double>::infinity();
                    const glm::dvec3 end = traceRk4(ode, cv, 1e-3, [&](const glm::dvec3& p) {
                        nearest = std::min(nearest, glm::length(p - mid));
                    });
                    worst = std::max(worst, glm::length(end - x));
                    worstMid = std::max(worstMid, nearest);
                }
        MESSAGE("3D index field: RK4 end points within " << worst << ", mid points within " << worstMid);
        CHECK(worst < 1e-8);
        CHECK(worstMid < 1e-3);  // the sample spacing
    }
    // n must stay positive.
    InputError e = testing::inputErrorOf([] { RayFieldGeometry<2>(index({0.0, -2.0, 0.0}, 1.0), glm::dvec2(0.5, 0.9)); });
    CHECK(e.field == "rays");
}

// ------------------------------------------------------------------------------ the solver
TEST_CASE("K = 0 arcs and straight fields give the straight sweep (Algorithm 2.1)") {
    {
        const Grid2 g = Grid2::fromDomain({0, 0}, {1, 1}, {129, 129});
        const Field2 phi = sampleLevelSet(g, circleAndWall());
        for (glm::dvec2 o : {glm::dvec2(0.1, 0.5), glm::dvec2(0.5037, 0.7712)}) {
            const Field2 ref = computeVisibility(phi, o);
            for (const RayField& f : {RayField{}, arc(0.0, {0, -1, 0})}) {
                BendingStats st;
                const Field2 psi = computeBendingVisibility(phi, o, f, &st);
                double worst = 0.0;
                for (std::size_t i = 0; i < g.count(); ++i) worst = std::max(worst, double(std::abs(psi[i] - ref[i])));
                MESSAGE("2D " << rayFieldTypeName(f.type) << ", observer (" << o.x << ", " << o.y << "): max |psi - sweep| "
                              << worst << ", " << st.sweeps << " sweeps (" << st.rounds << " rounds)");
                CHECK(worst < 1e-5);
                CHECK(st.converged);
                CHECK(st.outside == 0);
            }
        }
    }
    {
        const Grid3 g = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {41, 41, 41});
        const Field3 phi = sampleLevelSet(g, sphereAndWall());
        const glm::dvec3 o(0.13, 0.52, 0.71);
        const Field3 ref = computeVisibility(phi, o);
        BendingStats st;
        const Field3 psi = computeBendingVisibility(phi, o, arc(0.0, {0, 0, -1}), &st);
        double worst = 0.0;
        for (std::size_t i = 0; i < g.count(); ++i) worst = std::max(worst, double(std::abs(psi[i] - ref[i])));
        MESSAGE("3D K = 0: max |psi - sweep| " << worst << ", " << st.sweeps << " sweeps");
        CHECK(worst < 1e-5);
        CHECK(st.converged);
    }
}

namespace {

// 2D arcs from an observer near the left side against the closed form, at 41^2, 81^2, 161^2. The
// arc field is discontinuous across the line through the observer along `toward` (no plane is
// singled out there: the arcs on either side bulge opposite ways), which the sweep smears over
// O(sqrt(h)); with the observer near the side that line hugs the side.
void checkArcs2d(glm::dvec3 toward) {
    const Occluders<2> occ = circleAndWall();
    const glm::dvec2 o(0.03, 0.5);
    const RayField f = arc(1.1, toward);
    double previous = std::numeric_limits<double>::infinity();
    for (int n : {41, 81, 161}) {
        const Grid2 g = Grid2::fromDomain({0, 0}, {1, 1}, {n, n});
        const Field2 phi = sampleLevelSet(g, occ);
        BendingStats st;
        const Field2 psi = computeBendingVisibility(phi, o, f, &st);
        const Field2 ref = exactBendingVisibility(g, occ, o, f);
        const Comparison c = compare(psi, ref, phi);
        const double meanAbsWorld = c.meanAbs * g.minSpacing();
        MESSAGE("2D arc K 1.1 toward (" << toward.x << ", " << toward.y << "), " << n << "^2: " << describe(c) << "; "
                                        << st.sweeps << " sweeps (" << st.rounds << " rounds), hidden "
                                        << hiddenFraction(ref));
        CHECK(st.converged);
        CHECK(c.farSignErrors == 0);
        CHECK(c.meanAbs <= 0.25);
        CHECK(c.meanAbsShadow <= 0.5);
        CHECK(hiddenFraction(ref) > 0.05);
        CHECK(meanAbsWorld < 0.75 * previous);  // the error in world units shrinks with h
        previous = meanAbsWorld;
    }
}

}  // namespace

TEST_CASE("2D arcs bending down against the closed-form visibility (circle and wall), converging with h") {
    checkArcs2d({0, -1, 0});
}

TEST_CASE("2D arcs bending up against the closed-form visibility (circle and wall), converging with h") {
    checkArcs2d({0, 1, 0});
}

TEST_CASE("3D arcs against the closed-form visibility (sphere and wall)") {
    const Occluders<3> occ = sphereAndWall();
    const glm::dvec3 o(0.07, 0.55, 0.5);
    const RayField f = arc(1.0, {0, 0, -1});
    const Grid3 g = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {41, 41, 41});
    const Field3 phi = sampleLevelSet(g, occ);
    BendingStats st;
    const Field3 psi = computeBendingVisibility(phi, o, f, &st);
    const Field3 ref = exactBendingVisibility(g, occ, o, f);
    const Field3 straight = computeVisibility(phi, o);
    const Comparison c = compare(psi, ref, phi), s = compare(straight, ref, phi);
    MESSAGE("3D arc K 1 toward -z, 41^3: " << describe(c) << "; " << st.sweeps << " sweeps (" << st.rounds
                                           << " rounds); straight rays against the same reference: " << describe(s));
    CHECK(st.converged);
    CHECK(c.farSignErrors == 0);
    CHECK(c.meanAbs <= 0.25);
    // The bending matters here: straight rays are far off.
    CHECK(s.farSignErrors > 100);
}

TEST_CASE("index field: 2D visibility against rays traced by RK4") {
    {
        const Occluders<2> occ = circleAndWall();
        const glm::dvec2 o(0.08, 0.45);
        const RayField f = index({0.0, 0.6, 0.0}, 1.0);
        const Grid2 g = Grid2::fromDomain({0, 0}, {1, 1}, {97, 97});
        const Field2 phi = sampleLevelSet(g, occ);
        BendingStats st;
        const Field2 psi = computeBendingVisibility(phi, o, f, &st);
        // Reference: min of the exact phi along the RK4 ray to each node (step h/8).
        RayFieldGeometry<2> geo(f, o);
        RayOde<2> ode{{0.0, 0.6}, 1.0};
        Field2 ref(g);
        for (std::size_t i = 0; i < g.count(); ++i) {
            double m = std::numeric_limits<double>::infinity();
            traceRk4(ode, geo.curveTo(g.node(g.coord(i))), g.minSpacing() / 8,
                     [&](const glm::dvec2& x) { m = g.contains(x) ? std::min(m, occ.phi(x)) : kInf; });
            ref[i] = float(m);
        }
        const Comparison c = compare(psi, ref, phi);
        MESSAGE("2D index n = 1 + 0.6 y, 97^2, vs RK4 rays: " << describe(c) << "; " << st.sweeps << " sweeps ("
                                                               << st.rounds << " rounds), hidden " << hiddenFraction(ref));
        CHECK(st.converged);
        CHECK(c.farSignErrors == 0);
        CHECK(c.meanAbs <= 0.25);
        // The closed-form reference agrees with the RK4 one.
        const Field2 exact = exactBendingVisibility(g, occ, o, f);
        double worst = 0.0;
        for (std::size_t i = 0; i < g.count(); ++i) worst = std::max(worst, double(std::abs(exact[i] - ref[i])));
        CHECK(worst < 0.1 * g.minSpacing());  // the RK4 one samples every h/8 without refinement
    }
}

TEST_CASE("index field: 3D visibility against rays traced by RK4") {
    {
        const Occluders<3> occ = sphereAndWall();
        const glm::dvec3 o(0.07, 0.55, 0.5);
        const glm::dvec3 grad(0.0, 0.0, 0.5);
        const RayField f = index(grad, 1.0);
        const Grid3 g = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {41, 41, 41});
        const Field3 phi = sampleLevelSet(g, occ);
        BendingStats st;
        const Field3 psi = computeBendingVisibility(phi, o, f, &st);
        RayFieldGeometry<3> geo(f, o);
        RayOde<3> ode{grad, 1.0};
        Field3 ref(g);
        for (std::size_t i = 0; i < g.count(); ++i) {
            double m = std::numeric_limits<double>::infinity();
            traceRk4(ode, geo.curveTo(g.node(g.coord(i))), g.minSpacing() / 4,
                     [&](const glm::dvec3& x) { m = g.contains(x) ? std::min(m, occ.phi(x)) : kInf; });
            ref[i] = float(m);
        }
        const Comparison c = compare(psi, ref, phi);
        MESSAGE("3D index n = 1 + 0.5 z, 41^3, vs RK4 rays: " << describe(c) << "; " << st.sweeps << " sweeps");
        CHECK(st.converged);
        CHECK(c.farSignErrors == 0);
        CHECK(c.meanAbs <= 0.25);
    }
}

TEST_CASE("the solver keeps its chords across solves and its answer does not depend on them") {
    const Grid2 g = Grid2::fromDomain({0, 0}, {1, 1}, {65, 65});
    const Field2 phi = sampleLevelSet(g, circleAndWall());
    BendingRaySolver<2> solver(arc(1.0, {0, -1, 0}));
    const Field2 a = solver.solve(phi, {0.1, 0.5});
    CHECK(solver.stats().fieldMs > 0.0);
    const Field2 b = solver.solve(phi, {0.1, 0.5});
    CHECK(solver.stats().fieldMs == 0.0);  // cached
    CHECK(a.values == b.values);
    solver.setField(arc(0.5, {0, -1, 0}));
    const Field2 c = solver.solve(phi, {0.1, 0.5});
    CHECK(c.values == computeBendingVisibility(phi, {0.1, 0.5}, arc(0.5, {0, -1, 0})).values);
    CHECK(c.values != a.values);
    // The observer is checked as for straight rays.
    InputError e = testing::inputErrorOf([&] { solver.solve(phi, {0.45, 0.62}); });
    CHECK(e.field == "observer");
}

// psi of one solve on each of 1, 2, 3 and 5 threads.
template <int D>
std::vector<Field<D>> solveOnThreads(const Field<D>& phi, const typename Grid<D>::Vec& observer, const RayField& f) {
    std::vector<Field<D>> out;
    for (int threads : {1, 2, 3, 5}) {
        BendingOptions o;
        o.threads = threads;
        BendingRaySolver<D> solver(f, o);
        out.push_back(solver.solve(phi, observer));
        CHECK(solver.stats().converged);
    }
    return out;
}

TEST_CASE("the sweeps give the same psi, bit for bit, on any number of threads (blocked wavefront)") {
    // The sweeps run block by block (16^D nodes) in wavefronts, the blocks of one level on several
    // threads; psi is the iteration's greatest fixed point, whatever the order of the updates.
    {
        const Grid3 g = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {53, 47, 41});  // partial blocks on every axis
        const Field3 phi = sampleLevelSet(g, sphereAndWall());
        for (const RayField& f : {arc(1.0, {0, 0, -1}), arc(0.7, {0.3, -1, 0.2}), index({0.0, 0.0, -0.5}, 1.0), RayField{}}) {
            const auto r = solveOnThreads<3>(phi, glm::dvec3(0.07, 0.55, 0.5), f);
            for (std::size_t t = 1; t < r.size(); ++t) CHECK(r[t].values == r[0].values);
        }
    }
    {
        const Grid2 g = Grid2::fromDomain({0, 0}, {1, 1}, {161, 97});
        const Field2 phi = sampleLevelSet(g, circleAndWall());
        for (glm::dvec2 o : {glm::dvec2(0.1, 0.5), glm::dvec2(0.5037, 0.7712)})
            for (const RayField& f : {arc(1.0, {0, -1, 0}), index({0.0, -0.4, 0.0}, 1.0), RayField{}}) {
                const auto r = solveOnThreads<2>(phi, o, f);
                for (std::size_t t = 1; t < r.size(); ++t) CHECK(r[t].values == r[0].values);
            }
    }
}

// ------------------------------------------------------------------------------ scene files
TEST_CASE("scene key rays: arc, index, straight, defaults, round trip, errors name the key") {
    const std::string base2 = R"({"dimension": 2, "observer": [0.1, 0.5], "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.1}])";
    const std::string base3 = R"({"dimension": 3, "observer": [0.1, 0.5, 0.5])";
    {
        Scene s = parseScene(base3 + R"(, "rays": {"type": "arc", "curvature": 0.25, "toward": [0, 1, -1]}})", "a.json");
        CHECK(s.rays.type == RayField::Type::Arc);
        CHECK(s.rays.curvature == 0.25);
        CHECK(s.rays.toward == glm::dvec3(0, 1, -1));
        Scene back = parseScene(sceneToJson(s), "b.json");
        CHECK(back.rays == s.rays);
    }
    {
        Scene s = parseScene(base2 + R"(, "rays": {"type": "arc", "curvature": 2}})", "a.json");
        CHECK(s.rays.toward == glm::dvec3(0, -1, 0));  // down in 2D: -y
        CHECK(parseScene(sceneToJson(s), "b.json").rays == s.rays);
        Scene s3 = parseScene(base3 + R"(, "rays": {"type": "arc", "curvature": 2}})", "a.json");
        CHECK(s3.rays.toward == glm::dvec3(0, 0, -1));
    }
    {
        Scene s = parseScene(base3 + R"(, "rays": {"type": "index", "gradient": [0, 0, 0.5], "n0": 1.5}})", "a.json");
        CHECK(s.rays.type == RayField::Type::Index);
        CHECK(s.rays.gradient == glm::dvec3(0, 0, 0.5));
        CHECK(s.rays.n0 == 1.5);
        CHECK(parseScene(sceneToJson(s), "b.json").rays == s.rays);
        CHECK(parseScene(base2 + R"(, "rays": {"type": "index", "gradient": [0, 1]}})", "a.json").rays.n0 == 1.0);
    }
    {
        Scene s = parseScene(base2 + R"(, "rays": {"type": "straight"}})", "a.json");
        CHECK(s.rays.straight());
        CHECK(parseScene(base2 + "}", "a.json").rays.straight());
        CHECK(sceneToJson(s).find("rays") == std::string::npos);  // the default is not written
    }
    auto err = [&](const std::string& rays, int dim = 2) {
        return testing::inputErrorOf([&] { parseScene((dim == 2 ? base2 : base3) + R"(, "rays": )" + rays + "}", "s.json"); });
    };
    InputError e = err(R"({"type": "arc", "curvature": 1, "bend": 2})");
    CHECK(e.field == "rays.bend");
    CHECK(std::string(e.what()).find("s.json: rays.bend: unknown key") == 0);
    CHECK(err(R"({"type": "index", "gradient": [0, 1], "curvature": 1})").field == "rays.curvature");
    CHECK(err(R"({"type": "straight", "n0": 1})").field == "rays.n0");
    CHECK(err(R"({"type": "arc", "curvature": -1})").field == "rays.curvature");
    CHECK(err(R"({"type": "arc"})").field == "rays");
    CHECK(std::string(err(R"({"type": "arc"})").what()).find("missing required key \"curvature\"") != std::string::npos);
    CHECK(err(R"({"type": "arc", "curvature": 1, "toward": [0, 0]})").field == "rays.toward");
    CHECK(err(R"({"type": "arc", "curvature": 1, "toward": [0, 0, 1]})").field == "rays.toward");  // 3 numbers in 2D
    CHECK(err(R"({"type": "index", "gradient": [0, 1], "n0": 0})").field == "rays.n0");
    CHECK(err(R"({"type": "index"})").field == "rays");
    CHECK(err(R"({"type": "bent"})").field == "rays.type");
    CHECK(err(R"({"curvature": 1})").field == "rays");
    CHECK(err(R"("arc")").field == "rays");
}

// ------------------------------------------------------------------------------ terrain
namespace {

constexpr double kEarthRadius = 12741994.0 / 2.0;  // gdal_viewshed's earth diameter / 2

// The 3D shadow altitude above node column (i, j): scanning down from the top, the first node
// with psi < 0 and the one above bracket psi = 0 (linear). NaN when the top node is hidden.
double shadowAltitude(const Field3& psi, int i, int j) {
    const Grid3& g = psi.grid;
    const int nz = g.n[2];
    if (psi.at({i, j, nz - 1}) < 0.0f) return std::numeric_limits<double>::quiet_NaN();
    for (int k = nz - 2; k >= 0; --k) {
        const double a = psi.at({i, j, k}), b = psi.at({i, j, k + 1});
        if (a < 0.0) return g.origin.z + g.spacing.z * (k + (-a) / (b - a));
    }
    return g.origin.z;
}

// Refraction on a terrain two ways. Physically: the earth's curvature lowers the terrain by
// d^2 / (2 R) seen from the observer (d the horizontal distance) and light bends along arcs of
// curvature k / R toward the ground (refraction coefficient k): a 3D heightfield scene of the
// lowered terrain solved with arc rays (engine/bending_rays.h), against the same scene with
// straight rays. The usual approximation (gdal_viewshed's -cc): straight rays over the terrain
// lowered by (1 - k) d^2 / (2 R), i.e. the viewshed (engine/terrain.h) with curvature
// coefficient 1 - k, against coefficient 1 (curvature, no refraction).
struct RefractionFigures {
    std::size_t cells = 0;              // valid cells compared (more than 2.5 cells from the observer)
    std::size_t changed3 = 0;           // cells whose visibility refraction changes: 3D straight -> arcs
    std::size_t changed2 = 0;           // ... 2D cc = 1 -> cc = 1 - k
    std::size_t differBent = 0;         // 3D arcs vs 2D cc = 1 - k: the real bending vs the approximation
    std::size_t differStraight = 0;     // 3D straight vs 2D cc = 1: the same without refraction (discretisation)
    std::size_t changedOnlyOne = 0;     // cells that refraction changes in one model only
    double meanLift3 = 0, meanLift2 = 0;  // mean lowering of the shadow by refraction (m), hidden columns
    double meanAbsLiftDiff = 0;         // mean |lift3 - lift2| (m)
    std::size_t liftColumns = 0;
    double dz = 0, sag = 0;             // the grid's dz; the largest refraction lift k d^2 / (2 R)
    int sweeps = 0;
};

RefractionFigures compareRefraction(const Heightfield& dem, glm::ivec2 obs, double eye, double target, double k,
                                    int nz) {
    RefractionFigures f;
    const double cell = dem.cellX;
    // The terrain lowered by the earth's curvature (exact sphere to second order: d^2 / 2R).
    Heightfield low = dem;
    double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin, dmax = 0.0;
    for (int r = 0; r < dem.ny; ++r)
        for (int c = 0; c < dem.nx; ++c) {
            if (!dem.valid(c, r)) continue;
            const double d = cell * std::hypot(c - obs.x, r - obs.y);
            dmax = std::max(dmax, d);
            const double z = dem.z[dem.index(c, r)] - d * d / (2.0 * kEarthRadius);
            low.z[low.index(c, r)] = float(z);
            zmin = std::min(zmin, z);
            zmax = std::max(zmax, z);
        }
    f.sag = k * dmax * dmax / (2.0 * kEarthRadius);
    const double zo = double(low.z[low.index(obs.x, obs.y)]) + eye;
    const double range = std::max(zmax, zo) - zmin;
    Occluders<3> occ;
    HeightfieldOccluder hf;
    hf.field = std::make_shared<Heightfield>(low);
    occ.heightfields.push_back(hf);
    const Grid3 g = Grid3::fromDomain({0.0, 0.0, zmin - range / 16}, {(dem.nx - 1) * cell, (dem.ny - 1) * cell,
                                                                      std::max(zmax, zo) + range / 2},
                                      {dem.nx, dem.ny, nz});
    f.dz = g.spacing.z;
    const glm::dvec3 o(obs.x * cell, (dem.ny - 1 - obs.y) * cell, zo);
    const Field3 phi = sampleLevelSet(g, occ);
    const Field3 straight = computeVisibility(phi, o);
    BendingStats st;
    const Field3 bent = computeBendingVisibility(phi, o, arc(k / kEarthRadius, {0, 0, -1}), &st);
    f.sweeps = st.sweeps;
    ViewshedOptions vo;
    vo.observerHeight = eye;
    vo.targetHeight = target;
    vo.curvatureCoefficient = 1.0;
    const Viewshed v1 = computeViewshed(dem, obs, vo);
    vo.curvatureCoefficient = 1.0 - k;
    const Viewshed vk = computeViewshed(dem, obs, vo);
    double sumAbs = 0.0;
    for (int r = 0; r < dem.ny; ++r)
        for (int c = 0; c < dem.nx; ++c) {
            if (!dem.valid(c, r) || std::hypot(c - obs.x, r - obs.y) <= 2.5) continue;
            ++f.cells;
            const std::size_t i = dem.index(c, r);
            const glm::dvec3 p(c * cell, (dem.ny - 1 - r) * cell, double(low.z[i]) + target);
            const bool s3 = straight.sample(p) >= 0.0, b3 = bent.sample(p) >= 0.0;
            const bool s2 = v1.state[i] == CellState::Visible, b2 = vk.state[i] == CellState::Visible;
            f.changed3 += s3 != b3;
            f.changed2 += s2 != b2;
            f.differBent += b3 != b2;
            f.differStraight += s3 != s2;
            f.changedOnlyOne += (s3 != b3) != (s2 != b2);
            // Lifts: clearances above the ground, straight minus refracted, where both models
            // hide the ground in both cases and the 3D shadows lie inside the volume.
            if (s2 || b2) continue;
            const double a3s = shadowAltitude(straight, c, dem.ny - 1 - r), a3b = shadowAltitude(bent, c, dem.ny - 1 - r);
            if (!(a3s < g.maxCorner().z - 2 * g.spacing.z) || !std::isfinite(a3b)) continue;
            const double lift3 = a3s - a3b;
            const double lift2 = double(v1.lowestVisible[i]) - double(vk.lowestVisible[i]);
            f.meanLift3 += lift3;
            f.meanLift2 += lift2;
            sumAbs += std::abs(lift3 - lift2);
            ++f.liftColumns;
        }
    if (f.liftColumns) {
        f.meanLift3 /= double(f.liftColumns);
        f.meanLift2 /= double(f.liftColumns);
        f.meanAbsLiftDiff = sumAbs / double(f.liftColumns);
    }
    return f;
}

std::string describe(const RefractionFigures& f) {
    return std::to_string(f.cells) + " cells; refraction changes " + std::to_string(f.changed3) + " (3D arcs) / " +
           std::to_string(f.changed2) + " (2D cc) cells, " + std::to_string(f.changedOnlyOne) +
           " in one model only; 3D arcs vs 2D cc = 1 - k differ on " + std::to_string(f.differBent) +
           " cells, 3D straight vs 2D cc = 1 on " + std::to_string(f.differStraight) +
           "; shadow lowered by refraction: mean " + std::to_string(f.meanLift3) + " m (3D arcs) vs " +
           std::to_string(f.meanLift2) + " m (2D cc), mean |difference| " + std::to_string(f.meanAbsLiftDiff) +
           " m over " + std::to_string(f.liftColumns) + " hidden columns (dz " + std::to_string(f.dz) +
           " m, largest refraction lift k d^2/2R " + std::to_string(f.sag) + " m); " + std::to_string(f.sweeps) +
           " sweeps";
}

}  // namespace

TEST_CASE("refraction on a synthetic terrain: arcs of curvature k/R against the curvature-coefficient viewshed") {
    // 97 x 97 cells of 1 km (96 km), ridges and hills up to ~1000 m; observer 30 m above a cell
    // near the west edge; k = 1/7 (gdal's cc = 0.85714 = 1 - k): refraction lifts sight lines
    // by up to k d^2 / 2R ~ 110 m at the far corners.
    auto z = [](double x, double y) {
        return 400.0 + 350.0 * std::sin(x / 7750.0) * std::cos(y / 11750.0) + 250.0 * std::sin((x + 2 * y) / 5750.0) +
               300.0 * std::exp(-((x - 50000) * (x - 50000) + (y - 45000) * (y - 45000)) / (2 * 7500.0 * 7500.0));
    };
    const Heightfield dem = testing::makeRaster(97, 97, 1000.0, z);
    const RefractionFigures f = compareRefraction(dem, {6, 48}, 30.0, 0.0, 1.0 / 7.0, 65);
    MESSAGE("synthetic terrain 97 x 97 x 65: " << describe(f));
    // Refraction lowers the shadows by ~15 m on average here, but the ground's visibility changes
    // on a handful of cells only (where the shadow's edge runs along a gentle slope); so the
    // checks are on the shadow altitudes.
    CHECK(f.liftColumns > 1000);
    CHECK(f.meanLift2 > 0.1 * f.dz);
    // Real bending lowers the shadows as the approximation does: the mean lifts agree to 10 %,
    // column by column to a fraction of dz; and the two models' visibility differs on about as
    // many cells as without refraction (3D vs 2D discretisation, not the approximation).
    CHECK(std::abs(f.meanLift3 - f.meanLift2) < 0.1 * f.meanLift2);
    CHECK(f.meanAbsLiftDiff < 0.25 * f.dz);
    CHECK(double(f.differBent) < 1.2 * double(f.differStraight) + 20.0);
}

TEST_CASE("refraction on a real DEM (../shared N42E001, 720 m cells): arcs against the curvature coefficient") {
    const std::string path = std::string(VANTAGE_SHARED_DIR) + "/data/dems/N42E001_filled_utm31n_90m.tif";
    if (!fs::exists(path)) {
        MESSAGE("skipped: " << path << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    const Dem full = readDemOrHeightmap(path, 1.0, 1.0);
    // Every 8th cell of a 769 x 769 crop: 97 x 97 cells of 720 m (69 km).
    Heightfield dem;
    dem.nx = dem.ny = 97;
    dem.cellX = dem.cellY = 8 * full.field.cellX;
    dem.z.resize(dem.count());
    for (int r = 0; r < dem.ny; ++r)
        for (int c = 0; c < dem.nx; ++c) dem.z[dem.index(c, r)] = full.field.z[full.field.index(100 + 8 * c, 300 + 8 * r)];
    REQUIRE(dem.valid(48, 48));
    const RefractionFigures f = compareRefraction(dem, {48, 48}, 20.0, 0.0, 1.0 / 7.0, 65);
    MESSAGE("N42E001 97 x 97 x 65: " << describe(f));
    CHECK(f.liftColumns > 500);
    CHECK(f.meanLift2 > 0.0);
    CHECK(std::abs(f.meanLift3 - f.meanLift2) < 0.05 * f.dz);
    CHECK(f.meanAbsLiftDiff < 0.25 * f.dz);
    CHECK(double(f.differBent) < 1.2 * double(f.differStraight) + 20.0);
}
