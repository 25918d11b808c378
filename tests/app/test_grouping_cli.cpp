// `--group-scale S` end to end (the built binary, engine/grouping.h): on a 2D scene of a cluster
// of small circles and an isolated one, `solve --stats` hides more with the grouping (the gaps of
// the cluster closed) and `query` answers for the grouped occluders (a point behind a gap of the
// cluster becomes hidden, the isolated circle's shadow is gone); the scene's group_scale and the
// option agree; bad values and the exact method are refused, naming the option.
#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>

using vantage::testing::Result;
using vantage::testing::Sandbox;
using vantage::testing::writeText;

namespace {

// Circles of radius 0.02 at a pitch of 0.05 on a 4 x 4 lattice around (0.6, 0.5) (gaps of 0.01),
// and an isolated one at (0.6, 0.15); the observer at (0.1, 0.5).
std::string clusterScene(const std::string& extra = "", bool isolated = true) {
    std::ostringstream o;
    o << R"({"dimension": 2, "resolution": 257, "observer": [0.1, 0.5], )" << extra << R"("occluders": [)";
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            o << R"({"type": "circle", "center": [)" << 0.525 + 0.05 * i << ", " << 0.425 + 0.05 * j << R"(], "radius": 0.02}, )";
    if (isolated) o << R"({"type": "circle", "center": [0.6, 0.15], "radius": 0.02}]})";
    else o << R"({"type": "circle", "center": [0.6, 0.5], "radius": 0.001}]})";  // inside the lattice's hull
    return o.str();
}

// `vantage solve ARGS --stats s.json` in box: the hidden fraction it reports.
double hiddenFraction(const Sandbox& box, const std::string& args) {
    const Result r = box.run(args + " --stats s.json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    return nlohmann::json::parse(vantage::testing::readText(box / "s.json"))["hidden_fraction"].get<double>();
}

}  // namespace

TEST_CASE("cli --group-scale: solve hides the gaps of a cluster, query agrees, the scene key is the same") {
    Sandbox box;
    writeText(box / "cluster.json", clusterScene());
    writeText(box / "lattice.json", clusterScene("", false));
    writeText(box / "grouped.json", clusterScene(R"("group_scale": 0.03, )", false));
    // The lattice alone: the grouping fills its gaps, so it hides more.
    const double plain = hiddenFraction(box, "solve lattice.json");
    const double grouped = hiddenFraction(box, "solve lattice.json --group-scale 0.03");
    const double fromScene = hiddenFraction(box, "solve grouped.json");
    MESSAGE("hidden fraction of the lattice: " << plain << " ungrouped, " << grouped << " grouped");
    CHECK(grouped > plain);
    CHECK(fromScene == doctest::Approx(grouped).epsilon(1e-9));
    // Behind a gap of the lattice (between the circles at y = 0.475 and 0.525, on the observer's
    // line through y = 0.5) and behind the isolated circle (on the line from the observer through
    // its centre).
    writeText(box / "points.txt", "0.9 0.5\n0.75 0.045\n");
    const Result q0 = box.run("query cluster.json --points points.txt");
    const Result q1 = box.run("query cluster.json --points points.txt --group-scale 0.03");
    REQUIRE(q0.code == 0);
    REQUIRE(q1.code == 0);
    std::istringstream a(q0.out), b(q1.out);
    double psi0 = 0, psi1 = 0, psiIso0 = 0, psiIso1 = 0;
    std::string v0, v1, vi0, vi1;
    a >> psi0 >> v0 >> psiIso0 >> vi0;
    b >> psi1 >> v1 >> psiIso1 >> vi1;
    CHECK(psi0 > 0.0);   // the gap lets the ray through
    CHECK(psi1 < 0.0);   // the group closes it
    CHECK(psiIso0 < 0.0);  // the isolated circle hides it
    CHECK(psiIso1 > 0.0);  // and vanishes with the grouping
}

TEST_CASE("cli --group-scale: bad values and the exact method are refused, naming the option") {
    Sandbox box;
    writeText(box / "cluster.json", clusterScene());
    for (const char* bad : {"-1", "abc", "nan"}) {
        CAPTURE(bad);
        const Result r = box.run(std::string("solve cluster.json --group-scale ") + bad);
        CHECK(r.code == 1);
        CHECK(r.err.find("--group-scale") != std::string::npos);
    }
    // The methods that evaluate the occluders' own phi (not the grouped samples) refuse.
    for (const char* method : {"exact", "multilevel"}) {
        CAPTURE(method);
        const Result r = box.run(std::string("solve cluster.json --group-scale 0.03 --method ") + method);
        CHECK(r.code == 1);
        CHECK(r.err.find("group_scale") != std::string::npos);
    }
    writeText(box / "bad.json", clusterScene(R"("group_scale": {"scale": 0.03, "size": 1}, )"));
    const Result key = box.run("solve bad.json");
    CHECK(key.code == 1);
    CHECK(key.err.find("group_scale.size") != std::string::npos);
}
