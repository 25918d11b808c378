// Mesh occluders (engine/mesh_occluder.h, engine/io/mesh_source.h, the "mesh" scene type): a cube
// mesh against the box primitive and an icosphere against the sphere primitive (phi and psi), the
// winding-number sign of a mesh with a hole, meshes that enclose nothing, bad files, scene files.
#include "engine/io/mesh_source.h"
#include "engine/io/scene.h"
#include "engine/level_set.h"
#include "engine/mesh_occluder.h"
#include "engine/visibility.h"

#include "input_error_of.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

using namespace vantage;
using vantage::testing::inputErrorOf;

namespace {

const std::string kMeshes = std::string(VANTAGE_SOURCE_DIR) + "/assets/meshes/";

// The unit cube of assets/meshes/cube.obj, placed on [lo, hi].
MeshOccluder cubeMesh(const glm::dvec3& lo, const glm::dvec3& hi) {
    MeshOccluder::Source src;
    src.file = kMeshes + "cube.obj";
    MeshOccluder unit = loadMeshOccluder(src);
    std::vector<glm::dvec3> v;
    std::vector<std::array<std::uint32_t, 3>> t;
    for (std::size_t k = 0; k < unit.triangleCount(); ++k) {
        auto tr = unit.triangle(k);
        for (int c = 0; c < 3; ++c) v.push_back(lo + tr[c] * (hi - lo));
        t.push_back({std::uint32_t(3 * k), std::uint32_t(3 * k + 1), std::uint32_t(3 * k + 2)});
    }
    return MeshOccluder::fromTriangles(v, t);
}

Grid<3> unitGrid(int n) { return Grid<3>::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(n)); }

Field<3> primitivePhi(const Grid<3>& g, const Primitive<3>& p) {
    Occluders<3> occ;
    occ.primitives.push_back(p);
    return sampleLevelSet(g, occ);
}

Field<3> meshPhi(const Grid<3>& g, const MeshOccluder& m) {
    Occluders<3> occ;
    occ.meshes.push_back(m);
    return sampleLevelSet(g, occ);
}

// Max |a - b| over the nodes, and the nodes where the signs differ with |ref| > margin.
struct Diff {
    double maxAbs = 0.0;
    std::size_t signErrors = 0;
};
Diff compare(const Field<3>& a, const Field<3>& ref, double margin) {
    Diff d;
    for (std::size_t i = 0; i < ref.values.size(); ++i) {
        d.maxAbs = std::max(d.maxAbs, double(std::abs(a[i] - ref[i])));
        if (std::abs(ref[i]) > margin && (a[i] < 0.0f) != (ref[i] < 0.0f)) ++d.signErrors;
    }
    return d;
}

void writeText(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p) << text;
}

}  // namespace

TEST_CASE("cube mesh: exact distance, sign and winding number at points, against the box") {
    const Box<3> box{glm::dvec3(0.2, 0.3, 0.25), glm::dvec3(0.7, 0.8, 0.6)};
    const MeshOccluder m = cubeMesh(box.min, box.max);
    CHECK(m.triangleCount() == 12);
    CHECK(m.closed());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.3, 1.3);
    for (int k = 0; k < 2000; ++k) {
        const glm::dvec3 p(u(rng), u(rng), u(rng));
        const double ref = signedDistance<3>(box, p);
        CHECK(m.phi(p) == doctest::Approx(ref).epsilon(1e-12).scale(1.0));
        const double w = m.windingNumber(p);
        if (std::abs(ref) > 1e-3) CHECK(std::abs(w - (ref < 0.0 ? 1.0 : 0.0)) < 0.02);
    }
}

