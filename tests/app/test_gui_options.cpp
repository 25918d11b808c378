// app/cli/gui_options.h: which rasters `gui` reads before its window opens and which it leaves to
// the window's load job (issue 13: load progress in the panel when a large raster is given on
// the command line), and that the option checks are the same either way.
#include "app/cli/gui_options.h"

#include "engine/error.h"
#include "engine/io/raster_io.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

using namespace vantage;
using vantage::testing::TempDir;
namespace fs = std::filesystem;

namespace {

// An nx x ny float GeoTIFF (the fast path's own writer), UTM-like georeferencing, 30 m cells,
// heights from the cell index, nodata (NaN) at (nodataCol, nodataRow).
void writeDem(const std::string& path, int nx, int ny, int nodataCol, int nodataRow) {
    RasterInfo info;
    const double gt[6] = {500000.0, 30.0, 0.0, 4200000.0, 0.0, -30.0};
    std::copy(gt, gt + 6, info.geoTransform);
    std::vector<float> z(std::size_t(nx) * std::size_t(ny));
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) z[std::size_t(j) * nx + i] = float((i * 7 + j * 3) % 500);
    z[std::size_t(nodataRow) * nx + nodataCol] = std::numeric_limits<float>::quiet_NaN();
    writeRaster(path, info, nx, ny, z, -9999.0);
}

cli::GuiOptions guiOn(const std::string& path, const std::string& cell) {
    cli::GuiOptions o;
    o.scene.scenePath = path;
    o.terrain.observerCell = cell;
    return o;
}

std::string messageOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return {};
}

}  // namespace

TEST_CASE("gui: a large GeoTIFF is read in the window, its header and observer checked before") {
    TempDir tmp;
    // 2100 x 2100 = 4.41 M cells: over the 4 Mi-cell line; 1000 x 1000 below it.
    const std::string big = tmp / "big.tif", small = tmp / "small.tif";
    writeDem(big, 2100, 2100, 2000, 1500);
    writeDem(small, 1000, 1000, 900, 700);

    const cli::GuiLaunch g = cli::checkGuiOptions(guiOn(big, "1000,1200"));
    REQUIRE(g.terrain);
    CHECK(g.terrain->dem == nullptr);  // left to the window's load job
    REQUIRE(g.terrain->observerCell);
    CHECK(*g.terrain->observerCell == glm::ivec2(1000, 1200));
    CHECK(g.terrain->source == big);

    // --observer X,Y becomes the cell through the header's geotransform (cell centres at
    // 500015 + 30 i, 4199985 - 30 j).
    cli::GuiOptions byXY = guiOn(big, "");
    byXY.scene.observer = "530015,4163985";
    const cli::GuiLaunch gx = cli::checkGuiOptions(byXY);
    REQUIRE(gx.terrain->observerCell);
    CHECK(*gx.terrain->observerCell == glm::ivec2(1000, 1200));

    // The checks that need the cells are made before the window all the same.
    std::string m = messageOf([&] { (void)cli::checkGuiOptions(guiOn(big, "2000,1500")); });
    CHECK(m.find("--observer-cell") != std::string::npos);
    CHECK(m.find("nodata") != std::string::npos);
    m = messageOf([&] { (void)cli::checkGuiOptions(guiOn(big, "2100,5")); });
    CHECK(m.find("outside the raster (2100 x 2100 cells") != std::string::npos);
    byXY.scene.observer = "400000,4163985";
    m = messageOf([&] { (void)cli::checkGuiOptions(byXY); });
    CHECK(m.find("--observer") != std::string::npos);

    // The same messages as for a raster read before the window.
    const std::string ms = messageOf([&] { (void)cli::checkGuiOptions(guiOn(small, "900,700")); });
    CHECK(ms.find("--observer-cell: observer cell (900, 700) is nodata") != std::string::npos);

    // Small rasters, and `render` (one picture: nothing to show progress in), read it now.
    const cli::GuiLaunch gs = cli::checkGuiOptions(guiOn(small, "10,10"));
    REQUIRE(gs.terrain);
    REQUIRE(gs.terrain->dem != nullptr);
    CHECK(gs.terrain->dem->field.nx == 1000);
    cli::RenderOptions r;
    r.scene.scenePath = big;
    r.terrain.observerCell = "1000,1200";
    r.screenshot = tmp / "shot.png";
    const cli::RenderLaunch rl = cli::checkRenderOptions(r);
    REQUIRE(rl.terrain);
    REQUIRE(rl.terrain->dem != nullptr);
    CHECK(rl.terrain->dem->field.count() == std::size_t(2100) * 2100);

    // A file that is not a raster still fails before the window.
    {
        std::ofstream g2(tmp / "garbage.tif");
        g2 << "II*\0 this is not a TIFF";
    }
    m = messageOf([&] { (void)cli::checkGuiOptions(guiOn(tmp / "garbage.tif", "")); });
    CHECK(m.find("garbage.tif") != std::string::npos);
}
