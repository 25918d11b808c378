// `vantage contours` end to end (the built binary): the JSON of a 2D and a 3D scene with known
// answers (one circle: its two tangent points; one sphere: its horizon circle), the shadow-surface
// meshes (OBJ and PLY, counted), the GeoJSON of a DEM with a known answer (a wall) and of the
// shared n43 DEM (skipped without ../shared), opened through GDAL's OGR as QGIS and ogrinfo open
// it (LineString, kinds, CRS, coordinates inside the raster), and every error case (exit 1, the
// option named, no file left).
#include "app/cli/contours.h"

#include "engine/io/raster_io.h"

#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <cpl_conv.h>
#include <gdal.h>
#include <nlohmann/json.hpp>
#include <ogr_api.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

using namespace vantage;
using vantage::testing::readText;
using vantage::testing::Result;
using vantage::testing::Sandbox;
using vantage::testing::writeText;
using Json = nlohmann::json;

namespace {

// One circle of radius r at c seen from o: the tangent points (the exact horizons).
constexpr double kCx = 0.5, kCy = 0.5, kR = 0.2, kOx = 0.1, kOy = 0.5;

const char* kCircleScene = R"({"dimension": 2, "domain": {"min": [0, 0], "max": [1, 1]}, "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.2}], "observer": [0.1, 0.5]})";
const char* kSphereScene = R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [1, 1, 1]}, "resolution": 65,
  "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.2}], "observer": [0.1, 0.5, 0.5]})";

// The four lists, each a list of polylines of points of `dim` numbers, and their closed flags.
void checkShape(const Json& j, int dim) {
    for (const char* key : {"visible_horizons", "visible_terminators", "horizons", "terminators"}) {
        CAPTURE(key);
        REQUIRE(j.contains(key));
        REQUIRE(j[key].is_array());
        REQUIRE(j["closed"][key].size() == j[key].size());
        CHECK(j["counts"][key] == j[key].size());
        for (const Json& line : j[key]) {
            REQUIRE(line.is_array());
            CHECK(!line.empty());
            if (dim == 2) CHECK(line.size() == 1);
            for (const Json& p : line) {
                REQUIRE(p.is_array());
                REQUIRE(p.size() == std::size_t(dim));
                for (const Json& v : p) CHECK(v.is_number());
            }
        }
    }
    CHECK(j["visible_horizons"].size() <= j["horizons"].size());
    CHECK(j["visible_terminators"].size() <= j["terminators"].size());
}

std::size_t countLines(const std::string& text, const std::string& prefix) {
    std::istringstream in(text);
    std::size_t n = 0;
    for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0;
    return n;
}

// "element vertex N" / "element face N" of a PLY header.
std::size_t plyElement(const std::string& text, const std::string& name) {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line) && line.rfind("end_header", 0) != 0;) {
        std::istringstream l(line);
        std::string a, b;
        std::size_t n = 0;
        if (l >> a >> b >> n && a == "element" && b == name) return n;
    }
    return std::size_t(-1);
}

// ---- DEMs ----

// The wall DEM: kNx x kNy cells of 1 m, flat ground 0, a wall of kWall m on column kWallCol over
// every row; cell (c, r) centred at (kX0 + c + 0.5, kY0 - r - 0.5), UTM zone 33N (EPSG:32633).
constexpr int kNx = 41, kNy = 21, kWallCol = 15;
constexpr double kWall = 10.0, kX0 = 1000.0, kY0 = 2000.0;

std::string utm33Wkt() {
    OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
    REQUIRE(OSRImportFromEPSG(srs, 32633) == OGRERR_NONE);
    char* wkt = nullptr;
    OSRExportToWkt(srs, &wkt);
    std::string s = wkt;
    CPLFree(wkt);
    OSRDestroySpatialReference(srs);
    return s;
}

// A transverse Mercator CRS of its own (no EPSG code).
const char* kCustomWkt =
    R"(PROJCS["custom TM",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],)"
    R"(PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],)"
    R"(PARAMETER["latitude_of_origin",0],PARAMETER["central_meridian",15.5],PARAMETER["scale_factor",0.9996],)"
    R"(PARAMETER["false_easting",500000],PARAMETER["false_northing",0],UNIT["metre",1]])";

