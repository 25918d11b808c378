// Tests of engine/pipeline.h: the per-frame pipeline reproduces the engine's psi (eq. 2.2) bit
// for bit, meshes the shadow boundary in free space on the tangent cone behind an occluder,
// meshes it on the display subgrid, extracts 2D contours, and rejects bad observers and requests with InputError.
#include "engine/pipeline.h"

#include "engine/error.h"
#include "engine/io/scene.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using namespace vantage;

namespace {

const char* kSphereScene = R"({
  "dimension": 3,
  "domain": {"min": [0, 0, 0], "max": [1, 1, 1]},
  "resolution": 49,
  "occluders": [{"type": "sphere", "center": [0.55, 0.5, 0.5], "radius": 0.15}],
  "observer": [0.12, 0.47, 0.53]
})";

const char* kCircleScene = R"({
  "dimension": 2,
  "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.5, 0.52], "radius": 0.12}],
  "observer": [0.15, 0.45]
})";

glm::dvec3 vertex(const MeshBuffers& m, std::size_t v) {
    return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}

}  // namespace

TEST_CASE("buildSceneModel samples phi and meshes the occluders") {
    const Scene s = parseScene(kSphereScene, "sphere.json");
    const SceneModel m = buildSceneModel(s);
    CHECK(m.dimension == 3);
    REQUIRE(m.phi3.grid.n == glm::ivec3(49));
    CHECK(m.phi3.values == sampleLevelSet(s.grid<3>(), s.occluders<3>()).values);
    REQUIRE(m.occluderMesh.triangleCount() > 100);
    const TriMesh om = toOpenMesh(m.occluderMesh);
    CHECK(om.n_faces() == m.occluderMesh.triangleCount());
    std::size_t boundary = 0;
    for (auto he : om.halfedges()) boundary += om.is_boundary(he);
    CHECK(boundary == 0);
    for (std::size_t v = 0; v < m.occluderMesh.vertexCount(); ++v)
        CHECK(std::abs(glm::length(vertex(m.occluderMesh, v) - glm::dvec3(0.55, 0.5, 0.5)) - 0.15) <= 0.5 / 48);
    CHECK(m.buildMs >= 0.0);

    const SceneModel m2 = buildSceneModel(parseScene(kCircleScene, "circle.json"));
    CHECK(m2.dimension == 2);
    REQUIRE(m2.occluderOutline.lines.size() == 1);
    CHECK(isClosed(m2.occluderOutline.lines[0]));

    Scene bad = s;
    bad.dimension = 4;
    CHECK_THROWS_AS(buildSceneModel(bad), InputError);
}

TEST_CASE("3D frame: psi equals computeVisibility bit for bit, the shadow surface lies on the tangent cone in free space") {
    const Scene s = parseScene(kSphereScene, "sphere.json");
    const SceneModel model = buildSceneModel(s);
    FramePipeline pipeline;
    const glm::dvec3 c(0.55, 0.5, 0.5);
    const double r = 0.15, h = 1.0 / 48;

    for (glm::dvec3 obs : {s.observer, glm::dvec3(0.9, 0.2, 0.6), glm::dvec3(0.5, 0.5, 0.05)}) {
        INFO("observer (" << obs.x << ", " << obs.y << ", " << obs.z << ")");
        const FrameResult res = pipeline.run(model, obs, FrameRequest{});
        const Field3 ref = computeVisibility(model.phi3, obs);
        CHECK(res.dimension == 3);
        CHECK(res.observer == obs);
        REQUIRE(res.psi3.grid.n == ref.grid.n);
        CHECK(res.psi3.values == ref.values);  // bit for bit
        CHECK(res.hiddenFraction == hiddenFraction(ref));
        CHECK(res.hiddenFraction > 0.0);

        // Shadow boundary {psi = 0} in free space: non-empty, every vertex has phi > 0, and it is
        // the cone of rays from the observer tangent to the sphere, beyond the tangent circle.
        const MeshBuffers& sh = res.shadowBoundary;
        REQUIRE(sh.triangleCount() > 50);
        const glm::dvec3 axis = glm::normalize(c - obs);
        const double L = glm::length(c - obs), alpha = std::asin(r / L);
        double worstCone = 0;
        for (std::size_t v = 0; v < sh.vertexCount(); ++v) {
            const glm::dvec3 p = vertex(sh, v);
            CHECK(model.phi3.sample(p) > 0.0);
            const glm::dvec3 d = p - obs;
            const double theta = std::acos(std::clamp(glm::dot(glm::normalize(d), axis), -1.0, 1.0));
            worstCone = std::max(worstCone, glm::length(d) * std::sin(std::abs(theta - alpha)));
            CHECK(glm::dot(d, axis) > L * std::cos(alpha) * std::cos(alpha) - h);  // behind the sphere
        }
        CHECK(worstCone < 1.0 * h);  // measured 0.3-0.4 h
        MESSAGE("shadow surface: " << sh.triangleCount() << " triangles, max distance to the cone "
                                   << worstCone / h << " h");

        CHECK(res.timings.solveMs >= 0.0);
        CHECK(res.timings.meshingMs >= 0.0);
        CHECK(res.timings.contoursMs >= 0.0);
        CHECK(res.timings.engineMs() ==
              doctest::Approx(res.timings.solveMs + res.timings.meshingMs + res.timings.contoursMs));
    }
}

