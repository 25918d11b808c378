// Heightfield occluders in scene files (engine/io/scene.h, type "heightfield"): the parser's
// fields, default grid, origin, crop, stride and round trip, its messages, and the reading and
// resampling step it hands the spec to (engine/io/heightfield_source.h), with the field each
// error names (InputError::field). The 3D solves on heightfields: test_heightfield_occluder.cpp.
#include "engine/error.h"
#include "engine/io/heightfield_source.h"
#include "engine/io/scene.h"
#include "engine/level_set.h"
#include "tests/engine/input_error_of.h"
#include "tests/engine/raster_fixtures.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

using namespace vantage;
using testing::inputErrorOf;
using testing::makeRaster;
using testing::writeAsc;
using testing::writeText;
namespace fs = std::filesystem;

namespace {

std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("heightfield scene: fields, default grid, origin, crop, stride, round trip") {
    testing::TempDir dir("vantage-hf");
    // 6 x 5 cells of 3 m, z = col + 10 row (row 0 north, so the south-west cell is the highest
    // of its column), one nodata cell.
    Heightfield h = makeRaster(6, 5, 3.0, [](double x, double y) { return x / 3.0 + 10.0 * (4 - y / 3.0); });
    h.z[h.index(5, 0)] = std::numeric_limits<float>::quiet_NaN();
    fs::create_directory(dir.path / "sub");
    writeAsc(dir / "sub/t.asc", h);
    writeText(dir / "a.json", R"({"dimension": 3, "occluders": [{"type": "heightfield", "file": "sub/t.asc"}],
                                  "observer": [1, 1, 60]})");
    Scene s = loadScene(dir / "a.json");
    const HeightfieldOccluder& hf = s.occluders3.heightfields.at(0);
    CHECK(hf.field->nx == 6);
    CHECK(hf.field->cellX == 3.0);
    CHECK(fs::path(hf.source.file).is_absolute());
    CHECK(fs::equivalent(hf.source.file, dir.path / "sub/t.asc"));
    // Default domain: the rectangle of cell centres, z from min - R/16 to max + R/2 (R = 45 - 0).
    CHECK(s.domainMin.x == 0.0);
    CHECK(s.domainMax.x == doctest::Approx(15.0));
    CHECK(s.domainMax.y == doctest::Approx(12.0));
    CHECK(s.domainMin.z == doctest::Approx(-45.0 / 16));
    CHECK(s.domainMax.z >= 45.0 + 22.5);
    CHECK(s.resolution == glm::ivec3(6, 5, s.resolution.z));
    Grid3 g = s.grid<3>();
    CHECK(g.spacing.x == doctest::Approx(3.0));
    CHECK(g.spacing.z == doctest::Approx(std::min(3.0, (45.0 * 1.5625) / 48)));
    CHECK(g.n[2] >= 49);
    // y is north: the south-west cell (col 0, last row: height 40) sits at the origin.
    CHECK(hf.height(0.0, 0.0) == doctest::Approx(40.0));
    CHECK(hf.height(0.0, 12.0) == doctest::Approx(0.0));
    CHECK(hf.height(3.0, 0.0) == doctest::Approx(41.0));
    CHECK(hf.height(4.5, 1.5) == doctest::Approx(36.5));

