// Tests of engine/tracking.h, the advected horizons and terminators (paper §3.2-3.6), and of the
// terminator law (eq. 3.6, engine/dynamics.h), with closed-form answers:
//   one circle, the observer on a straight line: the tangent points after 60 advected frames
//   within 1 h, their velocities within 5 % of the exact derivative, no re-seed needed;
//   two circles: the terminator cast by the first on the second after 40 frames within 1 h, its
//   velocity within 5 % of the exact derivative, observer / horizon / terminator collinear (Fig. 16);
//   a sphere: the advected horizon curve within 1 h of the exact circle;
//   re-seeding on a jump and on request, the generator field P against the tangent points,
//   contourDistance on shifted sets, the input checks.
#include "engine/tracking.h"

#include "engine/dynamics.h"
#include "engine/error.h"
#include "engine/level_set.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

using namespace vantage;

namespace {

// The tangent contact of the rays from xo with the circle (c, R), on the side `sign` (+1 / -1).
glm::dvec2 tangentPoint(glm::dvec2 c, double R, glm::dvec2 xo, int sign) {
    const glm::dvec2 d = xo - c;
    const double L = glm::length(d), a = std::acos(R / L), base = std::atan2(d.y, d.x);
    return c + R * glm::dvec2(std::cos(base + sign * a), std::sin(base + sign * a));
}

// The first point where the ray from xo through p enters the circle (c, R); NaN when it misses.
glm::dvec2 rayEntry(glm::dvec2 xo, glm::dvec2 p, glm::dvec2 c, double R) {
    const glm::dvec2 r = glm::normalize(p - xo), f = xo - c;
    const double b = glm::dot(f, r), q = glm::dot(f, f) - R * R, disc = b * b - q;
    if (disc < 0.0) return glm::dvec2(std::numeric_limits<double>::quiet_NaN());
    return xo + (-b - std::sqrt(disc)) * r;
}

double nearestDistance(const std::vector<ContourPoint2>& pts, glm::dvec2 x, std::size_t* which = nullptr) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const double d = glm::length(pts[i].point - x);
        if (d < best) {
            best = d;
            if (which) *which = i;
        }
    }
    return best;
}

Field2 circles(const Grid2& g, std::vector<Ball<2>> balls) {
    Occluders<2> occ;
    for (const Ball<2>& b : balls) occ.primitives.push_back(b);
    return sampleLevelSet(g, occ);
}

TrackOptions noReseedOptions() {
    TrackOptions o;
    o.driftToleranceCells = 0.0;  // never re-seed for drift: the advection alone must be right
    o.driftCheckEvery = 0;
    o.contours.sweep.threads = 2;
    o.advection.threads = 2;
    return o;
}

}  // namespace

TEST_CASE("terminator law: two circles, the terminator's velocity is the derivative of the closed form") {
    // Exact derivatives of phi (sampled fine) and the generator's exact velocity: the law alone.
    const glm::dvec2 cA(-0.3, 0.0), cB(0.4, -0.05);
    const double RA = 0.25, RB = 0.2;
    const Field2 phi = circles(Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {513, 513}), {{cA, RA}, {cB, RB}});
    const glm::dvec2 xo(-0.9, -0.35), xoDot(0.1, 0.8);
    auto terminator = [&](double t) {
        const glm::dvec2 o = xo + t * xoDot;
        return rayEntry(o, tangentPoint(cA, RA, o, 1), cB, RB);
    };
    const glm::dvec2 x = terminator(0.0);
    REQUIRE(std::isfinite(x.x));
    const glm::dvec2 gen = tangentPoint(cA, RA, xo, 1);
    const glm::dvec2 genDot = (tangentPoint(cA, RA, xo + 1e-6 * xoDot, 1) - tangentPoint(cA, RA, xo - 1e-6 * xoDot, 1)) / 2e-6;
    const glm::dvec2 exact = (terminator(1e-6) - terminator(-1e-6)) / 2e-6;
    const TerminatorVelocity<2> v = terminatorVelocity<2>(phi, x, gen, genDot, xo, xoDot, 0.0);
    REQUIRE_FALSE(v.singular);
    CHECK(v.rDotN < 0.0);  // on the face toward the observer
    CAPTURE(exact.x);
    CAPTURE(exact.y);
    CAPTURE(v.velocity.x);
    CAPTURE(v.velocity.y);
    CHECK(glm::length(v.velocity - exact) <= 0.01 * glm::length(exact));
    // Singular where the ray grazes the surface at x (r . n -> 0): flagged, zero, finite.
    const TerminatorVelocity<2> s = terminatorVelocity<2>(phi, gen, gen, genDot, xo, xoDot, 0.05);
    CHECK(s.singular);
    CHECK(glm::length(s.velocity) == 0.0);
}

