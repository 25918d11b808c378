// engine/default_terrain.h: the generators of the default terrain and city are deterministic and
// plausible, and the committed assets (assets/terrain/*.tif) hold exactly their output.
// Regenerate the assets (after changing a generator) with
//     VANTAGE_REGENERATE_ASSETS=1 build-gui/bin/test_default_terrain   (or ctest -R default_terrain)
#include "engine/default_terrain.h"

#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "engine/terrain_mesh.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

using namespace vantage;

namespace {

const std::string kAssets = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/";

void checkAsset(const std::string& name, const Dem& generated) {
    const std::string path = kAssets + name;
    if (const char* regen = std::getenv("VANTAGE_REGENERATE_ASSETS"); regen && std::string(regen) == "1") {
        writeRaster(path, generated.info, generated.field.nx, generated.field.ny, generated.field.z, -9999.0);
        MESSAGE("regenerated " << path);
    }
    REQUIRE_MESSAGE(std::filesystem::exists(path), path << " is missing (VANTAGE_REGENERATE_ASSETS=1 writes it)");
    CHECK(std::filesystem::file_size(path) < 1500000u);
    Dem file = readDem(path);
    REQUIRE(file.field.nx == generated.field.nx);
    REQUIRE(file.field.ny == generated.field.ny);
    CHECK(file.field.cellX == doctest::Approx(generated.field.cellX));
    CHECK(file.field.cellY == doctest::Approx(generated.field.cellY));
    std::size_t differ = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < file.field.z.size(); ++i) {
        double d = std::abs(double(file.field.z[i]) - double(generated.field.z[i]));
        if (!(d <= 1e-3)) ++differ;  // (NaN counts as a difference)
        worst = std::max(worst, d);
    }
    CHECK_MESSAGE(differ == 0u, path << ": " << differ << " cells differ from the generator (worst " << worst
                                     << " m); regenerate with VANTAGE_REGENERATE_ASSETS=1");
}

bool same(const Dem& a, const Dem& b) {
    if (a.field.nx != b.field.nx || a.field.ny != b.field.ny || a.field.z.size() != b.field.z.size()) return false;
    for (std::size_t i = 0; i < a.field.z.size(); ++i)
        if (a.field.z[i] != b.field.z[i]) return false;
    return true;
}

}  // namespace

TEST_CASE("default terrain: deterministic, 512 x 512 cells of 20 m, hills and a valley in metres") {
    Dem a = defaultTerrain(), b = defaultTerrain();
    CHECK(same(a, b));
    CHECK(a.field.nx == 512);
    CHECK(a.field.cellX == 20.0);
    glm::dvec2 r = heightRange(a.field);
    CHECK(r.x > 100.0);
    CHECK(r.y < 1200.0);
    CHECK(r.y - r.x > 400.0);  // real relief at exaggeration 1
    CHECK(suggestedExaggeration(a.field) == 1.0);
    // The valley (south) is lower than the massif (north-west).
    CHECK(a.field.z[a.field.index(256, 380)] < a.field.z[a.field.index(128, 140)]);
    // The default observer sees part of the terrain, not all of it.
    Viewshed v = computeViewshed(a.field, defaultTerrainObserver(), ViewshedOptions{});
    const double seen = double(v.visibleCount) / double(a.field.count());
    CHECK(seen > 0.1);
    CHECK(seen < 0.8);
}

TEST_CASE("default city: deterministic, 300 x 300 cells of 1 m with buildings, streets and a plaza") {
    Dem a = defaultCity(), b = defaultCity();
    CHECK(same(a, b));
    CHECK(a.field.nx == 300);
    CHECK(a.field.cellX == 1.0);
    std::size_t buildings = 0;
    for (int r = 0; r < a.field.ny; ++r)
        for (int c = 0; c < a.field.nx; ++c)
            if (a.field.z[a.field.index(c, r)] > 48.0 - 0.007 * (c + r) + 5.0) ++buildings;
    CHECK(buildings > a.field.count() / 5);
    CHECK(buildings < a.field.count() * 3 / 4);
    CHECK(heightRange(a.field).y > 100.0);  // the tower
    TerrainMesh m = buildTerrainMesh(a.field);
    CHECK(m.wallTriangles > 1000u);  // sharp walls
    Viewshed v = computeViewshed(a.field, defaultCityObserver(), ViewshedOptions{});
    CHECK(v.state[a.field.index(140, 140)] == CellState::Visible);
    CHECK(double(v.visibleCount) / double(a.field.count()) < 0.5);  // buildings hide most streets
}

TEST_CASE("default terrain assets: assets/terrain/default_terrain.tif holds the generator's output") {
    checkAsset("default_terrain.tif", defaultTerrain());
}

TEST_CASE("default terrain assets: assets/terrain/default_city.tif holds the generator's output") {
    checkAsset("default_city.tif", defaultCity());
}
