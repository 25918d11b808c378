// --sweep-cells K on solve and query (SweepOptions::sweepCells, engine/visibility.h): the written
// psi equals the engine's solve with that K, query answers from it, the stats and the summary name
// K, and the option is refused where the straight-ray sweep does not run.
#ifdef VANTAGE_BINARY

#include "app/cli/common.h"
#include "engine/io/scene.h"
#include "engine/io/volume_io.h"
#include "engine/level_set.h"
#include "engine/visibility.h"

#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>
#include <string>

using namespace vantage;
using namespace vantage::testing;

namespace {

const char* kScene = R"({
  "dimension": 2,
  "domain": {"min": [0, 0], "max": [1, 1]},
  "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.15},
                {"type": "circle", "center": [0.3, 0.8], "radius": 0.07}],
  "observer": [0.1234, 0.4567]
})";

}  // namespace

TEST_CASE("solve --sweep-cells K writes the engine's psi for that K, query samples it") {
    Sandbox box;
    writeText(box / "s.json", kScene);
    Scene scene = loadScene((box / "s.json").string());
    const Field2 phi = sampleLevelSet(scene.grid<2>(), scene.occluders2);
    SweepOptions so{VisibilityMethod::Sweep, 2};
    so.sweepCells = 6;
    const Field2 expected = computeVisibility(phi, scene.observerVec<2>(), so);
    const Field2 plain = computeVisibility(phi, scene.observerVec<2>(), SweepOptions{VisibilityMethod::Sweep, 2});
    REQUIRE(expected.values != plain.values);  // K changes the answer near shadow edges

    Result r = box.run("solve s.json --sweep-cells 6 --threads 2 --out psi.raw --stats st.json");
    REQUIRE(r.code == 0);
    CHECK(r.out.find("sweep, 2 threads, 6 sweep cells") != std::string::npos);
    CHECK(readRaw<2>((box / "psi.raw").string()).values == expected.values);
    auto st = nlohmann::json::parse(readText(box / "st.json"));
    CHECK(st["sweep_cells"] == 6);

    // Without the option: solve's default K (kCliDefaultSweepCells, not the engine's K = 1); the
    // summary names K unless it is the paper's K = 1.
    r = box.run("solve s.json --threads 2 --out plain.raw --stats plain_stats.json");
    REQUIRE(r.code == 0);
    const int k = vantage::cli::kCliDefaultSweepCells;
    const std::string plainLine = k == 1 ? std::string("sweep, 2 threads\n")
                                         : "sweep, 2 threads, " + std::to_string(k) + " sweep cells";
    CHECK(r.out.find(plainLine) != std::string::npos);
    SweepOptions byDefault{VisibilityMethod::Sweep, 0};
    byDefault.sweepCells = k;
    CHECK(readRaw<2>((box / "plain.raw").string()).values == computeVisibility(phi, scene.observerVec<2>(), byDefault).values);
    CHECK(nlohmann::json::parse(readText(box / "plain_stats.json"))["sweep_cells"] == k);
    // --sweep-cells 1 is the paper's sweep, the engine's default.
    r = box.run("solve s.json --threads 2 --sweep-cells 1 --out k1.raw");
    REQUIRE(r.code == 0);
    CHECK(r.out.find("sweep, 2 threads\n") != std::string::npos);
    CHECK(readRaw<2>((box / "k1.raw").string()).values ==
          computeVisibility(phi, scene.observerVec<2>(), SweepOptions{VisibilityMethod::Sweep, 0}).values);

    // query: psi interpolated from the same field.
    const glm::dvec2 pts[] = {{0.9, 0.5}, {0.2, 0.2}, {0.71, 0.55}};
    std::string input;
    for (auto p : pts) input += std::to_string(p.x) + " " + std::to_string(p.y) + "\n";
    r = box.run("query s.json --points - --sweep-cells 6", input);
    REQUIRE(r.code == 0);
    std::istringstream in(r.out);
    for (auto p : pts) {
        double psi = 0;
        int vis = -1;
        REQUIRE(bool(in >> psi >> vis));
        CHECK(psi == doctest::Approx(expected.sample(p)).epsilon(1e-7));
        CHECK(vis == (psi >= 0 ? 1 : 0));
    }
}

TEST_CASE("--sweep-cells: out of range is a usage error, refused where the sweep does not run") {
    Sandbox box;
    writeText(box / "s.json", kScene);
    writeText(box / "obs.txt", "0.1 0.1\n0.9 0.9\n");
    writeText(box / "pts.txt", "0.9 0.5\n");
    for (const char* bad : {"0", "65", "x"}) {
        Result r = box.run(std::string("solve s.json --sweep-cells ") + bad);
        CHECK(r.code == 2);
        CHECK(r.err.find("--sweep-cells") != std::string::npos);
    }
    for (const char* args : {"solve s.json --sweep-cells 3 --method pde", "solve s.json --sweep-cells 3 --method exact",
                             "solve s.json --sweep-cells 3 --observers obs.txt",
                             "query s.json --points pts.txt --sweep-cells 3 --method pde"}) {
        CAPTURE(args);
        Result r = box.run(args);
        CHECK(r.code == 1);
        CHECK(r.err.find("--sweep-cells: only with --method sweep") != std::string::npos);
    }
}

#endif  // VANTAGE_BINARY
