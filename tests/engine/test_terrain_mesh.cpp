// engine/terrain_mesh.h: the display mesh of heightfields (positions, normals, holes, city walls,
// decimation) and the ray-heightfield intersection used to pick and drag the observer.
#include "engine/terrain_mesh.h"

#include "engine/error.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <set>

using namespace vantage;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

Heightfield field(int nx, int ny, double cx, double cy) {
    Heightfield f;
    f.nx = nx;
    f.ny = ny;
    f.cellX = cx;
    f.cellY = cy;
    f.z.assign(f.count(), 0.0f);
    return f;
}

// Heights of the plane z = a x + b y + c at the cell centres (world frame: y north, row 0 north).
Heightfield plane(int nx, int ny, double cx, double cy, double a, double b, double c) {
    Heightfield f = field(nx, ny, cx, cy);
    for (int r = 0; r < ny; ++r)
        for (int col = 0; col < nx; ++col) {
            glm::dvec3 p = cellCentreWorld(f, {col, r});
            f.z[f.index(col, r)] = float(a * p.x + b * p.y + c);
        }
    return f;
}

glm::dvec3 vertex(const MeshBuffers& m, std::size_t v) {
    return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}
glm::dvec3 normal(const MeshBuffers& m, std::size_t v) {
    return {m.normals[3 * v], m.normals[3 * v + 1], m.normals[3 * v + 2]};
}

bool interior(const Heightfield& f, const glm::dvec3& p) {
    return p.x > 1e-9 && p.y > 1e-9 && p.x < f.nx * f.cellX - 1e-9 && p.y < f.ny * f.cellY - 1e-9;
}

// A 20 x 20 city block of 1 m cells: ground at 0, one 10 m box on cells [8, 12) x [8, 12).
Heightfield boxCity() {
    Heightfield f = field(20, 20, 1.0, 1.0);
    for (int r = 8; r < 12; ++r)
        for (int c = 8; c < 12; ++c) f.z[f.index(c, r)] = 10.0f;
    return f;
}

}  // namespace

TEST_CASE("terrain mesh: a tilted plane is reproduced exactly, times the exaggeration, with the analytic normal") {
    const double a = 0.3, b = -0.2, c = 50.0, E = 2.5;
    Heightfield f = plane(13, 9, 10.0, 15.0, a, b, c);
    TerrainMeshOptions o;
    o.exaggeration = E;
    TerrainMesh t = buildTerrainMesh(f, o);
    CHECK(t.topTriangles == 2u * 13u * 9u);
    CHECK(t.wallTriangles == 0u);  // smooth: no jump above the threshold, no cracks
    CHECK(t.mesh.vertexCount() == 14u * 10u);  // one vertex per cell corner
    const glm::dvec3 analytic = glm::normalize(glm::dvec3(-a * E, -b * E, 1.0));
    int checked = 0;
    for (std::size_t v = 0; v < t.mesh.vertexCount(); ++v) {
        glm::dvec3 p = vertex(t.mesh, v);
        if (!interior(f, p)) continue;  // (edge corners average fewer cells)
        CHECK(p.z == doctest::Approx(E * (a * p.x + b * p.y + c)).epsilon(1e-6));
        ++checked;
        // Normals: of vertices whose four quads have interior corners only.
        if (p.x < 15.0 || p.y < 20.0 || p.x > 13 * 10.0 - 15.0 || p.y > 9 * 15.0 - 20.0) continue;
        glm::dvec3 n = normal(t.mesh, v);
        CHECK(glm::length(n - analytic) < 1e-5);
    }
    CHECK(checked == 12 * 8);
    // Corners lie on the cell corners: x multiples of cellX, y multiples of cellY, within the raster.
    std::set<std::pair<long, long>> corners;
    for (std::size_t v = 0; v < t.mesh.vertexCount(); ++v) {
        glm::dvec3 p = vertex(t.mesh, v);
        CHECK(std::fmod(p.x, 10.0) == doctest::Approx(0.0));
        CHECK(std::fmod(p.y, 15.0) == doctest::Approx(0.0));
        corners.insert({std::lround(p.x), std::lround(p.y)});
    }
    CHECK(corners.size() == 14u * 10u);
}

TEST_CASE("terrain mesh: interior vertices are the mean of the four cells around the corner, times the exaggeration") {
    Heightfield f = field(6, 5, 2.0, 2.0);
    for (std::size_t i = 0; i < f.z.size(); ++i) f.z[i] = float(100.0 + 0.7 * std::sin(0.9 * double(i)));  // smooth enough
    TerrainMeshOptions o;
    o.exaggeration = 3.0;
    TerrainMesh t = buildTerrainMesh(f, o);
    for (std::size_t v = 0; v < t.mesh.vertexCount(); ++v) {
        glm::dvec3 p = vertex(t.mesh, v);
        if (!interior(f, p)) continue;
        int i = int(std::lround(p.x / 2.0)), j = f.ny - int(std::lround(p.y / 2.0));  // corner (col, row)
        double mean = 0.25 * (f.z[f.index(i - 1, j - 1)] + f.z[f.index(i, j - 1)] + f.z[f.index(i - 1, j)] + f.z[f.index(i, j)]);
        CHECK(p.z == doctest::Approx(3.0 * mean).epsilon(1e-6));
    }
}