TEST_CASE("tracking: one circle, a straight path, 60 advected frames: tangent points within 1 h, velocities within 5 %") {
    const glm::dvec2 c(0.05, 0.0);
    const double R = 0.3;
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {129, 129});
    const double h = g.minSpacing();
    const Field2 phi = circles(g, {{c, R}});
    const glm::dvec2 x0(-0.8, -0.55), xoDot(0.1, 1.0);
    const int frames = 60;
    const double dt = 1.0 / 60.0;
    ContourTracker<2> tracker(noReseedOptions());
    tracker.start(phi, x0, 0.0);
    REQUIRE(tracker.contours().horizons.size() == 2);
    double worstPos = 0.0, worstVel = 0.0;
    for (int f = 1; f <= frames; ++f) {
        const double t = f * dt;
        const glm::dvec2 xo = x0 + t * xoDot;
        const Contours2& cs = tracker.advance(xo, t);
        REQUIRE(tracker.stats().reseeded == false);
        REQUIRE(cs.horizons.size() == 2);
        for (int sign : {-1, 1}) {
            const glm::dvec2 exact = tangentPoint(c, R, xo, sign);
            std::size_t k = 0;
            worstPos = std::max(worstPos, nearestDistance(cs.horizons, exact, &k) / h);
            const glm::dvec2 dExact =
                (tangentPoint(c, R, xo + 1e-6 * xoDot, sign) - tangentPoint(c, R, xo - 1e-6 * xoDot, sign)) / 2e-6;
            worstVel = std::max(worstVel, glm::length(tracker.velocities().horizons[k] - dExact) / glm::length(dExact));
        }
    }
    MESSAGE("60 frames: worst tangent point error " << worstPos << " h, worst velocity error " << 100.0 * worstVel << " %");
    CHECK(tracker.reseeds().size() == 1);  // the start only
    CHECK(worstPos <= 1.0);
    CHECK(worstVel <= 0.05);
    // The drift against the static answer, measured on the last frame, agrees.
    TrackOptions check = noReseedOptions();
    check.driftCheckEvery = 1;
    tracker.setOptions(check);
    tracker.advance(x0 + (frames + 1) * dt * xoDot, (frames + 1) * dt);
    CHECK(tracker.stats().driftHorizonCells >= 0.0);
    CHECK(tracker.stats().driftHorizonCells <= 1.0);
}

TEST_CASE("tracking: two circles, the advected terminator within 1 h, its velocity within 5 %, collinear with horizon and observer") {
    const glm::dvec2 cA(-0.3, 0.0), cB(0.4, -0.05);
    const double RA = 0.25, RB = 0.2;
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {161, 161});
    const double h = g.minSpacing();
    const Field2 phi = circles(g, {{cA, RA}, {cB, RB}});
    const glm::dvec2 x0(-0.9, -0.45), xoDot(0.0, 0.3);
    auto terminator = [&](glm::dvec2 o) { return rayEntry(o, tangentPoint(cA, RA, o, 1), cB, RB); };
    ContourTracker<2> tracker(noReseedOptions());
    tracker.start(phi, x0, 0.0);
    const int frames = 40;
    const double dt = 0.01;
    double worstPos = 0.0, worstVel = 0.0, worstCollinear = 0.0;
    for (int f = 1; f <= frames; ++f) {
        const double t = f * dt;
        const glm::dvec2 xo = x0 + t * xoDot;
        const Contours2& cs = tracker.advance(xo, t);
        REQUIRE_FALSE(tracker.stats().reseeded);
        const glm::dvec2 exact = terminator(xo);
        REQUIRE(std::isfinite(exact.x));
        std::size_t k = 0;
        REQUIRE_FALSE(cs.terminators.empty());
        worstPos = std::max(worstPos, nearestDistance(cs.terminators, exact, &k) / h);
        const glm::dvec2 dExact = (terminator(xo + 1e-6 * xoDot) - terminator(xo - 1e-6 * xoDot)) / 2e-6;
        worstVel = std::max(worstVel, glm::length(tracker.velocities().terminators[k] - dExact) / glm::length(dExact));
        // Fig. 16: the tracked horizon point that generates it lies on the line observer - terminator.
        std::size_t hk = 0;
        nearestDistance(cs.horizons, tangentPoint(cA, RA, xo, 1), &hk);
        const glm::dvec2 r = glm::normalize(cs.terminators[k].point - xo), q = cs.horizons[hk].point - xo;
        worstCollinear = std::max(worstCollinear, std::abs(r.x * q.y - r.y * q.x) / h);
    }
    MESSAGE("40 frames: terminator error " << worstPos << " h, velocity error " << 100.0 * worstVel
                                           << " %, horizon off the observer-terminator line " << worstCollinear << " h");
    CHECK(tracker.reseeds().size() == 1);
    CHECK(worstPos <= 1.0);
    CHECK(worstVel <= 0.05);
    CHECK(worstCollinear <= 1.0);
}

