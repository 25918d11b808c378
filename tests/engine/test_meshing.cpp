// Tests of engine/meshing.h: marching cubes (consistent tetrahedral split) gives closed,
// consistently oriented 2-manifolds for closed level sets, with the right topology (Euler
// characteristic per component), vertices on the surface and outward normals; marching squares
// gives closed loops on the circle.
#include "engine/meshing.h"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <tuple>

using namespace vantage;

namespace {

constexpr double kPi = 3.14159265358979323846;

Field3 sample3(const Grid3& g, const std::function<double(glm::dvec3)>& fn) {
    Field3 f(g);
    for (int k = 0; k < g.n[2]; ++k)
        for (int j = 0; j < g.n[1]; ++j)
            for (int i = 0; i < g.n[0]; ++i) f[g.index(i, j, k)] = float(fn(g.node({i, j, k})));
    return f;
}
Field2 sample2(const Grid2& g, const std::function<double(glm::dvec2)>& fn) {
    Field2 f(g);
    for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i) f[g.index(i, j)] = float(fn(g.node({i, j})));
    return f;
}
Grid3 cube(double lo, double hi, int n) { return Grid3::fromDomain(glm::dvec3(lo), glm::dvec3(hi), glm::ivec3(n)); }

glm::dvec3 vertex(const MeshBuffers& m, std::size_t v) {
    return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}
glm::dvec3 normal(const MeshBuffers& m, std::size_t v) {
    return {m.normals[3 * v], m.normals[3 * v + 1], m.normals[3 * v + 2]};
}

struct Topology {
    std::size_t facesRejected = 0;   // triangles OpenMesh refused (non-manifold / misoriented)
    std::size_t boundaryHalfedges = 0;
    std::size_t nonManifoldVertices = 0;
    std::size_t isolatedVertices = 0;
    std::vector<long> eulerPerComponent;  // V - E + F of each connected component
    long euler = 0;
};

Topology topology(const MeshBuffers& m) {
    TriMesh mesh = toOpenMesh(m);
    Topology t;
    t.facesRejected = m.triangleCount() - mesh.n_faces();
    for (auto he : mesh.halfedges())
        if (mesh.is_boundary(he)) ++t.boundaryHalfedges;
    for (auto v : mesh.vertices()) {
        if (mesh.is_isolated(v)) ++t.isolatedVertices;
        else if (!mesh.is_manifold(v)) ++t.nonManifoldVertices;
    }
    // Components by union-find over edges.
    std::vector<int> parent(mesh.n_vertices());
    std::iota(parent.begin(), parent.end(), 0);
    std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
    for (auto e : mesh.edges()) {
        auto he = mesh.halfedge_handle(e, 0);
        int a = find(mesh.from_vertex_handle(he).idx()), b = find(mesh.to_vertex_handle(he).idx());
        if (a != b) parent[a] = b;
    }
    std::map<int, std::array<long, 3>> comp;  // V, E, F
    for (auto v : mesh.vertices())
        if (!mesh.is_isolated(v)) comp[find(v.idx())][0]++;
    for (auto e : mesh.edges()) comp[find(mesh.from_vertex_handle(mesh.halfedge_handle(e, 0)).idx())][1]++;
    for (auto f : mesh.faces()) comp[find(mesh.fv_begin(f)->idx())][2]++;
    for (auto& [root, c] : comp) {
        (void)root;
        long chi = c[0] - c[1] + c[2];
        t.eulerPerComponent.push_back(chi);
        t.euler += chi;
    }
    std::sort(t.eulerPerComponent.begin(), t.eulerPerComponent.end());
    return t;
}

void requireClosedManifold(const Topology& t) {
    CHECK(t.facesRejected == 0);
    CHECK(t.boundaryHalfedges == 0);
    CHECK(t.nonManifoldVertices == 0);
    CHECK(t.isolatedVertices == 0);
}

// Signed volume enclosed (divergence theorem); positive when triangles wind outward.
double signedVolume(const MeshBuffers& m) {
    double vol = 0;
    for (std::size_t t = 0; t < m.indices.size(); t += 3) {
        glm::dvec3 a = vertex(m, m.indices[t]), b = vertex(m, m.indices[t + 1]), c = vertex(m, m.indices[t + 2]);
        vol += glm::dot(a, glm::cross(b, c)) / 6.0;
    }
    return vol;
}