TEST_CASE("terrain mesh: north is up (+y) and not mirrored: row 0 of the raster is the north edge") {
    Heightfield f = field(4, 3, 1.0, 1.0);
    f.z[f.index(3, 0)] = 100.0f;  // the north-east cell is a spike
    glm::dvec3 p = cellCentreWorld(f, {3, 0});
    CHECK(p.x == doctest::Approx(3.5));
    CHECK(p.y == doctest::Approx(2.5));  // ny - row - 0.5
    CHECK(p.z == doctest::Approx(100.0));
    TerrainMesh t = buildTerrainMesh(f);
    double best = -1.0;
    glm::dvec3 top(0.0);
    for (std::size_t v = 0; v < t.mesh.vertexCount(); ++v)
        if (vertex(t.mesh, v).z > best) best = vertex(t.mesh, v).z, top = vertex(t.mesh, v);
    CHECK(top.x >= 3.0);
    CHECK(top.y >= 2.0);
    CHECK(cellAtWorld(f, {3.2, 2.9}) == std::optional<glm::ivec2>(glm::ivec2(3, 0)));
    CHECK(cellAtWorld(f, {0.1, 0.1}) == std::optional<glm::ivec2>(glm::ivec2(0, 2)));
    CHECK_FALSE(cellAtWorld(f, {-0.1, 0.1}).has_value());
    CHECK_FALSE(cellAtWorld(f, {0.1, 3.01}).has_value());
}

TEST_CASE("terrain mesh: nodata cells produce no triangles (holes)") {
    Heightfield f = plane(8, 8, 1.0, 1.0, 0.1, 0.05, 3.0);
    f.z[f.index(3, 4)] = kNaN;
    f.z[f.index(6, 1)] = kNaN;
    TerrainMesh t = buildTerrainMesh(f);
    CHECK(t.topTriangles == 2u * (64u - 2u));
    CHECK(t.mesh.triangleCount() == t.topTriangles + t.wallTriangles);
    // No triangle covers the open footprint of a nodata cell.
    for (glm::ivec2 hole : {glm::ivec2(3, 4), glm::ivec2(6, 1)}) {
        glm::dvec3 c = cellCentreWorld(f, hole);
        for (std::size_t k = 0; k < t.mesh.indices.size(); k += 3) {
            glm::dvec3 centroid = (vertex(t.mesh, t.mesh.indices[k]) + vertex(t.mesh, t.mesh.indices[k + 1]) +
                                   vertex(t.mesh, t.mesh.indices[k + 2])) / 3.0;
            bool inside = std::abs(centroid.x - c.x) < 0.5 && std::abs(centroid.y - c.y) < 0.5;
            CHECK_FALSE(inside);
        }
    }
    // An all-nodata raster: no triangles at all.
    Heightfield empty = field(3, 3, 1.0, 1.0);
    for (float& z : empty.z) z = kNaN;
    CHECK(buildTerrainMesh(empty).mesh.triangleCount() == 0u);
}