TEST_CASE("3D frame: request options (PDE method, no shadow boundary)") {
    const SceneModel model = buildSceneModel(parseScene(kSphereScene, "sphere.json"));
    FramePipeline pipeline;
    FrameRequest req;
    req.method = VisibilityMethod::Pde;
    req.shadowBoundary = false;
    req.threads = 1;
    const glm::dvec3 obs = model.scene.observer;
    const FrameResult res = pipeline.run(model, obs, req);
    const Field3 ref = computeVisibility(model.phi3, obs, SweepOptions{VisibilityMethod::Pde, 1});
    CHECK(res.psi3.values == ref.values);
    CHECK(res.shadowBoundary.triangleCount() == 0);
}

TEST_CASE("display subgrid: stride choice, subsampling, and the shadow boundary meshed on it") {
    // Every s-th node, s the smallest with <= kDisplayMeshMaxNodes nodes.
    CHECK(displayStrideFor(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {33, 33, 33})) == 1);
    CHECK(displayStrideFor(Grid3::fromDomain({0, 0, 0}, {1, 1, 0.5}, {97, 97, 49})) == 2);
    CHECK(displayStrideFor(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {129, 129, 129})) == 3);
    const Grid3 g = Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {21, 21, 21});
    Field3 phi(g);
    for (std::size_t i = 0; i < phi.values.size(); ++i) phi.values[i] = float(i);
    Field3 coarse;
    subsampleField(phi, 2, coarse);
    CHECK(coarse.grid.n == glm::ivec3(11, 11, 11));
    CHECK(coarse.grid.spacing.x == doctest::Approx(0.1));
    CHECK(coarse.at({3, 4, 5}) == phi.at({6, 8, 10}));

    // A 97^3 sphere scene: the model carries the stride and a coarse occluder mesh; the shadow
    // boundary on the stride-s subgrid still lies on the tangent cone (within s cells), with
    // about s^2 times fewer triangles than on the full grid.
    Scene s = parseScene(kSphereScene, "sphere.json");
    s.resolution = glm::ivec3(97);
    const SceneModel model = buildSceneModel(s);
    REQUIRE(model.displayStride == 2);
    CHECK(model.coarseOccluderMesh.triangleCount() > 0);
    CHECK(model.coarseOccluderMesh.triangleCount() * 3 < model.occluderMesh.triangleCount());
    FramePipeline pipeline;
    FrameRequest full;
    full.shadowStride = 1;
    const FrameResult fine = pipeline.run(model, s.observer, full);
    const FrameResult disp = pipeline.run(model, s.observer, FrameRequest{});
    CHECK(disp.psi3.values == fine.psi3.values);
    REQUIRE(disp.shadowBoundary.triangleCount() > 50);
    CHECK(disp.shadowBoundary.triangleCount() * 2 < fine.shadowBoundary.triangleCount());
    const glm::dvec3 c(0.55, 0.5, 0.5), obs = s.observer;
    const double r = 0.15, h = 1.0 / 96;
    const glm::dvec3 axis = glm::normalize(c - obs);
    const double alpha = std::asin(r / glm::length(c - obs));
    double worst = 0;
    for (std::size_t v = 0; v < disp.shadowBoundary.vertexCount(); ++v) {
        const glm::dvec3 d = vertex(disp.shadowBoundary, v) - obs;
        const double theta = std::acos(std::clamp(glm::dot(glm::normalize(d), axis), -1.0, 1.0));
        worst = std::max(worst, glm::length(d) * std::sin(std::abs(theta - alpha)));
    }
    CHECK(worst < 2.0 * h * model.displayStride);
    FrameRequest bad;
    bad.shadowStride = -1;
    CHECK_THROWS_AS(pipeline.run(model, s.observer, bad), InputError);
}

