// `vantage viewshed` end to end (the built binary): a synthetic DEM with a known answer (a flat
// plane with one wall), every output mode, the cumulative viewshed, the stats JSON, every error
// case (non-zero exit, a message, no output file), and on the real n43 DEM (skipped without
// ../shared) the exact method against the brute-force R3 line of sight on every cell.
#include "engine/io/raster_io.h"
#include "engine/terrain.h"

#include "tests/command_run.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>
#include <gdal.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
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

// The wall scene: nx x ny cells of 1 m, ground 0, a wall of height kWall on column kWallCol over
// every row, one nodata cell. Georeferenced: cell (c, r) has its centre at
// (kX0 + c + 0.5, kY0 - r - 0.5), UTM zone 33N.
constexpr int kNx = 41, kNy = 21, kWallCol = 15;
constexpr double kWall = 10.0, kX0 = 1000.0, kY0 = 2000.0;
const glm::ivec2 kNoDataCell{2, 3};

RasterInfo wallInfo() {
    RasterInfo info;
    const double gt[6] = {kX0, 1.0, 0.0, kY0, 0.0, -1.0};
    std::copy(gt, gt + 6, info.geoTransform);
    return info;
}

void writeWallDem(const std::string& path) {
    std::vector<float> z(std::size_t(kNx) * kNy, 0.0f);
    for (int r = 0; r < kNy; ++r) z[std::size_t(r) * kNx + kWallCol] = float(kWall);
    z[std::size_t(kNoDataCell.y) * kNx + kNoDataCell.x] = std::numeric_limits<float>::quiet_NaN();
    writeRaster(path, wallInfo(), kNx, kNy, z, -9999.0);
}

// 'path' for the shell (built with append: GCC 12 warns falsely on "'" + std::string).
float at(const Dem& d, int c, int r) { return d.field.z[d.field.index(c, r)]; }

// Lowest visible altitude behind the wall, eye at height h0 over flat ground at column oc,
// no curvature: the sight line grazes the wall top (R3: the wall column is a grid line at
// height kWall), so at column c the altitude is h0 + (kWall - h0) (c - oc) / (kWallCol - oc).
double shadowBehindWall(int c, int oc, double h0) { return h0 + (kWall - h0) * double(c - oc) / double(kWallCol - oc); }

}  // namespace

TEST_CASE("viewshed --help") {
    TempDir tmp;
    Run r = viewshed(tmp, "--help");
    CHECK(r.rc == 0);
    for (const char* opt : {"--observer", "--observer-cell", "--observer-height", "--target-height", "--max-distance",
                            "--curvature-coefficient", "--mode", "--method", "--observers", "--visible-value",
                            "--invisible-value", "--out-of-range-value", "--out", "--stats"})
        CHECK(r.out.find(opt) != std::string::npos);
}

TEST_CASE("viewshed: the default --sweep-lines follows the mode (2 for visibility, 4 for the altitude modes), as the stats say") {
    // engine/terrain.h, defaultSweepLines: the states alone within the compute budget, the lowest
    // visible altitude at the line count whose heights beat gdal's DEM mode.
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    struct Want {
        std::string args;
        int lines;
    };
    for (const Want& w : {Want{"", defaultSweepLines(false)}, Want{"--mode height", defaultSweepLines(true)},
                          Want{"--mode ground", defaultSweepLines(true)}, Want{"--mode psi", defaultSweepLines(true)},
                          Want{"--sweep-lines 3", 3}, Want{"--mode height --sweep-lines 1", 1}}) {
        CAPTURE(w.args);
        const std::string out = tmp / "o.tif", stats = tmp / "s.json";
        Run r = viewshed(tmp, q(tmp / "wall.tif") + " --observer-cell 5,10 " + w.args + " --out " + q(out) + " --stats " +
                                  q(stats));
        REQUIRE(r.rc == 0);
        CHECK(nlohmann::json::parse(slurp(stats))["sweep_lines"] == w.lines);
    }
    CHECK(defaultSweepLines(false) == 2);
    CHECK(defaultSweepLines(true) == 4);
    CHECK(ViewshedOptions{}.sweepLines == defaultSweepLines(ViewshedOptions{}.lowestVisible));
}