TEST_CASE("terrain mesh: a box building has vertical walls with horizontal outward normals and flat roof and ground") {
    Heightfield f = boxCity();
    TerrainMesh t = buildTerrainMesh(f);
    CHECK(t.wallThreshold == doctest::Approx(2.5));
    CHECK(t.topTriangles == 2u * 400u);
    CHECK(t.wallTriangles == 2u * 16u);  // 4 sides x 4 cell edges, one quad each
    const MeshBuffers& m = t.mesh;
    std::set<std::uint32_t> wallVertices;
    for (std::size_t k = 2u * 3u * 400u; k < m.indices.size(); ++k) wallVertices.insert(m.indices[k]);
    CHECK(wallVertices.size() == 16u * 4u);
    for (std::uint32_t v : wallVertices) {
        glm::dvec3 p = vertex(m, v), n = normal(m, v);
        CHECK(n.z == 0.0);
        CHECK(glm::length(n) == doctest::Approx(1.0));
        CHECK((p.z == 0.0 || p.z == 10.0));
        // On the building's outline (x or y = 8 or 12), the normal pointing away from the box.
        const bool onX = (p.x == 8.0 || p.x == 12.0) && p.y >= 8.0 && p.y <= 12.0;
        const bool onY = (p.y == 8.0 || p.y == 12.0) && p.x >= 8.0 && p.x <= 12.0;
        CHECK((onX || onY));
        glm::dvec2 out(p.x - 10.0, p.y - 10.0);
        CHECK(glm::dot(glm::dvec2(n), out) > 0.0);
        CHECK((std::abs(n.x) == 1.0 || std::abs(n.y) == 1.0));
    }
    // Each wall triangle is vertical and wound counter-clockwise around its normal.
    for (std::size_t k = 2u * 3u * 400u; k < m.indices.size(); k += 3) {
        glm::dvec3 a = vertex(m, m.indices[k]), b = vertex(m, m.indices[k + 1]), c = vertex(m, m.indices[k + 2]);
        glm::dvec3 g = glm::cross(b - a, c - a);
        CHECK(glm::length(g) > 0.0);
        CHECK(glm::dot(glm::normalize(g), normal(m, m.indices[k])) == doctest::Approx(1.0));
    }
    // Roof and ground are flat right up to the walls: no normal is averaged across the jump.
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        if (wallVertices.count(std::uint32_t(v))) continue;
        glm::dvec3 p = vertex(m, v);
        CHECK((p.z == 0.0 || p.z == 10.0));
        CHECK(glm::length(normal(m, v) - glm::dvec3(0, 0, 1)) < 1e-12);
    }
    // Tops are wound counter-clockwise seen from above.
    for (std::size_t k = 0; k < 2u * 3u * 400u; k += 3) {
        glm::dvec3 a = vertex(m, m.indices[k]), b = vertex(m, m.indices[k + 1]), c = vertex(m, m.indices[k + 2]);
        CHECK(glm::cross(b - a, c - a).z > 0.0);
    }
    // A threshold above the jump: no walls, the roof edge slopes down over one cell.
    TerrainMeshOptions o;
    o.wallThreshold = 20.0;
    CHECK(buildTerrainMesh(f, o).wallTriangles == 0u);
}

TEST_CASE("terrain mesh: decimation keeps the raster's extent and the cell budget") {
    Heightfield f = plane(2512, 1903, 30.0, 30.0, 0.001, 0.002, 10.0);
    const int s = terrainStrideFor(f, 600000);
    CHECK(s == 3);
    CHECK(std::size_t((2512 + s - 1) / s) * std::size_t((1903 + s - 1) / s) <= 600000u);
    CHECK(terrainStrideFor(f, 2512u * 1903u) == 1);
    Heightfield small = plane(10, 7, 5.0, 5.0, 0.2, 0.1, 0.0);
    small.z[small.index(9, 6)] = kNaN;
    Heightfield d = decimateHeightfield(small, 3);
    CHECK(d.nx == 4);
    CHECK(d.ny == 3);
    CHECK(d.cellX == 15.0);
    // The last block averages the cells the raster has (column 9, rows 6: only nodata -> NaN).
    CHECK(std::isnan(d.z[d.index(3, 2)]));
    CHECK(d.z[d.index(0, 0)] == doctest::Approx((small.z[0] + small.z[1] + small.z[2] + small.z[10] + small.z[11] +
                                                 small.z[12] + small.z[20] + small.z[21] + small.z[22]) / 9.0));
    TerrainMeshOptions o;
    o.stride = 3;
    TerrainMesh t = buildTerrainMesh(small, o);
    double maxX = 0.0, maxY = 0.0;
    for (std::size_t v = 0; v < t.mesh.vertexCount(); ++v) {
        maxX = std::max(maxX, vertex(t.mesh, v).x);
        maxY = std::max(maxY, vertex(t.mesh, v).y);
    }
    CHECK(maxX == doctest::Approx(50.0));
    CHECK(maxY == doctest::Approx(35.0));
    CHECK(t.topTriangles == 2u * (12u - 1u));
}

TEST_CASE("terrain mesh: bad options are refused") {
    Heightfield f = boxCity();
    TerrainMeshOptions o;
    o.stride = 0;
    CHECK_THROWS_AS(buildTerrainMesh(f, o), InputError);
    o.stride = 1;
    o.exaggeration = 0.0;
    CHECK_THROWS_AS(buildTerrainMesh(f, o), InputError);
    CHECK_THROWS_AS(buildTerrainMesh(Heightfield{}), InputError);
}

TEST_CASE("suggested exaggeration: 1 for rugged rasters, a round value for flat ones") {
    CHECK(suggestedExaggeration(boxCity()) == 1.0);
    Heightfield flat = plane(100, 100, 30.0, 30.0, 0.0002, 0.0, 0.0);  // 0.6 m over 3 km
    double e = suggestedExaggeration(flat);
    CHECK(e > 1.0);
    CHECK(e <= 50.0);
    CHECK(heightRange(flat).y - heightRange(flat).x == doctest::Approx(0.0002 * 99 * 30.0).epsilon(1e-3));
}

