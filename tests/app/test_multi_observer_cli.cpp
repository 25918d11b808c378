// `vantage solve --observers` and `vantage query --observers` (app/cli/observers_cli.h): the count
// field written equals the engine's MultiObserverSolver (and the sum of single solves), the stats
// keys, query's "all any count" against single queries, and the errors naming file and line.
#ifdef VANTAGE_BINARY

#include "engine/io/scene.h"
#include "engine/io/volume_io.h"
#include "engine/level_set.h"
#include "engine/visibility.h"

#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>
#include <vector>

using namespace vantage;
using namespace vantage::testing;

namespace {

const char* kSpheres = R"({
  "dimension": 3,
  "domain": {"min": [0, 0, 0], "max": [1, 1, 1]},
  "resolution": 41,
  "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.15},
                {"type": "sphere", "center": [0.3, 0.25, 0.6], "radius": 0.08}],
  "observer": [0.1, 0.5, 0.5]
})";

const char* kCircle = R"({
  "dimension": 2,
  "resolution": 81,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.2}],
  "observer": [0.1, 0.5]
})";

// Three observers, with a comment, a blank line and commas (the points-file format).
const char* kObservers = "# three observers\n0.1 0.5 0.5\n\n0.9, 0.55, 0.45\n0.5 0.9 0.2  # above\n";
const std::vector<glm::dvec3> kObserverPoints{{0.1, 0.5, 0.5}, {0.9, 0.55, 0.45}, {0.5, 0.9, 0.2}};

std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> v;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
}

}  // namespace

TEST_CASE("solve --observers writes the count field (the sum of single solves) and the fractions") {
    Sandbox box;
    writeText(box / "spheres.json", kSpheres);
    writeText(box / "obs.txt", kObservers);
    Result r = box.run("solve spheres.json --observers obs.txt --out count.vtk --stats stats.json --repeat 2");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(r.err.empty());
    CHECK(r.out.find("observers 3 from obs.txt") != std::string::npos);
    CHECK(r.out.find("seen by   all") != std::string::npos);

    const Scene scene = loadScene((box / "spheres.json").string());
    const Field3 phi = sampleLevelSet(scene.grid<3>(), scene.occluders3);
    std::vector<float> sum(phi.values.size(), 0.0f);
    for (const auto& o : kObserverPoints) {
        const Field3 psi = computeVisibility(phi, o);
        for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += psi[i] >= 0.0f ? 1.0f : 0.0f;
    }
    std::string name;
    const Field3 count = readVtk<3>((box / "count.vtk").string(), &name);
    CHECK(name == "count");
    CHECK(count.grid.n == phi.grid.n);
    CHECK(count.values == sum);

    auto s = nlohmann::json::parse(readText(box / "stats.json"));
    // solve's keys kept, the multi-observer ones added.
    for (const char* key : {"solve_ms", "cells", "threads", "method", "hidden_fraction", "dimension", "resolution", "h",
                            "observer", "phi_ms", "total_ms", "peak_rss_mb", "repeat", "solve_ms_all", "observers",
                            "fraction_all", "fraction_any", "fraction_none", "observer_ms"})
        CHECK_MESSAGE(s.contains(key), "stats key " << key);
    std::size_t all = 0, any = 0;
    for (float c : sum) all += c == 3.0f ? 1u : 0u, any += c > 0.0f ? 1u : 0u;
    const double n = double(sum.size());
    CHECK(s["observers"] == 3);
    CHECK(s["observer"].size() == 3);
    CHECK(s["observer"][1][0].get<double>() == 0.9);
    CHECK(s["fraction_all"].get<double>() == doctest::Approx(double(all) / n).epsilon(1e-12));
    CHECK(s["fraction_any"].get<double>() == doctest::Approx(double(any) / n).epsilon(1e-12));
    CHECK(s["fraction_none"].get<double>() == doctest::Approx(1.0 - double(any) / n).epsilon(1e-12));
    CHECK(s["hidden_fraction"].get<double>() == s["fraction_none"].get<double>());
    CHECK(s["fraction_all"].get<double>() < s["fraction_any"].get<double>());
    CHECK(s["observer_ms"].size() == 3);
    CHECK(s["solve_ms_all"].size() == 2);
    CHECK(s["psi_max"].get<double>() == 3.0);

    // .raw + .json carries the same field; method exact counts the exact visible sets.
    r = box.run("solve spheres.json --observers obs.txt --out count.raw");
    REQUIRE(r.code == 0);
    CHECK(readRaw<3>((box / "count.raw").string()).values == sum);
    r = box.run("solve spheres.json --observers obs.txt --method exact --resolution 17 --out exact.vtk");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const Field3 ex = readVtk<3>((box / "exact.vtk").string());
    const Grid3 g17 = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(17));
    std::vector<float> exSum(g17.count(), 0.0f);
    for (const auto& o : kObserverPoints) {
        const Field3 psi = exactVisibility(g17, scene.occluders3, o, 1);
        for (std::size_t i = 0; i < exSum.size(); ++i) exSum[i] += psi[i] >= 0.0f ? 1.0f : 0.0f;
    }
    CHECK(ex.values == exSum);
}