TEST_CASE("cube mesh against the box primitive: phi within h, psi within h away from the boundary") {
    const Grid<3> g = unitGrid(49);
    const double h = g.spacing.x;
    const Box<3> box{glm::dvec3(0.3, 0.35, 0.2), glm::dvec3(0.62, 0.7, 0.55)};
    MeshLevelSetStats st;
    const Field<3> pm = meshLevelSet(g, cubeMesh(box.min, box.max), 2, &st);
    const Field<3> pb = primitivePhi(g, box);
    const Diff dphi = compare(pm, pb, 1e-6);
    CHECK(dphi.maxAbs < 0.05 * h);  // closest-point sweeping: exact for a box
    CHECK(dphi.signErrors == 0);
    CHECK(st.bandNodes > 0);
    CHECK(st.insideNodes > 0);
    // In the band the distance is exact (to float rounding).
    for (std::size_t i = 0; i < pb.values.size(); ++i)
        if (std::abs(pb[i]) <= kMeshExactBand * h) REQUIRE(std::abs(pm[i] - pb[i]) < 1e-6);
    // Through sampleLevelSet (the Occluders path) it is the same field.
    CHECK(meshPhi(g, cubeMesh(box.min, box.max)).values == pm.values);

    const glm::dvec3 obs(0.1, 0.5, 0.4);
    const Field<3> sm = computeVisibility(pm, obs, {VisibilityMethod::Sweep, 2});
    const Field<3> sb = computeVisibility(pb, obs, {VisibilityMethod::Sweep, 2});
    std::size_t counted = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < sb.values.size(); ++i) {
        if (std::abs(sb[i]) <= h) continue;  // away from the visibility boundary
        ++counted;
        worst = std::max(worst, double(std::abs(sm[i] - sb[i])));
        if ((sm[i] < 0.0f) != (sb[i] < 0.0f)) FAIL_CHECK("psi sign differs at node " << i);
    }
    CHECK(counted > sb.values.size() / 2);
    CHECK(worst < h);
}

TEST_CASE("icosphere (OFF) against the sphere primitive: phi and psi within h") {
    MeshOccluder::Source src;
    src.file = kMeshes + "icosphere.off";
    src.scale = 0.25;
    src.translate = glm::dvec3(0.55, 0.5, 0.45);
    const MeshOccluder m = loadMeshOccluder(src);
    CHECK(m.triangleCount() == 1280);
    CHECK(m.closed());
    const Ball<3> ball{src.translate, 0.25};
    const Grid<3> g = unitGrid(49);
    const double h = g.spacing.x;
    const Field<3> pm = meshPhi(g, m);
    const Field<3> pb = primitivePhi(g, ball);
    // The facets lie inside the sphere by at most r (1 - cos 4.6 deg) ~ 8e-4 = 0.04 h.
    const Diff dphi = compare(pm, pb, 0.1 * h);
    CHECK(dphi.maxAbs < h);
    CHECK(dphi.signErrors == 0);
    const glm::dvec3 obs(0.1, 0.2, 0.8);
    const Field<3> sm = computeVisibility(pm, obs, {VisibilityMethod::Sweep, 2});
    const Field<3> sb = computeVisibility(pb, obs, {VisibilityMethod::Sweep, 2});
    double worst = 0.0;
    std::size_t signs = 0;
    for (std::size_t i = 0; i < sb.values.size(); ++i) {
        if (std::abs(sb[i]) <= h) continue;
        worst = std::max(worst, double(std::abs(sm[i] - sb[i])));
        signs += (sm[i] < 0.0f) != (sb[i] < 0.0f);
    }
    CHECK(signs == 0);
    CHECK(worst < h);
}