TEST_CASE("2D frame: psi bit for bit, contours on the circle or on the two tangent rays") {
    const Scene s = parseScene(kCircleScene, "circle.json");
    const SceneModel model = buildSceneModel(s);
    FramePipeline pipeline;
    const glm::dvec2 c(0.5, 0.52), o(0.15, 0.45);
    const double r = 0.12, h = 1.0 / 128;
    const FrameResult res = pipeline.run(model, glm::dvec3(o, 0.0), FrameRequest{});
    const Field2 ref = computeVisibility(model.phi2, o);
    CHECK(res.dimension == 2);
    CHECK(res.psi2.values == ref.values);
    CHECK(res.psi3.values.empty());
    CHECK(res.hiddenFraction == hiddenFraction(ref));
    REQUIRE_FALSE(res.visibleContours.lines.empty());

    // Tangent rays from o: directions at +-alpha from the axis.
    const glm::dvec2 axis = glm::normalize(c - o);
    const double L = glm::length(c - o), alpha = std::asin(r / L);
    auto rot = [](glm::dvec2 v, double a) {
        return glm::dvec2(v.x * std::cos(a) - v.y * std::sin(a), v.x * std::sin(a) + v.y * std::cos(a));
    };
    const glm::dvec2 t1 = rot(axis, alpha), t2 = rot(axis, -alpha);
    auto lineDist = [&](glm::dvec2 p, glm::dvec2 dir) {
        glm::dvec2 d = p - o;
        return std::abs(d.x * dir.y - d.y * dir.x);
    };
    std::size_t onCircle = 0, onRays = 0, elsewhere = 0;
    for (const auto& line : res.visibleContours.lines)
        for (glm::dvec2 p : line) {
            if (std::abs(glm::length(p - c) - r) <= h) ++onCircle;
            else if (std::min(lineDist(p, t1), lineDist(p, t2)) <= 2 * h && glm::dot(p - o, axis) > 0) ++onRays;
            else ++elsewhere;
        }
    CHECK(onCircle > 10);
    CHECK(onRays > 50);
    CHECK(elsewhere == 0);
    CHECK(res.timings.contoursMs >= 0.0);
    CHECK(res.timings.meshingMs == 0.0);
}

TEST_CASE("frames: bad observers and requests throw InputError and leave the output alone") {
    const SceneModel model = buildSceneModel(parseScene(kSphereScene, "sphere.json"));
    FramePipeline pipeline;
    FrameResult out;
    pipeline.run(model, model.scene.observer, FrameRequest{}, out);
    const std::vector<float> before = out.psi3.values;
    const std::size_t tris = out.shadowBoundary.triangleCount();

    CHECK_THROWS_AS(pipeline.run(model, glm::dvec3(0.55, 0.5, 0.5), FrameRequest{}, out), InputError);  // inside the sphere
    CHECK_THROWS_AS(pipeline.run(model, glm::dvec3(1.5, 0.5, 0.5), FrameRequest{}, out), InputError);   // outside the domain
    CHECK_THROWS_AS(pipeline.run(model, glm::dvec3(NAN, 0.5, 0.5), FrameRequest{}, out), InputError);
    FrameRequest exact;
    exact.method = VisibilityMethod::Exact;
    CHECK_THROWS_AS(pipeline.run(model, model.scene.observer, exact, out), InputError);
    FrameRequest badStride;
    badStride.shadowStride = -2;
    CHECK_THROWS_AS(pipeline.run(model, model.scene.observer, badStride, out), InputError);
    CHECK(out.psi3.values == before);
    CHECK(out.shadowBoundary.triangleCount() == tris);

    // The pipeline still works after the errors, and switches between 2D and 3D scenes.
    const SceneModel flat = buildSceneModel(parseScene(kCircleScene, "circle.json"));
    pipeline.run(flat, glm::dvec3(0.15, 0.45, 0.0), FrameRequest{}, out);
    CHECK(out.dimension == 2);
    CHECK(out.psi3.values.empty());
    CHECK(out.shadowBoundary.triangleCount() == 0);
    pipeline.run(model, model.scene.observer, FrameRequest{}, out);
    CHECK(out.psi3.values == before);
    CHECK(out.shadowBoundary.triangleCount() == tris);
}
