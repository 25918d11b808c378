// The OpenGL side of `vantage` (app/gui, app/render): runs the built binary (VANTAGE_BINARY) in a
// temporary directory under a display (scripts/test runs the "gl" label under xvfb-run, Mesa
// llvmpipe) and checks the pictures it writes, read back with stb_image:
//
//   render     writes a PNG of exactly --size, not blank; other observers give other pictures;
//              --transparent has alpha 0 on the background and 255 on the geometry; bad input
//              (scene file, observer, size) fails with a message and writes no PNG
//   gui        --bench-frames N writes the benchmark JSON with the contract's keys, sane values
#ifdef VANTAGE_BINARY

#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <sys/wait.h>

namespace fs = std::filesystem;

namespace {

using namespace vantage::testing;


std::size_t distinctColours(const Image& img) {
    std::set<std::uint32_t> seen;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
        seen.insert(std::uint32_t(img.rgba[i]) << 16 | std::uint32_t(img.rgba[i + 1]) << 8 | img.rgba[i + 2]);
    return seen.size();
}

double lumaStdDev(const Image& img) {
    double sum = 0.0, sum2 = 0.0;
    std::size_t n = img.rgba.size() / 4;
    for (std::size_t i = 0; i < n; ++i) {
        double l = 0.2126 * img.rgba[4 * i] + 0.7152 * img.rgba[4 * i + 1] + 0.0722 * img.rgba[4 * i + 2];
        sum += l;
        sum2 += l * l;
    }
    double mean = sum / double(n);
    return std::sqrt(std::max(0.0, sum2 / double(n) - mean * mean));
}

// Fraction of pixels whose colour differs by more than `tol` in some channel.
double differingFraction(const Image& a, const Image& b, int tol = 8) {
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    std::size_t diff = 0, n = a.rgba.size() / 4;
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c)
            if (std::abs(int(a.rgba[4 * i + std::size_t(c)]) - int(b.rgba[4 * i + std::size_t(c)])) > tol) {
                ++diff;
                break;
            }
    return double(diff) / double(n);
}

const char* kTwoBoxes = R"({
  "dimension": 3,
  "domain": {"min": [0, 0, 0], "max": [1, 1, 1]},
  "resolution": 41,
  "occluders": [{"type": "box", "min": [0.35, 0.3, 0.0], "max": [0.55, 0.7, 0.6]},
                {"type": "sphere", "center": [0.75, 0.5, 0.3], "radius": 0.12}],
  "observer": [0.15, 0.5, 0.3]
})";

const char* kCircles2D = R"({
  "dimension": 2,
  "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.15},
                {"type": "box", "min": [0.7, 0.2], "max": [0.8, 0.4]}],
  "observer": [0.15, 0.5]
})";

}  // namespace

TEST_CASE("render writes a PNG of exactly --size that is not blank (default scene)") {
    Sandbox box;
    Result r = box.run("render --screenshot out.png --size 333x217");
    INFO(r.err);
    REQUIRE(r.code == 0);
    Image img = readPng(box / "out.png");
    CHECK(img.width == 333);
    CHECK(img.height == 217);
    CHECK(distinctColours(img) > 200);  // lit surfaces, colour map, background gradient
    CHECK(lumaStdDev(img) > 10.0);
    // Written atomically: only the PNG is left.
    CHECK(box.files() == std::vector<std::string>{"out.png"});
}

TEST_CASE("render: moving the observer changes the picture, the same observer gives the same one") {
    Sandbox box;
    writeText(box / "scene.json", kTwoBoxes);
    REQUIRE(box.run("render scene.json --size 320x240 --screenshot a.png").code == 0);
    REQUIRE(box.run("render scene.json --size 320x240 --screenshot b.png --observer 0.15,0.2,0.8").code == 0);
    REQUIRE(box.run("render scene.json --size 320x240 --screenshot c.png --observer 0.15,0.5,0.3").code == 0);
    Image a = readPng(box / "a.png"), b = readPng(box / "b.png"), c = readPng(box / "c.png");
    CHECK(differingFraction(a, b) > 0.01);
    CHECK(differingFraction(a, c) == doctest::Approx(0.0));  // --observer equal to the scene's: same picture
}

TEST_CASE("render --transparent: alpha 0 on the background, 255 on the geometry") {
    Sandbox box;
    writeText(box / "scene.json", kTwoBoxes);
    REQUIRE(box.run("render scene.json --size 300x200 --transparent --screenshot t.png").code == 0);
    REQUIRE(box.run("render scene.json --size 300x200 --screenshot o.png").code == 0);
    Image t = readPng(box / "t.png"), o = readPng(box / "o.png");
    for (auto [x, y] : {std::pair{0, 0}, {299, 0}, {0, 199}, {299, 199}}) {
        CHECK(int(t.at(x, y)[3]) == 0);
        CHECK(int(o.at(x, y)[3]) == 255);  // opaque background without the flag
    }
    // The middle of the picture is the box (opaque geometry): alpha 255, and the same colour as
    // on the opaque background (blending must not leave alpha < 1 over opaque surfaces).
    std::size_t opaque = 0, total = 0;
    for (int y = 90; y < 110; ++y)
        for (int x = 140; x < 160; ++x) {
            ++total;
            if (t.at(x, y)[3] == 255) ++opaque;
        }
    CHECK(opaque == total);
    std::size_t transparentPixels = 0;
    for (std::size_t i = 3; i < t.rgba.size(); i += 4) transparentPixels += t.rgba[i] == 0;
    CHECK(transparentPixels > t.rgba.size() / 4 / 10);  // a real background, not a corner glitch
}