TEST_CASE("a cube with its top face removed: the winding number still finds the inside") {
    MeshOccluder::Source src;
    src.file = kMeshes + "cube_open.obj";
    src.scale = 0.5;
    src.translate = glm::dvec3(0.25, 0.25, 0.2);
    const MeshOccluder m = loadMeshOccluder(src);
    CHECK(m.triangleCount() == 10);
    CHECK(!m.closed());
    // Centre of the cube: five faces of six, w = 5/6 (each face subtends 4 pi / 6).
    CHECK(m.windingNumber(glm::dvec3(0.5, 0.5, 0.45)) == doctest::Approx(5.0 / 6.0).epsilon(0.01));
    CHECK(m.phi(glm::dvec3(0.5, 0.5, 0.3)) < 0.0);
    CHECK(m.phi(glm::dvec3(0.5, 0.5, 0.95)) > 0.0);   // above the hole
    CHECK(m.phi(glm::dvec3(0.1, 0.5, 0.45)) > 0.0);   // beside the cube
    const Grid<3> g = unitGrid(41);
    const double h = g.spacing.x;
    const Box<3> box{glm::dvec3(0.25, 0.25, 0.2), glm::dvec3(0.75, 0.75, 0.7)};
    const Field<3> pm = meshPhi(g, m);
    std::size_t wrong = 0, insideChecked = 0;
    for (std::size_t i = 0; i < pm.values.size(); ++i) {
        const glm::dvec3 p = g.node(g.coord(i));
        const double ref = signedDistance<3>(box, p);
        if (std::abs(ref) <= 2.0 * h) continue;
        // Inside: the lower 3/4 of the cube (the w = 1/2 surface that closes the hole bulges
        // into the top quarter). Outside: everywhere outside the cube (above the hole too).
        if (ref < 0.0 && p.z < 0.575) {
            ++insideChecked;
            wrong += !(pm[i] < 0.0f);
        } else if (ref > 0.0) {
            wrong += !(pm[i] > 0.0f);
        }
    }
    CHECK(insideChecked > 1000);
    CHECK(wrong == 0);
}

TEST_CASE("hierarchical winding number against the direct sum of solid angles (open and closed)") {
    MeshOccluder::Source src;
    src.file = kMeshes + "icosphere.off";
    const MeshOccluder sphere = loadMeshOccluder(src);
    // The sphere with a cap cut off (z > 0.6): an open mesh with a boundary loop of many edges.
    std::vector<glm::dvec3> v;
    std::vector<std::array<std::uint32_t, 3>> t;
    for (std::size_t k = 0; k < sphere.triangleCount(); ++k) {
        auto tr = sphere.triangle(k);
        if ((tr[0].z + tr[1].z + tr[2].z) / 3.0 > 0.6) continue;
        for (int c = 0; c < 3; ++c) v.push_back(tr[c]);
        t.push_back({std::uint32_t(v.size() - 3), std::uint32_t(v.size() - 2), std::uint32_t(v.size() - 1)});
    }
    const MeshOccluder cut = MeshOccluder::fromTriangles(v, t);
    CHECK(sphere.closed());
    CHECK(!cut.closed());  // (the copied corners are welded by position)
    // Direct sum (Van Oosterom & Strackee).
    auto direct = [](const MeshOccluder& m, const glm::dvec3& q) {
        double omega = 0.0;
        for (std::size_t k = 0; k < m.triangleCount(); ++k) {
            auto tr = m.triangle(k);
            const glm::dvec3 a = tr[0] - q, b = tr[1] - q, c = tr[2] - q;
            const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
            omega += 2.0 * std::atan2(glm::dot(a, glm::cross(b, c)),
                                      la * lb * lc + glm::dot(a, b) * lc + glm::dot(a, c) * lb + glm::dot(b, c) * la);
        }
        return omega / (4.0 * 3.14159265358979323846);
    };
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.6, 1.6);
    double worst = 0.0;
    for (int k = 0; k < 400; ++k) {
        const glm::dvec3 q(u(rng), u(rng), u(rng));
        if (std::abs(glm::length(q) - 1.0) < 0.02) continue;  // on the surface w jumps
        worst = std::max(worst, std::abs(cut.windingNumber(q) - direct(cut, q)));
        worst = std::max(worst, std::abs(sphere.windingNumber(q) - direct(sphere, q)));
    }
    CHECK(worst < 0.01);
}

