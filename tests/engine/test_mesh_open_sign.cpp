// The sign of phi for open meshes (engine/mesh_occluder.h, meshLevelSet step 3: the mesh closed
// by fans over its boundary, the integer winding number of the closed surface carried along grid
// lines, the fans' own winding number subtracted) against the brute-force generalised winding
// number, the direct sum of every triangle's solid angle (Van Oosterom & Strackee), at every node
// of the grid away from the surface: an open city (buildings without floors, as most downloaded
// city models) and a sphere with two holes of curved outline, rotated off the grid axes.
#include "engine/io/mesh_source.h"
#include "engine/mesh_occluder.h"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

using namespace vantage;

namespace {

struct Soup {
    std::vector<glm::dvec3> v;
    std::vector<std::array<std::uint32_t, 3>> t;
};

// A box with each face split into 2 x 2 quads, outward triangles; no bottom face.
void addOpenBox(Soup& c, const glm::dvec3& lo, const glm::dvec3& hi) {
    auto face = [&](const glm::dvec3& o, const glm::dvec3& u, const glm::dvec3& w) {
        const std::uint32_t base = std::uint32_t(c.v.size());
        for (int b = 0; b <= 2; ++b)
            for (int a = 0; a <= 2; ++a) c.v.push_back(o + (a / 2.0) * u + (b / 2.0) * w);
        for (int b = 0; b < 2; ++b)
            for (int a = 0; a < 2; ++a) {
                const std::uint32_t p = base + std::uint32_t(b * 3 + a), q = p + 1, r = p + 3, s = r + 1;
                c.t.push_back({p, q, s});
                c.t.push_back({p, s, r});
            }
    };
    const glm::dvec3 d = hi - lo, X(d.x, 0, 0), Y(0, d.y, 0), Z(0, 0, d.z);
    face(lo + Z, X, Y);    // top (+z)
    face(lo, X, Z);        // y = lo
    face(lo + Y, Z, X);    // y = hi
    face(lo, Z, Y);        // x = lo
    face(lo + X, Y, Z);    // x = hi
}

// Brute-force generalised winding number: the direct sum of the solid angles.
double directWinding(const MeshOccluder& m, const glm::dvec3& q) {
    double omega = 0.0;
    for (std::size_t k = 0; k < m.triangleCount(); ++k) {
        const auto tr = m.triangle(k);
        const glm::dvec3 a = tr[0] - q, b = tr[1] - q, c = tr[2] - q;
        const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
        omega += 2.0 * std::atan2(glm::dot(a, glm::cross(b, c)),
                                  la * lb * lc + glm::dot(a, b) * lc + glm::dot(a, c) * lb + glm::dot(b, c) * la);
    }
    return omega / (4.0 * std::numbers::pi);
}

struct SignCheck {
    std::size_t checked = 0, wrong = 0, skipped = 0;
};

// Every node farther than h/2 from the triangles whose direct w is not within 0.01 of 1/2 (the
// hierarchical sums' error bound): phi < 0 iff w >= 1/2.
SignCheck checkSigns(const Grid<3>& g, const MeshOccluder& m, const Field<3>& phi) {
    SignCheck c;
    const double h = g.spacing.x;
    for (std::size_t i = 0; i < phi.values.size(); ++i) {
        const glm::dvec3 p = g.node(g.coord(i));
        if (m.unsignedDistance(p) < 0.5 * h) continue;
        const double w = directWinding(m, p);
        if (std::abs(w - 0.5) < 0.01) {
            ++c.skipped;
            continue;
        }
        ++c.checked;
        c.wrong += (phi[i] < 0.0f) != (w >= 0.5);
    }
    return c;
}

}  // namespace

TEST_CASE("open city (buildings without floors): the sign matches the direct winding number at every node") {
    Soup city;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const int lots = 4;
    const double lot = 0.8 / lots;
    for (int j = 0; j < lots; ++j)
        for (int i = 0; i < lots; ++i) {
            const double fx = 0.5 + 0.4 * u(rng), fy = 0.5 + 0.4 * u(rng), hgt = 0.05 + 0.5 * u(rng);
            const glm::dvec3 lo(0.1 + (i + 0.5 * (1 - fx)) * lot, 0.1 + (j + 0.5 * (1 - fy)) * lot, 0.13);
            addOpenBox(city, lo, lo + glm::dvec3(fx * lot, fy * lot, hgt));
        }
    const MeshOccluder m = MeshOccluder::fromTriangles(city.v, city.t, "city");
    REQUIRE(!m.closed());
    const Grid<3> g = Grid<3>::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(44));
    MeshLevelSetStats st;
    const Field<3> phi = meshLevelSet(g, m, 2, &st);
    CHECK(st.closureTriangles == 16u * 8u);  // a fan of 8 over each floor outline (2 x 2 quads a face)
    CHECK(st.insideNodes > 0);
    const SignCheck c = checkSigns(g, m, phi);
    MESSAGE("checked " << c.checked << " nodes, " << c.skipped << " with |w - 1/2| < 0.01 skipped; "
                       << st.exactNodes << " nodes took w_F one by one");
    CHECK(c.checked > g.count() * 3 / 4);
    CHECK(c.wrong == 0);
}

TEST_CASE("open sphere with two holes, rotated: the sign matches the direct winding number at every node") {
    MeshOccluder::Source src;
    src.file = std::string(VANTAGE_SOURCE_DIR) + "/assets/meshes/icosphere.off";
    const MeshOccluder sphere = loadMeshOccluder(src);
    // Cut a cap (z > 0.55) and a side window (x > 0.7): two boundary loops of many edges, not planar
    // where they meet the facets. Placed at the centre of the unit cube, radius 0.35, rotated.
    const double c30 = std::cos(0.5), s30 = std::sin(0.5), c20 = std::cos(0.3), s20 = std::sin(0.3);
    auto place = [&](const glm::dvec3& p) {
        const glm::dvec3 a(c30 * p.x - s30 * p.y, s30 * p.x + c30 * p.y, p.z);        // about z
        const glm::dvec3 b(a.x, c20 * a.y - s20 * a.z, s20 * a.y + c20 * a.z);        // about x
        return glm::dvec3(0.5) + 0.35 * b;
    };
    Soup s;
    for (std::size_t k = 0; k < sphere.triangleCount(); ++k) {
        const auto tr = sphere.triangle(k);
        const glm::dvec3 c = (tr[0] + tr[1] + tr[2]) / 3.0;
        if (c.z > 0.55 || c.x > 0.7) continue;
        for (int q = 0; q < 3; ++q) s.v.push_back(place(tr[q]));
        s.t.push_back({std::uint32_t(s.v.size() - 3), std::uint32_t(s.v.size() - 2), std::uint32_t(s.v.size() - 1)});
    }
    const MeshOccluder m = MeshOccluder::fromTriangles(s.v, s.t, "holes");
    REQUIRE(!m.closed());
    const Grid<3> g = Grid<3>::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(37));
    MeshLevelSetStats st;
    const Field<3> phi = meshLevelSet(g, m, 2, &st);
    CHECK(st.closureTriangles > 20u);
    const SignCheck c = checkSigns(g, m, phi);
    MESSAGE("checked " << c.checked << " nodes, " << c.skipped << " skipped; " << st.exactNodes << " by node");
    CHECK(c.checked > g.count() * 3 / 4);
    CHECK(c.wrong == 0);
}