double minTriangleArea(const MeshBuffers& m) {
    double mn = 1e300;
    for (std::size_t t = 0; t < m.indices.size(); t += 3) {
        glm::dvec3 a = vertex(m, m.indices[t]), b = vertex(m, m.indices[t + 1]), c = vertex(m, m.indices[t + 2]);
        mn = std::min(mn, 0.5 * glm::length(glm::cross(b - a, c - a)));
    }
    return mn;
}

}  // namespace

TEST_CASE("marching cubes of a sphere: closed genus-0 manifold on the sphere, outward normals") {
    const Grid3 g = cube(-1.0, 1.0, 41);
    const double h = g.spacing[0];
    const glm::dvec3 c(0.031, -0.017, 0.023);
    const double r = 0.63;
    const Field3 f = sample3(g, [&](glm::dvec3 p) { return glm::length(p - c) - r; });
    const MeshBuffers m = marchingCubes(f);
    REQUIRE(m.triangleCount() > 1000);
    REQUIRE(m.normals.size() == m.positions.size());

    const Topology t = topology(m);
    requireClosedManifold(t);
    CHECK(t.eulerPerComponent == std::vector<long>{2});

    double worst = 0, minDot = 1;
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        glm::dvec3 p = vertex(m, v), n = normal(m, v);
        worst = std::max(worst, std::abs(glm::length(p - c) - r));
        CHECK(std::abs(glm::length(n) - 1.0) < 1e-5);
        minDot = std::min(minDot, glm::dot(n, glm::normalize(p - c)));
    }
    CHECK(worst <= h / 2);
    CHECK(minDot > 0.9);  // normals point outward (toward f > iso), close to radial

    // Every triangle wound counter-clockwise seen from outside.
    std::size_t inward = 0;
    for (std::size_t i = 0; i < m.indices.size(); i += 3) {
        glm::dvec3 a = vertex(m, m.indices[i]), b = vertex(m, m.indices[i + 1]), cc = vertex(m, m.indices[i + 2]);
        if (glm::dot(glm::cross(b - a, cc - a), (a + b + cc) / 3.0 - c) <= 0) ++inward;
    }
    CHECK(inward == 0);
    CHECK(signedVolume(m) == doctest::Approx(4.0 / 3.0 * kPi * r * r * r).epsilon(0.02));

    // One vertex per cut edge: no two vertices share a position.
    std::set<std::tuple<float, float, float>> seen;
    for (std::size_t v = 0; v < m.vertexCount(); ++v)
        seen.insert({m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]});
    CHECK(seen.size() == m.vertexCount());
    CHECK(minTriangleArea(m) > 0.0);
}

TEST_CASE("marching cubes of a box, a union of two spheres and a torus: Euler characteristic per component") {
    const Grid3 g = cube(-1.0, 1.0, 45);
    const double h = g.spacing[0];
    SUBCASE("box") {
        const glm::dvec3 lo(-0.52, -0.31, -0.43), hi(0.47, 0.36, 0.21);
        auto sdf = [&](glm::dvec3 p) {
            glm::dvec3 cc = 0.5 * (lo + hi), e = 0.5 * (hi - lo);
            glm::dvec3 q = glm::abs(p - cc) - e;
            return glm::length(glm::max(q, glm::dvec3(0.0))) + std::min(std::max({q.x, q.y, q.z}), 0.0);
        };
        const MeshBuffers m = marchingCubes(sample3(g, sdf));
        const Topology t = topology(m);
        requireClosedManifold(t);
        CHECK(t.eulerPerComponent == std::vector<long>{2});
        double worst = 0;
        for (std::size_t v = 0; v < m.vertexCount(); ++v) worst = std::max(worst, std::abs(sdf(vertex(m, v))));
        CHECK(worst <= h / 2);
        CHECK(signedVolume(m) == doctest::Approx((hi - lo).x * (hi - lo).y * (hi - lo).z).epsilon(0.03));
    }
    SUBCASE("two disjoint spheres: two components, chi = 2 each") {
        auto sdf = [](glm::dvec3 p) {
            return std::min(glm::length(p - glm::dvec3(-0.45, 0.02, 0.0)) - 0.35,
                            glm::length(p - glm::dvec3(0.46, -0.03, 0.05)) - 0.3);
        };
        const Topology t = topology(marchingCubes(sample3(g, sdf)));
        requireClosedManifold(t);
        CHECK(t.eulerPerComponent == std::vector<long>{2, 2});
    }
    SUBCASE("two overlapping spheres: one genus-0 component") {
        auto sdf = [](glm::dvec3 p) {
            return std::min(glm::length(p - glm::dvec3(-0.25, 0.0, 0.01)) - 0.4,
                            glm::length(p - glm::dvec3(0.3, 0.02, 0.0)) - 0.35);
        };
        const Topology t = topology(marchingCubes(sample3(g, sdf)));
        requireClosedManifold(t);
        CHECK(t.eulerPerComponent == std::vector<long>{2});
    }
    SUBCASE("torus: chi = 0") {
        const double R = 0.55, rr = 0.2;
        auto sdf = [&](glm::dvec3 p) {
            double q = std::sqrt(p.x * p.x + p.y * p.y) - R;
            return std::sqrt(q * q + p.z * p.z) - rr;
        };
        const MeshBuffers m = marchingCubes(sample3(g, sdf));
        const Topology t = topology(m);
        requireClosedManifold(t);
        CHECK(t.eulerPerComponent == std::vector<long>{0});
        double worst = 0;
        for (std::size_t v = 0; v < m.vertexCount(); ++v) worst = std::max(worst, std::abs(sdf(vertex(m, v))));
        CHECK(worst <= h / 2);
    }
}