    // origin, vertical_scale, cell_size, crop, stride.
    writeText(dir / "b.json", R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [1, 1, 1]}, "resolution": 9,
        "occluders": [{"type": "heightfield", "file": "sub/t.asc", "origin": [100, 200, -5], "vertical_scale": 2,
                       "cell_size": 0.5, "crop": [1, 0, 5, 5], "stride": 2}],
        "observer": [0.5, 0.5, 0.5]})");
    Scene b = loadScene(dir / "b.json");
    CHECK(b.domainMax == glm::dvec3(1.0));  // an explicit domain and resolution are kept
    CHECK(b.resolution == glm::ivec3(9));
    const HeightfieldOccluder& hb = b.occluders3.heightfields.at(0);
    CHECK(hb.field->nx == 3);  // columns 1, 3, 5
    CHECK(hb.field->ny == 3);  // rows 0, 2, 4
    CHECK(hb.field->cellX == 1.0);
    // Cell (col 0, last row) = file (1, 4): height (1 + 40) * 2 - 5 at the origin.
    CHECK(hb.cellCentre(0, 2) == glm::dvec3(100.0, 200.0, 77.0));
    CHECK(hb.cellCentre(1, 0) == glm::dvec3(101.0, 202.0, 2.0 * (3 + 0) - 5.0));
    CHECK(std::isnan(hb.cellCentre(2, 0).z));  // file (5, 0) is nodata

    // Round trip: the absolute path, domain and resolution are written out.
    for (const Scene* sc : {&s, &b}) {
        Scene back = parseScene(sceneToJson(*sc), "/elsewhere/copy.json");
        CHECK(sceneToJson(back) == sceneToJson(*sc));
        REQUIRE(back.occluders3.heightfields.size() == 1);
        CHECK(back.occluders3.heightfields[0].field->z.size() == sc->occluders3.heightfields[0].field->z.size());
        CHECK(back.domainMax == sc->domainMax);
        CHECK(back.resolution == sc->resolution);
    }
    // A heightfield together with boxes writes valid JSON.
    writeText(dir / "c.json", R"({"dimension": 3, "occluders": [{"type": "box", "min": [1, 1, 0], "max": [2, 2, 50]},
        {"type": "heightfield", "file": "sub/t.asc"}], "observer": [1, 1, 60]})");
    Scene c = loadScene(dir / "c.json");
    CHECK(c.domainMax.z >= 50.0 + 25.0);  // the box is in the default domain
    CHECK(sceneToJson(parseScene(sceneToJson(c), "x.json")) == sceneToJson(c));
}

TEST_CASE("heightfield scene: bad input names the file, the field and what was expected") {
    testing::TempDir dir("vantage-hf");
    Heightfield h = makeRaster(4, 4, 1.0, [](double x, double) { return x; });
    writeAsc(dir / "t.asc", h);
    Heightfield allNodata = h;
    for (float& z : allNodata.z) z = std::numeric_limits<float>::quiet_NaN();
    writeAsc(dir / "void.asc", allNodata);
    writeText(dir / "junk.tif", "not a raster");
    auto err = [&](const std::string& occ, int dim = 3) {
        std::string obs = dim == 3 ? "[0.5, 0.5, 0.5]" : "[0.5, 0.5]";
        writeText(dir / "s.json", "{\"dimension\": " + std::to_string(dim) + ", \"occluders\": [" + occ +
                                      "], \"observer\": " + obs + "}");
        return errorOf([&] { loadScene(dir / "s.json"); });
    };
    auto has = [](const std::string& msg, const std::string& part) {
        INFO("message: " << msg << " / expected part: " << part);
        CHECK(msg.find(part) != std::string::npos);
    };
    std::string m = err(R"({"type": "heightfield", "file": "missing.tif"})");
    has(m, "s.json: occluders[0].file: ");
    has(m, "missing.tif");
    m = err(R"({"type": "heightfield", "file": "junk.tif"})");
    has(m, "occluders[0].file: ");
    has(m, "junk.tif");
    has(err(R"({"type": "heightfield"})"), "occluders[0]: missing required key \"file\"");
    has(err(R"({"type": "heightfield", "file": 3})"), "occluders[0].file: expected the raster file name");
    has(err(R"({"type": "heightfield", "file": ""})"), "occluders[0].file: expected the raster file name");
    has(err(R"({"type": "heightfield", "file": "t.asc", "vertical_scale": "big"})"),
        "occluders[0].vertical_scale: expected a positive number, got \"big\"");
    has(err(R"({"type": "heightfield", "file": "t.asc", "vertical_scale": 0})"),
        "occluders[0].vertical_scale: expected a positive number, got 0");
    has(err(R"({"type": "heightfield", "file": "t.asc", "cell_size": -1})"),
        "occluders[0].cell_size: expected a positive number");
    has(err(R"({"type": "heightfield", "file": "t.asc", "origin": [1, 2]})"),
        "occluders[0].origin: expected the origin, an array of 3 numbers");
    has(err(R"({"type": "heightfield", "file": "t.asc", "stride": 0})"),
        "occluders[0].stride: expected a whole number >= 1, got 0");
    has(err(R"({"type": "heightfield", "file": "t.asc", "stride": 1.5})"), "occluders[0].stride: expected a whole number");
    has(err(R"({"type": "heightfield", "file": "t.asc", "stride": 4})"), "at least 2 x 2 cells");
    has(err(R"({"type": "heightfield", "file": "t.asc", "crop": [0, 0, 2]})"),
        "occluders[0].crop: expected [col0, row0, ncols, nrows]");
    has(err(R"({"type": "heightfield", "file": "t.asc", "crop": [-1, 0, 2, 2]})"),
        "occluders[0].crop[0]: expected a whole number >= 0");
    has(err(R"({"type": "heightfield", "file": "t.asc", "crop": [3, 0, 2, 2]})"),
        "occluders[0].crop: the crop [3, 0, 2, 2] does not fit in the raster of 4 x 4 cells");
    has(err(R"({"type": "heightfield", "file": "t.asc", "crop": [0, 0, 1, 4]})"), "at least 2 x 2 cells");
    has(err(R"({"type": "heightfield", "file": "void.asc"})"), "occluders[0].file: every cell of the heightfield is nodata");
    m = err(R"({"type": "heightfield", "file": "t.asc", "scale": 2})");
    has(m, "occluders[0].scale: unknown key");
    has(m, "\"vertical_scale\"");
    has(err(R"({"type": "heightfield", "file": "t.asc"})", 2), "occluders[0].type: \"heightfield\" is not available in a 2D scene");
    // The default grid is capped (a relief of 3e8 cells needs that many nodes in z).
    has(err(R"({"type": "heightfield", "file": "t.asc", "vertical_scale": 1e8})"),
        "resolution: the default grid of the heightfield");
}

