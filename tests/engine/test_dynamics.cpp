// Tests of engine/dynamics.h, the horizon's velocity (eq. 3.3 / 3.4, App. A.4): exact for a
// quadratic level set (an ellipse, not a distance: the law holds for any phi), against the
// time derivative of the closed-form tangent points of a circle on sampled signed distances
// (within 5 %, closer as h shrinks), on a sphere in 3D (the plane of the observer's motion), and
// the singular rule on a flat face.
#include "engine/dynamics.h"

#include "engine/error.h"
#include "engine/level_set.h"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>

using namespace vantage;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The tangent contact of the rays from xo with the circle (c, R), on the side `sign` (+1 / -1).
glm::dvec2 tangentPoint(glm::dvec2 c, double R, glm::dvec2 xo, int sign) {
    const glm::dvec2 d = xo - c;
    const double L = glm::length(d), a = std::acos(R / L), base = std::atan2(d.y, d.x);
    return c + R * glm::dvec2(std::cos(base + sign * a), std::sin(base + sign * a));
}

// d/dt of f(t) by central differences (f smooth; dt small against the scale of the motion).
template <class F>
auto derivative(F&& f, double dt) {
    return (f(dt) - f(-dt)) / (2.0 * dt);
}

Field2 sampled(const Grid2& g, const std::function<double(glm::dvec2)>& f) {
    Field2 out(g);
    for (std::size_t i = 0; i < g.count(); ++i) out.values[i] = float(f(g.node(g.coord(i))));
    return out;
}

}  // namespace

TEST_CASE("horizon velocity: exact for an ellipse's quadratic level set (any phi, not a distance)") {
    // phi = (x/a)^2 + (y/b)^2 - 1: its central differences are exact, so the law must reproduce
    // the derivative of the tangent point exactly (up to the float samples).
    const double a = 0.3, b = 0.18;
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {81, 81});
    const Field2 phi = sampled(g, [&](glm::dvec2 p) { return (p.x * p.x) / (a * a) + (p.y * p.y) / (b * b) - 1.0; });
    // Tangent points of the ellipse from xo: map to the unit circle (x/a, y/b), where they are the
    // circle's tangent points, and back.
    auto tangent = [&](glm::dvec2 xo, int sign) {
        const glm::dvec2 u = tangentPoint({0.0, 0.0}, 1.0, {xo.x / a, xo.y / b}, sign);
        return glm::dvec2(u.x * a, u.y * b);
    };
    const glm::dvec2 xo(-0.7, 0.35), xoDot(0.4, -0.9);
    for (int sign : {-1, 1}) {
        const glm::dvec2 x = tangent(xo, sign);
        const glm::dvec2 exact = derivative([&](double t) { return tangent(xo + t * xoDot, sign); }, 1e-6);
        const HorizonVelocity<2> v = horizonVelocity<2>(phi, x, xo, xoDot);
        CHECK_FALSE(v.singular);
        CHECK(v.normalCurvature > 0.0);
        CAPTURE(sign);
        CHECK(glm::length(v.velocity - exact) <= 1e-4 * glm::length(exact));
    }
}

TEST_CASE("horizon velocity: a circle's tangent points on sampled distances, within 5 %, closer as h shrinks") {
    const glm::dvec2 c(0.52, 0.47), xo(0.1, 0.62), xoDot(0.3, -1.0);
    const double R = 0.2;
    double previous = 0.0;
    for (int n : {65, 129, 257}) {
        Occluders<2> occ;
        occ.primitives.push_back(Ball<2>{c, R});
        const Field2 phi = sampleLevelSet(Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {n, n}), occ);
        double worst = 0.0;
        for (int sign : {-1, 1}) {
            const glm::dvec2 x = tangentPoint(c, R, xo, sign);
            const glm::dvec2 exact = derivative([&](double t) { return tangentPoint(c, R, xo + t * xoDot, sign); }, 1e-6);
            const HorizonVelocity<2> v = horizonVelocity<2>(phi, x, xo, xoDot);
            REQUIRE_FALSE(v.singular);
            // eq. 3.3: along the ray, at speed (1/kappa) (x_o' . n) / |x - x_o|; kappa = 1/R.
            const glm::dvec2 r = glm::normalize(x - xo), nrm = (x - c) / R;
            const glm::dvec2 law = R * glm::dot(xoDot, nrm) / glm::length(x - xo) * r;
            CHECK(glm::length(law - exact) <= 1e-6 * glm::length(exact));  // the law itself, exactly
            CHECK(v.normalCurvature == doctest::Approx(1.0 / R).epsilon(0.05));
            worst = std::max(worst, glm::length(v.velocity - exact) / glm::length(exact));
        }
        MESSAGE("N = " << n << ": relative velocity error " << worst);
        CHECK(worst <= 0.05);
        if (previous > 0.0) CHECK(worst < previous);
        previous = worst;
    }
}

