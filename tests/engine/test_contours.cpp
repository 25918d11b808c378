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

// Errors under refinement: next(err, h) prints the observed order against the previous grid
// and returns false when err did not fall below the previous grid's (true on the first grid).
struct Refinement {
    double previous = 0.0, previousH = 0.0;
    bool next(double err, double h) {
        const bool first = previous <= 0.0, shrank = first || err < previous;
        if (!first) MESSAGE("  observed order " << std::log(previous / err) / std::log(previousH / h));
        previous = err;
        previousH = h;
        return shrank;
    }
};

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

// ---------------------------------------------------------------------------------------------
// Horizons and terminators (ContourSolver / computeContours), their curves, the shadow surface
// {psi~ = 0}, the pseudo-time evolution and the mesh output. Exact answers: the tangent contacts
// of circles and spheres, the entry points of the tangent rays into a second body, and a brute
// force (exact segment minima of the analytic occluders) for a non-convex L that shadows itself.

#include "input_error_of.h"

#include <OpenMesh/Core/IO/MeshIO.hh>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <limits>

namespace {

using vantage::testing::inputErrorOf;

// Distance from p to the segment [a, b] (2D or 3D).
template <class V>
double segmentDistance(const V& p, const V& a, const V& b) {
    const V ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * ab));
}

// Distance from p to a polyline given by its points (closed when the last repeats the first).
double polylineDistance(const glm::dvec3& p, const std::vector<glm::dvec3>& line) {
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k + 1 < line.size(); ++k) d = std::min(d, segmentDistance(p, line[k], line[k + 1]));
    return d;
}

// The first point where the ray o + t d (t > tMin) enters the ball (c, r); false if it misses.
template <class V>
bool rayEnters(const V& o, const V& d, const V& c, double r, double tMin, V& hit) {
    const V oc = o - c;
    const double b = glm::dot(oc, d), cc = glm::dot(oc, oc) - r * r, disc = b * b - cc;
    if (disc < 0.0) return false;
    const double t = -b - std::sqrt(disc);
    if (t <= tMin) return false;
    hit = o + t * d;
    return true;
}

// The horizon of a sphere seen from o: the circle of tangent contacts, centre c + R^2/L u, radius
// R sqrt(1 - R^2/L^2), in the plane perpendicular to u = (o - c) / L.
struct Circle3 {
    glm::dvec3 centre, axis;
    double radius;
    double distance(const glm::dvec3& p) const {
        const glm::dvec3 q = p - centre;
        const double along = glm::dot(q, axis);
        const double across = glm::length(q - along * axis);
        return std::hypot(along, across - radius);
    }
    glm::dvec3 at(double angle) const {
        glm::dvec3 e1 = glm::normalize(glm::cross(axis, std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0)));
        glm::dvec3 e2 = glm::cross(axis, e1);
        return centre + radius * (std::cos(angle) * e1 + std::sin(angle) * e2);
    }
};
Circle3 horizonCircle(const glm::dvec3& c, double R, const glm::dvec3& o) {
    const double L = glm::length(o - c);
    const glm::dvec3 u = (o - c) / L;
    return {c + (R * R / L) * u, u, R * std::sqrt(1.0 - R * R / (L * L))};
}

// Two bodies, one in front of the other as seen from the observer: A (small) casts its shadow,
// whole, on the face of B toward the observer. The same numbers in 2D (z dropped).
const glm::dvec3 kO3(0.08, 0.49, 0.51), kA3(0.4, 0.5, 0.5), kB3(0.78, 0.52, 0.49);
const double kRA = 0.07, kRB = 0.2;

Field3 spheresPhi(int n, bool withB) {
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{kA3, kRA});
    if (withB) occ.primitives.push_back(Ball<3>{kB3, kRB});
    return sampleLevelSet(Grid3::fromDomain({0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}, {n, n, n}), occ);
}
Field2 circlesPhi(int n) {
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{kA3.x, kA3.y}, kRA});
    occ.primitives.push_back(Ball<2>{{kB3.x, kB3.y}, kRB});
    return sampleLevelSet(Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {n, n}), occ);
}

// The exact terminator on B: the tangent rays from o to A (its horizon circle), entering B.
std::vector<glm::dvec3> exactTerminator3(int samples) {
    const Circle3 hc = horizonCircle(kA3, kRA, kO3);
    std::vector<glm::dvec3> line;
    for (int s = 0; s <= samples; ++s) {
        const glm::dvec3 q = hc.at(2.0 * M_PI * s / samples);
        const glm::dvec3 d = glm::normalize(q - kO3);
        glm::dvec3 hit;
        REQUIRE(rayEnters(kO3, d, kB3, kRB, glm::length(q - kO3), hit));
        line.push_back(hit);
    }
    return line;
}

std::array<glm::dvec2, 2> exactTerminators2() {
    const glm::dvec2 o(kO3.x, kO3.y), a(kA3.x, kA3.y), b(kB3.x, kB3.y);
    const glm::dvec2 d = o - a;
    const double L = glm::length(d), ang = std::acos(kRA / L), base = std::atan2(d.y, d.x);
    std::array<glm::dvec2, 2> out;
    for (int s = 0; s < 2; ++s) {
        const glm::dvec2 q = a + kRA * glm::dvec2(std::cos(base + (s ? -ang : ang)), std::sin(base + (s ? -ang : ang)));
        REQUIRE(rayEnters(o, glm::normalize(q - o), b, kRB, glm::length(q - o), out[std::size_t(s)]));
    }
    return out;
}

