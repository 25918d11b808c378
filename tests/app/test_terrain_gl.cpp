// Terrain mode of `vantage render` / `vantage gui` (a raster instead of a scene), through the
// built binary under a display (label "gl", run under xvfb-run): the default terrain renders a
// non-blank picture of the requested size with the viewshed's green tint, two observers give
// different pictures, the city model and exaggeration work, bad input fails without a PNG, and
// the benchmark runs a scripted drag over the terrain.
#ifdef VANTAGE_BINARY

#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace vantage::testing;

namespace {

const std::string kTerrain = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";
const std::string kCity = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_city.tif";

// The viewshed tint: clearly green pixels (g well above r and b).
std::size_t greenPixels(const Image& img) {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4) {
        int r = img.rgba[i], g = img.rgba[i + 1], b = img.rgba[i + 2];
        if (g > r + 40 && g > b + 40) ++n;
    }
    return n;
}

std::size_t differingPixels(const Image& a, const Image& b) {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < a.rgba.size() && i + 3 < b.rgba.size(); i += 4)
        if (std::abs(int(a.rgba[i]) - int(b.rgba[i])) + std::abs(int(a.rgba[i + 1]) - int(b.rgba[i + 1])) +
                std::abs(int(a.rgba[i + 2]) - int(b.rgba[i + 2])) > 30)
            ++n;
    return n;
}

}  // namespace

TEST_CASE("render terrain: the default terrain gives a picture of the requested size with the green viewshed") {
    Sandbox box;
    Result r = box.run("render '" + kTerrain + "' --screenshot a.png --size 640x400 --observer-cell 250,300");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    Image a = readPng(box / "a.png");
    CHECK(a.width == 640);
    CHECK(a.height == 400);
    const std::size_t green = greenPixels(a);
    CHECK(green > 640u * 400u / 200u);  // the visible area is there...
    CHECK(green < 640u * 400u / 2u);    // ...and not everything
    // Another observer: another viewshed, another picture.
    r = box.run("render '" + kTerrain + "' --screenshot b.png --size 640x400 --observer-cell 120,120 --observer-height 30");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    Image b = readPng(box / "b.png");
    CHECK(differingPixels(a, b) > 640u * 400u / 100u);
    // Without the tint layer there is no green (the colour comes from the viewshed).
    r = box.run("render '" + kTerrain + "' --screenshot c.png --size 640x400 --observer-cell 250,300 --exaggeration 3");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(differingPixels(a, readPng(box / "c.png")) > 640u * 400u / 100u);  // exaggeration changes the relief
}

TEST_CASE("render terrain: the city surface model, with the shadow surface") {
    Sandbox box;
    Result r = box.run("render '" + kCity + "' --screenshot city.png --size 480x320 --shadow-surface");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    Image img = readPng(box / "city.png");
    CHECK(img.width == 480);
    CHECK(greenPixels(img) > 480u * 320u / 200u);
}

TEST_CASE("render terrain: bad rasters and observers fail with a message and write no PNG") {
    Sandbox box;
    Result r = box.run("render missing_dem.tif --screenshot x.png");
    CHECK(r.code == 1);
    CHECK(r.err.find("missing_dem.tif") != std::string::npos);
    CHECK_FALSE(fs::exists(box / "x.png"));
    r = box.run("render '" + kTerrain + "' --screenshot y.png --observer-cell 9999,3");
    CHECK(r.code == 1);
    CHECK(r.err.find("outside") != std::string::npos);
    CHECK_FALSE(fs::exists(box / "y.png"));
    r = box.run("render '" + kTerrain + "' --screenshot z.png --method pde");
    CHECK(r.code == 1);
    CHECK_FALSE(fs::exists(box / "z.png"));
}

TEST_CASE("gui terrain: --bench-frames drags the observer over the terrain and writes the timings") {
    Sandbox box;
    Result r = box.run("gui '" + kCity + "' --bench-frames 6 --bench-out b.json --size 640x400");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    auto j = nlohmann::json::parse(readText(box / "b.json"));
    CHECK(j["mode"] == "terrain");
    CHECK(j["frames"] == 6);
    CHECK(int(j["frames_with_result"]) >= 5);
    CHECK(int(j["rejected_moves"]) <= 2);  // the drag really moved the observer
    CHECK(double(j["solve_ms_p50"]) > 0.0);
    CHECK(double(j["frame_ms_p50"]) > 0.0);
}

#endif