TEST_CASE("horizon velocity 3D: a sphere, the horizon point in the plane of the observer's motion") {
    const glm::dvec3 c(0.5, 0.5, 0.5), xo(0.1, 0.35, 0.6), xoDot(0.2, 0.9, -0.3);
    const double R = 0.2;
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{c, R});
    const Field3 phi = sampleLevelSet(Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(97)), occ);
    // The plane through c, xo and xo + xoDot contains the motion: there the 3D problem is the 2D
    // one (the plane's circle of radius R), and its tangent points move within it.
    const glm::dvec3 e1 = glm::normalize(xo - c);
    const glm::dvec3 e2 = glm::normalize(xoDot - glm::dot(xoDot, e1) * e1);
    auto toPlane = [&](glm::dvec3 p) { return glm::dvec2(glm::dot(p - c, e1), glm::dot(p - c, e2)); };
    auto fromPlane = [&](glm::dvec2 q) { return c + q.x * e1 + q.y * e2; };
    for (int sign : {-1, 1}) {
        auto tangent = [&](double t) {
            return fromPlane(tangentPoint({0.0, 0.0}, R, toPlane(xo + t * xoDot), sign));
        };
        const glm::dvec3 x = tangent(0.0), exact = derivative(tangent, 1e-6);
        const HorizonVelocity<3> v = horizonVelocity<3>(phi, x, xo, xoDot);
        REQUIRE_FALSE(v.singular);
        CAPTURE(sign);
        CHECK(glm::length(v.velocity - exact) <= 0.05 * glm::length(exact));
        CHECK(std::abs(glm::dot(v.velocity, glm::normalize(x - c))) <= 0.02 * glm::length(exact));  // tangent
    }
    // Points of the horizon circle off that plane: the constraints (A.1), (A.2) hold for the
    // computed velocity (the first-order change of phi(x) and of (x - x_o) . n vanish).
    const double d = glm::length(xo - c), rh = R * std::sqrt(1.0 - R * R / (d * d));
    const glm::dvec3 centre = c + (R * R / d) * glm::normalize(xo - c);
    const glm::dvec3 u = glm::normalize(glm::cross(xo - c, glm::dvec3(0.0, 0.0, 1.0)));
    const glm::dvec3 w = glm::normalize(glm::cross(xo - c, u));
    for (int k = 0; k < 8; ++k) {
        const double a = 2.0 * kPi * k / 8.0;
        const glm::dvec3 x = centre + rh * (std::cos(a) * u + std::sin(a) * w);
        const HorizonVelocity<3> v = horizonVelocity<3>(phi, x, xo, xoDot);
        REQUIRE_FALSE(v.singular);
        const glm::dvec3 n = glm::normalize(x - c);
        // d/dt [(x - x_o) . n(x)] with n' = x'/R on the sphere: (x' - x_o') . n + (x - x_o) . x'/R.
        const double rate = glm::dot(v.velocity - xoDot, n) + glm::dot(x - xo, v.velocity) / R;
        CAPTURE(k);
        CHECK(std::abs(glm::dot(v.velocity, n)) <= 0.02 * glm::length(xoDot));  // (A.1): stays on the sphere
        CHECK(std::abs(rate) <= 0.05 * glm::length(xoDot));                      // (A.2): stays a horizon
    }
}

TEST_CASE("horizon velocity: a flat face is singular (zero velocity, flagged), bad input refused") {
    // A box's face is flat: |II r| = 0 there, the horizon would jump; the rule flags it.
    Occluders<2> occ;
    occ.primitives.push_back(Box<2>{{0.4, 0.3}, {0.6, 0.7}});
    const Field2 phi = sampleLevelSet(Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {101, 101}), occ);
    const HorizonVelocity<2> v = horizonVelocity<2>(phi, {0.4, 0.5}, {0.4, 0.05}, {1.0, 0.0}, 1e-3);
    CHECK(v.singular);
    CHECK(v.velocity == glm::dvec2(0.0));
    // The observer on the point itself, and a bad threshold.
    CHECK(horizonVelocity<2>(phi, {0.3, 0.5}, {0.3, 0.5}, {1.0, 0.0}).singular);
    CHECK_THROWS_AS(horizonVelocity<2>(phi, {0.3, 0.5}, {0.1, 0.5}, {1.0, 0.0}, -1.0), InputError);
    const Field2 tiny(Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {2, 5}), 1.0f);
    CHECK_THROWS_AS(gradientAt<2>(tiny, {0.5, 0.5}), InputError);
}

TEST_CASE("gradient and hessian at a point: exact for a quadratic (interpolated from the nodes)") {
    const Grid3 g = Grid3::fromDomain(glm::dvec3(-1.0), glm::dvec3(1.0), glm::ivec3(21));
    Field3 q(g);
    auto f = [](glm::dvec3 p) { return 0.5 * p.x * p.x - 0.3 * p.x * p.y + 0.7 * p.y * p.z + 0.2 * p.z * p.z + p.x - 2.0 * p.z; };
    for (std::size_t i = 0; i < g.count(); ++i) q.values[i] = float(f(g.node(g.coord(i))));
    const glm::dvec3 p(0.13, -0.41, 0.27);
    const glm::dvec3 grad(p.x - 0.3 * p.y + 1.0, -0.3 * p.x + 0.7 * p.z, 0.7 * p.y + 0.4 * p.z - 2.0);
    CHECK(glm::length(gradientAt<3>(q, p) - grad) < 1e-5);
    const glm::dmat3 H = hessianAt<3>(q, p);
    const glm::dmat3 exact(1.0, -0.3, 0.0, -0.3, 0.0, 0.7, 0.0, 0.7, 0.4);
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) CHECK(H[a][b] == doctest::Approx(exact[a][b]).epsilon(1e-4).scale(1.0));
}
