// Scenes with "rays" end to end (the built binary, engine/bending_rays.h): `solve` reports the
// bending-ray sweep (rays, sweeps, rounds in the summary and the stats) and its hidden fraction
// agrees with the exact method's; a point hidden behind a wall from straight rays is seen over it
// along arcs that bend toward -y (they bulge up, as refracted light does); `query` answers along the curves (sweep and exact agree); pde
// and --observers refuse bent rays; a bad "rays" key names the key.
#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>

using vantage::testing::Result;
using vantage::testing::Sandbox;
using vantage::testing::writeText;

namespace {

// A wall x in [0.5, 0.56], y in [0.2, 0.42], the observer at (0.03, 0.5); `rays` is the key's
// text, or empty.
std::string wallScene(const std::string& rays) {
    return std::string(R"({"dimension": 2, "resolution": 129, "observer": [0.03, 0.5], )") +
           (rays.empty() ? "" : R"("rays": )" + rays + ", ") +
           R"("occluders": [{"type": "box", "min": [0.5, 0.2], "max": [0.56, 0.42]}]})";
}

nlohmann::json stats(const Sandbox& box, const std::string& args) {
    const Result r = box.run(args + " --stats s.json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    return nlohmann::json::parse(vantage::testing::readText(box / "s.json"));
}

}  // namespace

TEST_CASE("cli rays: solve and query follow bent rays, other methods refuse them") {
    Sandbox box;
    writeText(box / "straight.json", wallScene(""));
    writeText(box / "down.json", wallScene(R"({"type": "arc", "curvature": 1.5, "toward": [0, -1]})"));
    const Result r = box.run("solve down.json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("rays      arc: ") != std::string::npos);
    const nlohmann::json sweep = stats(box, "solve down.json");
    const nlohmann::json exact = stats(box, "solve down.json --method exact");
    const nlohmann::json straight = stats(box, "solve straight.json");
    CHECK(sweep["rays"] == "arc");
    CHECK(sweep["converged"] == true);
    CHECK(sweep["sweeps"].get<int>() == 4 * sweep["rounds"].get<int>());
    CHECK(straight["rays"] == "straight");
    MESSAGE("hidden fraction: arcs sweep " << sweep["hidden_fraction"] << ", exact " << exact["hidden_fraction"]
                                           << "; straight " << straight["hidden_fraction"]);
    CHECK(std::abs(sweep["hidden_fraction"].get<double>() - exact["hidden_fraction"].get<double>()) < 0.01);
    CHECK(std::abs(sweep["hidden_fraction"].get<double>() - straight["hidden_fraction"].get<double>()) > 0.02);
    // (0.9, 0.1): the segment from the observer crosses the wall (y = 0.28 at x = 0.5); the arc
    // bending toward -y bulges up by ~0.2 and passes over it. (0.9, 0.6): visible either way.
    writeText(box / "points.txt", "0.9 0.1\n0.9 0.6\n");
    const Result qs = box.run("query straight.json --points points.txt");
    const Result qb = box.run("query down.json --points points.txt");
    const Result qe = box.run("query down.json --points points.txt --method exact");
    INFO(qs.err << qb.err << qe.err);
    auto flags = [](const std::string& out) {
        std::istringstream in(out);
        std::string all;
        double psi;
        int visible;
        while (in >> psi >> visible) all += char('0' + visible);
        return all;
    };
    CHECK(flags(qs.out) == "01");
    CHECK(flags(qb.out) == "11");
    CHECK(flags(qe.out) == "11");
    // Methods that assume straight rays.
    const Result pde = box.run("solve down.json --method pde");
    CHECK(pde.code != 0);
    CHECK(pde.err.find("--method pde: ") != std::string::npos);
    CHECK(pde.err.find("bends the rays") != std::string::npos);
    writeText(box / "observers.txt", "0.03 0.5\n0.03 0.6\n");
    const Result obs = box.run("solve down.json --observers observers.txt");
    CHECK(obs.code != 0);
    CHECK(obs.err.find("--observers: ") != std::string::npos);
    // A bad key inside "rays" names it.
    writeText(box / "bad.json", wallScene(R"({"type": "arc", "curvature": 1.5, "bend": 1})"));
    const Result bad = box.run("solve bad.json");
    CHECK(bad.code != 0);
    CHECK(bad.err.find("bad.json: rays.bend: unknown key") != std::string::npos);
}