void writeWallDem(const std::string& path, const std::string& wkt = utm33Wkt()) {
    RasterInfo info;
    const double gt[6] = {kX0, 1.0, 0.0, kY0, 0.0, -1.0};
    std::copy(gt, gt + 6, info.geoTransform);
    info.crsWkt = wkt;
    std::vector<float> z(std::size_t(kNx) * kNy, 0.0f);
    for (int r = 0; r < kNy; ++r) z[std::size_t(r) * kNx + kWallCol] = float(kWall);
    writeRaster(path, info, kNx, kNy, z, -9999.0);
}

struct GeoLine {
    std::string kind;
    bool visible = false;
    std::vector<glm::dvec3> points;
};
struct GeoFile {
    bool opened = false;
    int layers = 0;
    OGRwkbGeometryType type = wkbUnknown;
    long long featureCount = -1;
    std::string authority, code;  // of the layer's SRS ("" without one)
    std::string srsWkt;
    std::vector<GeoLine> lines;
};

// Reads a GeoJSON file through GDAL's OGR (the reader QGIS and ogrinfo use).
GeoFile readGeoJson(const std::string& path) {
    GDALAllRegister();
    GeoFile g;
    const char* drivers[] = {"GeoJSON", nullptr};
    GDALDatasetH ds = GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, drivers, nullptr, nullptr);
    if (!ds) return g;
    g.opened = true;
    g.layers = GDALDatasetGetLayerCount(ds);
    OGRLayerH layer = GDALDatasetGetLayer(ds, 0);
    g.type = OGR_L_GetGeomType(layer);
    g.featureCount = OGR_L_GetFeatureCount(layer, 1);
    if (OGRSpatialReferenceH srs = OGR_L_GetSpatialRef(layer)) {
        OSRAutoIdentifyEPSG(srs);
        if (const char* a = OSRGetAuthorityName(srs, nullptr)) g.authority = a;
        if (const char* c = OSRGetAuthorityCode(srs, nullptr)) g.code = c;
        char* wkt = nullptr;
        OSRExportToWkt(srs, &wkt);
        if (wkt) g.srsWkt = wkt;
        CPLFree(wkt);
    }
    OGR_L_ResetReading(layer);
    while (OGRFeatureH f = OGR_L_GetNextFeature(layer)) {
        GeoLine l;
        const int ik = OGR_F_GetFieldIndex(f, "kind"), iv = OGR_F_GetFieldIndex(f, "visible");
        if (ik >= 0) l.kind = OGR_F_GetFieldAsString(f, ik);
        if (iv >= 0) l.visible = OGR_F_GetFieldAsInteger(f, iv) != 0;
        if (OGRGeometryH geom = OGR_F_GetGeometryRef(f)) {
            CHECK(OGR_G_GetGeometryType(geom) == wkbLineString25D);
            for (int k = 0; k < OGR_G_GetPointCount(geom); ++k)
                l.points.emplace_back(OGR_G_GetX(geom, k), OGR_G_GetY(geom, k), OGR_G_GetZ(geom, k));
        }
        g.lines.push_back(std::move(l));
        OGR_F_Destroy(f);
    }
    GDALClose(ds);
    return g;
}

std::string q(const std::string& s) {
    std::string r(1, '\'');
    r.append(s).append(1, '\'');
    return r;
}

}  // namespace

TEST_CASE("contours --help lists the options of both modes") {
    Sandbox box;
    Result r = box.run("contours --help");
    CHECK(r.code == 0);
    for (const char* opt : {"--observer", "--resolution", "--method", "--out", "--mesh-out", "--orthogonalize",
                            "--visible-tolerance", "--observer-cell", "--observer-height", "--target-height",
                            "--max-distance", "--curvature-coefficient", "--sweep-lines", "--hidden-horizons",
                            "--min-length", "--threads"})
        CHECK(r.out.find(opt) != std::string::npos);
}

