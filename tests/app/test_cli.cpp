// The `vantage` command line (app/main.cpp, app/cli/*): runs the built binary (VANTAGE_BINARY) in
// a temporary directory and checks its output, exit codes, messages and files.
#ifdef VANTAGE_BINARY

#include "app/cli/common.h"
#include "engine/error.h"
#include "engine/io/scene.h"
#include "engine/io/volume_io.h"
#include "engine/level_set.h"
#include "engine/visibility.h"

#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

using namespace vantage;
namespace fs = std::filesystem;

namespace {

using namespace vantage::testing;


std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> v;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
}

// The analytic scene: one circle of radius R at C, observer O, on [0,1]^2 with N nodes per axis.
constexpr double kR = 0.15;
const glm::dvec2 kC{0.5, 0.5}, kO{0.1, 0.5};
constexpr int kN = 201;
const char* kCircleScene = R"({
  "dimension": 2,
  "domain": {"min": [0, 0], "max": [1, 1]},
  "resolution": 201,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.15}],
  "observer": [0.1, 0.5]
})";

// psi(x) = (distance from C to the segment [O, x]) - R, the exact answer of (2.2) for one disc.
double analyticPsi(glm::dvec2 x) {
    glm::dvec2 d = x - kO;
    double t = std::clamp(glm::dot(kC - kO, d) / glm::dot(d, d), 0.0, 1.0);
    return glm::length(kO + t * d - kC) - kR;
}

struct Parsed {
    double psi;
    int visible;
};
std::vector<Parsed> parseQuery(const std::string& out) {
    std::vector<Parsed> v;
    for (const auto& l : lines(out)) {
        std::istringstream in(l);
        Parsed p{};
        REQUIRE_MESSAGE(bool(in >> p.psi >> p.visible), "bad output line: " << l);
        std::string rest;
        CHECK_FALSE(bool(in >> rest));
        v.push_back(p);
    }
    return v;
}

}  // namespace

TEST_CASE("query on a circle: one line per point, in order, matching the analytic psi") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    // Behind the circle, in front of it, off to the side (visible and hidden), inside the circle,
    // with blank lines, comments and comma separators.
    const std::vector<glm::dvec2> pts = {{0.9, 0.5}, {0.2, 0.5}, {0.9, 0.9}, {0.9, 0.3},
                                         {0.5, 0.9}, {0.5, 0.5}, {0.05, 0.05}, {1.0, 0.5}};
    std::string file = "# points for the circle scene\n0.9 0.5\n\n0.2, 0.5\n0.9\t0.9   # trailing comment\n"
                       "0.9 0.3\n  0.5 0.9\n0.5 0.5\n0.05 0.05\n1 0.5\n\n";
    writeText(box / "pts.txt", file);
    const double h = 1.0 / (kN - 1);

    for (const char* method : {"sweep", "pde"}) {
        CAPTURE(method);
        Result r = box.run(std::string("query circle.json --points pts.txt --method ") + method);
        REQUIRE(r.code == 0);
        CHECK(r.err.empty());
        auto got = parseQuery(r.out);
        REQUIRE(got.size() == pts.size());
        for (std::size_t i = 0; i < pts.size(); ++i) {
            CAPTURE(i);
            double exact = analyticPsi(pts[i]);
            CHECK(std::abs(got[i].psi - exact) <= 2.0 * h);
            CHECK(got[i].visible == (exact >= 0.0 ? 1 : 0));
            CHECK(got[i].visible == (got[i].psi >= 0.0 ? 1 : 0));
        }
        // The clear cases, spelled out.
        CHECK(got[0].visible == 0);  // behind the circle
        CHECK(got[0].psi < -0.1);
        CHECK(got[1].visible == 1);  // in front
        CHECK(got[1].psi == doctest::Approx(0.15).epsilon(1e-6));
    }

    // exact: evaluated at the point, no grid error.
    Result r = box.run("query circle.json --points pts.txt --method exact");
    REQUIRE(r.code == 0);
    auto got = parseQuery(r.out);
    REQUIRE(got.size() == pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
        CAPTURE(i);
        CHECK(got[i].psi == doctest::Approx(analyticPsi(pts[i])).epsilon(1e-7));
        CHECK(got[i].visible == (analyticPsi(pts[i]) >= 0.0 ? 1 : 0));
    }

    // stdin gives the same output as the file.
    Result a = box.run("query circle.json --points pts.txt");
    Result b = box.run("query circle.json --points -", file);
    REQUIRE(a.code == 0);
    CHECK(b.code == 0);
    CHECK(a.out == b.out);
}