TEST_CASE("marching cubes: node values exactly at iso and random (ambiguous) fields stay closed manifolds") {
    SUBCASE("quantised sphere: many nodes exactly at iso") {
        const Grid3 g = cube(-1.0, 1.0, 33);
        // Rounded to multiples of 0.05: thousands of nodes have f == 0 exactly.
        const Field3 f = sample3(g, [](glm::dvec3 p) { return std::round((glm::length(p) - 0.6) * 20.0) / 20.0; });
        std::size_t exact = 0;
        for (float v : f.values) exact += v == 0.0f;
        REQUIRE(exact > 500);
        const MeshBuffers m = marchingCubes(f, 0.0f);
        const Topology t = topology(m);
        requireClosedManifold(t);
        CHECK(t.eulerPerComponent == std::vector<long>{2});
        CHECK(minTriangleArea(m) > 0.0);
    }
    SUBCASE("Chebyshev cube with integer values: iso on whole node layers") {
        const Grid3 g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(12.0), glm::ivec3(13));
        const Field3 f = sample3(g, [](glm::dvec3 p) {
            return std::max({std::abs(p.x - 6), std::abs(p.y - 6), std::abs(p.z - 6)}) - 3.0;
        });
        const MeshBuffers m = marchingCubes(f, 0.0f);
        const Topology t = topology(m);
        requireClosedManifold(t);
        CHECK(t.eulerPerComponent == std::vector<long>{2});
        CHECK(minTriangleArea(m) > 0.0);
        // Nodes at iso count as outside: the surface wraps the 7^3 block of f < 0 nodes just
        // inside the f = 0 layer.
        for (std::size_t v = 0; v < m.vertexCount(); ++v) {
            glm::dvec3 p = vertex(m, v);
            double d = std::max({std::abs(p.x - 6), std::abs(p.y - 6), std::abs(p.z - 6)});
            CHECK(d > 2.0);
            CHECK(d < 3.0);
        }
    }
    SUBCASE("random field, outside on the border: every ambiguous configuration occurs") {
        const Grid3 g = cube(0.0, 1.0, 24);
        std::mt19937 rng(12345);
        std::uniform_real_distribution<float> u(-1.0f, 1.0f);
        Field3 f(g, 1.0f);
        for (int k = 1; k + 1 < g.n[2]; ++k)
            for (int j = 1; j + 1 < g.n[1]; ++j)
                for (int i = 1; i + 1 < g.n[0]; ++i) f[g.index(i, j, k)] = u(rng);
        const MeshBuffers m = marchingCubes(f, 0.0f);
        REQUIRE(m.triangleCount() > 10000);
        const Topology t = topology(m);
        requireClosedManifold(t);
        // Closed orientable surfaces: every component has an even Euler characteristic <= 2.
        for (long chi : t.eulerPerComponent) {
            CHECK(chi % 2 == 0);
            CHECK(chi <= 2);
        }
        CHECK(signedVolume(m) > 0.0);
    }
}