TEST_CASE("tracking: the generator field P carries the tangent point along the shadow boundary") {
    const glm::dvec2 cA(-0.3, 0.0), cB(0.4, -0.05);
    const double RA = 0.25, RB = 0.2;
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {161, 161});
    const double h = g.minSpacing();
    const Field2 phi = circles(g, {{cA, RA}, {cB, RB}});
    const glm::dvec2 xo(-0.9, -0.45);
    ContourTracker<2> tracker(noReseedOptions());
    tracker.start(phi, xo, 0.0);
    tracker.advance(xo + glm::dvec2(0.0, 1e-3), 0.01);
    const Field2& rho = tracker.generatorDistance();
    REQUIRE(rho.values.size() == g.count());
    // Nodes within a cell of the shadow boundary ray, between the circles: P within 2.5 h of the
    // tangent point (the tube's width, a = 1.5 h, plus interpolation).
    const glm::dvec2 tp = tangentPoint(cA, RA, xo, 1);  // P is computed at the step's start
    const glm::dvec2 entry = rayEntry(xo, tp, cB, RB);     // the terminator on B
    REQUIRE(std::isfinite(entry.x));
    const glm::dvec2 r = glm::normalize(tp - xo);
    int checked = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < g.count(); ++i) {
        const glm::dvec2 x = g.node(g.coord(i));
        const glm::dvec2 q = x - xo;
        const double along = glm::dot(q, r), across = std::abs(q.x * r.y - q.y * r.x);
        if (across > 0.5 * h || along < glm::length(tp - xo) + 3 * h || along > glm::length(entry - xo) - h) continue;
        REQUIRE(std::isfinite(rho.values[i]));
        const glm::dvec2 p = xo + double(rho.values[i]) * glm::normalize(x - xo);  // P(x), §3.5
        worst = std::max(worst, glm::length(p - tp) / h);
        ++checked;
    }
    MESSAGE(checked << " nodes on the shadow boundary ray: P within " << worst << " h of the tangent point");
    CHECK(checked > 20);
    CHECK(worst <= 2.5);
}

