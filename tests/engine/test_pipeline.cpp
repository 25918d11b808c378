// Tests of engine/pipeline.h: the per-frame pipeline reproduces the engine's psi (eq. 2.2) bit
// for bit, meshes the shadow boundary in free space on the tangent cone behind an occluder,
// meshes it on the display subgrid, extracts 2D contours, and rejects bad observers and requests with InputError.
#include "engine/pipeline.h"

#include "engine/bending_rays.h"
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

// ---- advection (FrameRequest::advect, engine/tracking.h) ------------------------------------

namespace {

bool sameContours(const Contours2& a, const Contours2& b) {
    auto same = [](const std::vector<ContourPoint2>& x, const std::vector<ContourPoint2>& y) {
        if (x.size() != y.size()) return false;
        for (std::size_t i = 0; i < x.size(); ++i)
            if (x[i].point != y[i].point || x[i].visible != y[i].visible) return false;
        return true;
    };
    return same(a.horizons, b.horizons) && same(a.terminators, b.terminators);
}
bool sameContours(const Contours3& a, const Contours3& b) {
    auto same = [](const std::vector<ContourCurve3>& x, const std::vector<ContourCurve3>& y) {
        if (x.size() != y.size()) return false;
        for (std::size_t i = 0; i < x.size(); ++i)
            if (x[i].points != y[i].points || x[i].visible != y[i].visible || x[i].closed != y[i].closed) return false;
        return true;
    };
    return same(a.horizons, b.horizons) && same(a.terminators, b.terminators);
}

// The visible contours (the tracker may leave the hidden ones out: TrackOptions::visibleOnly).
template <class C>
C visiblePart(const C& c) {
    C out;
    for (const auto& x : c.horizons)
        if (x.visible) out.horizons.push_back(x);
    for (const auto& x : c.terminators)
        if (x.visible) out.terminators.push_back(x);
    return out;
}

template <class C>
double distanceCells(const C& advected, const C& fixed, double h) {
    const C a = visiblePart(advected), b = visiblePart(fixed);
    return std::max(contourDistance(a.horizons, b.horizons), contourDistance(a.terminators, b.terminators)) / h;
}

// One velocity per contour point, all finite; the largest speed.
double checkVelocities(const FrameResult& f) {
    double top = 0.0;
    auto finite = [&](const auto& v) {
        for (int a = 0; a < int(v.length()); ++a) CHECK(std::isfinite(v[a]));
        top = std::max(top, glm::length(v));
    };
    if (f.dimension == 2) {
        REQUIRE(f.velocities2.horizons.size() == f.contours2.horizons.size());
        REQUIRE(f.velocities2.terminators.size() == f.contours2.terminators.size());
        for (const auto& v : f.velocities2.horizons) finite(v);
        for (const auto& v : f.velocities2.terminators) finite(v);
    } else {
        REQUIRE(f.velocities3.horizons.size() == f.contours3.horizons.size());
        REQUIRE(f.velocities3.terminators.size() == f.contours3.terminators.size());
        for (std::size_t i = 0; i < f.contours3.horizons.size(); ++i) {
            REQUIRE(f.velocities3.horizons[i].size() == f.contours3.horizons[i].points.size());
            for (const auto& v : f.velocities3.horizons[i]) finite(v);
        }
        for (std::size_t i = 0; i < f.contours3.terminators.size(); ++i) {
            REQUIRE(f.velocities3.terminators[i].size() == f.contours3.terminators[i].points.size());
            for (const auto& v : f.velocities3.terminators[i]) finite(v);
        }
    }
    return top;
}

// Advected contours, the drift measured every frame (the tracker's static check), so that every
// frame is either within the tolerance of the static answer or re-seeded from it.
FrameRequest advectRequest(double t) {
    FrameRequest r;
    r.contours = true;
    r.advect = true;
    r.time = t;
    r.track.driftCheckEvery = 1;
    return r;
}

}  // namespace

