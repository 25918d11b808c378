// Tests of engine/io/geotiff.h, the libtiff-only GeoTIFF path of raster_io: on every GeoTIFF DEM
// in ../shared it must read exactly what GDAL reads (values, nodata mask, geotransform, cell
// sizes), its outputs must read back through GDAL with the input's georeferencing, and it must
// decline what GDAL would read differently (side files), which readDem then reads through GDAL.
#include "engine/error.h"
#include "engine/io/geotiff.h"
#include "engine/io/raster_io.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <gdal.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace vantage;
using vantage::testing::TempDir;
namespace fs = std::filesystem;

namespace {

std::string sharedDems() { return std::string(VANTAGE_SHARED_DIR) + "/data/dems"; }

struct GdalRead {
    int nx = 0, ny = 0;
    double gt[6] = {};
    std::vector<float> z;  // nodata -> NaN
    bool hasNoData = false;
    double noData = 0;
    std::string wkt;
};

GdalRead gdalRead(const std::string& path) {
    GDALAllRegister();
    GdalRead r;
    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    REQUIRE(ds);
    r.nx = GDALGetRasterXSize(ds);
    r.ny = GDALGetRasterYSize(ds);
    GDALGetGeoTransform(ds, r.gt);
    if (const char* w = GDALGetProjectionRef(ds)) r.wkt = w;
    GDALRasterBandH b = GDALGetRasterBand(ds, 1);
    int has = 0;
    r.noData = GDALGetRasterNoDataValue(b, &has);
    r.hasNoData = has != 0;
    r.z.resize(std::size_t(r.nx) * r.ny);
    REQUIRE(GDALRasterIO(b, GF_Read, 0, 0, r.nx, r.ny, r.z.data(), r.nx, r.ny, GDT_Float32, 0, 0) == CE_None);
    for (float& v : r.z)
        if ((r.hasNoData && v == float(r.noData)) || !std::isfinite(v)) v = NAN;
    GDALClose(ds);
    return r;
}

bool sameCrs(const std::string& a, const std::string& b) {
    if (a.empty() || b.empty()) return a.empty() && b.empty();
    OGRSpatialReferenceH sa = OSRNewSpatialReference(a.c_str()), sb = OSRNewSpatialReference(b.c_str());
    const bool same = sa && sb && OSRIsSame(sa, sb);
    OSRDestroySpatialReference(sa);
    OSRDestroySpatialReference(sb);
    return same;
}

void checkSameAsGdal(const Dem& d, const GdalRead& g) {
    REQUIRE(d.field.nx == g.nx);
    REQUIRE(d.field.ny == g.ny);
    for (int k = 0; k < 6; ++k) CHECK(d.info.geoTransform[k] == g.gt[k]);
    CHECK(d.info.hasNoData == g.hasNoData);
    if (g.hasNoData) CHECK(d.info.noData == g.noData);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < g.z.size(); ++i) {
        const float a = d.field.z[i], b = g.z[i];
        differ += !((std::isnan(a) && std::isnan(b)) || a == b);
    }
    CHECK(differ == 0);
}

}  // namespace

TEST_CASE("GeoTIFF fast path: every shared GeoTIFF DEM reads as GDAL reads it") {
    if (!fs::exists(sharedDems())) {
        MESSAGE("skipped: " << sharedDems() << " not found (../shared absent)");
        return;
    }
    int read = 0;
    for (const auto& e : fs::directory_iterator(sharedDems())) {
        if (e.path().extension() != ".tif") continue;
        const std::string path = e.path().string();
        CAPTURE(path);
        const std::optional<Dem> fast = geotiff::readGeoTiff(path, 2);
        REQUIRE(fast.has_value());  // all of them are plain GeoTIFFs
        ++read;
        const GdalRead g = gdalRead(path);
        checkSameAsGdal(*fast, g);
        CHECK(sameCrs(resolveCrsWkt(fast->info), g.wkt));
        // Cell sizes: metres for the projected ones; from the latitude for the geographic one.
        if (fast->info.geographic) {
            const double lat = g.gt[3] + 0.5 * g.ny * g.gt[5];
            CHECK(fast->field.cellX == doctest::Approx(g.gt[1] * metresPerDegreeLongitude(lat)));
            CHECK(fast->field.cellY == doctest::Approx(-g.gt[5] * metresPerDegreeLatitude(lat)));
        } else {
            CHECK(fast->field.cellX == doctest::Approx(std::hypot(g.gt[1], g.gt[4])));
            CHECK(fast->field.cellY == doctest::Approx(std::hypot(g.gt[2], g.gt[5])));
        }
        // The same with one decoding thread.
        const std::optional<Dem> one = geotiff::readGeoTiff(path, 1);
        REQUIRE(one.has_value());
        CHECK(one->field.z.size() == fast->field.z.size());
        CHECK(std::equal(one->field.z.begin(), one->field.z.end(), fast->field.z.begin(),
                         [](float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }));
    }
    CHECK(read >= 8);
}