TEST_CASE("viewshed: a wall hides what lies behind it (visibility mode, both methods, stats)") {
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    for (const char* method : {"sweep", "exact"}) {
        CAPTURE(method);
        const std::string out = tmp / (std::string("vis-") + method + ".tif"), stats = tmp / "s.json";
        Run r = viewshed(tmp, q(tmp / "wall.tif") + " --observer-cell 5,10 --curvature-coefficient 0 --method " +
                                  method + " --visible-value 200 --invisible-value 50 --out " + q(out) + " --stats " +
                                  q(stats));
        REQUIRE(r.rc == 0);
        CHECK(r.err.empty());
        CHECK(r.out.find("visible") != std::string::npos);
        Dem v = readDem(out);
        REQUIRE(v.field.nx == kNx);
        REQUIRE(v.field.ny == kNy);
        for (int k = 0; k < 6; ++k) CHECK(v.info.geoTransform[k] == wallInfo().geoTransform[k]);
        CHECK(v.info.hasNoData);  // the out-of-range value 0 differs from both 200 and 50: declared nodata
        CHECK(v.info.noData == 0.0);
        std::size_t visible = 0;
        for (int row = 0; row < kNy; ++row)
            for (int c = 0; c < kNx; ++c) {
                const float val = at(v, c, row);
                if (glm::ivec2(c, row) == kNoDataCell) {
                    CHECK(std::isnan(val));  // written as the out-of-range value 0, declared nodata
                    continue;
                }
                if (c <= kWallCol) CHECK(val == 200.0f);
                else CHECK(val == 50.0f);
                visible += val == 200.0f;
            }
        nlohmann::json s = nlohmann::json::parse(slurp(stats));
        for (const char* key : {"compute_ms", "read_ms", "write_ms", "total_ms", "cells", "valid_cells", "visible_cells",
                                "exact_checks", "observer", "method", "peak_rss_mb"})
            CHECK(s.contains(key));
        CHECK(s["cells"] == kNx * kNy);
        CHECK(s["valid_cells"] == kNx * kNy - 1);
        CHECK(s["visible_cells"] == visible);
        CHECK(s["visible_cells"] == (kWallCol + 1) * kNy - 1);
        CHECK(s["method"] == method);
        CHECK(s["observer"]["col"] == 5);
        CHECK(s["observer"]["row"] == 10);
        CHECK(s["observer"]["altitude"] == 2.0);
        CHECK(s["compute_ms"].get<double>() >= 0.0);
        CHECK(s["compute_ms"].get<double>() <= s["total_ms"].get<double>());
        CHECK(s["peak_rss_mb"].get<double>() > 0.0);
    }
}