TEST_CASE("tracking: a sphere, the advected horizon within 1 h of the exact circle") {
    const glm::dvec3 c(0.0, 0.0, 0.0);
    const double R = 0.35;
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{c, R});
    const Grid3 g = Grid3::fromDomain(glm::dvec3(-1.0), glm::dvec3(1.0), glm::ivec3(49));
    const double h = g.minSpacing();
    const Field3 phi = sampleLevelSet(g, occ);
    const glm::dvec3 x0(-0.85, -0.4, 0.1), xoDot(0.2, 1.0, 0.1);
    ContourTracker<3> tracker(noReseedOptions());
    tracker.start(phi, x0, 0.0);
    double worst = 0.0;
    const int frames = 20;
    const double dt = 0.02;
    for (int f = 1; f <= frames; ++f) {
        const double t = f * dt;
        const glm::dvec3 xo = x0 + t * xoDot;
        const Contours3& cs = tracker.advance(xo, t);
        REQUIRE_FALSE(tracker.stats().reseeded);
        // The exact horizon: |p - c| = R and (p - c) . (xo - c) = R^2. Distance of a point p on the
        // sphere to that circle: the angle between p - c and the circle's cone, times R.
        const glm::dvec3 axis = glm::normalize(xo - c);
        const double cone = std::acos(R / glm::length(xo - c));
        std::size_t points = 0;
        for (const ContourCurve3& curve : cs.horizons)
            for (const glm::dvec3& p : curve.points) {
                const glm::dvec3 u = p - c;
                const double ang = std::acos(std::clamp(glm::dot(glm::normalize(u), axis), -1.0, 1.0));
                const double d = std::hypot(glm::length(u) - R, R * (ang - cone));
                worst = std::max(worst, d / h);
                ++points;
            }
        REQUIRE(points > 20);
    }
    MESSAGE(frames << " frames on 49^3: advected horizon within " << worst << " h of the exact circle");
    CHECK(tracker.reseeds().size() == 1);
    CHECK(worst <= 1.0);
}

TEST_CASE("tracking: a jump re-seeds, a request re-seeds with its cause, the static answer then") {
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {97, 97});
    const Field2 phi = circles(g, {{{0.0, 0.0}, 0.3}});
    TrackOptions o;
    o.advection.maxSubsteps = 4;
    ContourTracker<2> tracker(o);
    tracker.start(phi, {-0.8, -0.5}, 0.0);
    REQUIRE(tracker.reseeds().size() == 1);
    CHECK(tracker.reseeds()[0].cause == ReseedCause::Start);
    // Across the circle in one frame: the horizon would have to move far more than 4 CFL steps allow.
    tracker.advance({0.8, 0.6}, 0.01);
    CHECK(tracker.stats().reseeded);
    CHECK((tracker.stats().cause == ReseedCause::Speed || tracker.stats().cause == ReseedCause::Drift));
    const Contours2 fresh = computeContours<2>(phi, {0.8, 0.6}, o.contours);
    CHECK(contourDistance(tracker.contours().horizons, fresh.horizons) == 0.0);
    tracker.requestReseed(ReseedCause::Emergence);
    tracker.advance({0.8, 0.61}, 0.02);
    CHECK(tracker.stats().reseeded);
    CHECK(tracker.stats().cause == ReseedCause::Emergence);
    CHECK(tracker.reseeds().back().cause == ReseedCause::Emergence);
    CHECK(tracker.reseeds().back().frame == 2);
    CHECK(reseedCauseName(ReseedCause::Emergence) == "emergence");
}

