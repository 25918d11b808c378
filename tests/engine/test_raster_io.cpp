// Raster input/output (engine/io/raster_io.h): every format read and written, nodata, the
// georeferencing kept, geographic cell sizes in metres, PNG heightmaps, errors and atomicity.
// Small rasters are created here with GDAL itself (never skipped); the real DEMs of
// ../shared/data/dems are read when present (skipped with a message otherwise).
#include "engine/io/raster_io.h"

#include "engine/error.h"

#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <set>
#include <string>
#include <vector>

using namespace vantage;
namespace fs = std::filesystem;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

using vantage::testing::TempDir;

std::string wktOf(int epsg) {
    OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
    REQUIRE(OSRImportFromEPSG(srs, epsg) == OGRERR_NONE);
    char* wkt = nullptr;
    OSRExportToWkt(srs, &wkt);
    std::string s = wkt ? wkt : "";
    CPLFree(wkt);
    OSRDestroySpatialReference(srs);
    return s;
}

bool sameCrs(const std::string& a, const std::string& b) {
    OGRSpatialReferenceH sa = OSRNewSpatialReference(a.c_str()), sb = OSRNewSpatialReference(b.c_str());
    bool same = sa && sb && OSRIsSame(sa, sb);
    OSRDestroySpatialReference(sa);
    OSRDestroySpatialReference(sb);
    return same;
}

// Writes a one-band raster with GDAL directly (independent of writeRaster).
void createRaster(const std::string& path, const char* driver, int nx, int ny, GDALDataType type,
                  const std::vector<double>& values, const double gt[6], const std::string& wkt,
                  const double* noData = nullptr) {
    GDALAllRegister();
    GDALDriverH mem = GDALGetDriverByName("MEM");
    GDALDatasetH src = GDALCreate(mem, "", nx, ny, 1, type, nullptr);
    REQUIRE(src);
    double g[6];
    std::copy(gt, gt + 6, g);
    GDALSetGeoTransform(src, g);
    if (!wkt.empty()) GDALSetProjection(src, wkt.c_str());
    GDALRasterBandH b = GDALGetRasterBand(src, 1);
    if (noData) GDALSetRasterNoDataValue(b, *noData);
    std::vector<double> v(values);
    REQUIRE(GDALRasterIO(b, GF_Write, 0, 0, nx, ny, v.data(), nx, ny, GDT_Float64, 0, 0) == CE_None);
    GDALDatasetH out = GDALCreateCopy(GDALGetDriverByName(driver), path.c_str(), src, FALSE, nullptr, nullptr, nullptr);
    REQUIRE(out);
    GDALClose(out);
    GDALClose(src);
}

std::string sharedDems() { return std::string(VANTAGE_SHARED_DIR) + "/data/dems"; }
bool haveShared() { return fs::exists(sharedDems() + "/n43_utm17.tif"); }

// Independent series for WGS84 metres per degree (e.g. the NGA / "American Practical Navigator"
// expansions), accurate to about 0.01 m per degree.
double seriesLat(double phiDeg) {
    double p = phiDeg * std::numbers::pi / 180.0;
    return 111132.92 - 559.82 * std::cos(2 * p) + 1.175 * std::cos(4 * p) - 0.0023 * std::cos(6 * p);
}
double seriesLon(double phiDeg) {
    double p = phiDeg * std::numbers::pi / 180.0;
    return 111412.84 * std::cos(p) - 93.5 * std::cos(3 * p) + 0.118 * std::cos(5 * p);
}

std::string messageOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "<no InputError>";
}

const double kUtmGt[6] = {500000.0, 30.0, 0.0, 4200000.0, 0.0, -30.0};

}  // namespace

TEST_CASE("metres per degree: WGS84 known values and an independent series") {
    // Equator and pole: a(1-e^2) pi/180 = 110574.27 m; a/sqrt(1-e^2) pi/180 = 111693.98 m;
    // longitude at the equator: a pi/180 = 111319.49 m.
    CHECK(metresPerDegreeLatitude(0.0) == doctest::Approx(110574.27).epsilon(1e-7));
    CHECK(metresPerDegreeLatitude(90.0) == doctest::Approx(111693.98).epsilon(1e-7));
    CHECK(metresPerDegreeLongitude(0.0) == doctest::Approx(111319.49).epsilon(1e-7));
    CHECK(metresPerDegreeLongitude(90.0) == doctest::Approx(0.0).epsilon(1e-9));
    for (double phi : {-70.0, -33.3, 10.0, 36.5, 43.0, 55.5, 80.0}) {
        CHECK(std::abs(metresPerDegreeLatitude(phi) - seriesLat(phi)) < 0.1);  // < 1e-6 relative
        CHECK(std::abs(metresPerDegreeLongitude(phi) - seriesLon(phi)) < 0.1);
    }
    // A sphere (inverse flattening 0 = no flattening): both equal R pi/180 (times cos for longitude).
    CHECK(metresPerDegreeLatitude(30.0, 6371000.0, 0.0) == doctest::Approx(6371000.0 * std::numbers::pi / 180));
    CHECK(metresPerDegreeLongitude(60.0, 6371000.0, 0.0) ==
          doctest::Approx(0.5 * 6371000.0 * std::numbers::pi / 180));
}