TEST_CASE("query --observers prints all any count per point, agreeing with single queries") {
    Sandbox box;
    writeText(box / "spheres.json", kSpheres);
    writeText(box / "obs.txt", kObservers);
    writeText(box / "pts.txt", "0.9 0.5 0.5\n0.5 0.5 0.95\n0.05 0.05 0.05\n0.72 0.5 0.5\n0.5 0.5 0.68\n");
    for (const char* method : {"sweep", "exact"}) {
        CAPTURE(method);
        Result r = box.run(std::string("query spheres.json --points pts.txt --observers obs.txt --method ") + method);
        REQUIRE_MESSAGE(r.code == 0, r.err);
        const auto out = lines(r.out);
        REQUIRE(out.size() == 5);
        // Each observer's own query (its "visible" column) summed.
        std::vector<int> count(5, 0);
        for (const auto& o : kObserverPoints) {
            std::ostringstream opt;
            opt << o.x << "," << o.y << "," << o.z;
            Result one = box.run(std::string("query spheres.json --points pts.txt --method ") + method +
                                 " --observer " + opt.str());
            REQUIRE(one.code == 0);
            const auto ls = lines(one.out);
            REQUIRE(ls.size() == 5);
            for (std::size_t i = 0; i < 5; ++i) {
                std::istringstream in(ls[i]);
                double psi = 0;
                int visible = 0;
                in >> psi >> visible;
                count[i] += visible;
            }
        }
        int sawAll = 0;
        for (std::size_t i = 0; i < 5; ++i) {
            std::istringstream in(out[i]);
            int all = -1, any = -1, c = -1;
            REQUIRE(bool(in >> all >> any >> c));
            CHECK(c == count[i]);
            CHECK(all == (c == 3 ? 1 : 0));
            CHECK(any == (c > 0 ? 1 : 0));
            sawAll += all;
        }
        CHECK(sawAll > 0);  // (0.5, 0.5, 0.95), over the spheres
    }
    // 2D scenes take 2 numbers per observer.
    writeText(box / "circle.json", kCircle);
    writeText(box / "obs2.txt", "0.1 0.5\n0.9 0.5\n");
    // Below the circle: seen by both; just above it: behind it for both; beside the first
    // observer: seen by it alone (segment distances to the centre against the radius).
    writeText(box / "pts2.txt", "0.5 0.05\n0.5 0.72\n0.15 0.5\n");
    Result r = box.run("query circle.json --points pts2.txt --observers obs2.txt --method exact");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(lines(r.out) == std::vector<std::string>{"1 1 2", "0 0 0", "0 1 1"});
}

TEST_CASE("--observers errors name the file and the line, and nothing is written") {
    Sandbox box;
    writeText(box / "spheres.json", kSpheres);
    writeText(box / "pts.txt", "0.9 0.5 0.5\n");
    writeText(box / "short.txt", "0.1 0.5 0.5\n0.2 0.2\n");
    writeText(box / "word.txt", "0.1 0.5 0.5\n0.2 x 0.3\n");
    writeText(box / "empty.txt", "# none here\n\n");
    writeText(box / "inside.txt", "0.1 0.5 0.5\n\n0.5 0.5 0.5\n");
    writeText(box / "outside.txt", "1.5 0.5 0.5\n");
    struct Case {
        std::string args, error;
        int code;
    };
    const std::vector<Case> cases{
        {"solve spheres.json --observers short.txt --out c.vtk",
         "vantage: error: short.txt:2: expected 3 numbers (the scene is 3D), got 2 values: \"0.2 0.2\"", 1},
        {"solve spheres.json --observers word.txt --out c.vtk", "vantage: error: word.txt:2: \"x\" is not a finite number",
         1},
        {"solve spheres.json --observers empty.txt --out c.vtk",
         "vantage: error: empty.txt: no observers (expected one point per line, 3 numbers)", 1},
        {"solve spheres.json --observers inside.txt --out c.vtk",
         "vantage: error: inside.txt:3: observer (0.5, 0.5, 0.5) is inside an occluder", 1},
        {"solve spheres.json --observers inside.txt --method exact --out c.vtk",
         "vantage: error: inside.txt:3: observer (0.5, 0.5, 0.5) is inside an occluder", 1},
        {"solve spheres.json --observers outside.txt --out c.vtk",
         "vantage: error: outside.txt:1: observer (1.5, 0.5, 0.5) is outside the domain", 1},
        {"solve spheres.json --observers missing.txt --out c.vtk",
         "vantage: error: missing.txt: cannot open observers file", 1},
        {"solve spheres.json --observers . --out c.vtk", "vantage: error: .: is a directory, expected an observers file",
         1},
        {"query spheres.json --points pts.txt --observers inside.txt",
         "vantage: error: inside.txt:3: observer (0.5, 0.5, 0.5) is inside an occluder", 1},
        {"query spheres.json --points pts.txt --observers empty.txt", "vantage: error: empty.txt: no observers", 1},
        {"solve spheres.json --observers inside.txt --observer 0.1,0.1,0.1", "--observer excludes --observers", 2},
        {"solve spheres.json --observers short.txt --method multilevel",
         "vantage: error: --observers: not with --method multilevel", 1},
        {"query spheres.json --points pts.txt --observers short.txt --method multilevel",
         "vantage: error: --observers: not with --method multilevel", 1},
    };
    for (const Case& c : cases) {
        CAPTURE(c.args);
        Result r = box.run(c.args);
        CHECK(r.code == c.code);
        CHECK_MESSAGE(r.err.find(c.error) != std::string::npos, r.err);
        CHECK(r.out.empty());
    }
    CHECK_FALSE(fs::exists(box / "c.vtk"));
}

#endif  // VANTAGE_BINARY
