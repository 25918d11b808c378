// Tests of engine/multi_observer.h: the count of observers seeing each node, against single
// solves (exactly) and against exact and analytic visibility of spheres (away from the shadow
// boundaries, where a grid solve may differ by its O(h) error).
#include "engine/error.h"
#include "engine/io/scene.h"
#include "engine/level_set.h"
#include "engine/multi_observer.h"
#include "engine/pipeline.h"
#include "engine/visibility.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace vantage;

namespace {

Occluders<3> twoSpheres() {
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{{0.5, 0.5, 0.5}, 0.14});
    occ.primitives.push_back(Ball<3>{{0.3, 0.25, 0.6}, 0.08});
    return occ;
}

Grid3 unitGrid(int n) { return Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(n)); }

// Distance from c to the segment [a, b].
double segmentDistance(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
    const glm::dvec3 d = b - a;
    const double len2 = glm::dot(d, d);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(c - a, d) / len2, 0.0, 1.0) : 0.0;
    return glm::length(a + t * d - c);
}

}  // namespace

TEST_CASE("multi-observer: the count is the sum of the single solves' visible sets, node by node") {
    const Grid3 g = unitGrid(41);
    const Field3 phi = sampleLevelSet(g, twoSpheres());
    const std::vector<glm::dvec3> obs{{0.1, 0.5, 0.5}, {0.9, 0.55, 0.45}, {0.5, 0.9, 0.2}};
    for (VisibilityMethod m : {VisibilityMethod::Sweep, VisibilityMethod::Pde}) {
        CAPTURE(methodName(m));
        std::vector<int> sum(g.count(), 0);
        for (const auto& o : obs) {
            const Field3 psi = computeVisibility(phi, o, SweepOptions{m, 2});
            for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += psi[i] >= 0.0f ? 1 : 0;
        }
        MultiObserverSolver<3> solver(SweepOptions{m, 2});
        const Field3& count = solver.solve(phi, obs);
        REQUIRE(count.values.size() == g.count());
        std::size_t all = 0, any = 0, mismatches = 0;
        for (std::size_t i = 0; i < sum.size(); ++i) {
            mismatches += count[i] == float(sum[i]) ? 0u : 1u;
            all += sum[i] == 3 ? 1u : 0u;
            any += sum[i] > 0 ? 1u : 0u;
        }
        CHECK(mismatches == 0);
        const MultiObserverStats& s = solver.stats();
        CHECK(s.observers == 3);
        CHECK(s.nodesAll == all);
        CHECK(s.nodesAny == any);
        CHECK(s.fractionAll == doctest::Approx(double(all) / double(g.count())));
        CHECK(s.fractionNone == doctest::Approx(1.0 - double(any) / double(g.count())));
        CHECK(s.observerMs.size() == 3);
        CHECK(all < any);  // three observers around the spheres: the intersection is smaller
        // Reused buffers: a second solve with the observers in another order gives the same count.
        const std::vector<glm::dvec3> reversed(obs.rbegin(), obs.rend());
        const std::vector<float> first = count.values;
        const Field3& again = solver.solve(phi, reversed);
        CHECK(again.values == first);
        // The first observer's psi given (the viewer's frame has it): the same count, one sweep fewer.
        const Field3 psi0 = computeVisibility(phi, obs[0], SweepOptions{m, 2});
        const Field3& given = solver.solve(phi, obs, &psi0);
        CHECK(given.values == first);
    }
}

TEST_CASE("multi-observer: one observer is the single solve (count 1 exactly where psi >= 0), 2D and 3D") {
    const Grid3 g = unitGrid(33);
    const Field3 phi = sampleLevelSet(g, twoSpheres());
    const glm::dvec3 o(0.12, 0.4, 0.55);
    const Field3 psi = computeVisibility(phi, o);
    const Field3 count = computeObserverCount<3>(phi, {o});
    std::size_t bad = 0;
    for (std::size_t i = 0; i < psi.values.size(); ++i) bad += count[i] == (psi[i] >= 0.0f ? 1.0f : 0.0f) ? 0u : 1u;
    CHECK(bad == 0);
    const MultiObserverStats s = countStats<3>(count, 1);
    CHECK(s.fractionAll == doctest::Approx(1.0 - hiddenFraction<3>(psi)));
    CHECK(s.fractionAll == s.fractionAny);

    Occluders<2> occ2;
    occ2.primitives.push_back(Ball<2>{{0.5, 0.5}, 0.2});
    const Grid2 g2 = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(65));
    const Field2 phi2 = sampleLevelSet(g2, occ2);
    const Field2 psi2 = computeVisibility(phi2, glm::dvec2(0.1, 0.3));
    const Field2 count2 = computeObserverCount<2>(phi2, {glm::dvec2(0.1, 0.3)});
    bad = 0;
    for (std::size_t i = 0; i < psi2.values.size(); ++i) bad += count2[i] == (psi2[i] >= 0.0f ? 1.0f : 0.0f) ? 0u : 1u;
    CHECK(bad == 0);
}