std::size_t pointCount(const std::vector<ContourCurve3>& curves) {
    std::size_t n = 0;
    for (const auto& c : curves) n += c.points.size();
    return n;
}

// Consecutive points of every curve within `gap`; returns the largest step.
double largestStep(const std::vector<ContourCurve3>& curves) {
    double worst = 0.0;
    for (const auto& c : curves)
        for (std::size_t k = 0; k + 1 < c.points.size(); ++k) worst = std::max(worst, glm::length(c.points[k + 1] - c.points[k]));
    return worst;
}

}  // namespace

TEST_CASE("contour options: negative or non-finite values and the exact method are refused, by name") {
    ContourOptions o;
    CHECK_NOTHROW(checkOptions(o));
    o.orthogonalizeCells = -1.0;
    CHECK(inputErrorOf([&] { checkOptions(o); }).field == "orthogonalizeCells");
    o.orthogonalizeCells = std::numeric_limits<double>::quiet_NaN();
    CHECK(inputErrorOf([&] { checkOptions(o); }).field == "orthogonalizeCells");
    o = {};
    o.visibleToleranceCells = std::numeric_limits<double>::infinity();
    CHECK(inputErrorOf([&] { checkOptions(o); }).field == "visibleToleranceCells");
    o = {};
    o.sweep.threads = -2;
    CHECK(inputErrorOf([&] { checkOptions(o); }).field == "threads");
    o = {};
    o.sweep.method = VisibilityMethod::Exact;
    CHECK(inputErrorOf([&] { checkOptions(o); }).field == "method");
    CHECK(inputErrorOf([&] { ContourSolver<3> s(o); }).field == "method");
}

TEST_CASE("mesh level curves: a plane through a meshed sphere is one closed, ordered polyline on both") {
    Occluders<3> occ;
    const glm::dvec3 c(0.5, 0.48, 0.52);
    occ.primitives.push_back(Ball<3>{c, 0.3});
    const Field3 phi = sampleLevelSet(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {41, 41, 41}), occ);
    const double h = phi.grid.spacing.x;
    const MeshBuffers mesh = marchingCubes(phi);
    REQUIRE(mesh.vertexCount() > 100);
    // The plane z = z0 through some vertex: g is exactly 0 there (counted positive, no special case).
    const std::size_t pick = mesh.vertexCount() / 3;
    for (double z0 : {0.55, double(mesh.positions[3 * pick + 2])}) {
        std::vector<float> g(mesh.vertexCount());
        std::size_t zeros = 0;
        for (std::size_t v = 0; v < g.size(); ++v) {
            g[v] = float(double(mesh.positions[3 * v + 2]) - z0);
            zeros += g[v] == 0.0f;
        }
        const std::vector<ContourCurve3> curves = meshLevelCurves(mesh, g);
        REQUIRE(curves.size() == 1);
        const ContourCurve3& cv = curves[0];
        CHECK(cv.closed);
        CHECK(cv.points.front() == cv.points.back());
        const double r = std::sqrt(0.09 - (z0 - c.z) * (z0 - c.z));
        double offPlane = 0.0, offCircle = 0.0;
        for (const glm::dvec3& p : cv.points) {
            offPlane = std::max(offPlane, std::abs(p.z - z0));
            offCircle = std::max(offCircle, std::abs(std::hypot(p.x - c.x, p.y - c.y) - r));
        }
        // Consecutive points: crossings of two edges of one triangle (within its longest edge,
        // sqrt(3) h for the body diagonal) and never the same point twice in a row.
        double shortest = 1e9;
        for (std::size_t k = 0; k + 1 < cv.points.size(); ++k)
            shortest = std::min(shortest, glm::length(cv.points[k + 1] - cv.points[k]));
        MESSAGE("z0 = " << z0 << " (" << zeros << " vertices with g = 0): " << cv.points.size() << " points, off plane "
                        << offPlane / h << " h, off circle " << offCircle / h << " h, steps " << shortest / h << " .. "
                        << largestStep(curves) / h << " h");
        CHECK(offPlane <= 2e-3 * h);  // the crossings kept 1e-3 of an edge off its ends
        CHECK(offCircle <= 0.1 * h);  // the mesh's own error (second order)
        CHECK(largestStep(curves) <= std::sqrt(3.0) * h);
        CHECK(shortest > 0.0);
        // Closed around the sphere: its winding about the z axis through c is one full turn.
        double turn = 0.0;
        for (std::size_t k = 0; k + 1 < cv.points.size(); ++k) {
            const double a0 = std::atan2(cv.points[k].y - c.y, cv.points[k].x - c.x);
            const double a1 = std::atan2(cv.points[k + 1].y - c.y, cv.points[k + 1].x - c.x);
            turn += std::remainder(a1 - a0, 2.0 * M_PI);
        }
        CHECK(std::abs(std::abs(turn) - 2.0 * M_PI) < 1e-6);
    }
    // An open curve where the mesh has a border: one half of the sphere's mesh only.
    MeshBuffers half = mesh;
    half.indices.clear();
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        bool below = true;
        for (int k = 0; k < 3; ++k) below = below && mesh.positions[3 * mesh.indices[3 * t + std::size_t(k)] + 1] < c.y;
        if (below) half.indices.insert(half.indices.end(), mesh.indices.begin() + std::ptrdiff_t(3 * t),
                                       mesh.indices.begin() + std::ptrdiff_t(3 * t + 3));
    }
    std::vector<float> g(mesh.vertexCount());
    for (std::size_t v = 0; v < g.size(); ++v) g[v] = float(double(mesh.positions[3 * v + 2]) - 0.55);
    const auto open = meshLevelCurves(half, g);
    REQUIRE(open.size() == 1);
    CHECK_FALSE(open[0].closed);
    CHECK(open[0].points.front() != open[0].points.back());
    CHECK(inputErrorOf([&] { meshLevelCurves(mesh, std::vector<float>(3, 0.0f)); }).field == "g");
}