TEST_CASE("inward-facing triangles give the same solid") {
    const MeshOccluder m = cubeMesh(glm::dvec3(0.2), glm::dvec3(0.6));
    std::vector<glm::dvec3> v;
    std::vector<std::array<std::uint32_t, 3>> t;
    for (std::size_t k = 0; k < m.triangleCount(); ++k) {
        auto tr = m.triangle(k);
        v.insert(v.end(), {tr[0], tr[2], tr[1]});  // reversed
        t.push_back({std::uint32_t(3 * k), std::uint32_t(3 * k + 1), std::uint32_t(3 * k + 2)});
    }
    const MeshOccluder flipped = MeshOccluder::fromTriangles(v, t);
    CHECK(flipped.windingNumber(glm::dvec3(0.4)) == doctest::Approx(1.0).epsilon(0.01));
    const Grid<3> g = unitGrid(25);
    CHECK(meshLevelSet(g, flipped, 1).values == meshLevelSet(g, m, 1).values);
}

TEST_CASE("meshes that enclose nothing are an error naming the mesh") {
    const Grid<3> g = unitGrid(33);
    // One triangle.
    const MeshOccluder tri = MeshOccluder::fromTriangles(
        {glm::dvec3(0.2, 0.2, 0.5), glm::dvec3(0.8, 0.3, 0.5), glm::dvec3(0.4, 0.8, 0.55)}, {{0, 1, 2}}, "tri");
    InputError e = inputErrorOf([&] { (void)meshLevelSet(g, tri); });
    CHECK(std::string(e.what()).find("encloses nothing") != std::string::npos);
    // An open plane across the whole domain (a ground sheet).
    MeshOccluder plane = MeshOccluder::fromTriangles({glm::dvec3(-1, -1, 0.4), glm::dvec3(2, -1, 0.4),
                                                      glm::dvec3(2, 2, 0.4), glm::dvec3(-1, 2, 0.4)},
                                                     {{0, 1, 2}, {0, 2, 3}});
    plane.source.file = "/data/ground.obj";
    e = inputErrorOf([&] { (void)meshLevelSet(g, plane); });
    CHECK(std::string(e.what()).find("/data/ground.obj") == 0);
    CHECK(std::string(e.what()).find("encloses nothing") != std::string::npos);
    // A closed mesh entirely outside the grid.
    const MeshOccluder far = cubeMesh(glm::dvec3(3.0), glm::dvec3(4.0));
    CHECK_THROWS_AS((void)meshLevelSet(g, far), InputError);
    // Through the occluder set too.
    Occluders<3> occ;
    occ.meshes.push_back(tri);
    CHECK_THROWS_AS((void)sampleLevelSet(g, occ), InputError);
}

TEST_CASE("minOnSegment: exact clearance when the segment misses, sign against the box") {
    const Box<3> box{glm::dvec3(0.3), glm::dvec3(0.6, 0.7, 0.5)};
    const MeshOccluder m = cubeMesh(box.min, box.max);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int crossed = 0, missed = 0;
    for (int k = 0; k < 600; ++k) {
        const glm::dvec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
        if (signedDistance<3>(box, a) < 0.0) continue;
        const double ref = primitiveMinOnSegment<3>(Primitive<3>(box), a, b);
        const double got = m.minOnSegment(a, b);
        if (ref > 1e-9) {
            ++missed;
            CHECK(got == doctest::Approx(ref).epsilon(1e-9).scale(1.0));
        } else if (ref < -1e-9) {
            ++crossed;
            CHECK(got < 0.0);
            CHECK(got >= ref - 1e-12);  // an upper bound of the true min
        }
    }
    CHECK(crossed > 50);
    CHECK(missed > 50);
}