TEST_CASE("contours: one circle (2D): two horizon points at the tangent contacts, within 0.25 h") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    Result r = box.run("contours circle.json --out c.json");
    REQUIRE(r.code == 0);
    CHECK(r.err.empty());
    CHECK(r.out.find("horizons") != std::string::npos);
    const Json j = Json::parse(readText(box / "c.json"));
    checkShape(j, 2);
    CHECK(j["dimension"] == 2);
    CHECK(j["resolution"] == Json::array({129, 129}));
    const double h = 1.0 / 128.0;
    // Tangent points: the angle at the centre between the observer and a contact is acos(r / d).
    const double d = std::hypot(kCx - kOx, kCy - kOy), a = std::acos(kR / d);
    const double base = std::atan2(kOy - kCy, kOx - kCx);
    const glm::dvec2 exact[2] = {{kCx + kR * std::cos(base + a), kCy + kR * std::sin(base + a)},
                                 {kCx + kR * std::cos(base - a), kCy + kR * std::sin(base - a)}};
    REQUIRE(j["horizons"].size() == 2);
    REQUIRE(j["visible_horizons"].size() == 2);  // a lone convex body: both contacts in view
    bool found[2] = {false, false};
    for (const Json& line : j["horizons"]) {
        const glm::dvec2 p(line[0][0].get<double>(), line[0][1].get<double>());
        for (int k = 0; k < 2; ++k) {
            const double err = glm::length(p - exact[k]);
            if (err < 0.1) {
                CHECK(err <= 0.25 * h);
                found[k] = true;
            }
        }
    }
    CHECK(found[0]);
    CHECK(found[1]);
    // Anything reported as a terminator of a lone body is at a horizon (no spurious points beyond 2 h).
    for (const Json& line : j["terminators"]) {
        const glm::dvec2 p(line[0][0].get<double>(), line[0][1].get<double>());
        CHECK(std::min(glm::length(p - exact[0]), glm::length(p - exact[1])) <= 2.0 * h);
    }
    // --mesh-out is for 3D scenes only.
    r = box.run("contours circle.json --out c2.json --mesh-out m.obj");
    CHECK(r.code == 1);
    CHECK(r.err.find("--mesh-out") != std::string::npos);
    CHECK(r.err.find("2D") != std::string::npos);
    const auto files = box.files();
    CHECK(std::find(files.begin(), files.end(), "c2.json") == files.end());
    CHECK(std::find(files.begin(), files.end(), "m.obj") == files.end());
}

TEST_CASE("contours: one sphere (3D): one closed horizon on the exact circle, and the shadow-surface meshes") {
    Sandbox box;
    writeText(box / "sphere.json", kSphereScene);
    Result r = box.run("contours sphere.json --out s.json --mesh-out shadow.obj");
    REQUIRE(r.code == 0);
    CHECK(r.err.empty());
    const Json j = Json::parse(readText(box / "s.json"));
    checkShape(j, 3);
    CHECK(j["dimension"] == 3);
    const double h = 1.0 / 64.0;
    // The horizon circle: {(P - o) . (P - c) = 0} on the sphere, in the plane x = c.x - r^2 / d of
    // radius r sqrt(1 - r^2 / d^2) around the axis through o and c.
    const double d = kCx - kOx, planeX = kCx - kR * kR / d, rho = kR * std::sqrt(1.0 - kR * kR / (d * d));
    REQUIRE(j["horizons"].size() == 1);
    REQUIRE(j["visible_horizons"].size() == 1);
    CHECK(j["closed"]["horizons"][0] == true);
    const Json& line = j["horizons"][0];
    CHECK(line.size() >= 16);
    CHECK(line.front() == line.back());  // closed: the first point repeated
    double worst = 0.0;
    for (const Json& p : line) {
        const double x = p[0].get<double>(), y = p[1].get<double>(), z = p[2].get<double>();
        const double radial = std::hypot(y - kCy, z - kCy);
        worst = std::max(worst, std::hypot(x - planeX, radial - rho));
    }
    MESSAGE("sphere horizon: worst distance to the exact circle " << worst / h << " h");
    CHECK(worst <= 0.25 * h);

    // OBJ: {psi~ = 0} in shadow.obj, {psi = 0} in shadow_psi.obj; counts as in the JSON.
    REQUIRE(j["mesh_out"]["psi_tilde"]["path"] == "shadow.obj");
    REQUIRE(j["mesh_out"]["psi"]["path"] == "shadow_psi.obj");
    for (const char* key : {"psi_tilde", "psi"}) {
        CAPTURE(key);
        const Json& m = j["mesh_out"][key];
        const std::string text = readText(box / m["path"].get<std::string>());
        CHECK(m["triangles"].get<std::size_t>() > 0);
        CHECK(countLines(text, "v ") == m["vertices"].get<std::size_t>());
        CHECK(countLines(text, "f ") == m["triangles"].get<std::size_t>());
    }
    // PLY, the same surfaces.
    r = box.run("contours sphere.json --out s2.json --mesh-out shadow.PLY");
    REQUIRE(r.code == 0);
    const Json j2 = Json::parse(readText(box / "s2.json"));
    for (const char* key : {"psi_tilde", "psi"}) {
        CAPTURE(key);
        const Json& m = j2["mesh_out"][key];
        CHECK(m["triangles"] == j["mesh_out"][key]["triangles"]);
        const std::string text = readText(box / m["path"].get<std::string>());
        CHECK(text.rfind("ply", 0) == 0);
        CHECK(plyElement(text, "vertex") == m["vertices"].get<std::size_t>());
        CHECK(plyElement(text, "face") == m["triangles"].get<std::size_t>());
    }
    CHECK(j2["horizons"] == j["horizons"]);
}