TEST_CASE("multi-observer: two observers on either side of a sphere, all and any against exact visibility") {
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{{0.5, 0.5, 0.5}, 0.15});
    const Grid3 g = unitGrid(49);
    const double h = g.minSpacing();
    const Field3 phi = sampleLevelSet(g, occ);
    const glm::dvec3 a(0.13, 0.5, 0.5), b(0.87, 0.5, 0.5);
    const Field3 exactA = exactVisibility(g, occ, a, 2), exactB = exactVisibility(g, occ, b, 2);
    MultiObserverSolver<3> solver;
    const Field3& count = solver.solve(phi, {a, b});
    std::size_t checked = 0, wrong = 0, all = 0, one = 0;
    for (std::size_t i = 0; i < count.values.size(); ++i) {
        // Away from either shadow boundary (and the sphere itself): the sign of each exact psi is
        // unambiguous at the grid's resolution.
        if (std::abs(exactA[i]) < 3 * h || std::abs(exactB[i]) < 3 * h) continue;
        ++checked;
        const bool va = exactA[i] >= 0, vb = exactB[i] >= 0;
        const bool isAll = seenByAll(count[i], 2), isAny = seenByAny(count[i]);
        wrong += (isAll != (va && vb) || isAny != (va || vb)) ? 1u : 0u;
        all += va && vb ? 1u : 0u;
        one += va != vb ? 1u : 0u;
    }
    CHECK(checked > count.values.size() / 3);
    CHECK(wrong == 0);
    CHECK(all > 0);
    CHECK(one > 0);
    // Seen by none: the thin ring around the sphere's equator (x = 0.5) behind the tangent
    // points of both observers. Its mutual shadow is shallower than 3 h, so it is checked the
    // other way: there are such nodes, and each is (within the grid's error) hidden from both.
    std::size_t byNone = 0, notHidden = 0;
    for (std::size_t i = 0; i < count.values.size(); ++i) {
        if (seenByAny(count[i]) || phi[i] < 0.0f) continue;
        ++byNone;
        notHidden += exactA[i] > 2 * h || exactB[i] > 2 * h ? 1u : 0u;
        const glm::dvec3 x = g.node(g.coord(i));
        notHidden += std::abs(x.x - 0.5) > 0.1 ? 1u : 0u;  // the ring lies near the equator's plane
    }
    CHECK(byNone > 0);
    CHECK(notHidden == 0);
}

TEST_CASE("multi-observer: the region seen by none behind two spheres, against the analytic shadows") {
    // Two observers, two spheres: x is hidden from o when the segment [o, x] meets a ball,
    // i.e. its distance to a centre is below that radius (closed form).
    Occluders<3> occ = twoSpheres();
    const Grid3 g = unitGrid(65);
    const double h = g.minSpacing();
    const Field3 phi = sampleLevelSet(g, occ);
    // Near the big sphere (0.16 from its surface): their shadows overlap, deep enough to be
    // resolved, behind it in the corner x, y > 0.5.
    const std::vector<glm::dvec3> obs{{0.2, 0.5, 0.5}, {0.5, 0.2, 0.5}};
    const double sphereMargin = 2.0 * h, coneMargin = 1.5 * h;
    MultiObserverSolver<3> solver;
    const Field3& count = solver.solve(phi, obs);
    std::size_t checked = 0, wrong = 0, none = 0, all = 0;
    for (int k = 0; k < g.n.z; ++k)
        for (int j = 0; j < g.n.y; ++j)
            for (int i = 0; i < g.n.x; ++i) {
                const glm::ivec3 node(i, j, k);
                const glm::dvec3 x = g.node(node);
                // Margins from every ball and every shadow cone: the class is unambiguous.
                bool clear = true;
                int hiddenFrom = 0;
                for (const auto& o : obs) {
                    bool hidden = false;
                    for (const auto& p : occ.primitives) {
                        const Ball<3>& ball = std::get<Ball<3>>(p);
                        if (glm::length(x - ball.center) < ball.radius + sphereMargin) clear = false;
                        const double d = segmentDistance(o, x, ball.center);
                        if (std::abs(d - ball.radius) < coneMargin) clear = false;
                        hidden = hidden || d < ball.radius;
                    }
                    hiddenFrom += hidden ? 1 : 0;
                }
                if (!clear) continue;
                ++checked;
                const float c = count.at(node);
                const bool byNone = !seenByAny(c), byAll = seenByAll(c, obs.size());
                wrong += (byNone != (hiddenFrom == 2) || byAll != (hiddenFrom == 0)) ? 1u : 0u;
                none += hiddenFrom == 2 ? 1u : 0u;
                all += hiddenFrom == 0 ? 1u : 0u;
            }
    CHECK(checked > g.count() / 2);
    CHECK(wrong == 0);
    CHECK(none > 20);  // the shadows overlap behind the big sphere (the corner x, y > 0.5)
    CHECK(all > 0);
    const MultiObserverStats& s = solver.stats();
    CHECK(s.fractionNone > 0.0);
    CHECK(s.fractionAll + s.fractionNone <= 1.0);
}