TEST_CASE("readDem: a GeoTIFF written by GDAL keeps values, nodata, geotransform and CRS") {
    TempDir tmp;
    const int nx = 5, ny = 3;
    std::vector<double> v(nx * ny);
    for (int i = 0; i < nx * ny; ++i) v[std::size_t(i)] = 100.0 + 3 * i;
    v[7] = -32768.0;
    const double nd = -32768.0;
    const std::string wkt = wktOf(32617);
    createRaster(tmp / "a.tif", "GTiff", nx, ny, GDT_Int16, v, kUtmGt, wkt, &nd);
    Dem d = readDem(tmp / "a.tif");
    CHECK(d.field.nx == nx);
    CHECK(d.field.ny == ny);
    CHECK(d.info.driver == "GTiff");
    CHECK(d.info.hasNoData);
    CHECK(d.info.noData == -32768.0);
    CHECK(!d.info.geographic);
    CHECK(sameCrs(resolveCrsWkt(d.info), wkt));
    for (int k = 0; k < 6; ++k) CHECK(d.info.geoTransform[k] == kUtmGt[k]);
    CHECK(d.field.cellX == 30.0);
    CHECK(d.field.cellY == 30.0);
    for (int i = 0; i < nx * ny; ++i) {
        if (i == 7) {
            CHECK(std::isnan(d.field.z[std::size_t(i)]));
            CHECK(!d.field.valid(2, 1));
        } else {
            CHECK(d.field.z[std::size_t(i)] == float(v[std::size_t(i)]));
        }
    }

    // Float32 with a float nodata value (like the city dsm.tif) and a NaN cell.
    std::vector<double> f = {1.5, -3.4028230607370965e+38, 2.5, std::nan(""), 7.0, 8.25};
    const double fnd = -3.4028230607370965e+38;
    createRaster(tmp / "f.tif", "GTiff", 3, 2, GDT_Float32, f, kUtmGt, wkt, &fnd);
    Dem df = readDem(tmp / "f.tif");
    CHECK(df.field.z[0] == 1.5f);
    CHECK(std::isnan(df.field.z[1]));
    CHECK(df.field.z[2] == 2.5f);
    CHECK(std::isnan(df.field.z[3]));
    CHECK(df.field.z[5] == 8.25f);
}

TEST_CASE("readDem: a compressed tiled GeoTIFF decodes the same on 1 thread and on all") {
    TempDir tmp;
    const int nx = 300, ny = 200;
    std::vector<double> v(std::size_t(nx) * ny);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = double((i * 7919) % 4000) - 100.0;
    GDALAllRegister();
    GDALDatasetH mem = GDALCreate(GDALGetDriverByName("MEM"), "", nx, ny, 1, GDT_Int16, nullptr);
    REQUIRE(GDALRasterIO(GDALGetRasterBand(mem, 1), GF_Write, 0, 0, nx, ny, v.data(), nx, ny, GDT_Float64, 0, 0) ==
            CE_None);
    GDALSetGeoTransform(mem, const_cast<double*>(kUtmGt));
    const char* co[] = {"COMPRESS=DEFLATE", "TILED=YES", "BLOCKXSIZE=64", "BLOCKYSIZE=64", nullptr};
    GDALDatasetH out = GDALCreateCopy(GDALGetDriverByName("GTiff"), (tmp / "c.tif").c_str(), mem, FALSE,
                                      const_cast<char**>(co), nullptr, nullptr);
    REQUIRE(out);
    GDALClose(out);
    GDALClose(mem);
    Dem one = readDem(tmp / "c.tif", 1), all = readDem(tmp / "c.tif", 0), three = readDem(tmp / "c.tif", 3);
    CHECK(one.field.z == all.field.z);
    CHECK(one.field.z == three.field.z);
    for (std::size_t i = 0; i < v.size(); i += 997) CHECK(one.field.z[i] == float(v[i]));
}