TEST_CASE("2D contours of one circle: the two tangent contacts, visible, and no terminator") {
    const auto exact = tangentPoints();
    for (int n : {65, 129, 257}) {
        const Field2 phi = circlePhi(n);
        const double h = phi.grid.spacing.x;
        const Contours2 c = computeContours<2>(phi, kObserver);
        REQUIRE(c.horizons.size() == 2);
        double worst = 0.0;
        for (const ContourPoint2& p : c.horizons) {
            worst = std::max(worst, std::min(glm::length(p.point - exact[0]), glm::length(p.point - exact[1])));
            CHECK(p.visible);
        }
        CHECK(worst <= 0.25 * h);
        CHECK(c.terminators.empty());  // psi~ crosses zero only at the horizons
    }
}

TEST_CASE("2D contours of two circles: the terminators are where the tangent rays enter the second") {
    const auto exact = exactTerminators2();
    const glm::dvec2 o(kO3.x, kO3.y);
    Refinement refinement;
    for (int n : {129, 257, 513}) {
        const Field2 phi = circlesPhi(n);
        const double h = phi.grid.spacing.x;
        const Contours2 c = computeContours<2>(phi, o);
        // Horizons: 2 on each circle, all visible (A's shadow falls inside B's lit face).
        CHECK(c.horizons.size() == 4);
        for (const ContourPoint2& p : c.horizons) CHECK(p.visible);
        REQUIRE(c.terminators.size() == 2);
        double worst = 0.0;
        for (const ContourPoint2& p : c.terminators) {
            worst = std::max(worst, std::min(glm::length(p.point - exact[0]), glm::length(p.point - exact[1])));
            CHECK(p.visible);
        }
        CHECK(glm::length(c.terminators[0].point - c.terminators[1].point) > 0.05);  // one on each edge
        MESSAGE("N = " << n << ": terminators within " << worst / h << " h (" << worst << ")");
        CHECK(worst <= 1.0 * h);
        CHECK(refinement.next(worst, h));
    }
}

TEST_CASE("2D contours of an L that shadows itself agree with a brute-force reference") {
    // The L: a horizontal bar and a vertical bar; seen from above left, the vertical bar's top
    // corner casts a shadow edge onto the horizontal bar's top face.
    Occluders<2> occ;
    occ.primitives.push_back(Box<2>{{0.3, 0.3}, {0.7, 0.4}});
    occ.primitives.push_back(Box<2>{{0.3, 0.3}, {0.4, 0.7}});
    const glm::dvec2 o(0.2, 0.95);
    const std::vector<glm::dvec2> outline = {{0.3, 0.3}, {0.7, 0.3}, {0.7, 0.4}, {0.4, 0.4},
                                             {0.4, 0.7}, {0.3, 0.7}, {0.3, 0.3}};
    // Reference: exact visibility just outside the boundary, sampled every 1e-4; the changes
    // between visible and hidden away from the corners are the terminators.
    std::vector<glm::dvec2> reference;
    for (std::size_t e = 0; e + 1 < outline.size(); ++e) {
        const glm::dvec2 a = outline[e], b = outline[e + 1], t = glm::normalize(b - a);
        const glm::dvec2 normal(t.y, -t.x);  // outward: the outline runs counter-clockwise
        const int steps = int(glm::length(b - a) / 1e-4);
        int last = -1;
        for (int s = 1; s < steps; ++s) {
            const glm::dvec2 p = a + (double(s) / steps) * (b - a);
            const int vis = occ.minOnSegment(o, p + 1e-7 * normal) > 0.0 ? 1 : 0;
            const bool nearCorner = glm::length(p - a) < 0.01 || glm::length(p - b) < 0.01;
            if (last >= 0 && vis != last && !nearCorner) reference.push_back(p);
            last = vis;
        }
    }
    REQUIRE(reference.size() == 1);  // (0.64, 0.4): the ray over the corner (0.4, 0.7)
    CHECK(std::abs(reference[0].x - 0.64) < 1e-3);
    // The shadow edge is cast by a corner, which the sampled phi rounds off (by up to about a cell),
    // and a shift of the casting point moves the terminator by the lever |t - o| / |corner - o|
    // over the sine of the ray's angle with the face: here 2.2 / 0.78 = 2.8. So the terminator is
    // held to 1 h at the casting corner, carried along the ray: 2.8 h on the face.
    const glm::dvec2 corner(0.4, 0.7), ray = glm::normalize(reference[0] - o);
    const double lever = glm::length(reference[0] - o) / glm::length(corner - o) / std::abs(ray.y);
    Refinement refinement;
    for (int n : {129, 257, 513}) {
        const Field2 phi = sampleLevelSet(Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {n, n}), occ);
        const double h = phi.grid.spacing.x;
        const Contours2 c = computeContours<2>(phi, o);
        REQUIRE(c.terminators.size() == 1);
        const double err = glm::length(c.terminators[0].point - reference[0]);
        CHECK(c.terminators[0].visible);
        // Horizons: at the corners where hbar changes sign, the three convex ones visible, the
        // concave one (0.4, 0.4) in the shadow; within the rounding of the corner by the sampling.
        REQUIRE(c.horizons.size() == 4);
        double hWorst = 0.0;
        for (const ContourPoint2& p : c.horizons) {
            double d = 1e9;
            glm::dvec2 at(0.0);
            for (const glm::dvec2& q : outline)
                if (glm::length(p.point - q) < d) d = glm::length(p.point - q), at = q;
            hWorst = std::max(hWorst, d);
            CHECK(p.visible == (at != glm::dvec2(0.4, 0.4)));
        }
        MESSAGE("N = " << n << ": terminator " << err / h << " h from the brute force (bound " << lever
                       << " h); horizons within " << hWorst / h << " h of a corner");
        CHECK(err <= lever * h);
        CHECK(hWorst <= 1.5 * h);
        CHECK(refinement.next(err, h));
    }
}

