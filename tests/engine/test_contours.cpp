// Tests of engine/contours.h: the horizon function (eq. 3.1) is exact for a quadratic phi at every
// node (faces included) and converges at second order on a circle's signed distance; the carved
// level set is max(phi, -hbar) and keeps the circle's occlusion (§3.1.2); the 2D horizon points of
// a circle are its two tangent contacts, in closed form, within 0.25 h and closer as h shrinks.
#include "engine/contours.h"

#include "engine/error.h"
#include "engine/level_set.h"
#include "engine/visibility.h"

#include <doctest/doctest.h>

#include <array>
#include <cmath>

using namespace vantage;

namespace {

const glm::dvec2 kCentre(0.52, 0.47), kObserver(0.12, 0.61);
const double kRadius = 0.2;

Field2 circlePhi(int n) {
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{kCentre, kRadius});
    return sampleLevelSet(Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {n, n}), occ);
}

// The two points where the rays from the observer touch the circle.
std::array<glm::dvec2, 2> tangentPoints() {
    const glm::dvec2 d = kObserver - kCentre;
    const double L = glm::length(d), a = std::acos(kRadius / L), base = std::atan2(d.y, d.x);
    return {kCentre + kRadius * glm::dvec2(std::cos(base + a), std::sin(base + a)),
            kCentre + kRadius * glm::dvec2(std::cos(base - a), std::sin(base - a))};
}

}  // namespace

TEST_CASE("horizon function: exact for a quadratic phi at every node, faces included") {
    const Grid3 g = Grid3::fromDomain({-1.0, -0.5, 0.0}, {1.0, 1.5, 1.0}, {9, 11, 7});
    Field3 phi(g);
    for (std::size_t i = 0; i < g.count(); ++i) {
        const glm::dvec3 p = g.node(g.coord(i));
        phi.values[i] = float(p.x * p.x + 2.0 * p.y * p.y - p.z * p.z + 0.5 * p.x - 0.25);
    }
    const glm::dvec3 obs(0.3, -0.2, 2.0);
    const Field3 hbar = horizonFunction<3>(phi, obs);
    double worst = 0.0;
    for (std::size_t i = 0; i < g.count(); ++i) {
        const glm::dvec3 p = g.node(g.coord(i));
        const glm::dvec3 grad(2.0 * p.x + 0.5, 4.0 * p.y, -2.0 * p.z);
        worst = std::max(worst, std::abs(double(hbar.values[i]) - glm::dot(p - obs, grad)));
    }
    CHECK(worst < 1e-5);  // float rounding of phi only
    Field3 thin(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {2, 5, 5}));
    CHECK_THROWS_AS(horizonFunction<3>(thin, obs), InputError);
}

TEST_CASE("horizon function on a circle's signed distance: second order") {
    // Exact: hbar = (x - x_o) . (x - c) / |x - c|, compared on the band |phi| < 0.1 (smooth there).
    double previous = 0.0;
    for (int n : {65, 129, 257}) {
        const Field2 phi = circlePhi(n);
        const Field2 hbar = horizonFunction<2>(phi, kObserver);
        double worst = 0.0;
        for (std::size_t i = 0; i < phi.values.size(); ++i) {
            const glm::dvec2 p = phi.grid.node(phi.grid.coord(i));
            if (std::abs(glm::length(p - kCentre) - kRadius) > 0.1) continue;
            const double exact = glm::dot(p - kObserver, glm::normalize(p - kCentre));
            worst = std::max(worst, std::abs(double(hbar.values[i]) - exact));
        }
        MESSAGE("N = " << n << ": max |hbar error| on the band " << worst);
        if (previous > 0.0) CHECK(previous / worst > 3.3);  // second order: about 4 per halving of h
        previous = worst;
    }
}

TEST_CASE("carved level set: max(phi, -hbar), the same occlusion as phi away from the shadow edges") {
    const Field2 phi = circlePhi(129);
    const Field2 hbar = horizonFunction<2>(phi, kObserver);
    const Field2 carved = carvedLevelSet<2>(phi, hbar);
    for (std::size_t i = 0; i < phi.values.size(); ++i)
        REQUIRE(carved.values[i] == std::max(phi.values[i], -hbar.values[i]));
    // Visibility of phi and of phi~: the same hidden set in free space, except within 2 h of the
    // two tangent rays (the shadow boundary, where both are 0 up to the discretisation).
    const Field2 psi = computeVisibility(phi, kObserver), psiCarved = computeVisibility(carved, kObserver);
    const double h = phi.grid.spacing.x;
    const auto t = tangentPoints();
    std::size_t differ = 0, free = 0;
    for (std::size_t i = 0; i < phi.values.size(); ++i) {
        if (phi.values[i] <= 2.0 * h) continue;
        ++free;
        if ((psi.values[i] < 0.0f) == (psiCarved.values[i] < 0.0f)) continue;
        const glm::dvec2 p = phi.grid.node(phi.grid.coord(i));
        double edge = 1e9;
        for (const glm::dvec2& q : t) {
            const glm::dvec2 dir = glm::normalize(q - kObserver), d = p - kObserver;
            edge = std::min(edge, std::abs(d.x * dir.y - d.y * dir.x));
        }
        CHECK(edge <= 2.0 * h);
        ++differ;
    }
    MESSAGE(differ << " of " << free << " free-space nodes differ, all within 2 h of a shadow edge");
    Field2 other(Grid2::fromDomain({0, 0}, {1, 1}, {65, 65}));
    CHECK_THROWS_AS(carvedLevelSet<2>(phi, other), InputError);
}

TEST_CASE("2D horizon points of a circle: its two tangent contacts, visible, within 0.25 h") {
    const auto exact = tangentPoints();
    double previous = 0.0;
    for (int n : {65, 129, 257}) {
        const Field2 phi = circlePhi(n);
        const double h = phi.grid.spacing.x;
        const Field2 hbar = horizonFunction<2>(phi, kObserver);
        const Field2 psi = computeVisibility(phi, kObserver);
        const std::vector<HorizonPoint2> pts = horizonPoints(phi, hbar, psi);
        REQUIRE(pts.size() == 2);
        double worst = 0.0;
        for (const HorizonPoint2& p : pts) {
            const double d = std::min(glm::length(p.point - exact[0]), glm::length(p.point - exact[1]));
            worst = std::max(worst, d);
            CHECK(p.visible(h));
        }
        CHECK(glm::length(pts[0].point - pts[1].point) > 0.1);  // one at each contact
        MESSAGE("N = " << n << ": horizon points within " << worst / h << " h of the tangent contacts");
        CHECK(worst <= 0.25 * h);
        if (previous > 0.0) CHECK(worst < previous);
        previous = worst;
    }
}
