// A bare mesh file as the scene argument of `vantage render` and `vantage gui` (issue 11,
// docs/meshes.md): .obj/.ply/.stl/.off become the scene around the mesh (meshScene, through
// loadScene), the same picture as that scene written out as JSON; a missing, unreadable or
// enclosing-nothing mesh fails with a message naming the file and writes nothing. Runs the built
// binary under a display (label "gl").
#ifdef VANTAGE_BINARY

#include "engine/io/mesh_source.h"
#include "engine/io/scene.h"

#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

namespace fs = std::filesystem;
using namespace vantage::testing;

namespace {

const std::string kMeshes = std::string(VANTAGE_SOURCE_DIR) + "/assets/meshes/";

std::size_t differingPixels(const Image& a, const Image& b) {
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    std::size_t diff = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4)
        for (int c = 0; c < 4; ++c)
            if (std::abs(int(a.rgba[i + std::size_t(c)]) - int(b.rgba[i + std::size_t(c)])) > 2) {
                ++diff;
                break;
            }
    return diff;
}

std::size_t distinctColours(const Image& img) {
    std::set<std::uint32_t> seen;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
        seen.insert(std::uint32_t(img.rgba[i]) << 16 | std::uint32_t(img.rgba[i + 1]) << 8 | img.rgba[i + 2]);
    return seen.size();
}

}  // namespace

TEST_CASE("render MESH.obj / .off: the scene around the mesh, the same picture as that scene's JSON") {
    Sandbox box;
    for (const char* name : {"cube.obj", "icosphere.off"}) {
        INFO(name);
        fs::copy_file(kMeshes + name, box / name);
        // The scene meshScene makes, written out (absolute mesh path, domain, resolution, observer).
        writeText(box / "same.json", vantage::sceneToJson(vantage::meshScene((box / name).string())));
        const Result m = box.run(std::string("render ") + name + " --resolution 41 --size 320x240 --screenshot m.png");
        INFO(m.err);
        REQUIRE(m.code == 0);
        const Result j = box.run("render same.json --resolution 41 --size 320x240 --screenshot j.png");
        INFO(j.err);
        REQUIRE(j.code == 0);
        const Image a = readPng(box / "m.png"), b = readPng(box / "j.png");
        CHECK(a.width == 320);
        CHECK(a.height == 240);
        CHECK(distinctColours(a) > 100);  // lit mesh, shadow colours, background
        CHECK(differingPixels(a, b) == 0);
        fs::remove(box / name);
        fs::remove(box / "same.json");
        fs::remove(box / "m.png");
        fs::remove(box / "j.png");
    }
}

TEST_CASE("gui MESH.obj opens the scene around the mesh (--bench-frames)") {
    Sandbox box;
    fs::copy_file(kMeshes + "cube.obj", box / "cube.obj");
    const Result r = box.run("gui cube.obj --resolution 33 --size 320x240 --bench-frames 3 --bench-out bench.json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    const nlohmann::json j = nlohmann::json::parse(readText(box / "bench.json"));
    CHECK(j["frames"].get<int>() == 3);
    CHECK(j["frames_with_result"].get<int>() == 3);
}

TEST_CASE("render and gui with a bad mesh path fail with a message naming the file, and write nothing") {
    Sandbox box;
    SUBCASE("missing mesh file (render)") {
        const Result r = box.run("render nothere.obj --screenshot out.png");
        CHECK(r.code != 0);
        CHECK(r.err.find("nothere.obj") != std::string::npos);
        CHECK(r.err.find("no such mesh file") != std::string::npos);
    }
    SUBCASE("missing mesh file (gui)") {
        const Result r = box.run("gui nothere.stl --bench-frames 2 --bench-out bench.json");
        CHECK(r.code != 0);
        CHECK(r.err.find("nothere.stl") != std::string::npos);
        CHECK(r.err.find("no such mesh file") != std::string::npos);
    }
    SUBCASE("unreadable mesh data") {
        writeText(box / "junk.ply", "this is not a ply file\n");
        const Result r = box.run("render junk.ply --screenshot out.png");
        CHECK(r.code != 0);
        CHECK(r.err.find("junk.ply") != std::string::npos);
    }
    SUBCASE("a mesh that encloses nothing (one triangle)") {
        writeText(box / "sheet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        const Result r = box.run("render sheet.obj --screenshot out.png");
        CHECK(r.code != 0);
        CHECK(r.err.find("sheet.obj") != std::string::npos);
        CHECK(r.err.find("encloses nothing") != std::string::npos);
    }
    for (const std::string& f : box.files()) {
        CHECK(f.find(".png") == std::string::npos);
        CHECK(f != "bench.json");
    }
}

#endif