TEST_CASE("3D contours of one sphere: the horizon is one closed circle, ordered, within 0.25 h") {
    const glm::dvec3 c(0.52, 0.47, 0.5), o(0.15, 0.6, 0.42);
    const double R = 0.22;
    const Circle3 exact = horizonCircle(c, R, o);
    Refinement refinement;
    for (int n : {48, 96, 128}) {
        Occluders<3> occ;
        occ.primitives.push_back(Ball<3>{c, R});
        const Field3 phi = sampleLevelSet(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {n, n, n}), occ);
        const double h = phi.grid.spacing.x;
        const Contours3 cs = computeContours<3>(phi, o);
        REQUIRE(cs.horizons.size() == 1);
        const ContourCurve3& hz = cs.horizons[0];
        CHECK(hz.closed);
        CHECK(hz.visible);
        CHECK(largestStep(cs.horizons) <= 1.5 * h);
        double worst = 0.0;
        for (const glm::dvec3& p : hz.points) worst = std::max(worst, exact.distance(p));
        // It goes all the way round: every point of the exact circle has one nearby.
        double gap = 0.0;
        for (int s = 0; s < 360; ++s) gap = std::max(gap, polylineDistance(exact.at(s * M_PI / 180.0), hz.points));
        MESSAGE("N = " << n << ": horizon " << hz.points.size() << " points within " << worst / h
                       << " h of the exact circle; exact circle within " << gap / h << " h of it; "
                       << pointCount(cs.terminators) << " terminator points");
        CHECK(worst <= 0.25 * h);
        CHECK(gap <= 0.25 * h);
        CHECK(cs.terminators.empty());
        CHECK(refinement.next(worst, h));
    }
}

TEST_CASE("3D contours of two spheres: the terminator is where A's tangent cone enters B") {
    const std::vector<glm::dvec3> exactT = exactTerminator3(2000);
    const Circle3 hA = horizonCircle(kA3, kRA, kO3), hB = horizonCircle(kB3, kRB, kO3);
    Refinement refinement;
    for (int n : {64, 96, 128}) {
        const Field3 phi = spheresPhi(n, true);
        const double h = phi.grid.spacing.x;
        const Contours3 c = computeContours<3>(phi, kO3);
        // Horizons: one closed visible curve per sphere, each within 0.25 h of its circle.
        REQUIRE(c.horizons.size() == 2);
        double hWorst = 0.0;
        for (const ContourCurve3& cv : c.horizons) {
            CHECK(cv.closed);
            CHECK(cv.visible);
            for (const glm::dvec3& p : cv.points) hWorst = std::max(hWorst, std::min(hA.distance(p), hB.distance(p)));
        }
        // Terminators: one closed visible curve on B.
        REQUIRE(c.terminators.size() == 1);
        const ContourCurve3& t = c.terminators[0];
        CHECK(t.closed);
        CHECK(t.visible);
        CHECK(largestStep(c.terminators) <= 1.5 * h);
        double worst = 0.0, sum = 0.0;
        for (const glm::dvec3& p : t.points) {
            const double d = polylineDistance(p, exactT);
            worst = std::max(worst, d);
            sum += d;
        }
        double gap = 0.0;
        for (std::size_t s = 0; s < exactT.size(); s += 10) gap = std::max(gap, polylineDistance(exactT[s], t.points));
        MESSAGE("N = " << n << ": horizons within " << hWorst / h << " h; terminator " << t.points.size()
                       << " points, max " << worst / h << " h, mean " << sum / double(t.points.size()) / h
                       << " h (" << worst << "); exact terminator within " << gap / h << " h of it");
        CHECK(hWorst <= 0.25 * h);
        CHECK(worst <= 1.0 * h);
        CHECK(gap <= 1.0 * h);
        CHECK(refinement.next(worst, h));
    }
}