TEST_CASE("resampleHeightfield: crop, stride, vertical scale, cell size, each refusal naming its key") {
    // z = 10 col + row on a 7 x 5 raster of 2 m cells: every cell of the result tells where it came from.
    Heightfield in;
    in.nx = 7;
    in.ny = 5;
    in.cellX = in.cellY = 2.0;
    in.z.resize(in.count());
    for (int r = 0; r < in.ny; ++r)
        for (int c = 0; c < in.nx; ++c) in.z[in.index(c, r)] = float(10 * c + r);
    in.z[in.index(3, 1)] = std::numeric_limits<float>::quiet_NaN();

    HeightfieldOccluder::Source src;
    src.crop = {1, 1, 5, 3};  // columns 1..5, rows 1..3
    src.stride = 2;           // columns 1, 3, 5; rows 1, 3
    src.verticalScale = 0.5;
    Heightfield out = resampleHeightfield(in, src);
    REQUIRE(out.nx == 3);
    REQUIRE(out.ny == 2);
    CHECK(out.cellX == 4.0);  // the raster's 2 m times the stride
    CHECK(out.cellY == 4.0);
    for (int r = 0; r < out.ny; ++r)
        for (int c = 0; c < out.nx; ++c) {
            const int fc = 1 + 2 * c, fr = 1 + 2 * r;
            if (fc == 3 && fr == 1) CHECK(std::isnan(out.z[out.index(c, r)]));  // nodata stays nodata
            else CHECK(out.z[out.index(c, r)] == doctest::Approx(0.5 * (10 * fc + fr)));
        }
    // No crop, stride 1, a cell size given: the whole raster, cells resized, heights as they are.
    HeightfieldOccluder::Source whole;
    whole.cellSize = 30.0;
    Heightfield all = resampleHeightfield(in, whole);
    CHECK(all.nx == 7);
    CHECK(all.ny == 5);
    CHECK(all.cellX == 30.0);
    CHECK(all.z[all.index(6, 4)] == in.z[in.index(6, 4)]);

    HeightfieldOccluder::Source bad = whole;
    bad.crop = {5, 0, 3, 2};  // columns 5..7 of 7
    InputError e = inputErrorOf([&] { resampleHeightfield(in, bad); });
    CHECK(e.field == "crop");
    CHECK(e.reason == "the crop [5, 0, 3, 2] does not fit in the raster of 7 x 5 cells");
    CHECK(std::string(e.what()) == "crop: " + e.reason);
    bad.crop = {0, 0, 3, 1};  // one row
    e = inputErrorOf([&] { resampleHeightfield(in, bad); });
    CHECK(e.field == "crop");
    CHECK(e.reason == "the heightfield needs at least 2 x 2 cells, got 3 x 1");
    HeightfieldOccluder::Source strided;
    strided.stride = 4;  // 2 x 2 from 7 x 5: fine; stride 5: 2 x 1
    CHECK(resampleHeightfield(in, strided).nx == 2);
    strided.stride = 5;
    e = inputErrorOf([&] { resampleHeightfield(in, strided); });
    CHECK(e.field == "file");  // no crop: the file itself is too small for the stride
    CHECK(e.reason == "the heightfield needs at least 2 x 2 cells, got 2 x 1 (after the stride)");
    Heightfield voids = in;
    for (float& z : voids.z) z = std::numeric_limits<float>::quiet_NaN();
    e = inputErrorOf([&] { resampleHeightfield(voids, whole); });
    CHECK(e.field == "file");
    CHECK(e.reason == "every cell of the heightfield is nodata");
}