TEST_CASE("advect 2D: a smooth path stays within the drift tolerance of the static contours, psi is one sweep") {
    // Two circles (paper Fig. 8: the near one's tangent rays land on the far one),
    // the observer moving half a cell per frame at 60 frames per unit time.
    Scene s = loadScene(std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/two_circles_2d.json");
    s.resolution = {129, 129, 1};
    const SceneModel model = buildSceneModel(s);
    const double h = model.phi2.grid.minSpacing();
    FramePipeline pipeline;
    ContourSolver<2> reference;
    const int frames = 30;
    double tolerance = FrameRequest{}.track.driftToleranceCells;
    double worst = 0.0, fastest = 0.0;
    for (int k = 0; k < frames; ++k) {
        const glm::dvec2 o = glm::dvec2(s.observer) + glm::dvec2(0.0, 0.5 * h * k);
        const FrameResult f = pipeline.run(model, glm::dvec3(o, 0.0), advectRequest(k / 60.0));
        INFO("frame " << k);
        REQUIRE(f.haveContours);
        REQUIRE(f.advected);
        CHECK(f.psi2.values == computeVisibility(model.phi2, o).values);  // the frame's one sweep of phi
        const Contours2& ref = reference.solve(model.phi2, o);
        REQUIRE_FALSE(visiblePart(ref).horizons.empty());
        REQUIRE_FALSE(visiblePart(ref).terminators.empty());
        const double d = distanceCells(f.contours2, ref, h);
        CHECK(d <= tolerance + 1e-9);
        worst = std::max(worst, d);
        fastest = std::max(fastest, checkVelocities(f));
        if (k == 0) {
            CHECK(f.track.reseeded);
            CHECK(f.reseedCause == "start");
            CHECK(sameContours(visiblePart(f.contours2), visiblePart(ref)));  // the seed is the static answer
            CHECK(f.timings.advectMs == 0.0);
        } else {
            CHECK_FALSE(f.track.reseeded);  // a smooth path: advected, never re-seeded
            CHECK(f.reseedCause.empty());
            CHECK(f.track.frame == k);
            CHECK(f.timings.advectMs > 0.0);
        }
        CHECK(f.reseedCount == 0);
        CHECK(f.timings.engineMs() == doctest::Approx(f.timings.solveMs + f.timings.contoursMs + f.timings.meshingMs +
                                                      f.timings.horizonsMs + f.timings.advectMs));
    }
    CHECK(fastest > 0.0);  // the observer moves: so do the horizons
    MESSAGE("2D advected contours: worst distance from the static ones " << worst << " cells over " << frames
                                                                         << " frames");
}

TEST_CASE("advect 3D: a smooth path, a jump re-seeds, time going back starts again, contours off stops") {
    Scene s = loadScene(std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/two_spheres.json");
    s.resolution = {49, 49, 49};
    const SceneModel model = buildSceneModel(s);
    const double h = model.phi3.grid.minSpacing();
    FramePipeline pipeline;
    ContourSolver<3> reference;
    const double tolerance = FrameRequest{}.track.driftToleranceCells;
    glm::dvec3 o = s.observer;
    double t = 0.0;
    int drifts = 0;
    for (int k = 0; k < 8; ++k) {
        o = s.observer + glm::dvec3(0.0, 0.5 * h * k, 0.0);
        t = k / 60.0;
        const FrameResult f = pipeline.run(model, o, advectRequest(t));
        INFO("frame " << k);
        REQUIRE(f.advected);
        CHECK(f.psi3.values == computeVisibility(model.phi3, o).values);
        const Contours3& ref = reference.solve(model.phi3, o, &model.occluderMesh);
        REQUIRE_FALSE(visiblePart(ref).horizons.empty());
        CHECK(distanceCells(f.contours3, ref, h) <= tolerance + 1e-9);
        checkVelocities(f);
        // Re-seeded at the start, and otherwise only when the drift exceeded the tolerance.
        if (k == 0) CHECK(f.reseedCause == "start");
        else if (f.track.reseeded) CHECK(f.reseedCause == "drift");
        drifts += f.track.reseeded && k > 0;
        CHECK(f.reseedCount == drifts);
        CHECK(f.shadowBoundary.triangleCount() > 50);  // the rest of the frame as without advection
    }
    MESSAGE("3D, 8 frames at half a cell: " << drifts << " re-seeds for drift");

    // A jump of 15 cells (more than jumpCells = 8): re-seeded from the static answer, cause "jump".
    o += glm::dvec3(0.0, 15 * h, 0.0);
    t += 1.0 / 60.0;
    FrameResult f = pipeline.run(model, o, advectRequest(t));
    CHECK(f.track.reseeded);
    CHECK(f.reseedCause == "jump");
    CHECK(f.reseedCount == drifts + 1);
    REQUIRE(f.haveLastReseed);
    CHECK(f.lastReseedCause == "jump");
    CHECK(f.lastReseed.frame == f.track.frame);
    CHECK(sameContours(visiblePart(f.contours3), visiblePart(reference.solve(model.phi3, o, &model.occluderMesh))));
    // ... and advected again from there.
    o += glm::dvec3(0.0, 0.5 * h, 0.0);
    t += 1.0 / 60.0;
    f = pipeline.run(model, o, advectRequest(t));
    CHECK((!f.track.reseeded || f.reseedCause == "drift"));
    if (!f.track.reseeded) {
        CHECK(f.reseedCount == drifts + 1);
        CHECK(f.lastReseedCause == "jump");
    }

    // The caller's emergence request (§3.6): re-seeded, cause "emergence".
    o += glm::dvec3(0.0, 0.5 * h, 0.0);
    t += 1.0 / 60.0;
    FrameRequest emerge = advectRequest(t);
    emerge.reseedEmergence = true;
    const int reseedsBefore = f.reseedCount;
    f = pipeline.run(model, o, emerge);
    CHECK(f.track.reseeded);
    CHECK(f.reseedCause == "emergence");
    CHECK(f.reseedCount == reseedsBefore + 1);
    CHECK(f.lastReseedCause == "emergence");

    // Time not after the previous frame's (a new path): started again, nothing re-seeded since.
    f = pipeline.run(model, o, advectRequest(0.0));
    CHECK(f.track.reseeded);
    CHECK(f.reseedCause == "start");
    CHECK(f.reseedCount == 0);
    CHECK_FALSE(f.haveLastReseed);

    // Contours off: no tracker, the frame as before; back on, it starts again.
    FrameRequest off = advectRequest(1.0);
    off.contours = false;
    f = pipeline.run(model, o, off);
    CHECK_FALSE(f.haveContours);
    CHECK_FALSE(f.advected);
    CHECK(f.contours3.horizons.empty());
    CHECK(f.velocities3.horizons.empty());
    CHECK(f.psi3.values == computeVisibility(model.phi3, o).values);
    f = pipeline.run(model, o, advectRequest(2.0));
    CHECK(f.advected);
    CHECK(f.reseedCause == "start");

    // Advect without contours is no advection; a bad observer throws and leaves the result alone.
    const std::vector<float> before = f.psi3.values;
    CHECK_THROWS_AS(pipeline.run(model, glm::dvec3(0.45, 0.5, 0.5), advectRequest(3.0), f), InputError);
    CHECK(f.psi3.values == before);
    CHECK(f.advected);
    FrameRequest nan = advectRequest(NAN);
    CHECK_THROWS_AS(pipeline.run(model, o, nan, f), InputError);
    // The tracker was not disturbed: the next frame advances.
    f = pipeline.run(model, o + glm::dvec3(0.0, 0.5 * h, 0.0), advectRequest(3.0));
    CHECK(f.reseedCause != "start");
    CHECK(f.reseedCause != "jump");
}

TEST_CASE("advect: the static overlay equals ContourSolver's answer, and its drift figure is theirs") {
    const SceneModel m3 = buildSceneModel(parseScene(kSphereScene, "sphere.json"));
    const SceneModel m2 = buildSceneModel(parseScene(kCircleScene, "circle.json"));
    for (const SceneModel* m : {&m2, &m3}) {
        const int dim = m->dimension;
        INFO("dimension " << dim);
        const double h = dim == 3 ? m->phi3.grid.minSpacing() : m->phi2.grid.minSpacing();
        FramePipeline pipeline;
        ContourSolver<2> ref2;
        ContourSolver<3> ref3;
        for (int k = 0; k < 5; ++k) {
            const glm::dvec3 o = m->scene.observer + glm::dvec3(0.0, 0.5 * h * k, 0.0);
            FrameRequest r = advectRequest(k / 60.0);
            r.staticOverlay = k % 2 == 0;  // on and off: the advection goes on regardless
            const FrameResult f = pipeline.run(*m, o, r);
            REQUIRE(f.advected);
            CHECK(f.haveStatic == r.staticOverlay);
            CHECK(f.track.reseeded == (k == 0));
            if (!r.staticOverlay) {
                CHECK(f.staticDriftCells == -1.0);
                CHECK(f.timings.staticMs == 0.0);
                continue;
            }
            CHECK(f.timings.staticMs > 0.0);
            if (dim == 3) {
                const Contours3& ref = ref3.solve(m->phi3, o, &m->occluderMesh);
                CHECK(sameContours(f.staticContours3, ref));
                CHECK(f.staticDriftCells == doctest::Approx(distanceCells(f.contours3, ref, h)));
            } else {
                const Contours2& ref = ref2.solve(m->phi2, glm::dvec2(o));
                CHECK(sameContours(f.staticContours2, ref));
                CHECK(f.staticDriftCells == doctest::Approx(distanceCells(f.contours2, ref, h)));
            }
            if (k == 0) CHECK(f.staticDriftCells == 0.0);  // the seed is the static answer
        }
    }
}

TEST_CASE("frame with bent rays: psi is the bending-ray sweep's, the straight-ray contours are off, several observers refused") {
    const Scene s = parseScene(R"({"dimension": 2, "resolution": 97, "observer": [0.15, 0.45],
        "rays": {"type": "arc", "curvature": 1.5, "toward": [0, -1]},
        "occluders": [{"type": "circle", "center": [0.5, 0.52], "radius": 0.12}]})", "arc.json");
    const SceneModel model = buildSceneModel(s);
    FramePipeline pipeline;
    const glm::dvec2 o(0.15, 0.45);
    FrameRequest req;
    req.contours = true;
    req.advect = true;
    const FrameResult res = pipeline.run(model, glm::dvec3(o, 0.0), req);
    const Field2 bent = computeBendingVisibility<2>(model.phi2, o, s.rays);
    const Field2 straight = computeVisibility(model.phi2, o);
    CHECK(res.psi2.values == bent.values);
    CHECK(res.psi2.values != straight.values);  // the arcs see other nodes than the straight rays
    CHECK_FALSE(res.haveContours);
    CHECK(res.contours2.horizons.empty());
    // A second frame reuses the solver (its cached curves) and gives the same answer.
    const FrameResult again = pipeline.run(model, glm::dvec3(o, 0.0), req);
    CHECK(again.psi2.values == bent.values);
    FrameRequest several;
    several.otherObservers.push_back(glm::dvec3(0.2, 0.8, 0.0));
    CHECK_THROWS_WITH_AS(pipeline.run(model, glm::dvec3(o, 0.0), several), doctest::Contains("straight rays"), InputError);
}