TEST_CASE("contours: an observer off the grid is refused with a clear message, one near a body works") {
    const Field3 phi = spheresPhi(64, false);
    const InputError e = inputErrorOf([&] { computeContours<3>(phi, glm::dvec3(1.2, 0.5, 0.5)); });
    CHECK(e.field == "observer");
    CHECK(std::string(e.what()).find("outside the domain") != std::string::npos);
    const InputError inside = inputErrorOf([&] { computeContours<3>(phi, kA3); });
    CHECK(inside.field == "observer");
    CHECK(std::string(inside.what()).find("inside an occluder") != std::string::npos);
    const Field2 phi2 = circlePhi(65);
    CHECK(inputErrorOf([&] { computeContours<2>(phi2, glm::dvec2(-0.1, 0.5)); }).field == "observer");

    // Near: 1.5 cells off A's surface. The horizon circle is small (radius sqrt(2 R d)) and
    // still found within 0.25 h.
    for (int n : {64, 128}) {
        const Field3 p = spheresPhi(n, false);
        const double h = p.grid.spacing.x;
        const glm::dvec3 o = kA3 + (kRA + 1.5 * h) * glm::normalize(glm::dvec3(-1.0, 0.3, 0.2));
        const Circle3 exact = horizonCircle(kA3, kRA, o);
        const Contours3 c = computeContours<3>(p, o);
        REQUIRE(c.horizons.size() == 1);
        CHECK(c.horizons[0].closed);
        double worst = 0.0;
        for (const glm::dvec3& q : c.horizons[0].points) worst = std::max(worst, exact.distance(q));
        MESSAGE("N = " << n << ", observer 1.5 h off the sphere: horizon (radius " << exact.radius / h << " h) within "
                       << worst / h << " h; " << c.terminators.size() << " terminator curves");
        CHECK(worst <= 0.25 * h);
        CHECK(c.terminators.empty());
    }
}

TEST_CASE("orthogonalize: {psi~ = 0} meets {phi = 0} at a right angle at the terminators afterwards") {
    const Field2 phi = circlesPhi(257);
    const double h = phi.grid.spacing.x;
    const glm::dvec2 o(kO3.x, kO3.y), b(kB3.x, kB3.y);
    ContourOptions opt;
    ContourSolver<2> plain(opt);
    opt.orthogonalizeCells = 4.0;
    ContourSolver<2> evolved(opt);
    plain.solve(phi, o);
    evolved.solve(phi, o);
    REQUIRE(plain.contours().terminators.size() == 2);
    REQUIRE(evolved.contours().terminators.size() == 2);
    CHECK(evolved.timings().orthogonalizeMs > 0.0);
    // |cos| of the angle between grad psi~ (central differences of the bilinear field, step h)
    // and B's normal at each terminator.
    auto worstCos = [&](const ContourSolver<2>& s) {
        double worst = 0.0;
        for (const ContourPoint2& t : s.contours().terminators) {
            const Field2& f = s.psiTilde();
            const glm::dvec2 g((f.sample(t.point + glm::dvec2(h, 0)) - f.sample(t.point - glm::dvec2(h, 0))),
                               (f.sample(t.point + glm::dvec2(0, h)) - f.sample(t.point - glm::dvec2(0, h))));
            worst = std::max(worst, std::abs(glm::dot(glm::normalize(g), glm::normalize(t.point - b))));
        }
        return worst;
    };
    const double before = worstCos(plain), after = worstCos(evolved);
    MESSAGE("angle between {psi~ = 0} and {phi = 0} at the terminators: " << std::acos(before) * 180 / M_PI
                                                                          << " deg before, " << std::acos(after) * 180 / M_PI
                                                                          << " deg after");
    CHECK(after < 0.5 * before);
    CHECK(after < std::cos(80.0 * M_PI / 180.0));
    // The terminators stay where they were (the evolution keeps f on {phi = 0}).
    for (std::size_t k = 0; k < 2; ++k)
        CHECK(glm::length(plain.contours().terminators[k].point - evolved.contours().terminators[k].point) <= 0.5 * h);

    // 3D, the same property on the two spheres.
    const Field3 phi3 = spheresPhi(96, true);
    const double h3 = phi3.grid.spacing.x;
    ContourOptions o3;
    ContourSolver<3> p3(o3);
    o3.orthogonalizeCells = 4.0;
    ContourSolver<3> e3(o3);
    p3.solve(phi3, kO3);
    e3.solve(phi3, kO3);
    auto meanCos3 = [&](const ContourSolver<3>& s) {
        double sum = 0.0;
        std::size_t count = 0;
        for (const ContourCurve3& cv : s.contours().terminators)
            for (const glm::dvec3& t : cv.points) {
                const Field3& f = s.psiTilde();
                glm::dvec3 g;
                for (int a = 0; a < 3; ++a) {
                    glm::dvec3 e(0.0);
                    e[a] = h3;
                    g[a] = f.sample(t + e) - f.sample(t - e);
                }
                sum += std::abs(glm::dot(glm::normalize(g), glm::normalize(t - kB3)));
                ++count;
            }
        REQUIRE(count > 0);
        return sum / double(count);
    };
    const double before3 = meanCos3(p3), after3 = meanCos3(e3);
    MESSAGE("3D: mean angle " << std::acos(before3) * 180 / M_PI << " deg before, " << std::acos(after3) * 180 / M_PI
                              << " deg after");
    CHECK(after3 < 0.5 * before3);
    CHECK(after3 < std::cos(80.0 * M_PI / 180.0));
    Field2 other(Grid2::fromDomain({0, 0}, {1, 1}, {9, 9}));
    Field2 f = plain.psiTilde();
    CHECK(inputErrorOf([&] { orthogonalize<2>(f, other, 1.0); }).field == "phi");
    CHECK(inputErrorOf([&] { orthogonalize<2>(f, phi, -1.0); }).field == "orthogonalizeCells");
}

