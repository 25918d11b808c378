// `vantage solve|query --method multilevel [--levels K]` (app/cli/multilevel_cli.h): the stats
// keys and per-level counts, the VTK classification file, query's answers against the
// single-level sweep, and --levels errors naming the option.
#ifdef VANTAGE_BINARY

#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

using namespace vantage::testing;

namespace {

const char* kScene = R"({
  "dimension": 3,
  "domain": {"min": [0, 0, 0], "max": [1, 1, 1]},
  "resolution": 65,
  "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.2},
                {"type": "box", "min": [0.1, 0.1, 0.0], "max": [0.3, 0.2, 0.4]}],
  "observer": [0.1, 0.5, 0.5]
})";

std::vector<std::pair<double, int>> answers(const std::string& text) {
    std::vector<std::pair<double, int>> v;
    std::istringstream in(text);
    double psi;
    int vis;
    while (in >> psi >> vis) v.emplace_back(psi, vis);
    return v;
}

}  // namespace

TEST_CASE("solve --method multilevel: stats per level and the VTK classification") {
    Sandbox box;
    writeText(box / "s.json", kScene);
    Result r = box.run("solve s.json --method multilevel --levels 3 --stats st.json --out cls.vtk");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(r.out.find("multilevel, 3 levels") != std::string::npos);
    auto s = nlohmann::json::parse(readText(box / "st.json"));
    CHECK(s["method"] == "multilevel");
    CHECK(s["levels"] == 3);
    for (const char* key : {"solve_ms", "peak_rss_mb", "nodes_touched", "level_stats", "hidden_fraction"})
        CHECK_MESSAGE(s.contains(key), "stats key " << key);
    REQUIRE(s["level_stats"].size() == 3);
    std::size_t sum = 0;
    for (const auto& l : s["level_stats"]) sum += l["nodes_touched"].get<std::size_t>();
    CHECK(sum == s["nodes_touched"].get<std::size_t>());
    CHECK(s["level_stats"][2]["stride"] == 1);
    CHECK(s["level_stats"][0]["stride"] == 4);
    // The sweep's hidden fraction on the same grid, within the nodes near the shadow boundary.
    Result sw = box.run("solve s.json --stats sw.json");
    REQUIRE(sw.code == 0);
    auto t = nlohmann::json::parse(readText(box / "sw.json"));
    CHECK(std::abs(s["hidden_fraction"].get<double>() - t["hidden_fraction"].get<double>()) < 0.01);
    const std::string vtk = readText(box / "cls.vtk");
    CHECK(vtk.rfind("# vtk DataFile Version 3.0", 0) == 0);
    CHECK(vtk.find("DIMENSIONS 65 65 65") != std::string::npos);
    for (const char* f : {"SCALARS class float 1", "SCALARS psi float 1", "SCALARS level float 1"})
        CHECK_MESSAGE(vtk.find(f) != std::string::npos, f);
    CHECK(box.files() == std::vector<std::string>{"cls.vtk", "s.json", "st.json", "sw.json"});
}

TEST_CASE("query --method multilevel prints psi visible, the signs of the sweep away from the boundary") {
    Sandbox box;
    writeText(box / "s.json", kScene);
    std::string pts;
    for (int i = 0; i < 40; ++i) {
        const double x = 0.05 + 0.9 * ((i * 7) % 40) / 39.0, y = 0.05 + 0.9 * ((i * 13) % 40) / 39.0;
        pts += std::to_string(x) + " " + std::to_string(y) + " 0.45\n";
    }
    writeText(box / "p.txt", pts);
    Result ml = box.run("query s.json --points p.txt --method multilevel --levels 3");
    Result sw = box.run("query s.json --points p.txt --method sweep");
    REQUIRE_MESSAGE(ml.code == 0, ml.err);
    REQUIRE(sw.code == 0);
    auto a = answers(ml.out), b = answers(sw.out);
    REQUIRE(a.size() == 40);
    REQUIRE(b.size() == 40);
    const double h = 1.0 / 64;
    int compared = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        CHECK(a[i].second == (a[i].first >= 0 ? 1 : 0));
        if (std::abs(b[i].first) > 3 * h) {
            ++compared;
            CHECK(a[i].second == b[i].second);
        }
    }
    CHECK(compared > 20);
}

TEST_CASE("query --method multilevel on the shipped heightfield scene: the signs of the sweep away from the boundary") {
    Sandbox box;
    const std::string scene = std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/heightfield_terrain.json";
    std::string pts;
    for (int i = 0; i < 60; ++i) {  // domain 0 .. 10200 m in x and y, 108 .. 1066 m in z
        const double x = 300 + 9600 * ((i * 7) % 60) / 59.0, y = 300 + 9600 * ((i * 13) % 60) / 59.0;
        const double z = 150 + 700 * ((i * 17) % 60) / 59.0;
        pts += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
    }
    writeText(box / "p.txt", pts);
    const std::string args = " --resolution 97 --points p.txt";
    Result ml = box.run("query " + scene + args + " --method multilevel --levels 3");
    Result sw = box.run("query " + scene + args + " --method sweep");
    REQUIRE_MESSAGE(ml.code == 0, ml.err);
    REQUIRE_MESSAGE(sw.code == 0, sw.err);
    auto a = answers(ml.out), b = answers(sw.out);
    REQUIRE(a.size() == 60);
    REQUIRE(b.size() == 60);
    const double h = (1066.3486 - 108.2115) / 96;  // dz, the smallest spacing
    int compared = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        CHECK(a[i].second == (a[i].first >= 0 ? 1 : 0));
        if (std::abs(b[i].first) > 2 * h) {
            ++compared;
            CHECK(a[i].second == b[i].second);
        }
    }
    CHECK(compared > 15);
}

TEST_CASE("--levels: errors name the option") {
    Sandbox box;
    writeText(box / "s.json", kScene);
    Result r = box.run("solve s.json --method multilevel --levels 9");
    CHECK(r.code == 1);
    CHECK(r.err.find("--levels: expected 0 (chosen from the grid) or 1 .. 7 for this grid, got 9") != std::string::npos);
    r = box.run("solve s.json --levels 2");
    CHECK(r.code == 1);
    CHECK(r.err.find("--levels: only with --method multilevel") != std::string::npos);
    r = box.run("query s.json --points - --method multilevel --levels -1", "0.5 0.5 0.9\n");
    CHECK(r.code == 1);
    CHECK(r.err.find("--levels: expected 0") != std::string::npos);
    r = box.run("solve s.json --method multilevel --out x.raw");
    CHECK(r.code == 1);
    CHECK(r.err.find("--out: method multilevel writes a VTK legacy file") != std::string::npos);
    CHECK(box.files() == std::vector<std::string>{"s.json"});
}

#endif