TEST_CASE("render of a 2D scene: top-down view of phi and psi, not blank, observer-dependent") {
    Sandbox box;
    writeText(box / "flat.json", kCircles2D);
    REQUIRE(box.run("render flat.json --size 256x256 --screenshot a.png").code == 0);
    REQUIRE(box.run("render flat.json --size 256x256 --screenshot b.png --observer 0.5,0.9").code == 0);
    Image a = readPng(box / "a.png"), b = readPng(box / "b.png");
    CHECK(a.width == 256);
    CHECK(distinctColours(a) > 100);
    CHECK(differingFraction(a, b) > 0.05);
    // The observer is drawn as a green disc at (0.15, 0.5): some clearly green pixels.
    std::size_t green = 0;
    for (std::size_t i = 0; i + 3 < a.rgba.size(); i += 4)
        if (a.rgba[i + 1] > 120 && a.rgba[i + 1] > a.rgba[i] + 60 && a.rgba[i + 1] > a.rgba[i + 2] + 60) ++green;
    CHECK(green > 20);
}

TEST_CASE("render: bad input fails with a message naming the problem and writes no PNG") {
    Sandbox box;
    SUBCASE("malformed scene file") {
        writeText(box / "bad.json", "{\"dimension\": 3, \"observer\": [0.5, 0.5]}");
        Result r = box.run("render bad.json --screenshot out.png");
        CHECK(r.code != 0);
        CHECK(r.err.find("bad.json") != std::string::npos);
        CHECK(r.err.find("observer") != std::string::npos);
    }
    SUBCASE("missing scene file") {
        Result r = box.run("render nothere.json --screenshot out.png");
        CHECK(r.code != 0);
        CHECK(r.err.find("nothere.json") != std::string::npos);
    }
    SUBCASE("observer inside an occluder") {
        writeText(box / "scene.json", kTwoBoxes);
        Result r = box.run("render scene.json --observer 0.45,0.5,0.3 --screenshot out.png");
        CHECK(r.code != 0);
        CHECK(r.err.find("occluder") != std::string::npos);
    }
    SUBCASE("bad --size") {
        Result r = box.run("render --size 12x --screenshot out.png");
        CHECK(r.code != 0);
        CHECK(r.err.find("--size") != std::string::npos);
    }
    CHECK_FALSE(fs::exists(box / "out.png"));
    for (const std::string& f : box.files()) CHECK(f.find(".png") == std::string::npos);
}

TEST_CASE("gui --bench-frames writes the benchmark JSON with the contract's keys") {
    Sandbox box;
    writeText(box / "scene.json", kTwoBoxes);
    Result r = box.run("gui scene.json --size 320x240 --bench-frames 5 --bench-out bench.json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    nlohmann::json j = nlohmann::json::parse(readText(box / "bench.json"));
    CHECK(j["frames"].get<int>() == 5);
    for (const char* key : {"frame_ms_p50", "frame_ms_p95", "engine_ms_p50", "render_ms_p50"}) {
        INFO(key);
        REQUIRE(j.contains(key));
        CHECK(j[key].get<double>() > 0.0);
        CHECK(j[key].get<double>() < 60000.0);
    }
    CHECK(j["frame_ms_p95"].get<double>() >= j["frame_ms_p50"].get<double>());
    // A frame contains its engine work and its drawing.
    CHECK(j["frame_ms_p50"].get<double>() >= 0.5 * (j["engine_ms_p50"].get<double>() + j["render_ms_p50"].get<double>()));
    CHECK(j["frames_with_result"].get<int>() == 5);  // every scripted drag step was solved
    CHECK(box.files() == std::vector<std::string>{"bench.json", "scene.json"});
}

TEST_CASE("gui --bench-out without --bench-frames, or into a missing directory, is an error") {
    Sandbox box;
    Result r = box.run("gui --bench-out b.json");
    CHECK(r.code != 0);
    CHECK(r.err.find("--bench-frames") != std::string::npos);
    r = box.run("gui --bench-frames 2 --bench-out nodir/b.json");
    CHECK(r.code != 0);
    CHECK(r.err.find("nodir") != std::string::npos);
    // --ready-out (the interactive window's first result; tests/app/test_mouse_gl.cpp waits for it).
    r = box.run("gui --ready-out nodir/r.json");
    CHECK(r.code != 0);
    CHECK(r.err.find("nodir") != std::string::npos);
    r = box.run("gui --bench-frames 2 --ready-out r.json");
    CHECK(r.code != 0);
    CHECK(r.err.find("--ready-out") != std::string::npos);
    CHECK(box.files().empty());
}

#endif  // VANTAGE_BINARY