TEST_CASE("ray-heightfield: the analytic point on a horizontal plane, near it on a tilted one") {
    Heightfield f = plane(40, 30, 2.0, 2.0, 0.0, 0.0, 5.0);
    Ray r{{13.0, 17.0, 100.0}, glm::normalize(glm::dvec3(0.3, 0.2, -1.0))};
    auto hit = intersectHeightfield(f, r);
    REQUIRE(hit.has_value());
    const double t = (5.0 - 100.0) / r.dir.z;
    CHECK(hit->point.z == doctest::Approx(5.0));
    CHECK(hit->point.x == doctest::Approx(13.0 + t * r.dir.x));
    CHECK(hit->point.y == doctest::Approx(17.0 + t * r.dir.y));
    CHECK(hit->cell == cellAtWorld(f, glm::dvec2(hit->point)).value());
    // With exaggeration 3 the plane is at 15.
    auto hit3 = intersectHeightfield(f, r, 3.0);
    REQUIRE(hit3.has_value());
    CHECK(hit3->point.z == doctest::Approx(15.0));

    const double a = 0.25, b = 0.1;
    Heightfield tilted = plane(60, 60, 1.0, 1.0, a, b, 2.0);
    Ray q{{5.0, 8.0, 80.0}, glm::normalize(glm::dvec3(0.5, 0.4, -1.0))};
    auto h2 = intersectHeightfield(tilted, q);
    REQUIRE(h2.has_value());
    // Analytic: o.z + t d.z = a (o.x + t d.x) + b (o.y + t d.y) + 2.
    const double ta = (a * q.origin.x + b * q.origin.y + 2.0 - q.origin.z) / (q.dir.z - a * q.dir.x - b * q.dir.y);
    glm::dvec3 exact = q.origin + ta * q.dir;
    CHECK(glm::length(glm::dvec2(h2->point - exact)) < 1.0);  // within a cell (cells are flat-topped columns)
    CHECK(std::abs(h2->point.z - exact.z) < 0.5);
}

TEST_CASE("ray-heightfield: a box building is hit on its wall and on its roof, misses and holes") {
    Heightfield f = boxCity();
    // Horizontal ray at 5 m from the west, through y = 10.5: the west wall at x = 8.
    auto w = intersectHeightfield(f, Ray{{0.5, 10.5, 5.0}, {1.0, 0.0, 0.0}});
    REQUIRE(w.has_value());
    CHECK(w->point.x == doctest::Approx(8.0));
    CHECK(w->point.z == doctest::Approx(5.0));
    CHECK(w->cell == glm::ivec2(8, 20 - 1 - 10));
    // Straight down onto the roof.
    auto roof = intersectHeightfield(f, Ray{{9.3, 10.7, 50.0}, {0.0, 0.0, -1.0}});
    REQUIRE(roof.has_value());
    CHECK(roof->point.z == doctest::Approx(10.0));
    CHECK(roof->point.x == doctest::Approx(9.3));
    // A slanted ray that clears the roof and lands on the ground beyond it (a wider street).
    Heightfield wide = field(60, 20, 1.0, 1.0);
    for (int r = 8; r < 12; ++r)
        for (int c = 8; c < 12; ++c) wide.z[wide.index(c, r)] = 10.0f;
    Ray over{{2.0, 10.5, 20.0}, glm::normalize(glm::dvec3(1.0, 0.0, -0.9))};
    auto g = intersectHeightfield(wide, over);
    REQUIRE(g.has_value());
    CHECK(g->point.z == doctest::Approx(0.0).epsilon(1e-9));
    CHECK(g->point.x == doctest::Approx(2.0 + 20.0 / 0.9));
    // Pointing up, or beside the raster: no hit.
    CHECK_FALSE(intersectHeightfield(f, Ray{{5.0, 5.0, 20.0}, glm::normalize(glm::dvec3(0.1, 0.1, 1.0))}).has_value());
    CHECK_FALSE(intersectHeightfield(f, Ray{{-5.0, -5.0, 20.0}, {0.0, 0.0, -1.0}}).has_value());
    // A nodata cell is a hole: the ray goes through it to the next cell's side.
    Heightfield holed = boxCity();
    for (int r = 0; r < 20; ++r) holed.z[holed.index(3, r)] = kNaN;
    auto h = intersectHeightfield(holed, Ray{{3.5, 5.5, 5.0}, glm::normalize(glm::dvec3(0.0, 0.0, -1.0))});
    CHECK_FALSE(h.has_value());
    auto side = intersectHeightfield(holed, Ray{{3.5, 5.5, -1.0}, {1.0, 0.0, 0.0}});
    REQUIRE(side.has_value());
    CHECK(side->point.x == doctest::Approx(4.0));
}
