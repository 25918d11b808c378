// `vantage viewshed --mode height --method exact` end to end on the real n43 DEM (skipped without
// ../shared): every valid cell's lowest visible altitude equals R3's (issue 12, exact heights),
// to float32 rounding, and the ground mode is that altitude less the ground.
#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "engine/terrain_sweep.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

using namespace vantage;
namespace fs = std::filesystem;

namespace {

std::string q(const std::string& path) {
    std::string s(1, '\'');
    s.append(path).append(1, '\'');
    return s;
}

int vantageViewshed(const std::string& args) {
    const std::string cmd = q(VANTAGE_BINARY) + " viewshed " + args + " >/dev/null 2>&1";
    return std::system(cmd.c_str());
}

bool sameAltitude(double a, double ref) {
    return std::abs(a - ref) <= 4.0 * std::ldexp(1.0, std::ilogb(std::max(1.0, std::abs(ref))) - 23);
}

}  // namespace

TEST_CASE("viewshed --mode height --method exact on n43: R3's lowest visible altitude on every valid cell") {
    const std::string dem = std::string(VANTAGE_SHARED_DIR) + "/data/dems/n43_utm17.tif";
    if (!fs::exists(dem)) {
        MESSAGE("skipped: " << dem << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    vantage::testing::TempDir tmp;
    const std::string h = tmp / "h.tif", g = tmp / "g.tif";
    const std::string common = q(dem) + " --observer-cell 36,72 --observer-height 2 --method exact";
    REQUIRE(vantageViewshed(common + " --mode height --out " + q(h)) == 0);
    REQUIRE(vantageViewshed(common + " --mode ground --out " + q(g)) == 0);
    const Dem d = readDem(dem), vh = readDem(h), vg = readDem(g);
    REQUIRE(vh.field.nx == d.field.nx);
    REQUIRE(vh.field.ny == d.field.ny);
    const glm::ivec2 o{36, 72};
    REQUIRE(d.field.valid(o.x, o.y));
    const double zo = double(d.field.z[d.field.index(o.x, o.y)]) + 2.0;
    const double ccd = 0.85714 / terrain_sweep::kEarthDiameter;
    std::size_t wrong = 0, wrongGround = 0, valid = 0, above = 0;
    for (int r = 0; r < d.field.ny; ++r)
        for (int c = 0; c < d.field.nx; ++c) {
            if (!d.field.valid(c, r)) continue;
            ++valid;
            const std::size_t i = d.field.index(c, r);
            const double dx = (c - o.x) * d.field.cellX, dy = (r - o.y) * d.field.cellY;
            const double d2 = dx * dx + dy * dy, dist = std::sqrt(d2);
            const double zc = d.field.z[i];
            const double s = terrain_sweep::maxCrossingSlopeR3(d.field, o, zo, {c, r}, ccd);
            const double ref = std::isfinite(s) ? std::max(zc, zo + s * dist + ccd * d2) : zc;
            wrong += !sameAltitude(vh.field.z[i], ref);
            above += ref > zc;
            // ground mode: the altitude less the ground (float32 of the difference)
            wrongGround += !(std::abs(double(vg.field.z[i]) - (ref - zc)) <= 1e-6 * std::max(1.0, std::abs(ref)) * 4);
        }
    MESSAGE("n43 --mode height --method exact: " << wrong << " of " << valid << " valid cells off R3 (" << above
                                                << " above the ground)");
    CHECK(valid > 10000);
    CHECK(above > 1000);
    CHECK(wrong == 0);
    CHECK(wrongGround == 0);
}