TEST_CASE("contour solver: reused across observers, identical to the one-off call") {
    const Field3 phi = spheresPhi(64, true);
    const Field2 phi2 = circlesPhi(129);
    ContourSolver<3> s3;
    ContourSolver<2> s2;
    const glm::dvec3 o1 = kO3, o2(0.1, 0.3, 0.7);
    for (const glm::dvec3& o : {o1, o2, o1}) {
        const Contours3 one = computeContours<3>(phi, o);
        const Contours3& re = s3.solve(phi, o);
        REQUIRE(re.horizons.size() == one.horizons.size());
        REQUIRE(re.terminators.size() == one.terminators.size());
        for (std::size_t k = 0; k < one.horizons.size(); ++k) {
            CHECK(re.horizons[k].points == one.horizons[k].points);
            CHECK(re.horizons[k].visible == one.horizons[k].visible);
        }
        for (std::size_t k = 0; k < one.terminators.size(); ++k) CHECK(re.terminators[k].points == one.terminators[k].points);
        CHECK(s3.psi().values == computeVisibility(phi, o).values);
        CHECK(s3.psiTilde().values == computeVisibility(carvedLevelSet<3>(phi, horizonFunction<3>(phi, o)), o).values);
        CHECK(s3.timings().totalMs() > 0.0);

        const glm::dvec2 q(o.x, o.y);
        const Contours2 one2 = computeContours<2>(phi2, q);
        const Contours2& re2 = s2.solve(phi2, q);
        REQUIRE(re2.horizons.size() == one2.horizons.size());
        REQUIRE(re2.terminators.size() == one2.terminators.size());
        for (std::size_t k = 0; k < one2.horizons.size(); ++k) CHECK(re2.horizons[k].point == one2.horizons[k].point);
        for (std::size_t k = 0; k < one2.terminators.size(); ++k) CHECK(re2.terminators[k].point == one2.terminators[k].point);
    }
    // One thread (the sweeps one after the other) and three (side by side): the same contours.
    for (int threads : {1, 3}) {
        ContourOptions to;
        to.sweep.threads = threads;
        ContourSolver<3> st(to);
        const Contours3& a = st.solve(phi, o1);
        const Contours3 b = computeContours<3>(phi, o1);
        REQUIRE(a.terminators.size() == b.terminators.size());
        REQUIRE(a.horizons.size() == b.horizons.size());
        for (std::size_t k = 0; k < b.terminators.size(); ++k) CHECK(a.terminators[k].points == b.terminators[k].points);
        for (std::size_t k = 0; k < b.horizons.size(); ++k) CHECK(a.horizons[k].points == b.horizons[k].points);
        CHECK(st.psiTilde().values == computeVisibility(st.phiTilde(), o1).values);
    }
    // The caller's surface mesh gives the same curves as the one meshed and cached here.
    const MeshBuffers surface = marchingCubes(phi);
    ContourSolver<3> given;
    const Contours3& a = given.solve(phi, o1, &surface);
    const Contours3 b = computeContours<3>(phi, o1);
    REQUIRE(a.terminators.size() == b.terminators.size());
    for (std::size_t k = 0; k < b.terminators.size(); ++k) CHECK(a.terminators[k].points == b.terminators[k].points);
    // Horizons only: one sweep, no psi~.
    ContourOptions ho;
    ho.terminators = false;
    ContourSolver<3> only(ho);
    const Contours3& h = only.solve(phi, o1);
    CHECK(h.terminators.empty());
    CHECK(h.horizons.size() == b.horizons.size());
    CHECK(only.psiTilde().values.empty());
    CHECK(only.timings().solveTildeMs == 0.0);
}