TEST_CASE("viewshed: height, ground and psi modes follow the wall's shadow line") {
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    // Observer by georeferenced coordinates: the centre of cell (5, 10).
    const std::string obs = "--observer " + std::to_string(kX0 + 5.5) + "," + std::to_string(kY0 - 10.5);
    for (const char* method : {"exact", "sweep"}) {
        CAPTURE(method);
        // The sweep interpolates the steepest slope between grid nodes (App. A.1): close, not
        // exact. The exact method re-checks only the cells whose visibility is uncertain, so the
        // shadow height of a clearly hidden cell is the sweep's there too.
        const double tol = 0.35;
        const std::string common = q(tmp / "wall.tif") + " " + obs + " --curvature-coefficient 0 --method " + method;
        for (const char* ext : {".tif", ".asc"}) {
            CAPTURE(ext);
            const std::string h = tmp / (std::string("h") + ext), g = tmp / (std::string("g") + ext),
                              p = tmp / (std::string("p") + ext);
            REQUIRE(viewshed(tmp, common + " --mode height --out " + q(h) + "").rc == 0);
            REQUIRE(viewshed(tmp, common + " --mode ground --out " + q(g) + "").rc == 0);
            REQUIRE(viewshed(tmp, common + " --mode psi --target-height 1 --out " + q(p) + "").rc == 0);
            Dem dh = readDem(h), dg = readDem(g), dp = readDem(p);
            CHECK(dh.info.hasNoData);
            CHECK(dh.info.noData == -9999.0);  // the DEM's nodata value, taken by no output cell
            for (int row = 0; row < kNy; ++row)
                for (int c = 0; c < kNx; ++c) {
                    CAPTURE(c);
                    CAPTURE(row);
                    if (glm::ivec2(c, row) == kNoDataCell) {
                        CHECK(std::isnan(at(dh, c, row)));
                        CHECK(std::isnan(at(dg, c, row)));
                        CHECK(std::isnan(at(dp, c, row)));
                        continue;
                    }
                    const double ground = c == kWallCol ? kWall : 0.0;
                    if (c <= kWallCol) {  // visible: the lowest visible altitude is the ground itself
                        CHECK(at(dh, c, row) == doctest::Approx(ground).epsilon(1e-6));
                        CHECK(at(dg, c, row) == doctest::Approx(0.0));
                        CHECK(at(dp, c, row) == doctest::Approx(1.0));  // target height 1 above the ground
                    } else {
                        const double shadow = shadowBehindWall(c, 5, 2.0);
                        CHECK(std::abs(at(dh, c, row) - shadow) <= tol * (1 + shadow * 0.05));
                        CHECK(std::abs(at(dg, c, row) - shadow) <= tol * (1 + shadow * 0.05));
                        CHECK(std::abs(at(dp, c, row) - (1.0 - shadow)) <= tol * (1 + shadow * 0.05));
                        CHECK(at(dp, c, row) < 0.0f);  // hidden
                    }
                }
        }
    }
}

TEST_CASE("viewshed: max distance and the out-of-range value, PNG output") {
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    const std::string out = tmp / "md.png";
    Run r = viewshed(tmp, q(tmp / "wall.tif") +
                              " --observer-cell 5,10 --max-distance 8 --out-of-range-value 7 --out " + q(out));
    REQUIRE(r.rc == 0);
    Dem v = readDem(out);  // 8-bit PNG, nodata 7 declared (differs from 255 and 0)
    CHECK(v.info.hasNoData);
    CHECK(v.info.noData == 7.0);
    for (int g = 0; g < 6; ++g) CHECK(v.info.geoTransform[g] == wallInfo().geoTransform[g]);
    for (int row = 0; row < kNy; ++row)
        for (int c = 0; c < kNx; ++c) {
            const double d = std::hypot(c - 5, row - 10);
            const float val = at(v, c, row);
            if (glm::ivec2(c, row) == kNoDataCell || d > 8.0) CHECK(std::isnan(val));
            else CHECK(val == 255.0f);  // everything within 8 m is in front of the wall
        }
}

TEST_CASE("viewshed --observers: cumulative counts") {
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    {
        std::ofstream f(tmp / "obs.txt");
        f << "# two observers, one each side of the wall\n"
          << (kX0 + 5.5) << " " << (kY0 - 10.5) << "\n\n"
          << (kX0 + 30.5) << "," << (kY0 - 4.5) << ", 3   # with its own height\n";
    }
    const std::string out = tmp / "cum.tif", stats = tmp / "cum.json";
    Run r = viewshed(tmp, q(tmp / "wall.tif") + " --observers " + q(tmp / "obs.txt") +
                              " --curvature-coefficient 0 --out " + q(out) + " --stats " + q(stats));
    REQUIRE(r.rc == 0);
    Dem v = readDem(out);
    CHECK(!v.info.hasNoData);
    for (int row = 0; row < kNy; ++row)
        for (int c = 0; c < kNx; ++c) {
            const float val = at(v, c, row);
            if (glm::ivec2(c, row) == kNoDataCell) CHECK(val == 0.0f);
            else if (c == kWallCol) CHECK(val == 2.0f);  // the wall is seen from both sides
            else CHECK(val == 1.0f);                     // each side by its own observer only
        }
    nlohmann::json s = nlohmann::json::parse(slurp(stats));
    CHECK(s["observers"] == 2);
    CHECK(s["max_count"] == 2);
    CHECK(s["visible_cells"] == kNx * kNy - 1);
    CHECK(s.contains("compute_ms"));
}