TEST_CASE("readDem: ESRI ASCII grid and SRTM .hgt written by GDAL") {
    TempDir tmp;
    // ASCII grid, local coordinates (no CRS), nodata -9999.
    std::vector<double> v = {1, 2, 3, -9999, 5, 6};
    const double gt[6] = {10.0, 2.0, 0.0, 20.0, 0.0, -2.0};
    const double nd = -9999.0;
    createRaster(tmp / "g.asc", "AAIGrid", 3, 2, GDT_Float32, v, gt, "", &nd);
    Dem a = readDem(tmp / "g.asc");
    CHECK(a.info.driver == "AAIGrid");
    CHECK(a.field.nx == 3);
    CHECK(a.field.ny == 2);
    CHECK(a.field.cellX == 2.0);
    CHECK(a.field.cellY == 2.0);
    CHECK(a.info.crsWkt.empty());
    CHECK(a.info.geoTransform[0] == 10.0);
    CHECK(a.info.geoTransform[3] == 20.0);
    CHECK(a.field.z[2] == 3.0f);
    CHECK(std::isnan(a.field.z[3]));
    CHECK(a.field.z[5] == 6.0f);

    // SRTM3 .hgt: 1201 x 1201 at 3 arc-seconds, the file name gives the tile (N55W003).
    const int n = 1201;
    std::vector<double> h(std::size_t(n) * n);
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c) h[std::size_t(r) * n + c] = (r * 7 + c * 3) % 1000;
    h[5] = -32768.0;
    const double step = 1.0 / 1200.0;
    const double hgt[6] = {-3.0 - step / 2, step, 0.0, 56.0 + step / 2, 0.0, -step};
    createRaster(tmp / "N55W003.hgt", "SRTMHGT", n, n, GDT_Int16, h, hgt, wktOf(4326));
    Dem s = readDem(tmp / "N55W003.hgt");
    CHECK(s.info.driver == "SRTMHGT");
    CHECK(s.info.geographic);
    CHECK(s.info.hasNoData);
    CHECK(std::isnan(s.field.z[5]));
    CHECK(s.field.z[std::size_t(600) * n + 17] == float((600 * 7 + 17 * 3) % 1000));
    // Cell size in metres at the centre latitude 55.5 N, checked against the independent series.
    CHECK(s.field.cellX == doctest::Approx(seriesLon(55.5) * step).epsilon(1e-5));
    CHECK(s.field.cellY == doctest::Approx(seriesLat(55.5) * step).epsilon(1e-5));
    CHECK(s.field.cellX == doctest::Approx(52.66).epsilon(2e-4));
    CHECK(s.field.cellY == doctest::Approx(92.78).epsilon(2e-4));
}

TEST_CASE("readDem: projected CRS in US survey feet: cell sizes converted to metres, heights in feet too") {
    TempDir tmp;
    std::vector<double> v = {10, 20, 30, 40};
    const double gt[6] = {6000000.0, 100.0, 0.0, 2000000.0, 0.0, -100.0};
    createRaster(tmp / "ft.tif", "GTiff", 2, 2, GDT_Float32, v, gt, wktOf(2227));  // NAD83 / California zone 3 (ftUS)
    Dem d = readDem(tmp / "ft.tif");
    CHECK(d.field.cellX == doctest::Approx(100.0 * 1200.0 / 3937.0).epsilon(1e-9));
    CHECK(d.field.cellY == doctest::Approx(100.0 * 1200.0 / 3937.0).epsilon(1e-9));
    CHECK(d.field.z[1] == 20.0f);  // no vertical unit declared: heights as they are

    // A band with unit "ft" and a scale/offset: height = (offset + scale * raw) * 0.3048.
    GDALDatasetH ds = GDALOpen((tmp / "ft.tif").c_str(), GA_Update);
    REQUIRE(ds);
    GDALRasterBandH b = GDALGetRasterBand(ds, 1);
    GDALSetRasterUnitType(b, "ft");
    GDALSetRasterScale(b, 2.0);
    GDALSetRasterOffset(b, 5.0);
    GDALClose(ds);
    Dem e = readDem(tmp / "ft.tif");
    CHECK(e.field.z[1] == doctest::Approx((5.0 + 2.0 * 20.0) * 0.3048));
}