TEST_CASE("shadow surface {psi~ = 0}: on the tangent cones behind the horizons, not on the lit surface") {
    const Field3 phi = spheresPhi(96, true);
    const double h = phi.grid.spacing.x;
    ContourSolver<3> s;
    s.solve(phi, kO3);
    const MeshBuffers m = shadowSurfaceTilde(s.psiTilde(), s.phiTilde(), phi);
    REQUIRE(m.vertexCount() > 100);
    // Distance of p to the tangent cone of a sphere from the observer.
    auto coneDistance = [](const glm::dvec3& p, const glm::dvec3& c, double R) {
        const glm::dvec3 v = p - kO3, u = glm::normalize(c - kO3);
        const double alpha = std::asin(R / glm::length(c - kO3));
        const double theta = std::acos(std::clamp(glm::dot(glm::normalize(v), u), -1.0, 1.0));
        return glm::length(v) * std::sin(std::min(std::abs(theta - alpha), M_PI / 2));
    };
    double worst = 0.0;
    std::size_t nearTerminator = 0;
    const std::vector<glm::dvec3> exactT = exactTerminator3(500);
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const glm::dvec3 p(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]);
        worst = std::max(worst, std::min(coneDistance(p, kA3, kRA), coneDistance(p, kB3, kRB)));
        nearTerminator += polylineDistance(p, exactT) <= 3.0 * h;
    }
    MESSAGE(m.vertexCount() << " vertices, all within " << worst / h << " h of a tangent cone; " << nearTerminator
                            << " within 3 h of the terminator");
    CHECK(worst <= 1.5 * h);
    CHECK(nearTerminator > 0);  // it reaches the terminator (it goes into B there)
    CHECK(inputErrorOf([&] { shadowSurfaceTilde(s.psiTilde(), s.phiTilde(), spheresPhi(32, true)); }).field == "phi");
}

TEST_CASE("writeMesh: OBJ and PLY round-trip through OpenMesh, a bad name or directory leaves no file") {
    const Field3 phi = spheresPhi(32, true);
    const MeshBuffers mesh = marchingCubes(phi);
    REQUIRE(mesh.triangleCount() > 100);
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("vantage_test_contours_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    for (const char* name : {"shadow.obj", "shadow.PLY"}) {
        const std::string path = (dir / name).string();
        writeMesh(mesh, path);
        TriMesh back;
        REQUIRE(OpenMesh::IO::read_mesh(back, path));
        CHECK(back.n_vertices() == mesh.vertexCount());
        CHECK(back.n_faces() == mesh.triangleCount());
        // Positions survive (9 significant digits).
        double worst = 0.0;
        for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
            const auto p = back.point(TriMesh::VertexHandle(int(v)));
            for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(double(p[a]) - mesh.positions[3 * v + std::size_t(a)]));
        }
        CHECK(worst < 1e-6);
    }
    const std::string bad = (dir / "shadow.stl").string();
    const InputError e = inputErrorOf([&] { writeMesh(mesh, bad); });
    CHECK(std::string(e.what()).find(bad) != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(bad));
    const std::string missing = (dir / "no_such_dir" / "m.obj").string();
    CHECK(std::string(inputErrorOf([&] { writeMesh(mesh, missing); }).what()).find(missing) != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(missing));
    std::size_t files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file();
    CHECK(files == 2);  // no temporary left behind
    std::filesystem::remove_all(dir);
}

TEST_CASE("3D contours: a horizon partly hidden by another body splits into visible and hidden runs") {
    // B moved up so that A, in front of it, hides part of B's silhouette: B's horizon is seen in
    // part, and A's shadow edge on B (the terminator) is an open arc ending near B's horizon.
    const glm::dvec3 b(0.78, 0.62, 0.49);
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{kA3, kRA});
    occ.primitives.push_back(Ball<3>{b, kRB});
    const Circle3 hB = horizonCircle(b, kRB, kO3), hA = horizonCircle(kA3, kRA, kO3);
    // Clearance of the sight line from o to p past A: > 0 visible, < 0 hidden (exact).
    auto clearance = [&](const glm::dvec3& p) { return segmentDistance(kA3, kO3, p) - kRA; };
    for (int n : {96, 128}) {
        const Field3 phi = sampleLevelSet(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {n, n, n}), occ);
        const double h = phi.grid.spacing.x;
        const Contours3 c = computeContours<3>(phi, kO3);
        std::vector<const ContourCurve3*> onB;
        std::size_t visibleRuns = 0, hiddenRuns = 0, wrong = 0, checked = 0;
        for (const ContourCurve3& cv : c.horizons) {
            if (hA.distance(cv.points[0]) < 0.25 * h) {
                CHECK(cv.closed);  // A's horizon: whole and visible
                CHECK(cv.visible);
                continue;
            }
            onB.push_back(&cv);
            CHECK_FALSE(cv.closed);
            (cv.visible ? visibleRuns : hiddenRuns) += 1;
            for (const glm::dvec3& p : cv.points) {
                CHECK(hB.distance(p) <= 0.25 * h);
                const double cl = clearance(p);
                if (std::abs(cl) < 1.5 * h) continue;  // the transition, smeared by the sweep
                ++checked;
                wrong += (cl > 0.0) != cv.visible;
            }
        }
        // The runs join up: every end of a run is the end of another run, and together they cover
        // the circle.
        for (const ContourCurve3* r : onB)
            for (const glm::dvec3& end : {r->points.front(), r->points.back()}) {
                std::size_t meets = 0;
                for (const ContourCurve3* s : onB)
                    if (s != r && (s->points.front() == end || s->points.back() == end)) ++meets;
                CHECK(meets == 1);
            }
        double gap = 0.0;
        for (int s = 0; s < 360; ++s) {
            double d = 1e9;
            for (const ContourCurve3* r : onB) d = std::min(d, polylineDistance(hB.at(s * M_PI / 180.0), r->points));
            gap = std::max(gap, d);
        }
        // The terminator on B: the tangent rays from o past A that enter B, as one open arc.
        std::vector<std::vector<glm::dvec3>> arcs(1);
        for (int s = 0; s <= 4000; ++s) {
            const glm::dvec3 q = hA.at(2.0 * M_PI * s / 4000);
            glm::dvec3 hit;
            if (rayEnters(kO3, glm::normalize(q - kO3), b, kRB, glm::length(q - kO3), hit)) arcs.back().push_back(hit);
            else if (!arcs.back().empty()) arcs.emplace_back();
        }
        double tWorst = 0.0;
        std::size_t tPoints = 0;
        for (const ContourCurve3& t : c.terminators)
            for (const glm::dvec3& p : t.points) {
                double d = 1e9;
                for (const auto& arc : arcs) d = std::min(d, polylineDistance(p, arc));
                tWorst = std::max(tWorst, d);
                ++tPoints;
            }
        MESSAGE("N = " << n << ": B's horizon in " << visibleRuns << " visible and " << hiddenRuns << " hidden runs; "
                       << wrong << " of " << checked << " points off the transition flagged wrongly; circle covered within "
                       << gap / h << " h; terminator: " << c.terminators.size() << " curves, " << tPoints
                       << " points within " << tWorst / h << " h");
        CHECK(visibleRuns >= 1);
        CHECK(hiddenRuns >= 1);
        CHECK(checked > 100);
        CHECK(wrong == 0);
        CHECK(gap <= 0.25 * h);
        REQUIRE(c.terminators.size() == 1);
        CHECK_FALSE(c.terminators[0].closed);
        CHECK(c.terminators[0].visible);
        CHECK(tWorst <= 1.0 * h);
    }
}