TEST_CASE("query: --observer and --resolution override the scene") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    writeText(box / "pts.txt", "0.1 0.5\n0.9 0.5\n");
    // Observer moved to the right of the circle: the left point is now the hidden one.
    Result r = box.run("query circle.json --points pts.txt --observer 0.9,0.5 --method exact");
    REQUIRE(r.code == 0);
    auto got = parseQuery(r.out);
    REQUIRE(got.size() == 2);
    CHECK(got[0].visible == 0);
    CHECK(got[1].visible == 1);
    CHECK(got[1].psi == doctest::Approx(0.25).epsilon(1e-7));  // the point is the observer: psi = phi = 0.4 - 0.15
    // A coarser grid still answers, within its own h.
    r = box.run("query circle.json --points pts.txt --resolution 41 --observer 0.9,0.5");
    REQUIRE(r.code == 0);
    got = parseQuery(r.out);
    REQUIRE(got.size() == 2);
    CHECK(std::abs(got[0].psi - -0.15) <= 2.0 / 40);
    CHECK(got[0].visible == 0);
}

TEST_CASE("query in 3D: behind a sphere is hidden, in front is visible") {
    Sandbox box;
    writeText(box / "ball.json", R"({"dimension": 3, "resolution": 41,
        "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.2}],
        "observer": [0.1, 0.5, 0.5]})");
    writeText(box / "pts.txt", "0.9 0.5 0.5\n0.2 0.5 0.5\n0.9,0.9,0.9\n");
    for (const char* method : {"sweep", "pde", "exact"}) {
        CAPTURE(method);
        Result r = box.run(std::string("query ball.json --points pts.txt --method ") + method);
        REQUIRE(r.code == 0);
        auto got = parseQuery(r.out);
        REQUIRE(got.size() == 3);
        CHECK(got[0].visible == 0);
        const double h = 1.0 / 40;
        CHECK(std::abs(got[0].psi - -0.2) <= 2 * h);
        CHECK(got[1].visible == 1);
        CHECK(std::abs(got[1].psi - 0.1) <= 2 * h);
        // (0.9,0.9,0.9): psi = distance from the centre to the segment, minus the radius.
        glm::dvec3 o(0.1, 0.5, 0.5), c(0.5), x(0.9);
        glm::dvec3 d = x - o;
        double t = std::clamp(glm::dot(c - o, d) / glm::dot(d, d), 0.0, 1.0);
        double exact = glm::length(o + t * d - c) - 0.2;
        CHECK(std::abs(got[2].psi - exact) <= 2 * h);
        CHECK(got[2].visible == (exact >= 0 ? 1 : 0));
    }
}