TEST_CASE("GeoTIFF fast path: outputs carry the input's grid, CRS and nodata, as GDAL reads them") {
    if (!fs::exists(sharedDems())) {
        MESSAGE("skipped: " << sharedDems() << " not found (../shared absent)");
        return;
    }
    TempDir tmp;
    // PixelIsPoint (n43, N48W125), PixelIsArea (dsm, Krovak), geographic (jacksboro), none (volcano).
    for (const char* name : {"n43_utm17.tif", "dsm.tif", "jacksboro_fault_dem.tif", "r_volcano_northup_10m.tif",
                             "N48W125_south_utm10n_30m.tif"}) {
        const std::string in = sharedDems() + "/" + name;
        CAPTURE(in);
        const Dem d = readDem(in, 0);
        REQUIRE((d.info.geoTiffKeys != nullptr || d.info.crsWkt.empty()));
        const GdalRead src = gdalRead(in);
        std::vector<std::uint8_t> bytes(d.field.count());
        for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = std::uint8_t(i % 251);
        const std::string outB = tmp / "b.tif", outF = tmp / "f.tif";
        writeRaster(outB, d.info, d.field.nx, d.field.ny, bytes, 255.0);
        std::vector<float> f(d.field.z.begin(), d.field.z.end());
        writeRaster(outF, d.info, d.field.nx, d.field.ny, f, -9999.0);
        for (const std::string& out : {outB, outF}) {
            const GdalRead g = gdalRead(out);
            for (int k = 0; k < 6; ++k) CHECK(g.gt[k] == src.gt[k]);
            CHECK(sameCrs(g.wkt, src.wkt));
            CHECK(g.hasNoData);
        }
        const GdalRead gb = gdalRead(outB), gf = gdalRead(outF);
        CHECK(gb.noData == 255.0);
        CHECK(gf.noData == -9999.0);
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < bytes.size(); ++i) {
            wrong += !(bytes[i] == 255 ? std::isnan(gb.z[i]) : gb.z[i] == float(bytes[i]));
            wrong += !((std::isnan(f[i]) && std::isnan(gf.z[i])) || gf.z[i] == f[i]);
        }
        CHECK(wrong == 0);
        // Round trip through the fast reader: the same cells and cell sizes.
        const Dem back = readDem(outF);
        CHECK(back.field.cellX == doctest::Approx(d.field.cellX));
        CHECK(back.field.cellY == doctest::Approx(d.field.cellY));
        CHECK(back.info.geographic == d.info.geographic);
    }
}

TEST_CASE("GeoTIFF fast path declines what GDAL reads from side files, and readDem then follows GDAL") {
    if (!fs::exists(sharedDems())) {
        MESSAGE("skipped: " << sharedDems() << " not found (../shared absent)");
        return;
    }
    TempDir tmp;
    {  // A GeoTIFF without georeferencing of its own, and a world file beside it: GDAL uses it.
        const std::string plain = tmp / "plain.tif";
        writeRaster(plain, RasterInfo{}, 4, 3, std::vector<float>(12, 1.0f), -9999.0);
        const std::optional<Dem> bare = geotiff::readGeoTiff(plain, 1);
        REQUIRE(bare.has_value());
        CHECK(bare->info.geoTransform[1] == 1.0);
        CHECK(bare->info.geoTransform[5] == 1.0);
        std::ofstream w(tmp / "plain.tfw");
        w << "5.0\n0.0\n0.0\n-5.0\n1002.5\n2997.5\n";  // centre of the top-left cell
    }
    CHECK(!geotiff::readGeoTiff(tmp / "plain.tif", 1).has_value());
    const Dem viaGdal = readDem(tmp / "plain.tif");
    CHECK(viaGdal.info.geoTransform[0] == 1000.0);
    CHECK(viaGdal.info.geoTransform[1] == 5.0);
    CHECK(viaGdal.info.geoTransform[3] == 3000.0);
    CHECK(viaGdal.field.cellX == 5.0);

    const std::string copy = tmp / "dem.tif";
    fs::copy_file(sharedDems() + "/r_volcano_northup_10m.tif", copy);
    REQUIRE(geotiff::readGeoTiff(copy, 1).has_value());
    {  // A PAM side file with a nodata value overrides the file's own (none).
        std::ofstream a(copy + ".aux.xml");
        a << "<PAMDataset><PAMRasterBand band=\"1\"><NoDataValue>0</NoDataValue></PAMRasterBand></PAMDataset>\n";
    }
    CHECK(!geotiff::readGeoTiff(copy, 1).has_value());
    const Dem nd = readDem(copy);
    CHECK(nd.info.hasNoData);
    CHECK(nd.info.noData == 0.0);
    {  // Statistics only: nothing GDAL would read differently.
        std::ofstream a(copy + ".aux.xml");
        a << "<PAMDataset><PAMRasterBand band=\"1\"><Metadata><MDI key=\"STATISTICS_MAXIMUM\">1</MDI>"
             "</Metadata></PAMRasterBand></PAMDataset>\n";
    }
    CHECK(geotiff::readGeoTiff(copy, 1).has_value());
}