TEST_CASE("multi-observer: bad observers are refused before any sweep, naming the observer") {
    const Grid3 g = unitGrid(17);
    const Field3 phi = sampleLevelSet(g, twoSpheres());
    MultiObserverSolver<3> solver;
    CHECK_THROWS_AS(solver.solve(phi, {}), InputError);
    try {
        solver.solve(phi, {{0.1, 0.1, 0.1}, {0.5, 0.5, 0.5}});  // the second one inside the big sphere
        FAIL("no error");
    } catch (const InputError& e) {
        const std::string what = e.what();
        CHECK(what.find("observer 2 of 2") != std::string::npos);
        CHECK(what.find("inside an occluder") != std::string::npos);
        CHECK(e.field == "observers");
    }
    CHECK_THROWS_AS(solver.solve(phi, {{0.1, 0.1, 0.1}, {1.5, 0.5, 0.5}}), InputError);
    CHECK(solver.count().values.empty());  // nothing solved
}

TEST_CASE("multi-observer: the frame pipeline counts its observer and the others (K observers, K sweeps)") {
    const Scene scene = parseScene(R"({
      "dimension": 3, "domain": {"min": [0, 0, 0], "max": [1, 1, 1]}, "resolution": 33,
      "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.15}],
      "observer": [0.1, 0.5, 0.5]
    })",
                                   "sphere.json");
    const SceneModel model = buildSceneModel(scene);
    FramePipeline pipeline;
    FrameRequest request;
    request.shadowBoundary = false;
    FrameResult single = pipeline.run(model, scene.observer, request);
    CHECK(single.observers == 1);
    CHECK(single.seenCount3.values.empty());

    request.otherObservers = {{0.9, 0.5, 0.5}, {0.5, 0.9, 0.8}};
    FrameResult multi = pipeline.run(model, scene.observer, request);
    CHECK(multi.observers == 3);
    const Field3 expected =
        computeObserverCount<3>(model.phi3, {scene.observer, request.otherObservers[0], request.otherObservers[1]});
    CHECK(multi.seenCount3.values == expected.values);
    CHECK(multi.psi3.values == single.psi3.values);  // the frame's psi is still its own observer's
    CHECK(multi.multi.fractionAll == doctest::Approx(countStats<3>(expected, 3).fractionAll));
    CHECK(multi.multi.observerMs.size() == 3);
    CHECK(multi.timings.observersMs > 0.0);

    // A bad other observer: refused before anything changes, named by its place.
    request.otherObservers = {{0.5, 0.5, 0.5}};
    try {
        pipeline.run(model, scene.observer, request, multi);
        FAIL("no error");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("observer 2 of 2") != std::string::npos);
    }
    CHECK(multi.observers == 3);  // unchanged

    // 2D as well.
    const Scene s2 = parseScene(R"({"dimension": 2, "resolution": 65,
      "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.2}], "observer": [0.1, 0.5]})",
                                "circle.json");
    const SceneModel m2 = buildSceneModel(s2);
    FrameRequest r2;
    r2.otherObservers = {{0.9, 0.5, 0.0}};
    const FrameResult f2 = pipeline.run(m2, s2.observer, r2);
    CHECK(f2.seenCount2.values ==
          computeObserverCount<2>(m2.phi2, {glm::dvec2(s2.observer), glm::dvec2(0.9, 0.5)}).values);
    CHECK(f2.seenCount3.values.empty());
}