TEST_CASE("mesh files: missing, empty, truncated, wrong format are InputErrors naming the file") {
    vantage::testing::TempDir dir("mesh_files");
    auto load = [](const std::string& f) {
        MeshOccluder::Source s;
        s.file = f;
        return loadMeshOccluder(s);
    };
    const std::string missing = (dir.path / "nope.obj").string();
    InputError e = inputErrorOf([&] { (void)load(missing); });
    CHECK(e.field == "file");
    CHECK(std::string(e.what()).find(missing) != std::string::npos);

    const auto empty = dir.path / "empty.obj";
    writeText(empty, "");
    e = inputErrorOf([&] { (void)load(empty.string()); });
    CHECK(std::string(e.what()).find(empty.string()) != std::string::npos);

    const auto cut = dir.path / "cut.obj";  // vertices only: the faces were cut off
    writeText(cut, "v 0 0 0\nv 1 0 0\nv 0 1");
    e = inputErrorOf([&] { (void)load(cut.string()); });
    CHECK(std::string(e.what()).find(cut.string()) != std::string::npos);

    const auto txt = dir.path / "cube.txt";
    writeText(txt, "v 0 0 0\n");
    e = inputErrorOf([&] { (void)load(txt.string()); });
    CHECK(std::string(e.what()).find(".obj, .ply, .stl or .off") != std::string::npos);

    MeshOccluder::Source bad;
    bad.file = kMeshes + "cube.obj";
    bad.scale = 0.0;
    CHECK(inputErrorOf([&] { (void)loadMeshOccluder(bad); }).field == "scale");
    CHECK(isMeshFile("City.OBJ"));
    CHECK(isMeshFile("a.stl"));
    CHECK(!isMeshFile("a.json"));
}

TEST_CASE("scene files: the mesh type, its placement, errors and the round trip") {
    vantage::testing::TempDir dir("mesh_scene");
    std::filesystem::copy_file(kMeshes + "cube.obj", dir.path / "cube.obj");
    const auto scenePath = dir.path / "scene.json";
    writeText(scenePath, R"({"dimension": 3, "resolution": 33, "observer": [0.1, 0.1, 0.9],
        "occluders": [{"type": "mesh", "file": "cube.obj", "scale": 0.4, "translate": [0.5, 0.3, 0.2],
                       "rotate": [0, 0, 90]}]})");
    const Scene s = loadScene(scenePath.string());
    REQUIRE(s.occluders3.meshes.size() == 1);
    const MeshOccluder& m = s.occluders3.meshes[0];
    CHECK(m.source.file == (dir.path / "cube.obj").lexically_normal().string());
    // Rotated 90 degrees about z: x' = -y, y' = x; then translated.
    CHECK(m.boundsMin().x == doctest::Approx(0.1));
    CHECK(m.boundsMax().x == doctest::Approx(0.5));
    CHECK(m.boundsMin().y == doctest::Approx(0.3));
    CHECK(m.boundsMax().y == doctest::Approx(0.7));
    CHECK(m.boundsMin().z == doctest::Approx(0.2));
    CHECK(m.boundsMax().z == doctest::Approx(0.6));
    CHECK(s.occluderCount() == 1);
    const Field<3> phi = sampleLevelSet(s.grid<3>(), s.occluders3);
    CHECK(phi.sample(glm::dvec3(0.3, 0.5, 0.4)) < 0.0);
    // Round trip.
    const Scene back = parseScene(sceneToJson(s), (dir.path / "back.json").string());
    REQUIRE(back.occluders3.meshes.size() == 1);
    CHECK(back.occluders3.meshes[0].source.file == m.source.file);
    CHECK(back.occluders3.meshes[0].boundsMin() == m.boundsMin());
    CHECK(sceneToJson(back) == sceneToJson(s));

    auto err = [&](const std::string& text) {
        writeText(scenePath, text);
        return std::string(inputErrorOf([&] { (void)loadScene(scenePath.string()); }).what());
    };
    std::string msg = err(R"({"dimension": 3, "observer": [0.1, 0.1, 0.9],
        "occluders": [{"type": "mesh", "file": "missing.obj"}]})");
    CHECK(msg.find("scene.json: occluders[0].file") != std::string::npos);
    CHECK(msg.find("missing.obj") != std::string::npos);
    msg = err(R"({"dimension": 3, "observer": [0.1, 0.1, 0.9],
        "occluders": [{"type": "mesh", "file": "cube.obj", "colour": 1}]})");
    CHECK(msg.find("colour") != std::string::npos);
    msg = err(R"({"dimension": 3, "observer": [0.1, 0.1, 0.9],
        "occluders": [{"type": "mesh", "file": "cube.obj", "scale": -2}]})");
    CHECK(msg.find("occluders[0].scale") != std::string::npos);
    msg = err(R"({"dimension": 2, "observer": [0.1, 0.1],
        "occluders": [{"type": "mesh", "file": "cube.obj"}]})");
    CHECK(msg.find("mesh occluders are 3D") != std::string::npos);
}