TEST_CASE("loadHeightfield reads the raster then resamples, an unreadable file naming the key \"file\"") {
    testing::TempDir dir("vantage-hf-load");
    Heightfield h = makeRaster(5, 4, 3.0, [](double x, double y) { return x + 100.0 * y; });
    writeAsc(dir / "t.asc", h);
    HeightfieldOccluder::Source src;
    src.file = dir / "t.asc";
    src.crop = {1, 0, 4, 4};
    auto f = loadHeightfield(src);
    REQUIRE(f);
    CHECK(f->nx == 4);
    CHECK(f->ny == 4);
    CHECK(f->cellX == doctest::Approx(3.0));
    CHECK(f->z[f->index(0, 0)] == doctest::Approx(h.z[h.index(1, 0)]));
    src.file = dir / "missing.tif";
    const InputError e = inputErrorOf([&] { loadHeightfield(src); });
    CHECK(e.field == "file");
    CHECK(e.reason.find("missing.tif") != std::string::npos);
}

TEST_CASE("scene parser errors carry the JSON path as InputError::field") {
    testing::TempDir dir("vantage-hf-field");
    writeAsc(dir / "t.asc", makeRaster(4, 4, 1.0, [](double x, double) { return x; }));
    auto fieldOf = [&](const std::string& json) {
        writeText(dir / "s.json", json);
        return inputErrorOf([&] { loadScene(dir / "s.json"); }).field;
    };
    CHECK(fieldOf(R"({"dimension": 3, "observer": [0.5, 0.5, 0.5],
                      "occluders": [{"type": "heightfield", "file": "t.asc", "crop": [3, 0, 2, 2]}]})") ==
          "occluders[0].crop");
    CHECK(fieldOf(R"({"dimension": 3, "observer": [0.5, 0.5, 0.5],
                      "occluders": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]},
                                    {"type": "heightfield", "file": "nope.asc"}]})") == "occluders[1].file");
    CHECK(fieldOf(R"({"dimension": 3, "observer": [0.5, 0.5, 0.5],
                      "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": -1}]})") ==
          "occluders[0].radius");
    CHECK(fieldOf(R"({"dimension": 3, "observer": [0.5, 0.5]})") == "observer");
    CHECK(fieldOf(R"({"dimension": 3, "dimension": 3, "observer": [0.5, 0.5, 0.5]})") == "dimension");
    CHECK(fieldOf(R"({"dimension": 3, "observer": [0.5, 0.5, 0.5)") == "");  // a syntax error: no field
}