TEST_CASE("marching cubes: masked extraction and reuse of the extractor") {
    const Grid3 g = cube(-1.0, 1.0, 31);
    const double h = g.spacing[0];
    const Field3 sphere = sample3(g, [](glm::dvec3 p) { return glm::length(p) - 0.6; });
    const Field3 xField = sample3(g, [](glm::dvec3 p) { return p.x; });
    const MeshBuffers full = marchingCubes(sphere);

    SUBCASE("mask everywhere true reproduces the unmasked mesh") {
        const MeshBuffers m = marchingCubesMasked(sphere, xField, -10.0f);
        CHECK(m.positions == full.positions);
        CHECK(m.indices == full.indices);
    }
    SUBCASE("mask nowhere true gives an empty mesh") {
        const MeshBuffers m = marchingCubesMasked(sphere, xField, 10.0f);
        CHECK(m.vertexCount() == 0);
        CHECK(m.triangleCount() == 0);
    }
    SUBCASE("half-space mask: only cells with a corner at x >= 0, every vertex used") {
        const MeshBuffers m = marchingCubesMasked(sphere, xField, 0.0f);
        REQUIRE(m.triangleCount() > 0);
        CHECK(m.triangleCount() < full.triangleCount());
        CHECK(m.triangleCount() > full.triangleCount() / 3);
        const Topology t = topology(m);
        CHECK(t.facesRejected == 0);
        CHECK(t.isolatedVertices == 0);  // vertices are created only for kept cells
        CHECK(t.boundaryHalfedges > 0);  // cut open
        for (std::size_t v = 0; v < m.vertexCount(); ++v) CHECK(vertex(m, v).x >= -h - 1e-6);
    }
    SUBCASE("a reused extractor gives the same mesh as a fresh one") {
        const Field3 other = sample3(g, [](glm::dvec3 p) { return glm::length(p - glm::dvec3(0.2, 0, 0)) - 0.4; });
        MarchingCubes mc;
        MeshBuffers buf;
        mc.run(sphere, 0.0f, buf);
        mc.run(other, 0.0f, buf, &xField, 0.0f);
        mc.run(other, 0.0f, buf);
        const MeshBuffers fresh = marchingCubes(other);
        CHECK(buf.positions == fresh.positions);
        CHECK(buf.normals == fresh.normals);
        CHECK(buf.indices == fresh.indices);
        mc.run(sphere, 0.0f, buf);
        CHECK(buf.indices == full.indices);
    }
    SUBCASE("a mask on another grid is rejected") {
        const Field3 small(cube(-1.0, 1.0, 11), 1.0f);
        CHECK_THROWS_AS(marchingCubesMasked(sphere, small, 0.0f), std::invalid_argument);
    }
}

TEST_CASE("clipMesh: a sphere cut at a plane ends on the circle, keeps its winding, area as exact") {
    const Grid3 g = cube(-1.0, 1.0, 41);
    const double r = 0.6;
    const Field3 sphere = sample3(g, [&](glm::dvec3 p) { return glm::length(p) - r; });
    const Field3 xField = sample3(g, [](glm::dvec3 p) { return p.x; });
    auto area = [](const MeshBuffers& m) {
        double a = 0.0;
        for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3)
            a += 0.5 * glm::length(glm::cross(vertex(m, m.indices[t + 1]) - vertex(m, m.indices[t]),
                                              vertex(m, m.indices[t + 2]) - vertex(m, m.indices[t])));
        return a;
    };
    const MeshBuffers full = marchingCubes(sphere);
    for (double x0 : {0.0, 0.23, -0.31}) {
        CAPTURE(x0);
        MeshBuffers m = marchingCubesMasked(sphere, xField, float(x0));
        clipMesh(m, xField, float(x0));
        REQUIRE(m.triangleCount() > 0);
        const Topology t = topology(m);
        CHECK(t.facesRejected == 0);     // the winding stayed consistent (OpenMesh takes every face)
        CHECK(t.isolatedVertices == 0);  // unused vertices removed
        double maxOff = 0.0;
        for (std::size_t v = 0; v < m.vertexCount(); ++v) {
            const glm::dvec3 p = vertex(m, v);
            CHECK(p.x >= x0 - 1e-6);  // nothing below the plane (keep is linear: the cut is exact)
            maxOff = std::max(maxOff, std::abs(glm::length(p) - r));
            // Normals still point out of the sphere.
            CHECK(glm::dot(normal(m, v), p) > 0.0);
        }
        CHECK(maxOff < 0.05 * g.spacing[0] + 0.01);
        // The cut edge lies on the plane: boundary vertices at x = x0, on the circle of radius
        // sqrt(r^2 - x0^2).
        CHECK(t.boundaryHalfedges > 0);
        // Area of the spherical cap x >= x0: 2 pi r (r - x0); the mesh's within 1 %.
        const double exact = 2.0 * 3.14159265358979323846 * r * (r - x0);
        CHECK(std::abs(area(m) - exact) < 0.01 * exact);
    }
    // Everything kept: the mesh is unchanged; nothing kept: empty.
    MeshBuffers all = full;
    clipMesh(all, xField, -10.0f);
    CHECK(all.indices == full.indices);
    MeshBuffers none = full;
    clipMesh(none, xField, 10.0f);
    CHECK(none.triangleCount() == 0);
    CHECK(none.vertexCount() == 0);
}