TEST_CASE("GeoTIFF fast path: a truncated file is declined, and readDem reports it through GDAL") {
    if (!fs::exists(sharedDems())) {
        MESSAGE("skipped: " << sharedDems() << " not found (../shared absent)");
        return;
    }
    TempDir tmp;
    const std::string cut = tmp / "cut.tif";
    {
        std::ifstream in(sharedDems() + "/N48W125_south_utm10n_30m.tif", std::ios::binary);
        std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        std::ofstream out(cut, std::ios::binary);
        out.write(bytes.data(), std::streamsize(bytes.size() / 2));
    }
    CHECK(!geotiff::readGeoTiff(cut, 2).has_value());
    CHECK_THROWS_AS(readDem(cut, 2), InputError);
}

TEST_CASE("GeoTIFF StripWriter: strips in any order give the bytes of strips in row order, and read back") {
    TempDir tmp;
    // No ../shared needed: a synthetic raster with several strips, the last one short (float32:
    // 12 strips of 55 rows; bytes: 3 of 219), with and without georeferencing.
    const int nx = 300, ny = 617;
    RasterInfo georef;
    const double gt[6] = {500000.0, 30.0, 0.0, 4200000.0, 0.0, -30.0};
    std::copy(gt, gt + 6, georef.geoTransform);
    for (const RasterInfo& info : {RasterInfo{}, georef}) {
        for (geotiff::SampleType type : {geotiff::SampleType::Float32, geotiff::SampleType::UInt8}) {
            const std::size_t sb = type == geotiff::SampleType::Float32 ? 4 : 1, rowBytes = std::size_t(nx) * sb;
            std::vector<unsigned char> data(rowBytes * std::size_t(ny));
            for (std::size_t i = 0; i < data.size(); ++i) data[i] = (unsigned char)((i * 2654435761u) >> 13);
            if (type == geotiff::SampleType::Float32) {  // finite floats: GDAL reads them back exactly
                for (std::size_t i = 0; i < data.size() / 4; ++i) {
                    const float v = float(i % 9973) * 0.25f - 100.0f;
                    std::memcpy(data.data() + 4 * i, &v, 4);
                }
            }
            const std::string inOrder = tmp / "in_order.tif", shuffled = tmp / "shuffled.tif";
            REQUIRE(geotiff::writeGeoTiff(inOrder, info, nx, ny, type, data.data(), 7.0));
            fs::remove(shuffled);
            auto w = geotiff::StripWriter::open(shuffled, info, nx, ny, type, 7.0);
            REQUIRE(w);
            const int strips = w->strips(), rps = w->rowsPerStrip();
            REQUIRE(strips >= 3);
            // Outward from a middle strip, alternating sides (as the streamed sweep finishes them).
            std::vector<int> order;
            const int mid = strips / 2;
            order.push_back(mid);
            for (int d = 1; int(order.size()) < strips; ++d) {
                if (mid + d < strips) order.push_back(mid + d);
                if (mid - d >= 0) order.push_back(mid - d);
            }
            for (int s : order) w->writeStrip(s, data.data() + std::size_t(s) * std::size_t(rps) * rowBytes);
            CHECK_FALSE(fs::exists(shuffled));  // nothing at the destination before finish()
            w->finish();
            std::ifstream a(inOrder, std::ios::binary), b(shuffled, std::ios::binary);
            const std::string ba((std::istreambuf_iterator<char>(a)), {}), bb((std::istreambuf_iterator<char>(b)), {});
            CHECK(ba.size() > data.size());
            CHECK_MESSAGE(ba == bb, "strips written out of order gave other bytes");
            const GdalRead g = gdalRead(shuffled);
            REQUIRE(g.nx == nx);
            REQUIRE(g.ny == ny);
            std::size_t wrong = 0;
            for (std::size_t i = 0; i < std::size_t(nx) * ny; ++i) {
                float want = 0.0f;
                if (type == geotiff::SampleType::Float32) std::memcpy(&want, data.data() + 4 * i, 4);
                else want = float(data[i]);
                wrong += !(want == 7.0f ? std::isnan(g.z[i]) : g.z[i] == want);
            }
            CHECK(wrong == 0);
        }
    }
}