TEST_CASE("tracking: a terminator outrunning its band re-seeds (Speed), or recomputes with autoStatic, while a slower one is advected") {
    // A small circle near the observer casts its shadow on a large one far behind: the terminator
    // moves about 4 times as fast as the observer (|s| / |s*|). The band reaches bandCells - 1 = 2
    // cells from it: at 0.002 per frame (0.6 cells of terminator motion) it is advected and stays
    // within 1 h of the closed form; at 0.01 per frame (3.2 cells) it would leave its band, so the
    // next frame re-seeds and gives the static answer.
    const glm::dvec2 cA(-0.55, 0.0), cB(0.55, 0.2);
    const double RA = 0.08, RB = 0.3;
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {161, 161});
    const double h = g.minSpacing();
    const Field2 phi = circles(g, {{cA, RA}, {cB, RB}});
    const glm::dvec2 x0(-0.85, -0.1), dir(0.0, -1.0);
    auto terminator = [&](glm::dvec2 o) { return rayEntry(o, tangentPoint(cA, RA, o, 1), cB, RB); };
    const double ratio = glm::length(terminator(x0 + 1e-6 * dir) - terminator(x0 - 1e-6 * dir)) / 2e-6;
    REQUIRE(ratio > 3.5);
    TrackOptions o = noReseedOptions();
    const double reach = (o.bandCells - 1.0) * h;
    SUBCASE("slow: advected, within 1 h") {
        const double step = 0.002;
        REQUIRE(ratio * step < 0.5 * reach);
        ContourTracker<2> tracker(o);
        tracker.start(phi, x0, 0.0);
        double worst = 0.0;
        for (int f = 1; f <= 20; ++f) {
            const glm::dvec2 xo = x0 + (f * step) * dir;
            const Contours2& cs = tracker.advance(xo, f * 0.01);
            CHECK(tracker.stats().outrunTerminators == 0);
            REQUIRE_FALSE(tracker.stats().reseeded);
            worst = std::max(worst, nearestDistance(cs.terminators, terminator(xo)) / h);
        }
        MESSAGE("slow terminator: error " << worst << " h after 20 advected frames");
        CHECK(worst <= 1.0);
        CHECK(tracker.reseeds().size() == 1);
    }
    SUBCASE("fast: outrun, the next frame re-seeds with cause Speed") {
        const double step = 0.01;
        REQUIRE(ratio * step > 1.2 * reach);
        ContourTracker<2> tracker(o);
        tracker.start(phi, x0, 0.0);
        tracker.advance(x0 + step * dir, 0.01);
        CHECK_FALSE(tracker.stats().reseeded);
        CHECK(tracker.stats().outrunTerminators > 0);
        const glm::dvec2 x2 = x0 + 2.0 * step * dir;
        tracker.advance(x2, 0.02);
        CHECK(tracker.stats().reseeded);
        CHECK(tracker.stats().cause == ReseedCause::Speed);
        CHECK(tracker.reseeds().back().cause == ReseedCause::Speed);
        Contours2 fresh = computeContours<2>(phi, x2, o.contours);
        keepVisible(fresh);
        CHECK(contourDistance(tracker.contours().terminators, fresh.terminators) == 0.0);
        std::size_t k = 0;
        CHECK(nearestDistance(tracker.contours().terminators, terminator(x2), &k) <= h);
        // The velocity of a re-seeded frame: its generator found along the ray (no current P).
        const glm::dvec2 xoDot = (step / 0.01) * dir;
        const glm::dvec2 dExact = (terminator(x2 + 1e-6 * xoDot) - terminator(x2 - 1e-6 * xoDot)) / 2e-6;
        const double velError = glm::length(tracker.velocities().terminators.at(k) - dExact) / glm::length(dExact);
        MESSAGE("re-seeded frame: terminator velocity error " << 100.0 * velError << " %");
        CHECK(velError <= 0.05);
    }
    SUBCASE("fast with autoStatic: recomputed frames, flagged, no re-seed") {
        const double step = 0.01;
        o.autoStatic = true;
        ContourTracker<2> tracker(o);
        tracker.start(phi, x0, 0.0);
        tracker.advance(x0 + step * dir, 0.01);
        REQUIRE(tracker.stats().outrunTerminators > 0);
        for (int f = 2; f <= 4; ++f) {
            tracker.advance(x0 + (f * step) * dir, f * 0.01);
            CHECK(tracker.stats().staticMode);
            CHECK(tracker.stats().staticOutrun);
            CHECK_FALSE(tracker.stats().reseeded);
        }
        CHECK(tracker.reseeds().size() == 1);
    }
}

TEST_CASE("tracking: contourDistance is the Hausdorff distance of shifted sets") {
    std::vector<ContourPoint2> a(3), b(3);
    for (int i = 0; i < 3; ++i) {
        a[i].point = {0.1 * i, 0.0};
        b[i].point = {0.1 * i, 0.02};
    }
    CHECK(contourDistance(a, b) == doctest::Approx(0.02));
    b.pop_back();
    CHECK(contourDistance(a, b) == doctest::Approx(std::hypot(0.1, 0.02)));
    CHECK(contourDistance(std::vector<ContourPoint2>{}, std::vector<ContourPoint2>{}) == 0.0);
    CHECK(std::isinf(contourDistance(a, std::vector<ContourPoint2>{})));
    ContourCurve3 c3, d3;
    for (int i = 0; i <= 50; ++i) {
        const double s = 0.02 * i;
        c3.points.push_back({s, 0.0, 0.0});
        d3.points.push_back({s + 0.01, 0.03, 0.0});  // shifted along too: the distance is to the polyline
    }
    const double d = contourDistance(std::vector<ContourCurve3>{c3}, std::vector<ContourCurve3>{d3});
    // Interior points are 0.03 from the other line; the ends overhang by 0.01 along it.
    CHECK(d == doctest::Approx(std::hypot(0.01, 0.03)).epsilon(1e-9));
    CHECK(std::isinf(contourDistance(std::vector<ContourCurve3>{c3}, std::vector<ContourCurve3>{})));
}