TEST_CASE("3D contours of an extruded L that shadows itself agree with a brute-force reference") {
    // The 2D L extruded along z over [0.3, 0.7]; the observer above left, halfway in z. The
    // vertical bar's top edge (x = 0.4, y = 0.7) casts a shadow edge across the horizontal bar's
    // top face (y = 0.4), which ends at that face's side edges (horizons: the sides z = 0.3 and
    // z = 0.7 face away from the observer).
    Occluders<3> occ;
    occ.primitives.push_back(Box<3>{{0.3, 0.3, 0.3}, {0.7, 0.4, 0.7}});
    occ.primitives.push_back(Box<3>{{0.3, 0.3, 0.3}, {0.4, 0.7, 0.7}});
    const glm::dvec3 o(0.2, 0.95, 0.5);
    // Reference: exact visibility just above the top face, along lines of constant z, sampled every
    // 1e-4 in x; the change from hidden to visible on each line (the face's ends excluded).
    std::vector<glm::dvec3> reference;
    double lever = 0.0;
    for (int s = 0; s <= 80; ++s) {
        const double z = 0.3 + 0.4 * s / 80.0;
        int last = -1;
        for (double x = 0.41; x < 0.69; x += 1e-4) {
            const glm::dvec3 p(x, 0.4, z);
            const int vis = occ.minOnSegment(o, p + glm::dvec3(0.0, 1e-7, 0.0)) > 0.0 ? 1 : 0;
            if (last >= 0 && vis != last) {
                reference.push_back(p);
                // The casting edge point and the lever (see the 2D case).
                const double t = (o.y - 0.7) / (o.y - 0.4);
                const glm::dvec3 e = o + t * (p - o), dir = glm::normalize(p - o);
                lever = std::max(lever, glm::length(p - o) / glm::length(e - o) / std::abs(dir.y));
            }
            last = vis;
        }
    }
    REQUIRE(reference.size() == 81);  // one change per line, at x = 0.64
    for (const glm::dvec3& r : reference) CHECK(std::abs(r.x - 0.64) < 1e-3);
    Refinement refinement;
    for (int n : {64, 96, 128}) {
        const Field3 phi = sampleLevelSet(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {n, n, n}), occ);
        const double h = phi.grid.spacing.x;
        const Contours3 c = computeContours<3>(phi, o);
        REQUIRE(c.terminators.size() == 1);
        const ContourCurve3& t = c.terminators[0];
        CHECK(t.visible);
        CHECK_FALSE(t.closed);
        double worst = 0.0;
        for (const glm::dvec3& p : t.points) worst = std::max(worst, polylineDistance(p, reference));
        // Covered from end to end, but for the gap kept to the horizons at the face's sides.
        double gap = 0.0;
        for (const glm::dvec3& r : reference)
            if (r.z > 0.3 + 3.0 * h && r.z < 0.7 - 3.0 * h) gap = std::max(gap, polylineDistance(r, t.points));
        MESSAGE("N = " << n << ": terminator " << t.points.size() << " points within " << worst / h
                       << " h of the brute force (bound " << lever << " h), which it covers within " << gap / h << " h");
        CHECK(worst <= lever * h);
        CHECK(gap <= lever * h);
        refinement.next(worst, h);  // reported, not required: the error stalls at 128
    }
}
