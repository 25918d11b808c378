// `vantage viewshed` streamed (app/cli/viewshed_stream.h): the output equals the in-memory
// viewshed bit for bit (computeViewshed on the DEM as readDem reads it, turned into the output
// values as app/cli/viewshed.h specifies them), for every mode, on the shipped DEMs (../shared,
// skipped when absent) with observers in the middle, next to each edge and in each corner, with
// nodata and --max-distance; the stats say "streamed": true and count what the in-memory path
// counts; the runs that stay in memory say "streamed": false; a damaged tiled GeoTIFF is one
// clean error and leaves no output.
#include "engine/io/raster_io.h"
#include "engine/terrain.h"

#include "tests/engine/raster_fixtures.h"
#include "tests/command_run.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>
#include <gdal.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <sys/wait.h>

using namespace vantage;
namespace fs = std::filesystem;

namespace {

using vantage::testing::TempDir;

using vantage::testing::q;
using vantage::testing::slurp;
using Run = vantage::testing::CommandRun;
Run viewshed(const TempDir& tmp, const std::string& args) { return vantage::testing::runViewshed(tmp, args); }

std::string sharedDem(const std::string& name) { return std::string(VANTAGE_SHARED_DIR) + "/data/dems/" + name; }

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Band 1 of a raster as floats, read by GDAL.
std::vector<float> readBand(const std::string& path, int& nx, int& ny) {
    GDALAllRegister();
    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    REQUIRE(ds);
    nx = GDALGetRasterXSize(ds);
    ny = GDALGetRasterYSize(ds);
    std::vector<float> v(std::size_t(nx) * std::size_t(ny));
    REQUIRE(GDALRasterIO(GDALGetRasterBand(ds, 1), GF_Read, 0, 0, nx, ny, v.data(), nx, ny, GDT_Float32, 0, 0) == CE_None);
    GDALClose(ds);
    return v;
}

// The output the in-memory path writes (app/cli/viewshed.h): visibility bytes 255 / 0 / 0, or
// the float modes with NaN cells as `noData`.
std::vector<float> expected(const Heightfield& f, const Viewshed& v, const std::string& mode, double ht, float noData) {
    std::vector<float> out(f.count());
    for (std::size_t i = 0; i < f.count(); ++i) {
        const CellState s = v.state[i];
        if (mode == "visibility") {
            out[i] = s == CellState::Visible ? 255.0f : 0.0f;
            continue;
        }
        float val = std::numeric_limits<float>::quiet_NaN();
        if (s == CellState::Visible || s == CellState::Invisible) {
            const double lv = v.lowestVisible[i], g = f.z[i];
            if (mode == "height") val = float(lv);
            else if (mode == "ground") val = float(std::max(0.0, lv - g));
            else val = float(g + ht - lv);
        }
        out[i] = std::isnan(val) ? noData : val;
    }
    return out;
}

// Runs the command on `dem` from cell `obs` and compares the output with the in-memory result.
void checkStreamed(const TempDir& tmp, const std::string& dem, const Dem& d, glm::ivec2 obs, const std::string& mode,
                   double maxDistance, int sweepLines) {
    CAPTURE(dem);
    CAPTURE(obs.x);
    CAPTURE(obs.y);
    CAPTURE(mode);
    CAPTURE(maxDistance);
    const std::string out = tmp / "out.tif", stats = tmp / "stats.json";
    const Run r = viewshed(tmp, q(dem) + " --observer-cell " + std::to_string(obs.x) + "," + std::to_string(obs.y) +
                                    " --mode " + mode + " --max-distance " + std::to_string(maxDistance) +
                                    " --sweep-lines " + std::to_string(sweepLines) + " --out " + q(out) +
                                    " --stats " + q(stats));
    REQUIRE(r.rc == 0);
    const nlohmann::json s = nlohmann::json::parse(slurp(stats));
    CHECK(s["streamed"] == true);
    ViewshedOptions o;
    o.maxDistance = maxDistance;
    o.sweepLines = sweepLines;
    o.lowestVisible = mode != "visibility";
    const Viewshed v = computeViewshed(d.field, obs, o);
    std::size_t valid = 0, invisible = 0, oor = 0;
    for (std::size_t i = 0; i < d.field.count(); ++i) {
        valid += v.state[i] != CellState::NoData;
        invisible += v.state[i] == CellState::Invisible;
        oor += v.state[i] == CellState::OutOfRange;
    }
    CHECK(s["visible_cells"] == v.visibleCount);
    CHECK(s["valid_cells"] == valid);
    CHECK(s["invisible_cells"] == invisible);
    CHECK(s["out_of_range_cells"] == oor);
    CHECK(s["observer"]["altitude"] == v.observerAltitude);
    const float nd = mode == "visibility" ? 0.0f : float(s["nodata"].get<double>());
    int nx = 0, ny = 0;
    const std::vector<float> got = readBand(out, nx, ny);
    REQUIRE(nx == d.field.nx);
    REQUIRE(ny == d.field.ny);
    const std::vector<float> want = expected(d.field, v, mode, 0.0, nd);
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < want.size(); ++i) wrong += !sameBits(got[i], want[i]);
    CHECK(wrong == 0);
}

}  // namespace