TEST_CASE("tracking: bad input is refused, naming the field") {
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {65, 65});
    const Field2 phi = circles(g, {{{0.0, 0.0}, 0.3}});
    ContourTracker<2> tracker;
    CHECK_THROWS_AS(tracker.advance({-0.8, 0.0}, 1.0), InputError);  // not started
    tracker.start(phi, {-0.8, 0.0}, 0.0);
    try {
        tracker.advance({-0.8, 0.1}, 0.0);
        FAIL("a time that does not increase was accepted");
    } catch (const InputError& e) {
        CHECK(e.field == "t");
    }
    try {
        tracker.advance({0.0, 0.0}, 0.5);  // inside the circle
        FAIL("an observer inside the occluder was accepted");
    } catch (const InputError& e) {
        CHECK(e.field == "observer");
    }
    CHECK(tracker.frame() == 0);  // unchanged by the refusals
    auto refused = [](auto edit, const char* field) {
        TrackOptions o;
        edit(o);
        try {
            checkOptions(o);
            FAIL("accepted a bad " << field);
        } catch (const InputError& e) {
            CHECK(e.field == field);
        }
    };
    refused([](TrackOptions& o) { o.bandCells = 1.0; }, "bandCells");
    refused([](TrackOptions& o) { o.tubeCells = 0.0; }, "tubeCells");
    refused([](TrackOptions& o) { o.flatRadiusCells = -1.0; }, "flatRadiusCells");
    refused([](TrackOptions& o) { o.rDotNMin = 1.0; }, "rDotNMin");
    refused([](TrackOptions& o) { o.driftCheckEvery = -1; }, "driftCheckEvery");
    refused([](TrackOptions& o) { o.advection.cfl = 2.0; }, "cfl");
}

TEST_CASE("tracking: a non-convex body (Fig. 15), horizons breaking and merging: no contour lost past a drift check") {
    // A bean: two overlapping circles. As the observer passes, the horizon points on the concave
    // side appear and vanish in pairs (the tangent ray sweeps across the inflections). The
    // advection cannot create points, so a new pair shows as drift at the next check, which
    // re-seeds: the tracked visible horizons then equal the static ones again.
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {161, 161});
    const double h = g.minSpacing();
    const Field2 phi = circles(g, {{{-0.18, 0.0}, 0.25}, {{0.18, 0.05}, 0.25}});
    TrackOptions o;
    o.contours.sweep.threads = 2;
    o.advection.threads = 2;
    o.driftCheckEvery = 4;
    ContourTracker<2> tracker(o);
    const glm::dvec2 x0(-0.9, 0.75), xoDot(1.8, 0.0);  // along the top, past the concave side
    tracker.start(phi, x0, 0.0);
    int frames = 0, mismatched = 0, longest = 0, run = 0;
    std::size_t minCount = 1000, maxCount = 0;
    for (int f = 1; f <= 60; ++f) {
        const double t = f / 60.0;
        const glm::dvec2 xo = x0 + t * xoDot;
        tracker.advance(xo, t);
        ++frames;
        Contours2 fresh = computeContours<2>(phi, xo, o.contours);
        std::erase_if(fresh.horizons, [](const ContourPoint2& p) { return !p.visible; });
        minCount = std::min(minCount, fresh.horizons.size());
        maxCount = std::max(maxCount, fresh.horizons.size());
        const bool same = tracker.contours().horizons.size() == fresh.horizons.size() &&
                          contourDistance(tracker.contours().horizons, fresh.horizons) <= o.driftToleranceCells * h;
        run = same ? 0 : run + 1;
        mismatched += !same;
        longest = std::max(longest, run);
    }
    MESSAGE(frames << " frames: visible horizons " << minCount << " to " << maxCount << " points, " << mismatched
                   << " frames off the static answer (longest run " << longest << "), "
                   << tracker.reseeds().size() - 1 << " re-seeds");
    CHECK(maxCount > minCount);                      // the topology did change along the path
    CHECK(longest <= o.driftCheckEvery);             // fixed at the next check at the latest
    CHECK(mismatched < frames / 2);                  // and the advection carried most frames
}