TEST_CASE("contours: bad input names the option, exits 1 and leaves no file") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    writeText(box / "sphere.json", kSphereScene);
    writeWallDem((box / "wall.tif").string());
    struct Case {
        std::string args, expect;
    };
    const std::vector<Case> cases = {
        {"circle.json --observer 0.5,0.5 --out o.json", "--observer"},        // inside the circle
        {"circle.json --observer 2,0.5 --out o.json", "--observer"},          // outside the domain
        {"circle.json --observer 1,2,3 --out o.json", "--observer"},          // 3 numbers in 2D
        {"circle.json --out o.txt", "--out"},                                 // extension
        {"circle.json --out o.geojson", "--out"},                             // a raster's output
        {"circle.json --out nodir/o.json", "--out"},                          // unwritable
        {"sphere.json --out o.json --mesh-out m.stl", "--mesh-out"},          // extension
        {"sphere.json --out o.json --mesh-out nodir/m.obj", "--mesh-out"},    // unwritable
        {"sphere.json --out o.json --mesh-out o.json", "--mesh-out"},         // not a mesh
        {"circle.json --out o.json --method exact", "--method"},
        {"circle.json --out o.json --orthogonalize -1", "--orthogonalize"},
        {"circle.json --out o.json --visible-tolerance abc", "--visible-tolerance"},
        {"circle.json --out o.json --observer-height 3", "--observer-height"}, // raster-only option
        {"circle.json --out o.json --hidden-horizons", "--hidden-horizons"},
        {"wall.tif --observer 5000,5000 --out o.geojson", "--observer"},      // outside the raster
        {"wall.tif --observer 1005.5,1989.5,3 --out o.geojson", "--observer"},
        {"wall.tif --observer-cell 41,0 --out o.geojson", "--observer-cell"},
        {"wall.tif --out o.geojson", "--observer"},                           // none
        {"wall.tif --observer-cell 5,10 --observer 1005.5,1989.5 --out o.geojson", "only one"},
        {"wall.tif --observer-cell 5,10 --out o.json", "--out"},              // extension
        {"wall.tif --observer-cell 5,10 --out nodir/o.geojson", "--out"},     // unwritable
        {"wall.tif --observer-cell 5,10 --out o.geojson --observer-height x", "--observer-height"},
        {"wall.tif --observer-cell 5,10 --out o.geojson --max-distance -1", "--max-distance"},
        {"wall.tif --observer-cell 5,10 --out o.geojson --sweep-lines 0", "--sweep-lines"},
        {"wall.tif --observer-cell 5,10 --out o.geojson --min-length -2", "--min-length"},
        {"wall.tif --observer-cell 5,10 --out o.geojson --method pde", "--method"},
        {"wall.tif --observer-cell 5,10 --out o.geojson --resolution 33", "--resolution"},  // scene-only
        {"wall.tif --observer-cell 5,10 --out o.geojson --mesh-out m.obj", "--mesh-out"},
        {"missing.tif --observer-cell 5,10 --out o.geojson", "missing.tif"},
    };
    const auto before = box.files();
    for (const Case& c : cases) {
        CAPTURE(c.args);
        Result r = box.run("contours " + c.args);
        CHECK(r.code == 1);
        CHECK(r.err.rfind("vantage: error: ", 0) == 0);
        CHECK(r.err.find(c.expect) != std::string::npos);
        CHECK(r.out.empty());
        CHECK(box.files() == before);
    }
    // --out naming a directory: refused before any work, no mesh written.
    std::filesystem::create_directory(box / "dir.json");
    const auto withDir = box.files();
    Result r = box.run("contours sphere.json --out dir.json --mesh-out m.obj");
    CHECK(r.code == 1);
    CHECK(r.err.find("dir.json") != std::string::npos);
    CHECK(box.files() == withDir);
    std::filesystem::remove(box / "dir.json");
    // A missing --out is a command-line usage error (CLI11, like every command's required option):
    // exit 2, the option named, nothing written.
    r = box.run("contours circle.json");
    CHECK(r.code == 2);
    CHECK(r.err.find("--out") != std::string::npos);
    CHECK(box.files() == before);
}

