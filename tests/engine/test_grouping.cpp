// Tests of engine/grouping.h, grouping by scale (paper §2.5, Fig. 7): a cluster of 30 small
// spheres becomes one occluder casting one shadow, an isolated small sphere vanishes, a large
// isolated one stays at its size; the components counted before and after; the closing / opening
// radii exact on analytic shapes; the scene key and the exact method's refusal.
#include "engine/grouping.h"

#include "engine/error.h"
#include "engine/io/scene.h"
#include "engine/level_set.h"
#include "engine/visibility.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace vantage;

namespace {

// 30 spheres of radius 0.018 on a jittered 5 x 3 x 2 lattice of pitch 0.05 (gaps of about 0.014)
// around (0.55, 0.5, 0.5), one isolated sphere of the same size at (0.55, 0.15, 0.2).
Occluders<3> clusterScene() {
    Occluders<3> occ;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> jitter(-0.004, 0.004);
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 2; ++k)
                occ.primitives.push_back(Ball<3>{glm::dvec3(0.45 + 0.05 * i + jitter(rng), 0.45 + 0.05 * j + jitter(rng),
                                                            0.475 + 0.05 * k + jitter(rng)),
                                                 0.018});
    occ.primitives.push_back(Ball<3>{glm::dvec3(0.55, 0.15, 0.2), 0.018});
    return occ;
}

}  // namespace

TEST_CASE("grouping: 30 small spheres merge into one occluder with one shadow, an isolated one vanishes") {
    const Grid3 g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(97));
    Occluders<3> occ = clusterScene();
    const glm::dvec3 observer(0.08, 0.5, 0.5);
    const float h = float(g.minSpacing());
    const Field3 before = sampleLevelSet(g, occ);
    const std::size_t componentsBefore = countComponents(before);
    // S = 0.03: the gaps (0.014 between neighbours, 0.025 from the lattice's voids to the spheres)
    // close; V = S: closed components thinner than 0.06 vanish (the isolated sphere: 0.036
    // across; the group's slab is 0.086 thick and stays).
    occ.grouping.scale = 0.03;
    occ.grouping.origin = observer;
    const Field3 after = sampleLevelSet(g, occ);
    const std::size_t componentsAfter = countComponents(after);
    MESSAGE("occluder components: " << componentsBefore << " before grouping, " << componentsAfter << " after");
    CHECK(componentsBefore == 31);
    CHECK(componentsAfter == 1);
    // The isolated sphere is gone: free space around its centre.
    CHECK(after.sample(glm::dvec3(0.55, 0.15, 0.2)) > 0.0);
    // The group's hull is covered: the gaps between the lattice spheres are inside.
    CHECK(after.sample(glm::dvec3(0.475, 0.475, 0.5)) < 0.0);
    CHECK(before.sample(glm::dvec3(0.475, 0.475, 0.5)) > 0.0);

    VisibilitySolver<3> solver({VisibilityMethod::Sweep, 2});
    const Field3 psiBefore = solver.solve(before, observer);
    const Field3 psiAfter = solver.solve(after, observer);
    const std::size_t shadowsBefore = countComponents(psiBefore), shadowsAfter = countComponents(psiAfter);
    MESSAGE("hidden-region components (occluder with its shadow): " << shadowsBefore << " before, " << shadowsAfter << " after");
    CHECK(shadowsAfter == 1);
    CHECK(shadowsBefore > 1);
    // One shadow, without the holes the gaps let through: behind the group (away from the isolated
    // sphere), what the spheres hid is hidden (the closing contains them), and more (the gaps).
    std::size_t hiddenBefore = 0, alsoAfter = 0, hiddenAfter = 0;
    for (std::size_t i = 0; i < g.count(); ++i) {
        const glm::dvec3 x = g.node(g.coord(i));
        if (x.y < 0.3) continue;
        hiddenAfter += psiAfter[i] < 0.0f;
        if (!(psiBefore[i] < -0.5f * h)) continue;  // off the shadow boundaries (redistancing: first order)
        ++hiddenBefore;
        alsoAfter += psiAfter[i] < 0.0f;
    }
    REQUIRE(hiddenBefore > 0);
    MESSAGE("behind the group: " << hiddenBefore << " nodes hidden by the 30 spheres (psi < -h/2), " << hiddenAfter
                                 << " by the group, " << 100.0 * double(alsoAfter) / double(hiddenBefore)
                                 << " % of the first also by the group");
    CHECK(double(alsoAfter) / double(hiddenBefore) >= 0.99);
    CHECK(hiddenAfter > hiddenBefore);
}