TEST_CASE("viewshed errors: non-zero exit, a message, no output") {
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    {
        std::ofstream g(tmp / "garbage.tif");
        g << "not a raster\n";
        std::ofstream o(tmp / "bad-obs.txt");
        o << (kX0 + 5.5) << " " << (kY0 - 10.5) << "\n" << "1000.5 abc\n";
        std::ofstream o2(tmp / "out-obs.txt");
        o2 << (kX0 + 5.5) << " " << (kY0 - 10.5) << "\n\n" << "5 5\n";
    }
    const std::string dem = q(tmp / "wall.tif") + " ";
    const std::string out = tmp / "out.tif";
    const std::string outArg = " --out " + q(out) + " --stats " + q(tmp / "out.json");
    struct Case {
        std::string args, expect;
    };
    const std::vector<Case> cases = {
        {dem + "--observer 5000,5000", "outside the raster"},
        {dem + "--observer " + std::to_string(kX0 + 2.5) + "," + std::to_string(kY0 - 3.5), "nodata"},
        {dem + "--observer-cell 2,3", "nodata"},
        {dem + "--observer-cell 41,0", "outside the raster"},
        {dem + "--observer 1,abc", "\"abc\" is not a finite number"},
        {dem + "--observer 1,2,3", "--observer"},
        {dem + "--observer-cell 1.5,2", "not a whole number"},
        {dem + "--observer-cell 5,10 --observer-height abc", "--observer-height"},
        {dem + "--observer-cell 5,10 --target-height nan", "--target-height"},
        {dem + "--observer-cell 5,10 --max-distance -1", "--max-distance"},
        {dem + "--observer-cell 5,10 --curvature-coefficient 1e999", "--curvature-coefficient"},
        {dem + "--observer-cell 5,10 --visible-value 300", "--visible-value"},
        {dem + "--observer-cell 5,10 --mode shadow", "--mode"},
        {dem + "--observer-cell 5,10 --method fast", "sweep or exact"},
        {dem + "--observers " + q(tmp / "bad-obs.txt"), "bad-obs.txt:2"},
        {dem + "--observers " + q(tmp / "out-obs.txt"), "out-obs.txt:3"},
        {dem + "--observers " + q(tmp / "missing.txt"), "missing.txt"},
        {dem + "--observers " + q(tmp / "bad-obs.txt") + " --mode height", "--mode"},
        {dem, "an observer is required"},
        {q(tmp / "missing.tif") + " --observer-cell 1,1", "missing.tif"},
        {q(tmp / "garbage.tif") + " --observer-cell 1,1", "garbage.tif"},
    };
    const std::set<std::string> before = tmp.files();
    for (const Case& c : cases) {
        CAPTURE(c.args);
        Run r = viewshed(tmp, c.args + outArg);
        CHECK(r.rc != 0);
        CHECK(r.err.find("vantage: error: ") != std::string::npos);
        CHECK(r.err.find(c.expect) != std::string::npos);
        CHECK(r.out.empty());
        CHECK(tmp.files() == before);
    }
    // Unknown output extension / missing output directory: checked before any work.
    Run r = viewshed(tmp, dem + "--observer-cell 5,10 --out " + q(tmp / "out.jpg"));
    CHECK(r.rc != 0);
    CHECK(r.err.find("out.jpg") != std::string::npos);
    CHECK(r.err.find(".tif") != std::string::npos);
    r = viewshed(tmp, dem + "--observer-cell 5,10 --out " + q(tmp / "nodir/out.tif"));
    CHECK(r.rc != 0);
    CHECK(r.err.find("does not exist") != std::string::npos);
    // Cumulative counts beyond 255 still fit a 16-bit PNG; a PNG nodata clash is impossible here.
    CHECK(tmp.files() == before);
    // Usage errors (CLI11): exit 2.
    r = viewshed(tmp, dem + "--observer-cell 5,10 --observer 1,2 --out " + q(out) + "");
    CHECK(r.rc == 2);
    r = viewshed(tmp, dem + "--observer-cell 5,10");
    CHECK(r.rc == 2);
    CHECK(r.err.find("--out") != std::string::npos);
    CHECK(tmp.files() == before);
}