TEST_CASE("readDem: the real DEMs of ../shared (skipped when absent)") {
    if (!haveShared()) {
        MESSAGE("skipped: " << sharedDems() << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    const std::string dir = sharedDems();
    Dem t = readDem(dir + "/n43_utm17.tif");
    CHECK(t.field.nx == 103);
    CHECK(t.field.ny == 140);
    CHECK(t.field.cellX == doctest::Approx(809.5808047));
    CHECK(t.info.hasNoData);
    CHECK(t.info.noData == -32767.0);
    CHECK(!t.field.valid(0, 0));  // nodata corners
    CHECK(t.field.valid(51, 70));
    CHECK(t.info.geoTransform[0] == doctest::Approx(579834.6109516198));
    CHECK(t.info.geoTransform[3] == doctest::Approx(4874288.238629549));
    CHECK(!t.info.geographic);
    CHECK(resolveCrsWkt(t.info).find("UTM zone 17N") != std::string::npos);

    // The .asc copy holds the same cells (and nodata in the same places).
    Dem a = readDem(dir + "/n43_utm17.asc");
    REQUIRE(a.field.count() == t.field.count());
    std::size_t same = 0, nodata = 0;
    for (std::size_t i = 0; i < t.field.count(); ++i) {
        bool bothNan = std::isnan(a.field.z[i]) && std::isnan(t.field.z[i]);
        same += bothNan || a.field.z[i] == t.field.z[i];
        nodata += std::isnan(t.field.z[i]);
    }
    CHECK(same == t.field.count());
    CHECK(nodata > 0);
    CHECK(nodata < t.field.count() / 10);

    // SRTM .hgt: geographic, 3 arc-seconds, metres from the centre latitude 55.5 N.
    Dem h = readDem(dir + "/N55W003.hgt");
    CHECK(h.field.nx == 1201);
    CHECK(h.field.ny == 1201);
    CHECK(h.info.geographic);
    CHECK(h.field.cellX == doctest::Approx(seriesLon(55.5) / 1200.0).epsilon(1e-5));
    CHECK(h.field.cellY == doctest::Approx(seriesLat(55.5) / 1200.0).epsilon(1e-5));
    glm::ivec2 c = cellOf(h.info, h.field.nx, h.field.ny, -2.5, 55.5);  // the tile centre
    CHECK(c == glm::ivec2(600, 600));

    // Geographic without nodata tag (Jacksboro, 36.6 N).
    Dem j = readDem(dir + "/jacksboro_fault_dem.tif");
    CHECK(j.info.geographic);
    const double lat = j.info.geoTransform[3] + 0.5 * j.field.ny * j.info.geoTransform[5];
    CHECK(j.field.cellX == doctest::Approx(seriesLon(lat) * j.info.geoTransform[1]).epsilon(1e-5));

    // City DSM: float nodata -3.4e38 -> NaN, no absurd heights remain.
    Dem dsm = readDem(dir + "/dsm.tif");
    CHECK(dsm.field.nx == 223);
    CHECK(dsm.field.ny == 175);
    std::size_t nan = 0;
    float lo = 1e30f, hi = -1e30f;
    for (float z : dsm.field.z) {
        if (std::isnan(z)) {
            ++nan;
            continue;
        }
        lo = std::min(lo, z);
        hi = std::max(hi, z);
    }
    CHECK(nan > 0);
    CHECK(lo > -500.0f);
    CHECK(hi < 9000.0f);

    // Local coordinates, no CRS: cell size taken as metres; .asc and .tif agree.
    Dem v1 = readDem(dir + "/r_volcano_northup_10m.tif"), v2 = readDem(dir + "/r_volcano_northup_10m.asc");
    CHECK(v1.field.cellX == 10.0);
    CHECK(v1.field.z == v2.field.z);
}

TEST_CASE("writeRaster + readDem round trip in GeoTIFF, ASCII grid and PNG") {
    TempDir tmp;
    RasterInfo info;
    const double gt[6] = {350790.0, 30.0, 0.0, 5373840.0, 0.0, -30.0};
    std::copy(gt, gt + 6, info.geoTransform);
    info.crsWkt = wktOf(32610);
    const int nx = 7, ny = 4;

    SUBCASE("float32 with NaN cells") {
        std::vector<float> v(nx * ny);
        for (int i = 0; i < nx * ny; ++i) v[std::size_t(i)] = 123.456f + 1.0f / float(i + 3) - 0.5f * float(i);
        v[3] = kNaN;
        v[20] = kNaN;
        for (const char* name : {"f.tif", "f.asc"}) {
            CAPTURE(name);
            writeRaster(tmp / name, info, nx, ny, v, -9999.0);
            Dem d = readDem(tmp / name);
            CHECK(d.info.hasNoData);
            CHECK(d.info.noData == -9999.0);
            for (int k = 0; k < 6; ++k) CHECK(d.info.geoTransform[k] == doctest::Approx(gt[k]).epsilon(1e-12));
            CHECK(sameCrs(resolveCrsWkt(d.info), info.crsWkt));
            for (std::size_t i = 0; i < v.size(); ++i) {
                if (std::isnan(v[i])) CHECK(std::isnan(d.field.z[i]));
                else CHECK(d.field.z[i] == v[i]);  // exact: float32 kept bit for bit
            }
        }
        // .asc keeps its CRS in a .prj side file; nothing else is left in the directory.
        CHECK(tmp.files() == std::set<std::string>{"f.tif", "f.asc", "f.prj"});

        // PNG: non-integral values are quantized to 16 bits with scale/offset.
        writeRaster(tmp / "f.png", info, nx, ny, v, -9999.0);
        Dem p = readDem(tmp / "f.png");
        float lo = 1e30f, hi = -1e30f;
        for (float x : v)
            if (!std::isnan(x)) lo = std::min(lo, x), hi = std::max(hi, x);
        for (std::size_t i = 0; i < v.size(); ++i) {
            if (std::isnan(v[i])) CHECK(std::isnan(p.field.z[i]));
            else CHECK(std::abs(p.field.z[i] - v[i]) <= (hi - lo) / 131068.0 * 1.01 + 1e-4);
        }
        for (int k = 0; k < 6; ++k) CHECK(p.info.geoTransform[k] == doctest::Approx(gt[k]).epsilon(1e-12));
        CHECK(sameCrs(resolveCrsWkt(p.info), info.crsWkt));
    }

    SUBCASE("integral floats in PNG are stored exactly (8-bit, then 16-bit)") {
        std::vector<float> small(nx * ny), big(nx * ny);
        for (int i = 0; i < nx * ny; ++i) {
            small[std::size_t(i)] = float(i * 9 % 250);
            big[std::size_t(i)] = float(i * 2311 % 65000);
        }
        small[2] = kNaN;
        writeRaster(tmp / "s.png", info, nx, ny, small, -1.0);
        writeRaster(tmp / "b.png", info, nx, ny, big, -1.0);
        GDALAllRegister();
        GDALDatasetH ds = GDALOpen((tmp / "s.png").c_str(), GA_ReadOnly);
        REQUIRE(ds);
        CHECK(GDALGetRasterDataType(GDALGetRasterBand(ds, 1)) == GDT_Byte);
        GDALClose(ds);
        ds = GDALOpen((tmp / "b.png").c_str(), GA_ReadOnly);
        REQUIRE(ds);
        CHECK(GDALGetRasterDataType(GDALGetRasterBand(ds, 1)) == GDT_UInt16);
        GDALClose(ds);
        Dem s = readDem(tmp / "s.png"), b = readDem(tmp / "b.png");
        CHECK(std::isnan(s.field.z[2]));
        for (std::size_t i = 0; i < small.size(); ++i) {
            if (i != 2) CHECK(s.field.z[i] == small[i]);
            CHECK(b.field.z[i] == big[i]);
        }
    }

    SUBCASE("Byte, UInt16, UInt32 keep type, values and nodata") {
        std::vector<std::uint8_t> b8(nx * ny);
        std::vector<std::uint16_t> b16(nx * ny);
        std::vector<std::uint32_t> b32(nx * ny);
        for (int i = 0; i < nx * ny; ++i) {
            b8[std::size_t(i)] = std::uint8_t(i * 37 % 256);
            b16[std::size_t(i)] = std::uint16_t(i * 2003 % 65536);
            b32[std::size_t(i)] = std::uint32_t(i) * 100000u;
        }
        for (const char* ext : {".tif", ".asc", ".png"}) {
            CAPTURE(ext);
            const std::string p8 = tmp / (std::string("b8") + ext), p16 = tmp / (std::string("b16") + ext);
            writeRaster(p8, info, nx, ny, b8, 7.0);
            writeRaster(p16, info, nx, ny, b16);
            Dem d8 = readDem(p8), d16 = readDem(p16);
            CHECK(d8.info.hasNoData);
            CHECK(d8.info.noData == 7.0);
            CHECK(!d16.info.hasNoData);
            for (std::size_t i = 0; i < b8.size(); ++i) {
                if (b8[i] == 7) CHECK(std::isnan(d8.field.z[i]));
                else CHECK(d8.field.z[i] == float(b8[i]));
                CHECK(d16.field.z[i] == float(b16[i]));
            }
            for (int k = 0; k < 6; ++k) CHECK(d8.info.geoTransform[k] == doctest::Approx(gt[k]).epsilon(1e-12));
            GDALDatasetH ds = GDALOpen(p8.c_str(), GA_ReadOnly);
            REQUIRE(ds);
            if (std::string(ext) != ".asc") CHECK(GDALGetRasterDataType(GDALGetRasterBand(ds, 1)) == GDT_Byte);
            GDALClose(ds);
        }
        writeRaster(tmp / "b32.tif", info, nx, ny, b32);
        Dem d32 = readDem(tmp / "b32.tif");
        for (std::size_t i = 0; i < b32.size(); ++i) CHECK(d32.field.z[i] == float(b32[i]));
        // Counts beyond 65535 do not fit a PNG: an error, and no file.
        std::string m = messageOf([&] { writeRaster(tmp / "b32.png", info, nx, ny, b32); });
        CHECK(m.find("b32.png") != std::string::npos);
        CHECK(m.find("16-bit PNG") != std::string::npos);
        CHECK(!fs::exists(tmp / "b32.png"));
    }
}

TEST_CASE("writeRaster: replacing a file, stale side files, failures leave nothing behind") {
    TempDir tmp;
    RasterInfo info;
    const double gt[6] = {0.0, 1.0, 0.0, 10.0, 0.0, -1.0};
    std::copy(gt, gt + 6, info.geoTransform);
    info.crsWkt = wktOf(32633);
    std::vector<float> v = {1, 2, 3, 4, 5, 6};

    // A stale .png.aux.xml from an older file would override the new georeferencing: removed.
    writeRaster(tmp / "a.png", info, 3, 2, v, -1.0);
    RasterInfo moved = info;
    moved.geoTransform[0] = 500.0;
    moved.crsWkt.clear();
    writeRaster(tmp / "a.png", moved, 3, 2, v, -1.0);
    Dem a = readDem(tmp / "a.png");
    CHECK(a.info.geoTransform[0] == 500.0);
    CHECK(a.info.crsWkt.empty());

    const std::set<std::string> before = tmp.files();
    // Unknown extension.
    std::string m = messageOf([&] { writeRaster(tmp / "x.jpg", info, 3, 2, v, -1.0); });
    CHECK(m.find("x.jpg") != std::string::npos);
    CHECK(m.find(".tif") != std::string::npos);
    // Missing directory.
    m = messageOf([&] { writeRaster(tmp / "no/such/dir/x.tif", info, 3, 2, v, -1.0); });
    CHECK(m.find("x.tif") != std::string::npos);
    // Wrong number of values.
    m = messageOf([&] { writeRaster(tmp / "x.tif", info, 4, 2, v, -1.0); });
    CHECK(m.find("x.tif") != std::string::npos);
    // The ASCII grid cannot store a rotated geotransform.
    RasterInfo rotated = info;
    rotated.geoTransform[2] = 0.5;
    m = messageOf([&] { writeRaster(tmp / "x.asc", rotated, 3, 2, v, -1.0); });
    CHECK(m.find("x.asc") != std::string::npos);
    CHECK(m.find("rotated") != std::string::npos);
    // Nodata that a PNG cannot hold.
    std::vector<std::uint8_t> b = {1, 2, 3, 4, 5, 6};
    m = messageOf([&] { writeRaster(tmp / "x.png", info, 3, 2, b, -5.0); });
    CHECK(m.find("x.png") != std::string::npos);
    CHECK(tmp.files() == before);  // no partial output, no temporary directory left

    // A failed write keeps an existing file whole.
    writeRaster(tmp / "keep.asc", info, 3, 2, v, -1.0);
    std::ifstream in1(tmp / "keep.asc");
    std::string original((std::istreambuf_iterator<char>(in1)), std::istreambuf_iterator<char>());
    CHECK_THROWS_AS(writeRaster(tmp / "keep.asc", rotated, 3, 2, v, -1.0), InputError);
    std::ifstream in2(tmp / "keep.asc");
    std::string after((std::istreambuf_iterator<char>(in2)), std::istreambuf_iterator<char>());
    CHECK(after == original);
}

TEST_CASE("readDem errors name the file: missing, garbage, truncated, empty, directory") {
    TempDir tmp;
    std::string m = messageOf([&] { readDem(tmp / "missing.tif"); });
    CHECK(m.find("missing.tif") != std::string::npos);
    CHECK(m.find("no such file") != std::string::npos);

    {
        std::ofstream g(tmp / "garbage.tif");
        g << "this is not a raster at all\n";
    }
    m = messageOf([&] { readDem(tmp / "garbage.tif"); });
    CHECK(m.find("garbage.tif") != std::string::npos);

    // A GeoTIFF cut in half: the header opens, the pixels cannot be read.
    RasterInfo info;
    const int n = 200;
    std::vector<float> v(std::size_t(n) * n);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = float(i % 977) * 0.5f;
    writeRaster(tmp / "full.tif", info, n, n, v, -1.0);
    const auto size = fs::file_size(tmp / "full.tif");
    fs::copy_file(tmp / "full.tif", tmp / "cut.tif");
    fs::resize_file(tmp / "cut.tif", size / 2);
    m = messageOf([&] { readDem(tmp / "cut.tif"); });
    CHECK(m.find("cut.tif") != std::string::npos);

    // An ASCII grid whose header promises more rows than it has.
    {
        std::ofstream g(tmp / "short.asc");
        g << "ncols 3\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n";
    }
    m = messageOf([&] { readDem(tmp / "short.asc"); });
    CHECK(m.find("short.asc") != std::string::npos);

    fs::create_directory(tmp / "adir");
    m = messageOf([&] { readDem(tmp / "adir"); });
    CHECK(m.find("adir") != std::string::npos);
}

TEST_CASE("PNG heightmaps through stb: 8-bit and 16-bit, scale, cell size, errors") {
    TempDir tmp;
    const int nx = 6, ny = 4;
    std::vector<double> v8(nx * ny), v16(nx * ny);
    for (int i = 0; i < nx * ny; ++i) {
        v8[std::size_t(i)] = i * 10;
        v16[std::size_t(i)] = 1000 + i * 2500;
    }
    const double gt[6] = {0, 1, 0, 0, 0, -1};
    createRaster(tmp / "h8.png", "PNG", nx, ny, GDT_Byte, v8, gt, "");
    createRaster(tmp / "h16.png", "PNG", nx, ny, GDT_UInt16, v16, gt, "");

    Dem a = readPngHeightmap(tmp / "h8.png", 2.5, 0.5);
    CHECK(a.field.nx == nx);
    CHECK(a.field.ny == ny);
    CHECK(a.field.cellX == 2.5);
    CHECK(a.field.cellY == 2.5);
    CHECK(a.info.geoTransform[1] == 2.5);
    CHECK(a.info.geoTransform[5] == -2.5);
    Dem b = readPngHeightmap(tmp / "h16.png", 1.0, 0.01);
    for (int i = 0; i < nx * ny; ++i) {
        CHECK(a.field.z[std::size_t(i)] == doctest::Approx(v8[std::size_t(i)] * 0.5));
        CHECK(b.field.z[std::size_t(i)] == doctest::Approx(v16[std::size_t(i)] * 0.01));  // > 255: really 16-bit
    }
    // readDemOrHeightmap dispatches on the extension.
    CHECK(readDemOrHeightmap(tmp / "h8.png", 3.0, 1.0).field.cellX == 3.0);

    std::string m = messageOf([&] { readPngHeightmap(tmp / "h8.png", 0.0, 1.0); });
    CHECK(m.find("cell size") != std::string::npos);
    {
        std::ofstream g(tmp / "fake.png");
        g << "GIF89a not a png";
    }
    m = messageOf([&] { readPngHeightmap(tmp / "fake.png", 1.0, 1.0); });
    CHECK(m.find("fake.png") != std::string::npos);
    CHECK(m.find("not a PNG") != std::string::npos);
    fs::copy_file(tmp / "h16.png", tmp / "cut.png");
    fs::resize_file(tmp / "cut.png", fs::file_size(tmp / "h16.png") - 30);
    m = messageOf([&] { readPngHeightmap(tmp / "cut.png", 1.0, 1.0); });
    CHECK(m.find("cut.png") != std::string::npos);
    m = messageOf([&] { readPngHeightmap(tmp / "none.png", 1.0, 1.0); });
    CHECK(m.find("none.png") != std::string::npos);
}

TEST_CASE("cellCentre / pixelOf / cellOf: inverse geotransform, outside is an error") {
    RasterInfo info;
    const double gt[6] = {1000.0, 30.0, 0.0, 5000.0, 0.0, -30.0};
    std::copy(gt, gt + 6, info.geoTransform);
    for (int r : {0, 3, 9})
        for (int c : {0, 5, 19}) {
            glm::dvec2 p = cellCentre(info, c, r);
            CHECK(p.x == doctest::Approx(1000.0 + 30.0 * (c + 0.5)));
            CHECK(p.y == doctest::Approx(5000.0 - 30.0 * (r + 0.5)));
            CHECK(cellOf(info, 20, 10, p.x, p.y) == glm::ivec2(c, r));
            glm::dvec2 q = pixelOf(info, p.x, p.y);
            CHECK(q.x == doctest::Approx(c + 0.5));
            CHECK(q.y == doctest::Approx(r + 0.5));
        }
    // Cell (0, 0) covers [1000, 1030) x (4970, 5000]; the corner belongs to it.
    CHECK(cellOf(info, 20, 10, 1000.0, 5000.0) == glm::ivec2(0, 0));
    CHECK(cellOf(info, 20, 10, 1599.999, 4700.001) == glm::ivec2(19, 9));
    std::string m = messageOf([&] { cellOf(info, 20, 10, 1600.0, 4800.0); });
    CHECK(m.find("outside") != std::string::npos);
    CHECK(m.find("1000 .. 1600") != std::string::npos);
    CHECK_THROWS_AS(cellOf(info, 20, 10, 999.9, 4990.0), InputError);
    CHECK_THROWS_AS(cellOf(info, 20, 10, 1010.0, 5000.1), InputError);

    // Rotated (and sheared) geotransform: the inverse still maps centres back.
    RasterInfo rot;
    const double g2[6] = {10.0, 2.0, 0.5, 20.0, -0.3, -1.5};
    std::copy(g2, g2 + 6, rot.geoTransform);
    glm::dvec2 p = cellCentre(rot, 4, 7);
    CHECK(cellOf(rot, 10, 10, p.x, p.y) == glm::ivec2(4, 7));

    RasterInfo bad;
    const double g3[6] = {0, 1, 2, 0, 2, 4};  // determinant 0
    std::copy(g3, g3 + 6, bad.geoTransform);
    CHECK_THROWS_AS(pixelOf(bad, 1.0, 1.0), InputError);
}

TEST_CASE("readDem: GDAL reads DEM formats only, and VANTAGE_GDAL_DRIVERS replaces the list") {
    TempDir tmp;
    // A grid-shift file (CTable2, the NAD datum shifts) is a raster to GDAL but not a DEM: its open
    // allocates a scanline of the width its header declares, so it is not even opened.
    const std::vector<double> v = {1, 2, 3, 4, 5, 6};
    const double gt[6] = {-80.0, 0.5, 0.0, 45.0, 0.0, -0.5};
    {
        GDALAllRegister();
        GDALDatasetH ct = GDALCreate(GDALGetDriverByName("CTable2"), (tmp / "shift.ct2").c_str(), 3, 2, 2,
                                     GDT_Float32, nullptr);
        REQUIRE(ct);
        double g[6];
        std::copy(gt, gt + 6, g);
        GDALSetGeoTransform(ct, g);
        std::vector<float> shift = {1, 2, 3, 4, 5, 6};
        for (int b = 1; b <= 2; ++b)
            REQUIRE(GDALRasterIO(GDALGetRasterBand(ct, b), GF_Write, 0, 0, 3, 2, shift.data(), 3, 2, GDT_Float32, 0,
                                 0) == CE_None);
        GDALClose(ct);
    }
    ::unsetenv("VANTAGE_GDAL_DRIVERS");
    std::string m = messageOf([&] { readDem(tmp / "shift.ct2"); });
    CHECK(m.find("shift.ct2") != std::string::npos);
    CHECK(m.find("'CTable2'") != std::string::npos);
    CHECK(m.find("VANTAGE_GDAL_DRIVERS") != std::string::npos);

    createRaster(tmp / "g.asc", "AAIGrid", 3, 2, GDT_Float32, v, gt, "", nullptr);
    CHECK(readDem(tmp / "g.asc").info.driver == "AAIGrid");

    // Allowed on request: the user names the driver (or ALL).
    ::setenv("VANTAGE_GDAL_DRIVERS", "CTable2", 1);
    CHECK(readDem(tmp / "shift.ct2").info.driver == "CTable2");
    // ... and then the list is that list: an ASCII grid is refused.
    m = messageOf([&] { readDem(tmp / "g.asc"); });
    CHECK(m.find("g.asc") != std::string::npos);
    CHECK(m.find("'AAIGrid'") != std::string::npos);
    ::setenv("VANTAGE_GDAL_DRIVERS", "ALL", 1);
    CHECK(readDem(tmp / "shift.ct2").info.driver == "CTable2");
    CHECK(readDem(tmp / "g.asc").info.driver == "AAIGrid");
    // A name GDAL does not have is an error naming the variable and the name.
    ::setenv("VANTAGE_GDAL_DRIVERS", "AAIGrid,NoSuchDriver", 1);
    m = messageOf([&] { readDem(tmp / "g.asc"); });
    CHECK(m.find("VANTAGE_GDAL_DRIVERS") != std::string::npos);
    CHECK(m.find("'NoSuchDriver'") != std::string::npos);
    ::unsetenv("VANTAGE_GDAL_DRIVERS");
}