TEST_CASE("grouping: exact radii on balls (2D and 3D): closing by S, opening by V") {
    // A lone disc of radius r: its closing is itself; it stays when r > V, is gone when r < V.
    const Grid2 g = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(257));
    const double h = g.minSpacing();
    for (double r : {0.05, 0.15}) {
        Occluders<2> occ;
        occ.primitives.push_back(Ball<2>{glm::dvec2(0.5, 0.5), r});
        occ.grouping.scale = 0.1;
        const Field2 phi = sampleLevelSet(g, occ);
        if (r < 0.1) {
            CHECK(countComponents(phi) == 0);
        } else {
            // The zero crossing along the x axis at r (within the redistancing's first-order error).
            double lo = 0.5, hi = 0.5 + 2.0 * r;
            for (int it = 0; it < 40; ++it) {
                const double m = 0.5 * (lo + hi);
                (phi.sample(glm::dvec2(m, 0.5)) < 0.0 ? lo : hi) = m;
            }
            MESSAGE("disc r = " << r << ": grouped radius " << lo - 0.5);
            CHECK(std::abs((lo - 0.5) - r) <= 1.0 * h);
        }
    }
    // Two balls of radius 0.1 with a gap of 0.06 merge when S = 0.06 (> gap / 2), stay apart with
    // S = 0.02; V = 0.01 keeps both (they are 0.2 across).
    const Grid3 g3 = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(65));
    for (double S : {0.02, 0.06}) {
        Occluders<3> occ;
        occ.primitives.push_back(Ball<3>{glm::dvec3(0.37, 0.5, 0.5), 0.1});
        occ.primitives.push_back(Ball<3>{glm::dvec3(0.63, 0.5, 0.5), 0.1});
        occ.grouping.scale = S;
        occ.grouping.vanish = 0.01;
        const Field3 phi = sampleLevelSet(g3, occ);
        CHECK(countComponents(phi) == (S > 0.03 ? 1u : 2u));
        CHECK((phi.sample(glm::dvec3(0.5, 0.5, 0.5)) < 0.0) == (S > 0.03));
    }
}

TEST_CASE("grouping: the scale growing with distance drops far small objects and keeps near ones") {
    const Grid2 g = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(201));
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{glm::dvec2(0.2, 0.5), 0.03});  // near the observer
    occ.primitives.push_back(Ball<2>{glm::dvec2(0.9, 0.5), 0.03});  // far
    occ.grouping.scale = 0.01;
    occ.grouping.perDistance = 5.0;  // S = V = 0.01 (1 + 5 d): about 0.016 near, 0.05 far
    occ.grouping.origin = glm::dvec3(0.1, 0.5, 0.0);
    const Field2 phi = sampleLevelSet(g, occ);
    CHECK(phi.sample(glm::dvec2(0.2, 0.5)) < 0.0);
    CHECK(phi.sample(glm::dvec2(0.9, 0.5)) > 0.0);
    CHECK(countComponents(phi) == 1);
}

TEST_CASE("grouping: scene key group_scale, bad values named, the exact method refuses") {
    const std::string text = R"({"dimension": 2, "resolution": 65, "observer": [0.1, 0.5],
        "group_scale": {"scale": 0.05, "vanish": 0.02, "per_distance": 1.5},
        "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.1}]})";
    const Scene s = parseScene(text, "g.json");
    CHECK(s.occluders2.grouping.scale == doctest::Approx(0.05));
    CHECK(s.occluders2.grouping.vanish == doctest::Approx(0.02));
    CHECK(s.occluders2.grouping.perDistance == doctest::Approx(1.5));
    CHECK(s.occluders2.grouping.origin.x == doctest::Approx(0.1));
    // Written back and read again: the same options.
    const Scene again = parseScene(sceneToJson(s), "again.json");
    CHECK(again.occluders2.grouping.scale == doctest::Approx(0.05));
    CHECK(again.occluders2.grouping.vanish == doctest::Approx(0.02));
    CHECK(again.occluders2.grouping.perDistance == doctest::Approx(1.5));
    const Scene plain = parseScene(R"({"dimension": 2, "observer": [0.1, 0.5], "group_scale": 0.03})", "p.json");
    CHECK(plain.occluders2.grouping.scale == doctest::Approx(0.03));
    CHECK(plain.occluders2.grouping.vanishScale() == doctest::Approx(0.03));

    auto errorOf = [](const std::string& t) {
        try {
            parseScene(t, "bad.json");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    CHECK(errorOf(R"({"dimension": 2, "observer": [0.1, 0.5], "group_scale": -1})").find("group_scale") != std::string::npos);
    CHECK(errorOf(R"({"dimension": 2, "observer": [0.1, 0.5], "group_scale": {"scale": 0.1, "radius": 2}})")
              .find("group_scale.radius: unknown key") != std::string::npos);
    CHECK(errorOf(R"({"dimension": 2, "observer": [0.1, 0.5], "group_scale": {"vanish": 0.1}})")
              .find("scale") != std::string::npos);
    CHECK(errorOf(R"({"dimension": 2, "observer": [0.1, 0.5], "group_scale": "big"})").find("group_scale") != std::string::npos);

    Occluders<2> occ = s.occluders2;
    const Grid2 g = s.grid<2>();
    CHECK_THROWS_WITH_AS(exactVisibility<2>(g, occ, glm::dvec2(0.1, 0.5)), doctest::Contains("group_scale"), InputError);
    GroupingOptions bad;
    bad.scale = std::nan("");
    CHECK_THROWS_AS(checkOptions(bad), InputError);
}

TEST_CASE("grouping: countComponents counts face-connected sets") {
    const Grid2 g = Grid2::fromDomain(glm::dvec2(0.0), glm::dvec2(1.0), glm::ivec2(5));
    Field2 f(g);
    for (auto& v : f.values) v = 1.0f;
    CHECK(countComponents(f) == 0);
    f.values[g.index(glm::ivec2(0, 0))] = -1.0f;
    f.values[g.index(glm::ivec2(1, 1))] = -1.0f;  // diagonal: a separate component
    CHECK(countComponents(f) == 2);
    f.values[g.index(glm::ivec2(1, 0))] = -1.0f;  // joins them across faces
    CHECK(countComponents(f) == 1);
    f.values[g.index(glm::ivec2(4, 4))] = -0.5f;
    CHECK(countComponents(f) == 2);
    CHECK(countComponents(f, -0.75f) == 1);  // the -0.5 node is not below the level
}