TEST_CASE("viewshed: a truncated compressed DEM is one clean error (GDAL's worker threads stay quiet)") {
    TempDir tmp;
    // A DEFLATE-compressed tiled GeoTIFF (decoded on several threads), cut short.
    GDALAllRegister();
    const int n = 512;
    GDALDatasetH mem = GDALCreate(GDALGetDriverByName("MEM"), "", n, n, 1, GDT_Float32, nullptr);
    REQUIRE(mem);
    std::vector<float> z(std::size_t(n) * n);
    for (std::size_t i = 0; i < z.size(); ++i) z[i] = float((i * 2654435761u) % 1000u);  // poorly compressible
    REQUIRE(GDALRasterIO(GDALGetRasterBand(mem, 1), GF_Write, 0, 0, n, n, z.data(), n, n, GDT_Float32, 0, 0) == CE_None);
    const char* co[] = {"COMPRESS=DEFLATE", "TILED=YES", "BLOCKXSIZE=64", "BLOCKYSIZE=64", nullptr};
    const std::string full = tmp / "full.tif", cut = tmp / "cut.tif";
    GDALDatasetH out = GDALCreateCopy(GDALGetDriverByName("GTiff"), full.c_str(), mem, FALSE, const_cast<char**>(co),
                                      nullptr, nullptr);
    REQUIRE(out);
    GDALClose(out);
    GDALClose(mem);
    Run ok = viewshed(tmp, q(full) + " --observer-cell 10,10 --out " + q(tmp / "ok.tif"));
    CHECK(ok.rc == 0);
    fs::copy_file(full, cut);
    fs::resize_file(cut, fs::file_size(full) * 6 / 10);
    Run r = viewshed(tmp, q(cut) + " --observer-cell 10,10 --out " + q(tmp / "out.tif"));
    CHECK(r.rc == 1);
    CHECK(r.err.rfind("vantage: error: ", 0) == 0);
    CHECK(r.err.find("cut.tif") != std::string::npos);
    CHECK(r.err.find("ERROR") == std::string::npos);                        // nothing printed by GDAL itself
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);               // one line
    CHECK(!fs::exists(tmp / "out.tif"));
}

TEST_CASE("viewshed on n43 (GDAL's test case): exact agrees with the brute-force R3 on every cell") {
    const std::string dem = std::string(VANTAGE_SHARED_DIR) + "/data/dems/n43_utm17.tif";
    if (!fs::exists(dem)) {
        MESSAGE("skipped: " << dem << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    TempDir tmp;
    const std::string out = tmp / "n43.tif", stats = tmp / "n43.json";
    Run r = viewshed(tmp, q(dem) + " --observer 621528,4817617 --observer-height 100 --method exact --out " + q(out) +
                              " --stats " + q(stats));
    REQUIRE(r.rc == 0);
    Dem d = readDem(dem), v = readDem(out);
    nlohmann::json s = nlohmann::json::parse(slurp(stats));
    const glm::ivec2 o(s["observer"]["col"].get<int>(), s["observer"]["row"].get<int>());
    CHECK(o == cellOf(d.info, d.field.nx, d.field.ny, 621528, 4817617));
    const double zo = double(d.field.z[d.field.index(o.x, o.y)]) + 100.0;
    std::size_t wrong = 0, visible = 0;
    for (int row = 0; row < d.field.ny; ++row)
        for (int c = 0; c < d.field.nx; ++c) {
            if (!d.field.valid(c, row)) {
                CHECK(at(v, c, row) == 0.0f);  // nodata cells: the out-of-range value
                continue;
            }
            const bool r3 = lineOfSightR3(d.field, o, zo, {c, row}, 0.0, 0.85714);
            const bool ours = at(v, c, row) == 255.0f;
            wrong += r3 != ours;
            visible += r3;
        }
    CHECK(wrong == 0);
    CHECK(s["visible_cells"] == visible);
    MESSAGE("n43: R3 and exact see " << visible << " of " << s["valid_cells"] << " valid cells (gdal_viewshed: 6579)");
}
