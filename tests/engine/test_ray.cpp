// Tests of engine/ray.h: ray/sphere, ray/plane and ray/box intersections.
#include "engine/ray.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

using namespace vantage;

TEST_CASE("intersectSphere: miss, tangent, through, from inside, behind") {
    const glm::dvec3 c(0.0);
    const double r = 1.0;
    CHECK_FALSE(intersectSphere({{0, 1.5, -5}, {0, 0, 1}}, c, r).has_value());  // miss
    auto tangent = intersectSphere({{0, 1, -5}, {0, 0, 1}}, c, r);
    REQUIRE(tangent.has_value());
    CHECK(*tangent == doctest::Approx(5.0));
    auto through = intersectSphere({{0, 0.6, -5}, {0, 0, 1}}, c, r);
    REQUIRE(through.has_value());
    CHECK(*through == doctest::Approx(5.0 - 0.8));  // sqrt(1 - 0.36) = 0.8
    auto inside = intersectSphere({{0, 0, 0.25}, {0, 0, 1}}, c, r);
    REQUIRE(inside.has_value());
    CHECK(*inside == doctest::Approx(0.75));  // the exit point
    CHECK_FALSE(intersectSphere({{0, 0, 5}, {0, 0, 1}}, c, r).has_value());  // sphere behind
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, 2, 2));
    auto diag = intersectSphere({glm::dvec3(3, 3, 3) - 10.0 * d, d}, glm::dvec3(3, 3, 3), 2.0);
    REQUIRE(diag.has_value());
    CHECK(*diag == doctest::Approx(8.0));
}

TEST_CASE("intersectPlane: hit, parallel, behind") {
    auto hit = intersectPlane({{0, 0, 5}, {0, 0, -1}}, {7, -3, 1}, {0, 0, 1});
    REQUIRE(hit.has_value());
    CHECK(*hit == doctest::Approx(4.0));
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, 1, -1));
    auto oblique = intersectPlane({{0, 0, 2}, d}, {0, 0, 0}, {0, 0, 3});
    REQUIRE(oblique.has_value());
    CHECK(*oblique == doctest::Approx(2.0 * std::sqrt(3.0)));
    CHECK_FALSE(intersectPlane({{0, 0, 5}, {1, 0, 0}}, {0, 0, 1}, {0, 0, 1}).has_value());  // parallel
    CHECK_FALSE(intersectPlane({{0, 0, 5}, {0, 0, 1}}, {0, 0, 1}, {0, 0, 1}).has_value());  // behind
}

TEST_CASE("clipRayToBox: entry and exit of the slabs, origin inside, parallel miss, infinite bounds") {
    const glm::dvec3 lo(0, 0, 0), hi(2, 1, 1);
    // Along +x from x = -1 at mid height: enters at t = 1, leaves at t = 3.
    auto s = clipRayToBox({{-1, 0.5, 0.5}, {1, 0, 0}}, lo, hi);
    REQUIRE(s.has_value());
    CHECK(s->x == doctest::Approx(1.0));
    CHECK(s->y == doctest::Approx(3.0));
    // Origin inside: t0 = 0, exit on the far face.
    auto in = clipRayToBox({{1, 0.5, 0.5}, {0, 1, 0}}, lo, hi);
    REQUIRE(in.has_value());
    CHECK(in->x == 0.0);
    CHECK(in->y == doctest::Approx(0.5));
    // Parallel to a slab and outside it: no interval; pointing away: none either.
    CHECK_FALSE(clipRayToBox({{-1, 2.0, 0.5}, {1, 0, 0}}, lo, hi).has_value());
    CHECK_FALSE(clipRayToBox({{3, 0.5, 0.5}, {1, 0, 0}}, lo, hi).has_value());
    // A diagonal through the corner region: each point of [t0, t1] lies in the box.
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, 0.5, 0.25));
    const Ray diag{{-0.5, -0.2, 0.1}, d};
    auto dg = clipRayToBox(diag, lo, hi);
    REQUIRE(dg.has_value());
    for (double t : {dg->x + 1e-9, 0.5 * (dg->x + dg->y), dg->y - 1e-9}) {
        const glm::dvec3 p = diag.origin + t * diag.dir;
        CHECK(glm::all(glm::greaterThanEqual(p, lo - 1e-12)));
        CHECK(glm::all(glm::lessThanEqual(p, hi + 1e-12)));
    }
    // Infinite z bounds (a heightfield column): only x and y clip.
    const double inf = std::numeric_limits<double>::infinity();
    auto col = clipRayToBox({{-1, 0.5, 100}, {1, 0, 0}}, glm::dvec3(0, 0, -inf), glm::dvec3(2, 1, inf));
    REQUIRE(col.has_value());
    CHECK(col->x == doctest::Approx(1.0));
    CHECK(col->y == doctest::Approx(3.0));
}