TEST_CASE("solve writes .vtk and .raw + .json equal to the engine's psi, and stats with the keys") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    Result r = box.run("solve circle.json --threads 2 --repeat 3 --out psi.vtk --stats stats.json");
    REQUIRE(r.code == 0);
    CHECK(r.err.empty());
    CHECK(r.out.find("circle.json") != std::string::npos);
    CHECK(r.out.find("201 x 201") != std::string::npos);
    CHECK(r.out.find("sweep, 2 threads") != std::string::npos);
    CHECK(r.out.find("hidden") != std::string::npos);
    CHECK(r.out.find("wrote     psi.vtk") != std::string::npos);

    // The written field is exactly the engine's solve of the same scene, with solve's default
    // --sweep-cells.
    Scene scene = loadScene((box / "circle.json").string());
    Field2 phi = sampleLevelSet(scene.grid<2>(), scene.occluders2);
    SweepOptions so;
    so.sweepCells = vantage::cli::kCliDefaultSweepCells;
    Field2 expected = computeVisibility(phi, scene.observerVec<2>(), so);
    Field2 vtk = readVtk<2>((box / "psi.vtk").string());
    CHECK(vtk.grid.n == expected.grid.n);
    CHECK(vtk.grid.origin == expected.grid.origin);
    CHECK(vtk.values == expected.values);

    auto s = nlohmann::json::parse(readText(box / "stats.json"));
    for (const char* key : {"solve_ms", "cells", "threads", "method", "hidden_fraction", "dimension", "resolution",
                            "h", "observer", "phi_ms", "total_ms", "peak_rss_mb", "repeat", "solve_ms_all"})
        CHECK_MESSAGE(s.contains(key), "stats key " << key);
    CHECK(s["method"] == "sweep");
    CHECK(s["threads"] == 2);
    CHECK(s["cells"] == 201 * 201);
    CHECK(s["dimension"] == 2);
    CHECK(s["resolution"] == nlohmann::json::array({201, 201}));
    CHECK(s["h"][0].get<double>() == doctest::Approx(0.005));
    CHECK(s["hidden_fraction"].get<double>() == doctest::Approx(hiddenFraction(expected)).epsilon(1e-12));
    CHECK(s["hidden_fraction"].get<double>() > 0.05);  // the circle and its shadow
    CHECK(s["solve_ms_all"].size() == 3);
    double best = 1e300;
    for (const auto& v : s["solve_ms_all"]) best = std::min(best, v.get<double>());
    CHECK(s["solve_ms"].get<double>() == best);
    CHECK(s["solve_ms"].get<double>() > 0.0);
    CHECK(s["total_ms"].get<double>() >= s["solve_ms"].get<double>());
    CHECK(s["peak_rss_mb"].get<double>() > 0.0);

    // .raw + .json, method pde, and the exact method against the engine's exactVisibility.
    r = box.run("solve circle.json --method pde --out psi.raw");
    REQUIRE(r.code == 0);
    CHECK(fs::exists(box / "psi.json"));
    SweepOptions pde;
    pde.method = VisibilityMethod::Pde;
    CHECK(readRaw<2>((box / "psi.raw").string()).values == computeVisibility(phi, scene.observerVec<2>(), pde).values);

    r = box.run("solve circle.json --method exact --resolution 51 --out exact.vtk --stats exact_stats.json");
    REQUIRE(r.code == 0);
    Field2 ex = readVtk<2>((box / "exact.vtk").string());
    CHECK(ex.grid.n == glm::ivec2(51, 51));
    for (std::size_t i = 0; i < ex.values.size(); i += 37) {
        auto p = ex.grid.node(ex.grid.coord(i));
        CHECK(ex.values[i] == doctest::Approx(analyticPsi(p)).epsilon(1e-6));
    }
    CHECK(nlohmann::json::parse(readText(box / "exact_stats.json"))["method"] == "exact");

    CHECK(box.files() == std::vector<std::string>{"circle.json", "exact.vtk", "exact_stats.json", "psi.json",
                                                  "psi.raw", "psi.vtk", "stats.json"});
}

TEST_CASE("solve without a scene uses the built-in city") {
    Sandbox box;
    Result r = box.run("solve --resolution 33 --stats s.json");
    REQUIRE(r.code == 0);
    CHECK(r.out.find("<default>") != std::string::npos);
    CHECK(r.out.find("3D") != std::string::npos);
    auto s = nlohmann::json::parse(readText(box / "s.json"));
    CHECK(s["dimension"] == 3);
    CHECK(s["cells"] == 33 * 33 * 33);
    double hidden = s["hidden_fraction"].get<double>();
    CHECK(hidden > 0.1);
    CHECK(hidden < 0.99);
}