TEST_CASE("viewshed streamed: the output equals the in-memory viewshed on the shipped DEMs, every mode") {
    if (!fs::exists(sharedDem("n43_utm17.tif"))) {
        MESSAGE("skipped: " << sharedDem("") << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    TempDir tmp;
    // n43: nodata corners; Kilauea, N42E001: real relief, the whole raster (a few M cells).
    for (const char* name : {"n43_utm17.tif", "r_volcano_northup_10m.tif", "Kilauea_utm.tif", "N42E001_filled_utm31n_90m.tif"}) {
        const std::string dem = sharedDem(name);
        const Dem d = readDem(dem);
        const Heightfield& f = d.field;
        const int x1 = f.nx - 1, y1 = f.ny - 1;
        const std::vector<glm::ivec2> cells = {{f.nx / 2, f.ny / 2}, {0, f.ny / 3}, {x1, f.ny / 2}, {f.nx / 3, 0},
                                               {f.nx / 2, y1},       {0, 0},         {x1, 0},        {0, y1},
                                               {x1, y1}};
        const bool big = f.count() > 1000000;
        for (std::size_t k = 0; k < cells.size(); ++k) {
            if (big && k > 2) break;  // the large rasters: the middle and two edges
            const glm::ivec2 obs = vantage::testing::nearestValid(f, cells[k]);
            const char* modes[] = {"visibility", "height", "ground", "psi"};
            const std::string mode = modes[k % 4];
            checkStreamed(tmp, dem, d, obs, mode, k % 3 == 1 ? 30.0 * f.cellX : 0.0, k % 2 ? 1 : 4);
        }
    }
}

TEST_CASE("viewshed streamed only where it applies: exact, ASCII output and observers files stay in memory") {
    if (!fs::exists(sharedDem("n43_utm17.tif"))) {
        MESSAGE("skipped: " << sharedDem("") << " not found");
        return;
    }
    TempDir tmp;
    const std::string dem = q(sharedDem("n43_utm17.tif")) + " --observer 621528,4817617 --observer-height 100 ";
    auto streamed = [&](const std::string& args) {
        const Run r = viewshed(tmp, dem + args + " --stats " + q(tmp / "s.json"));
        REQUIRE(r.rc == 0);
        return nlohmann::json::parse(slurp(tmp / "s.json"))["streamed"].get<bool>();
    };
    CHECK(streamed("--out " + q(tmp / "a.tif")));
    CHECK(!streamed("--method exact --out " + q(tmp / "b.tif")));
    CHECK(!streamed("--out " + q(tmp / "c.asc")));
    // The same raster either way.
    int nx = 0, ny = 0, nx2 = 0, ny2 = 0;
    const std::vector<float> a = readBand(tmp / "a.tif", nx, ny), c = readBand(tmp / "c.asc", nx2, ny2);
    CHECK(a == c);
}

TEST_CASE("viewshed streamed: a damaged tiled DEM is one clean error and writes nothing") {
    TempDir tmp;
    GDALAllRegister();
    const int n = 512;
    GDALDatasetH mem = GDALCreate(GDALGetDriverByName("MEM"), "", n, n, 1, GDT_Float32, nullptr);
    REQUIRE(mem);
    std::vector<float> z(std::size_t(n) * n);
    for (std::size_t i = 0; i < z.size(); ++i) z[i] = float((i * 2654435761u) % 1000u);  // poorly compressible
    REQUIRE(GDALRasterIO(GDALGetRasterBand(mem, 1), GF_Write, 0, 0, n, n, z.data(), n, n, GDT_Float32, 0, 0) == CE_None);
    const char* co[] = {"COMPRESS=DEFLATE", "TILED=YES", "BLOCKXSIZE=64", "BLOCKYSIZE=64", nullptr};
    const std::string full = tmp / "full.tif", bad = tmp / "bad.tif";
    GDALDatasetH out = GDALCreateCopy(GDALGetDriverByName("GTiff"), full.c_str(), mem, FALSE, const_cast<char**>(co),
                                      nullptr, nullptr);
    REQUIRE(out);
    GDALClose(out);
    GDALClose(mem);
    fs::copy_file(full, bad);
    {  // tiles past the middle overwritten; the size and the header kept (the streamed reader opens it)
        std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
        const std::size_t size = fs::file_size(bad);
        f.seekp(std::streamoff(size / 2));
        const std::string junk(size / 4, '\xff');
        f.write(junk.data(), std::streamsize(junk.size()));
    }
    const Run ok = viewshed(tmp, q(full) + " --observer-cell 10,10 --out " + q(tmp / "ok.tif") + " --stats " +
                                     q(tmp / "ok.json"));
    CHECK(ok.rc == 0);
    CHECK(nlohmann::json::parse(slurp(tmp / "ok.json"))["streamed"] == true);
    for (const char* mode : {"visibility", "height"}) {
        const Run r = viewshed(tmp, q(bad) + " --observer-cell 10,10 --mode " + mode + " --out " + q(tmp / "out.tif"));
        CHECK(r.rc == 1);
        CHECK(r.err.rfind("vantage: error: ", 0) == 0);
        CHECK(r.err.find("bad.tif") != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);  // one line
        CHECK(!fs::exists(tmp / "out.tif"));
        int temps = 0;  // no temporary file left either
        for (const auto& e : fs::directory_iterator(tmp.path))
            temps += e.path().filename().string().find("out.tif") != std::string::npos;
        CHECK(temps == 0);
    }
}