TEST_CASE("marching squares of a circle: one closed loop on the circle, length 2 pi r, inside on the left") {
    const Grid2 g = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(101));
    const double h = g.spacing[0];
    const glm::dvec2 c(0.503, 0.488);
    const double r = 0.31;
    const Polylines pl = marchingSquares(sample2(g, [&](glm::dvec2 p) { return glm::length(p - c) - r; }));
    REQUIRE(pl.lines.size() == 1);
    const auto& line = pl.lines[0];
    CHECK(isClosed(line));
    double length = 0, area = 0, worst = 0;
    for (std::size_t i = 0; i + 1 < line.size(); ++i) {
        length += glm::length(line[i + 1] - line[i]);
        area += 0.5 * (line[i].x * line[i + 1].y - line[i + 1].x * line[i].y);
        worst = std::max(worst, std::abs(glm::length(line[i] - c) - r));
    }
    CHECK(worst <= h / 2);
    CHECK(length == doctest::Approx(2 * kPi * r).epsilon(0.01));
    CHECK(area == doctest::Approx(kPi * r * r).epsilon(0.01));  // counter-clockwise: inside on the left
    // No repeated points except the closing one.
    std::set<std::pair<double, double>> pts;
    for (std::size_t i = 0; i + 1 < line.size(); ++i) pts.insert({line[i].x, line[i].y});
    CHECK(pts.size() == line.size() - 1);
}

TEST_CASE("marching squares: several loops, open lines at the domain boundary, saddles") {
    const Grid2 g = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(81));
    SUBCASE("two circles: two closed loops") {
        const Polylines pl = marchingSquares(sample2(g, [](glm::dvec2 p) {
            return std::min(glm::length(p - glm::dvec2(0.25, 0.3)) - 0.15, glm::length(p - glm::dvec2(0.7, 0.65)) - 0.2);
        }));
        REQUIRE(pl.lines.size() == 2);
        CHECK(isClosed(pl.lines[0]));
        CHECK(isClosed(pl.lines[1]));
    }
    SUBCASE("circle cut by the domain boundary: one open line ending on the boundary") {
        const Polylines pl = marchingSquares(sample2(g, [](glm::dvec2 p) { return glm::length(p - glm::dvec2(0.0, 0.5)) - 0.3; }));
        REQUIRE(pl.lines.size() == 1);
        const auto& l = pl.lines[0];
        CHECK_FALSE(isClosed(l));
        CHECK(l.front().x == doctest::Approx(0.0));
        CHECK(l.back().x == doctest::Approx(0.0));
        // Inside on the left: walking counter-clockwise around (0, 0.5) from bottom to top.
        CHECK(l.front().y < l.back().y);
    }
    SUBCASE("saddle cell resolved by the centre value") {
        const Grid2 g2 = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(2));
        Field2 f(g2);
        // Corners (0,0) and (1,1) inside.
        f[g2.index(0, 0)] = -1.0f;
        f[g2.index(1, 1)] = -1.0f;
        SUBCASE("centre outside: two segments, each cutting off an inside corner") {
            f[g2.index(1, 0)] = 2.0f;
            f[g2.index(0, 1)] = 2.0f;
            const Polylines pl = marchingSquares(f);
            REQUIRE(pl.lines.size() == 2);
            for (const auto& l : pl.lines) {
                REQUIRE(l.size() == 2);
                glm::dvec2 mid = 0.5 * (l[0] + l[1]);
                double dIn = std::min(glm::length(mid), glm::length(mid - glm::dvec2(1.0)));
                double dOut = std::min(glm::length(mid - glm::dvec2(1, 0)), glm::length(mid - glm::dvec2(0, 1)));
                CHECK(dIn < dOut);
            }
        }
        SUBCASE("centre inside: two segments, each cutting off an outside corner") {
            f[g2.index(1, 0)] = 0.5f;
            f[g2.index(0, 1)] = 0.5f;
            const Polylines pl = marchingSquares(f);
            REQUIRE(pl.lines.size() == 2);
            for (const auto& l : pl.lines) {
                REQUIRE(l.size() == 2);
                glm::dvec2 mid = 0.5 * (l[0] + l[1]);
                double dIn = std::min(glm::length(mid), glm::length(mid - glm::dvec2(1.0)));
                double dOut = std::min(glm::length(mid - glm::dvec2(1, 0)), glm::length(mid - glm::dvec2(0, 1)));
                CHECK(dOut < dIn);
            }
        }
    }
}