TEST_CASE("bad input: non-zero exit, a clear message, no output file") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    writeText(box / "pts.txt", "0.2 0.5\n");
    const std::vector<std::string> before = box.files();

    struct Case {
        std::string args, input, message;
        int code;
    };
    const std::vector<Case> cases = {
        {"solve circle.json --observer 1.5,0.5 --out o.vtk --stats o.json", "",
         "vantage: error: --observer: observer (1.5, 0.5) is outside the domain (0, 0) .. (1, 1)", 1},
        {"solve circle.json --observer 0.5,0.55 --out o.vtk", "", "is inside an occluder", 1},
        {"solve circle.json --observer 0.5,0.55 --method exact --out o.vtk", "", "is inside an occluder", 1},
        {"query circle.json --observer 0.5,0.55 --points pts.txt", "", "is inside an occluder", 1},
        // Coordinates at the grid's precision: spacing 1/200 -> 5 decimals (engine/format.h).
        {"solve circle.json --observer 0.512345678,0.55123456 --out o.vtk", "",
         "vantage: error: --observer: observer (0.51235, 0.55123) is inside an occluder (phi = -0.0", 1},
        {"solve circle.json --observer 0.512345678,0.55123456 --method exact --out o.vtk", "",
         "vantage: error: --observer: observer (0.51235, 0.55123) is inside an occluder (phi = -0.0", 1},
        {"query circle.json --points -", "0.2 0.5\n0.3 0.5\n0.4 x\n", "vantage: error: <stdin>:3: \"x\" is not a finite number", 1},
        {"query circle.json --points -", "0.2 0.5\n\n0.3 0.5 0.1\n",
         "vantage: error: <stdin>:3: expected 2 numbers (the scene is 2D), got 3 values", 1},
        {"query circle.json --points -", "0.2 0.5\n1.5 0.5\n",
         "vantage: error: <stdin>:2: point (1.5, 0.5) is outside the domain (0, 0) .. (1, 1)", 1},
        {"query circle.json --points missing.txt", "", "vantage: error: missing.txt: cannot open points file", 1},
        {"solve missing.json --out o.vtk", "", "vantage: error: missing.json: scene file not found", 1},
        {"query missing.json --points pts.txt", "", "vantage: error: missing.json: scene file not found", 1},
        {"solve circle.json --method fast --out o.vtk", "", "vantage: error: --method: fast not in {sweep,pde,exact,multilevel}", 2},
        {"solve circle.json --observer 1,abc --out o.vtk", "", "vantage: error: --observer: \"abc\" is not a finite number", 1},
        {"solve circle.json --observer 0.2,0.5,0.5 --out o.vtk", "",
         "vantage: error: --observer: expected 2 comma-separated numbers (the scene is 2D)", 1},
        {"solve circle.json --threads -1 --out o.vtk", "", "vantage: error: --threads", 2},
        {"solve circle.json --repeat 0 --out o.vtk", "", "vantage: error: --repeat", 2},
        {"solve circle.json --resolution 1 --out o.vtk", "", "vantage: error: --resolution: expected N or NX,NY", 1},
        {"solve circle.json --out o.png", "", "vantage: error: --out: o.png: unknown volume format \".png\"", 1},
        {"solve circle.json --out nodir/o.vtk", "", "vantage: error: --out: nodir/o.vtk: directory 'nodir' does not exist", 1},
        {"query circle.json", "", "vantage: error: --points is required", 2},
        {"frobnicate", "", "vantage: error: ", 2},
    };
    for (const Case& c : cases) {
        CAPTURE(c.args);
        Result r = box.run(c.args, c.input);
        CHECK(r.code == c.code);
        CHECK(r.out.empty());  // no partial output on stdout
        CHECK_MESSAGE(r.err.find(c.message) != std::string::npos, "stderr: " << r.err);
        CHECK(r.err.rfind("vantage: error: ", 0) == 0);
        CHECK(box.files() == before);  // no o.vtk, o.json, nor temporaries
    }

    // A scene file with a syntax error: the message has the line.
    writeText(box / "broken.json", "{\n  \"dimension\": 2,\n  \"observer\": [0.1 0.5]\n}\n");
    Result r = box.run("solve broken.json --out o.vtk");
    CHECK(r.code == 1);
    CHECK(r.err.rfind("vantage: error: broken.json:3:", 0) == 0);
    CHECK_FALSE(fs::exists(box / "o.vtk"));
    // And an observer in the file outside the domain names the file.
    writeText(box / "far.json", R"({"dimension": 2, "observer": [2, 0.5]})");
    r = box.run("solve far.json --out o.vtk");
    CHECK(r.code == 1);
    CHECK(r.err.rfind("vantage: error: far.json: observer (2, 0.5) is outside the domain", 0) == 0);
    CHECK_FALSE(fs::exists(box / "o.vtk"));
}