TEST_CASE("scene files with meshes and no domain: the domain fits the meshes as meshScene does") {
    vantage::testing::TempDir dir("mesh_domain");
    // A box of 4 x 2 x 1 in the file, 0.4 x 0.2 x 0.1 once placed: the three axes differ.
    writeText(dir.path / "slab.obj",
              "v 0 0 0\nv 4 0 0\nv 4 2 0\nv 0 2 0\nv 0 0 1\nv 4 0 1\nv 4 2 1\nv 0 2 1\n"
              "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
    const auto scenePath = dir.path / "scene.json";
    auto load = [&](const std::string& extra) {
        writeText(scenePath, R"({"dimension": 3, )" + extra + R"("observer": [0.0, 0.1, 0.05],
            "occluders": [{"type": "mesh", "file": "slab.obj", "scale": 0.1, "translate": [0.2, 0.0, 0.0]}]})");
        return loadScene(scenePath.string());
    };
    const Scene dropped = meshScene((dir.path / "slab.obj").string());  // the viewer's rule, unscaled
    const Scene s = load("");
    // The bounding box [0.2, 0.6] x [0, 0.2] x [0, 0.1] grown by 15 % of 0.4 on every side.
    CHECK(s.domainMin.x == doctest::Approx(0.14));
    CHECK(s.domainMin.y == doctest::Approx(-0.06));
    CHECK(s.domainMin.z == doctest::Approx(-0.06));
    CHECK(s.resolution.x == 129);
    const Grid<3> g = s.grid<3>();
    CHECK(g.spacing.x == doctest::Approx(0.52 / 128.0));
    CHECK(g.spacing.y == doctest::Approx(g.spacing.x));  // cubic cells
    CHECK(g.spacing.z == doctest::Approx(g.spacing.x));
    CHECK(s.domainMax.y >= 0.26 - 1e-12);
    CHECK(s.domainMax.z >= 0.16 - 1e-12);
    CHECK(s.domainMax.y < 0.26 + g.spacing.x);
    // The same rule as a dropped mesh: the same grid, scaled by 0.1 and moved.
    CHECK(s.resolution == dropped.resolution);
    for (int a = 0; a < 3; ++a) {
        CHECK(s.domainMin[a] == doctest::Approx(0.1 * dropped.domainMin[a] + (a == 0 ? 0.2 : 0.0)));
        CHECK(s.domainMax[a] == doctest::Approx(0.1 * dropped.domainMax[a] + (a == 0 ? 0.2 : 0.0)));
    }
    // "resolution": N along the longest axis; an array is kept; a given domain is unchanged.
    const Scene n33 = load(R"("resolution": 33, )");
    CHECK(n33.resolution.x == 33);
    CHECK(n33.grid<3>().spacing.z == doctest::Approx(0.52 / 32.0));
    const Scene arr = load(R"("resolution": [20, 10, 8], )");
    CHECK(arr.resolution == glm::ivec3(20, 10, 8));
    CHECK(arr.domainMax.x == doctest::Approx(0.66));
    CHECK(arr.domainMax.z == doctest::Approx(0.16));
    const Scene given = load(R"("domain": {"min": [0, 0, 0], "max": [1, 1, 1]}, "resolution": 17, )");
    CHECK(given.domainMin == glm::dvec3(0.0));
    CHECK(given.domainMax == glm::dvec3(1.0));
    CHECK(given.resolution == glm::ivec3(17));
    // The fitted grid holds the mesh's solid: phi < 0 at its centre and > 0 at the domain's corner.
    const Field<3> phi = sampleLevelSet(g, s.occluders3);
    CHECK(phi.sample(glm::dvec3(0.4, 0.1, 0.05)) < 0.0);
    CHECK(phi.sample(s.domainMin) > 0.0);
}