TEST_CASE("contours: a wall on flat ground (DEM): the horizon on the wall, the terminator where its shadow ends") {
    Sandbox box;
    writeWallDem((box / "wall.tif").string());
    // Eye 20 m above the ground at cell (5, 10), wall 10 m high 10 cells away: the ray grazing the
    // wall top lands on the ground twice as far away, on column 25, for every row it reaches.
    Result r = box.run("contours wall.tif --observer-cell 5,10 --observer-height 20 --curvature-coefficient 0 "
                       "--out wall.geojson");
    REQUIRE(r.code == 0);
    CHECK(r.err.empty());
    CHECK(r.out.find("EPSG:32633") != std::string::npos);
    const Json j = Json::parse(readText(box / "wall.geojson"));
    CHECK(j["type"] == "FeatureCollection");
    CHECK(j["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32633");
    for (const Json& f : j["features"]) {
        CHECK(f["geometry"]["type"] == "LineString");
        CHECK(f["properties"]["visible"].is_boolean());
        for (const Json& p : f["geometry"]["coordinates"]) CHECK(p.size() == 3);
    }

    const GeoFile g = readGeoJson((box / "wall.geojson").string());
    REQUIRE(g.opened);
    CHECK(g.layers == 1);
    CHECK(g.type == wkbLineString25D);
    CHECK(g.featureCount == static_cast<long long>(j["features"].size()));
    CHECK(g.authority == "EPSG");
    CHECK(g.code == "32633");
    std::size_t horizons = 0, terminators = 0;
    for (const GeoLine& l : g.lines) {
        CAPTURE(l.kind);
        REQUIRE(l.points.size() >= 2);
        for (const glm::dvec3& p : l.points) {
            // Inside the raster's extent, in map coordinates.
            CHECK(p.x >= kX0);
            CHECK(p.x <= kX0 + kNx);
            CHECK(p.y <= kY0);
            CHECK(p.y >= kY0 - kNy);
            const double col = p.x - kX0 - 0.5;  // raster coordinates of the point
            if (l.kind == "horizon") {
                CHECK(col >= kWallCol - 1.0);  // within a cell of the wall's hidden side
                CHECK(col <= kWallCol + 2.0);
            } else {
                CHECK(l.kind == "terminator");
                CHECK(std::abs(col - 25.0) <= 1.0);
                CHECK(std::abs(p.z) <= 1e-6);  // on the flat ground
            }
        }
        horizons += l.kind == "horizon";
        terminators += l.kind == "terminator";
    }
    CHECK(horizons >= 1);
    CHECK(terminators >= 1);
}

TEST_CASE("contours: a CRS without an EPSG code goes into the GeoJSON as its WKT, no CRS as a local one") {
    Sandbox box;
    writeWallDem((box / "custom.tif").string(), kCustomWkt);
    Result r = box.run("contours custom.tif --observer-cell 5,10 --observer-height 20 --curvature-coefficient 0 "
                       "--out custom.geojson");
    REQUIRE(r.code == 0);
    CHECK(r.out.find("WKT") != std::string::npos);
    const GeoFile g = readGeoJson((box / "custom.geojson").string());
    REQUIRE(g.opened);
    CHECK(g.featureCount > 0);
    REQUIRE(!g.srsWkt.empty());
    OGRSpatialReferenceH a = OSRNewSpatialReference(kCustomWkt), b = OSRNewSpatialReference(g.srsWkt.c_str());
    CHECK(OSRIsSame(a, b));
    OSRDestroySpatialReference(a);
    OSRDestroySpatialReference(b);
    // Without a CRS: a local one (GDAL would read a GeoJSON without "crs" as WGS 84 lon/lat).
    RasterInfo info;
    std::vector<float> z(std::size_t(kNx) * kNy, 0.0f);
    for (int row = 0; row < kNy; ++row) z[std::size_t(row) * kNx + kWallCol] = float(kWall);
    writeRaster((box / "local.tif").string(), info, kNx, kNy, z, -9999.0);
    r = box.run("contours local.tif --observer-cell 5,10 --observer-height 20 --out local.geojson");
    REQUIRE(r.code == 0);
    const Json j = Json::parse(readText(box / "local.geojson"));
    CHECK(!j["features"].empty());
    const GeoFile local = readGeoJson((box / "local.geojson").string());
    REQUIRE(local.opened);
    REQUIRE(!local.srsWkt.empty());
    OGRSpatialReferenceH l = OSRNewSpatialReference(local.srsWkt.c_str());
    CHECK(OSRIsLocal(l));
    CHECK(!OSRIsGeographic(l));
    OSRDestroySpatialReference(l);
}

TEST_CASE("contours on n43 (shared DEM): GeoJSON that GDAL opens, both kinds, inside the raster, its CRS") {
    const std::string dem = std::string(VANTAGE_SHARED_DIR) + "/data/dems/n43_utm17.tif";
    if (!std::filesystem::exists(dem)) {
        MESSAGE("skipped: " << dem << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    Sandbox box;
    // GDAL's viewshed test case: -ox 621528 -oy 4817617 -oz 100.
    Result r = box.run("contours " + q(dem) + " --observer 621528,4817617 --observer-height 100 --hidden-horizons "
                                              "--out n43.geojson");
    REQUIRE(r.code == 0);
    CHECK(r.err.empty());
    MESSAGE(r.out);
    const Dem d = readDem(dem);
    const double* gt = d.info.geoTransform;
    const double xMin = gt[0], xMax = gt[0] + d.field.nx * gt[1];
    const double yMax = gt[3], yMin = gt[3] + d.field.ny * gt[5];
    const GeoFile g = readGeoJson((box / "n43.geojson").string());
    REQUIRE(g.opened);
    CHECK(g.type == wkbLineString25D);
    CHECK(g.featureCount > 0);
    CHECK(g.code == "32617");
    std::size_t horizons = 0, terminators = 0, hidden = 0;
    float zMin = std::numeric_limits<float>::max(), zMax = -zMin;
    for (float z : d.field.z) {
        if (z != z) continue;  // nodata
        zMin = std::min(zMin, z);
        zMax = std::max(zMax, z);
    }
    for (const GeoLine& l : g.lines) {
        CHECK((l.kind == "horizon" || l.kind == "terminator"));
        horizons += l.kind == "horizon";
        terminators += l.kind == "terminator";
        hidden += !l.visible;
        for (const glm::dvec3& p : l.points) {
            CHECK(p.x >= xMin);
            CHECK(p.x <= xMax);
            CHECK(p.y >= yMin);
            CHECK(p.y <= yMax);
            CHECK(p.z >= zMin - 1e-3);
            CHECK(p.z <= zMax + 1e-3);
        }
    }
    MESSAGE("n43: " << horizons << " horizons (" << hidden << " hidden), " << terminators << " terminators");
    CHECK(horizons > 0);
    CHECK(terminators > 0);
}

TEST_CASE("contours: EPSG codes from GeoTIFF keys and from WKT roots") {
    using vantage::cli::epsgCode;
    GeoTiffKeys keys;
    // Projected (model 1), ProjectedCSTypeGeoKey 32617; GeographicTypeGeoKey of the base 4326.
    keys.directory = {1, 1, 0, 3, 1024, 0, 1, 1, 2048, 0, 1, 4326, 3072, 0, 1, 32617};
    CHECK(epsgCode(&keys, "") == 32617);
    // User-defined projected CRS: no code (not the base's 4326).
    keys.directory = {1, 1, 0, 3, 1024, 0, 1, 1, 2048, 0, 1, 4326, 3072, 0, 1, 32767};
    CHECK(epsgCode(&keys, "") == 0);
    keys.directory = {1, 1, 0, 2, 1024, 0, 1, 2, 2048, 0, 1, 4326};
    CHECK(epsgCode(&keys, "") == 4326);
    CHECK(epsgCode(nullptr, utm33Wkt()) == 32633);
    CHECK(epsgCode(nullptr, R"(PROJCRS["x",BASEGEOGCRS["WGS 84",ID["EPSG",4326]],ID["EPSG",32617]])") == 32617);
    CHECK(epsgCode(nullptr, R"(PROJCS["x",GEOGCS["WGS 84",AUTHORITY["EPSG","4326"]]])") == 0);  // the root has none
    CHECK(epsgCode(nullptr, R"(GEOGCS["a ""quoted]"" name",AUTHORITY["EPSG","4269"]])") == 4269);
    CHECK(epsgCode(nullptr, "") == 0);
}