TEST_CASE("usage and --help") {
    // (`vantage` with no command opens the GUI; see the GUI tests.)
    Sandbox box;
    Result r = box.run("--help");
    CHECK(r.code == 0);
    CHECK(r.out.find("Usage: vantage") != std::string::npos);
    CHECK(r.out.find("query") != std::string::npos);
    CHECK(r.out.find("solve") != std::string::npos);
    r = box.run("query --help");
    CHECK(r.code == 0);
    CHECK(r.out.find("--points") != std::string::npos);
    CHECK(r.out.find("--observer") != std::string::npos);
    r = box.run("solve --help");
    CHECK(r.code == 0);
    CHECK(r.out.find("--stats") != std::string::npos);
    CHECK(r.out.find("--repeat") != std::string::npos);
}

TEST_CASE("option value parsing (app/cli/common.h)") {
    using namespace vantage::cli;
    CHECK(parseVectorOption("--observer", "1,2.5,-3", 3) == glm::dvec3(1, 2.5, -3));
    CHECK(parseVectorOption("--observer", " 0.25 , 0.5 ", 2) == glm::dvec3(0.25, 0.5, 0.0));
    CHECK(parseVectorOption("--observer", "+1e-1,2", 2).x == 0.1);
    CHECK_THROWS_WITH_AS(parseVectorOption("--observer", "1,2", 3),
                         "--observer: expected 3 comma-separated numbers (the scene is 3D), got \"1,2\"", InputError);
    CHECK_THROWS_AS(parseVectorOption("--observer", "1,,2", 3), InputError);
    CHECK_THROWS_AS(parseVectorOption("--observer", "1,2,nan", 3), InputError);
    CHECK_THROWS_AS(parseVectorOption("--observer", "1,2,3x", 3), InputError);
    CHECK_THROWS_AS(parseVectorOption("--observer", "", 2), InputError);
    CHECK(parseResolutionOption("--resolution", "65", 3) == glm::ivec3(65));
    CHECK(parseResolutionOption("--resolution", "65,33", 2) == glm::ivec3(65, 33, 1));
    CHECK_THROWS_AS(parseResolutionOption("--resolution", "65,33", 3), InputError);
    CHECK_THROWS_AS(parseResolutionOption("--resolution", "1", 2), InputError);
    CHECK_THROWS_AS(parseResolutionOption("--resolution", "-5", 2), InputError);
    CHECK_THROWS_AS(parseResolutionOption("--resolution", "4.5", 2), InputError);
    CHECK_THROWS_AS(parseResolutionOption("--resolution", "2048", 3), InputError);  // > Grid::kMaxNodes
}

#endif  // VANTAGE_BINARY
