// engine/terrain_stream.h: the streamed viewshed equals computeViewshed bit for bit (state,
// lowest visible altitude, shadow altitude, visible count) on the shipped DEMs (../shared, skipped
// when absent) and on synthetic rasters, for observers in the middle, next to each edge and in
// each corner, with nodata, --max-distance, one and several sweep lines, small and odd bands,
// one and two threads, with and without the prefetch thread, and for every single quadrant
// (which reads only its own rectangle). The GeoTIFF row source gives readDem's values; a
// damaged tiled GeoTIFF fails with StreamReadError naming the file.
#include "engine/io/raster_io.h"
#include "engine/io/raster_stream.h"
#include "engine/terrain.h"
#include "engine/terrain_stream.h"

#include "tests/engine/raster_fixtures.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>
#include <gdal.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace vantage;
using namespace vantage::testing;
namespace fs = std::filesystem;

namespace {

// The streamed rows gathered into full rasters (cells never emitted keep `unset`), and which
// rows and columns were read from the source.
struct Gathered {
    std::vector<CellState> state;
    std::vector<float> alt, shadow;
    std::vector<int> emittedTimes;  // per cell
    StreamedViewshed res;
};

// A source that records the rectangle read.
class RecordingSource final : public DemRowSource {
public:
    explicit RecordingSource(const Heightfield& f) : inner_(f), f_(f) {}
    int width() const override { return f_.nx; }
    int height() const override { return f_.ny; }
    double cellX() const override { return f_.cellX; }
    double cellY() const override { return f_.cellY; }
    void readRows(int row0, int rows, int col0, int cols, float* dst, std::size_t stride) override {
        REQUIRE(row0 >= 0);
        REQUIRE(rows >= 1);
        REQUIRE(row0 + rows <= f_.ny);
        REQUIRE(col0 >= 0);
        REQUIRE(col0 + cols <= f_.nx);
        rowMin = std::min(rowMin, row0);
        rowMax = std::max(rowMax, row0 + rows - 1);
        colMin = std::min(colMin, col0);
        colMax = std::max(colMax, col0 + cols - 1);
        inner_.readRows(row0, rows, col0, cols, dst, stride);
    }
    int rowMin = 1 << 30, rowMax = -1, colMin = 1 << 30, colMax = -1;

private:
    HeightfieldRowSource inner_;
    const Heightfield& f_;
};

Gathered stream(DemRowSource& src, glm::ivec2 obs, const ViewshedOptions& o, const StreamOptions& so) {
    Gathered g;
    const std::size_t n = std::size_t(src.width()) * std::size_t(src.height());
    g.state.assign(n, CellState(255));
    g.alt.assign(n, 12345.0f);
    g.shadow.assign(n, 12345.0f);
    g.emittedTimes.assign(n, 0);
    const int nx = src.width();
    g.res = streamViewshed(src, obs, o, [&](const ViewshedRow& r) {
        for (int c = 0; c < r.cols; ++c) {
            const std::size_t i = std::size_t(r.row) * std::size_t(nx) + std::size_t(r.col0 + c);
            g.state[i] = r.state[c];
            if (r.lowestVisible) g.alt[i] = r.lowestVisible[c];
            if (r.shadowAltitude) g.shadow[i] = r.shadowAltitude[c];
            ++g.emittedTimes[i];
        }
    }, so);
    return g;
}

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Streamed == in memory on every cell (of the selected quadrants' rectangle).
void checkSame(const Heightfield& f, glm::ivec2 obs, const ViewshedOptions& o, const StreamOptions& so,
               const std::string& what) {
    CAPTURE(what);
    CAPTURE(obs.x);
    CAPTURE(obs.y);
    CAPTURE(o.sweepLines);
    CAPTURE(o.maxDistance);
    CAPTURE(so.bandRows);
    CAPTURE(so.quadrants);
    const Viewshed ref = computeViewshed(f, obs, o);
    RecordingSource src(f);
    const Gathered g = stream(src, obs, o, so);
    const bool east = so.quadrants & (kQuadrantSouthEast | kQuadrantNorthEast);
    const bool west = so.quadrants & (kQuadrantSouthWest | kQuadrantNorthWest);
    const bool south = so.quadrants & (kQuadrantSouthEast | kQuadrantSouthWest);
    const bool north = so.quadrants & (kQuadrantNorthEast | kQuadrantNorthWest);
    std::size_t wrongState = 0, wrongAlt = 0, wrongShadow = 0, badEmit = 0, visible = 0;
    for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
            // The observer's row comes out over the columns of every selected quadrant, each
            // side's rows over those of its selected quadrants (the observer's column included).
            const unsigned qe = j == obs.y ? (kQuadrantSouthEast | kQuadrantNorthEast)
                                           : (j > obs.y ? kQuadrantSouthEast : kQuadrantNorthEast);
            const unsigned qw = j == obs.y ? (kQuadrantSouthWest | kQuadrantNorthWest)
                                           : (j > obs.y ? kQuadrantSouthWest : kQuadrantNorthWest);
            const bool e = so.quadrants & qe, w = so.quadrants & qw;
            const bool want = (e || w) && i >= (w ? 0 : obs.x) && i <= (e ? f.nx - 1 : obs.x);
            const std::size_t c = f.index(i, j);
            if (!want) continue;
            if (g.emittedTimes[c] != 1) {
                ++badEmit;
                continue;
            }
            wrongState += g.state[c] != ref.state[c];
            visible += ref.state[c] == CellState::Visible;
            if (o.lowestVisible) wrongAlt += !sameBits(g.alt[c], ref.lowestVisible[c]);
            if (o.shadowAltitude) wrongShadow += !sameBits(g.shadow[c], ref.shadowAltitude[c]);
        }
    CHECK(badEmit == 0);
    CHECK(wrongState == 0);
    CHECK(wrongAlt == 0);
    CHECK(wrongShadow == 0);
    CHECK(g.res.observerAltitude == ref.observerAltitude);
    CHECK(g.res.visibleCount == visible);   // over the emitted cells: the selected quadrants'
    if (so.quadrants == kAllQuadrants) {
        CHECK(g.res.visibleCount == ref.visibleCount);
        // Every emitted cell was emitted once and nothing else was.
        std::size_t emitted = 0;
        for (int t : g.emittedTimes) emitted += std::size_t(t);
        CHECK(emitted == f.count());
    } else {
        // The rectangle of the selected quadrants only was read.
        const int rLo = north ? 0 : obs.y, rHi = south ? f.ny - 1 : obs.y;
        const int cLo = west ? 0 : obs.x, cHi = east ? f.nx - 1 : obs.x;
        CHECK(src.rowMin >= rLo);
        CHECK(src.rowMax <= rHi);
        CHECK(src.colMin >= cLo);
        CHECK(src.colMax <= cHi);
    }
}

std::string sharedDem(const std::string& name) { return std::string(VANTAGE_SHARED_DIR) + "/data/dems/" + name; }

const char* kDems[] = {"n43_utm17.tif",         "r_volcano_northup_10m.tif",     "dsm.tif",
                       "jacksboro_fault_dem.tif", "Kilauea_utm.tif",              "N42E001_filled_utm31n_90m.tif",
                       "N48W125_south_utm10n_30m.tif", "N55W003_utm30n_90m.tif", "srtm_bigtujunga30m_utm11.tif"};

// Observers: the middle, next to each edge, in each corner (the nearest valid cell to each).
std::vector<glm::ivec2> observersOf(const Heightfield& f) {
    const int x1 = f.nx - 1, y1 = f.ny - 1, mx = f.nx / 2, my = f.ny / 2;
    std::vector<glm::ivec2> want = {{mx, my}, {0, my}, {x1, my}, {mx, 0}, {mx, y1}, {1, my},
                                    {0, 0},   {x1, 0}, {0, y1},  {x1, y1}, {2, y1 - 1}};
    std::vector<glm::ivec2> out;
    for (glm::ivec2 p : want) out.push_back(nearestValid(f, glm::clamp(p, glm::ivec2(0), glm::ivec2(x1, y1))));
    return out;
}

}  // namespace

TEST_CASE("streamViewshed equals computeViewshed on synthetic rasters: every observer position class, bands, lines") {
    // Rough terrain with nodata holes and a few rows and columns; sizes that are not multiples of
    // the band.
    for (glm::ivec2 size : {glm::ivec2{1, 1}, glm::ivec2{1, 9}, glm::ivec2{9, 1}, glm::ivec2{2, 2}, glm::ivec2{37, 23},
                            glm::ivec2{64, 130}}) {
        Heightfield f = makeRasterCells(size.x, size.y, 10.0, [](int c, int r) {
            return 50.0 * std::sin(c * 0.37) * std::cos(r * 0.21) + 3.0 * ((c * 7 + r * 13) % 5);
        });
        for (int j = 0; j < f.ny; ++j)
            for (int i = 0; i < f.nx; ++i)
                if ((i * 31 + j * 17) % 23 == 0 && f.count() > 4) f.z[f.index(i, j)] = std::nanf("");
        for (glm::ivec2 obs : observersOf(f)) {
            if (!f.valid(obs.x, obs.y)) continue;
            for (int lines : {1, 2, 4}) {
                for (int band : {1, 3, 7, 64}) {
                    ViewshedOptions o;
                    o.sweepLines = lines;
                    o.lowestVisible = true;
                    o.shadowAltitude = band != 3;
                    o.maxDistance = band == 7 ? 150.0 : 0.0;
                    o.threads = band == 1 ? 1 : 2;
                    StreamOptions so;
                    so.bandRows = band;
                    so.prefetch = band != 64;
                    checkSame(f, obs, o, so, "synthetic " + std::to_string(f.nx) + "x" + std::to_string(f.ny));
                }
            }
        }
    }
}

TEST_CASE("streamViewshed equals computeViewshed on the shipped DEMs: middle, edges, corners, nodata, max distance") {
    if (!fs::exists(sharedDem("n43_utm17.tif"))) {
        MESSAGE("skipped: " << sharedDem("") << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    for (const char* name : kDems) {
        const Dem dem = readDem(sharedDem(name));
        const Heightfield& full = dem.field;
        // The whole DEM from its middle (default options: the CLI's visibility mode, and the
        // height modes' altitude), then windows of at most 300 x 300 cells (fast under the
        // sanitizers) from every edge and corner, with several sweep lines and max distances.
        {
            const glm::ivec2 mid = nearestValid(full, {full.nx / 2, full.ny / 2});
            ViewshedOptions o;
            o.lowestVisible = true;
            checkSame(full, mid, o, StreamOptions{}, name);
        }
        const Heightfield f = cropAround(full, full.nx * 0.37, full.ny * 0.61, 300);
        const std::vector<glm::ivec2> obs = observersOf(f);
        for (std::size_t k = 0; k < obs.size(); ++k) {
            if (!f.valid(obs[k].x, obs[k].y)) continue;
            ViewshedOptions o;
            o.sweepLines = k % 3 == 0 ? 1 : (k % 3 == 1 ? 4 : 6);
            o.lowestVisible = true;
            o.shadowAltitude = k % 2 == 0;
            o.maxDistance = k % 4 == 1 ? 40.0 * f.cellX : 0.0;
            o.observerHeight = k % 2 ? 2.0 : 30.0;
            StreamOptions so;
            so.bandRows = k % 2 ? 64 : 29;
            checkSame(f, obs[k], o, so, std::string(name) + " window");
        }
    }
}

TEST_CASE("streamViewshed: one quadrant at a time reads only its rectangle and gives the same cells") {
    if (!fs::exists(sharedDem("N42E001_filled_utm31n_90m.tif"))) {
        MESSAGE("skipped: " << sharedDem("") << " not found");
        return;
    }
    const Dem dem = readDem(sharedDem("N42E001_filled_utm31n_90m.tif"));
    const Heightfield f = cropAround(dem.field, dem.field.nx * 0.5, dem.field.ny * 0.5, 400);
    for (glm::ivec2 obs : {nearestValid(f, {f.nx / 3, f.ny / 2}), nearestValid(f, {0, f.ny - 1})}) {
        for (unsigned q : {1u, 2u, 4u, 8u, 3u, 12u, 5u, 10u, 7u}) {
            ViewshedOptions o;
            o.lowestVisible = true;
            o.shadowAltitude = true;
            StreamOptions so;
            so.quadrants = q;
            so.bandRows = 50;
            checkSame(f, obs, o, so, "quadrants");
        }
    }
}

TEST_CASE("streamViewshed refuses what computeViewshed refuses, and the exact method") {
    Heightfield f = makeRasterCells(10, 5, 1.0, [](int c, int r) { return c + r; });
    f.z[f.index(3, 3)] = std::nanf("");
    HeightfieldRowSource src(f);
    auto sink = [](const ViewshedRow&) {};
    auto message = [&](glm::ivec2 obs, const ViewshedOptions& o, const StreamOptions& so = {}) {
        try {
            streamViewshed(src, obs, o, sink, so);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    auto inMemory = [&](glm::ivec2 obs, const ViewshedOptions& o) {
        try {
            computeViewshed(f, obs, o);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    ViewshedOptions o;
    CHECK(message({10, 2}, o) == inMemory({10, 2}, o));
    CHECK(message({10, 2}, o).find("outside the raster (10 x 5 cells") != std::string::npos);
    CHECK(message({3, 3}, o) == inMemory({3, 3}, o));
    CHECK(message({3, 3}, o).find("nodata") != std::string::npos);
    ViewshedOptions bad;
    bad.sweepLines = 0;
    CHECK(message({1, 1}, bad) == inMemory({1, 1}, bad));
    ViewshedOptions exact;
    exact.method = ViewshedMethod::Exact;
    CHECK(message({1, 1}, exact).find("sweep only") != std::string::npos);
    StreamOptions none;
    none.quadrants = 0;
    CHECK(message({1, 1}, o, none).find("quadrant") != std::string::npos);
}

TEST_CASE("GeoTiffRowSource gives readDem's values, and a damaged tiled GeoTIFF fails with StreamReadError") {
    TempDir tmp;
    GDALAllRegister();
    const int nx = 300, ny = 200;
    GDALDatasetH mem = GDALCreate(GDALGetDriverByName("MEM"), "", nx, ny, 1, GDT_Int16, nullptr);
    REQUIRE(mem);
    std::vector<std::int16_t> z(std::size_t(nx) * ny);
    for (std::size_t i = 0; i < z.size(); ++i) z[i] = std::int16_t((i * 2654435761u) % 1000u);  // poorly compressible
    z[5] = -32768;
    GDALRasterBandH band = GDALGetRasterBand(mem, 1);
    REQUIRE(GDALRasterIO(band, GF_Write, 0, 0, nx, ny, z.data(), nx, ny, GDT_Int16, 0, 0) == CE_None);
    GDALSetRasterNoDataValue(band, -32768);
    const double gt[6] = {1000, 10, 0, 5000, 0, -10};
    GDALSetGeoTransform(mem, const_cast<double*>(gt));
    for (const char* layoutName : {"tiled", "striped"}) {
        const std::string layout(layoutName);
        CAPTURE(layout);
        const bool tiled = layout == "tiled";
        const char* coTiled[] = {"COMPRESS=DEFLATE", "TILED=YES", "BLOCKXSIZE=64", "BLOCKYSIZE=32", nullptr};
        const char* coStriped[] = {"COMPRESS=DEFLATE", "BLOCKYSIZE=7", nullptr};
        const std::string full = tmp / (layout + ".tif"), cut = tmp / (layout + "_cut.tif");
        GDALDatasetH out = GDALCreateCopy(GDALGetDriverByName("GTiff"), full.c_str(), mem, FALSE,
                                          const_cast<char**>(tiled ? coTiled : coStriped), nullptr, nullptr);
        REQUIRE(out);
        GDALClose(out);
        const Dem ref = readDem(full);
        std::unique_ptr<GeoTiffRowSource> src = GeoTiffRowSource::open(full);
        REQUIRE(src);
        CHECK(src->width() == nx);
        CHECK(src->height() == ny);
        CHECK(src->cellX() == ref.field.cellX);
        CHECK(src->blockRows() == (tiled ? 32 : 7));
        // Windows that start and end off block boundaries, over column ranges off tile edges.
        for (glm::ivec4 w : {glm::ivec4{0, 200, 0, 300}, glm::ivec4{31, 40, 63, 70}, glm::ivec4{199, 1, 299, 1},
                             glm::ivec4{5, 100, 1, 298}}) {
            std::vector<float> got(std::size_t(w.y) * std::size_t(w.w));
            src->readRows(w.x, w.y, w.z, w.w, got.data(), std::size_t(w.w));
            std::size_t diff = 0;
            for (int r = 0; r < w.y; ++r)
                for (int c = 0; c < w.w; ++c)
                    diff += !sameBits(got[std::size_t(r) * std::size_t(w.w) + std::size_t(c)],
                                      ref.field.z[ref.field.index(w.z + c, w.x + r)]);
            CHECK(diff == 0);
        }
        // The streamed viewshed over the file equals the in-memory one.
        ViewshedOptions o;
        o.lowestVisible = true;
        const Viewshed v = computeViewshed(ref.field, {100, 77}, o);
        std::size_t wrong = 0;
        streamViewshed(*src, {100, 77}, o, [&](const ViewshedRow& r) {
            for (int c = 0; c < r.cols; ++c) {
                const std::size_t i = ref.field.index(r.col0 + c, r.row);
                wrong += r.state[c] != v.state[i] || !sameBits(r.lowestVisible[c], v.lowestVisible[i]);
            }
        });
        CHECK(wrong == 0);

        // Tile data overwritten past the middle of the file (its size and header kept: the fast
        // path opens it; the damaged blocks fail their zlib checksum as they are decoded).
        fs::copy_file(full, cut);
        {
            std::fstream f(cut, std::ios::in | std::ios::out | std::ios::binary);
            const std::size_t size = fs::file_size(cut);
            f.seekp(std::streamoff(size / 2));
            const std::string junk(size * 4 / 10, '\xff');
            f.write(junk.data(), std::streamsize(junk.size()));
        }
        std::unique_ptr<GeoTiffRowSource> bad = GeoTiffRowSource::open(cut);
        REQUIRE(bad);  // the header is whole
        std::string err;
        try {
            streamViewshed(*bad, {100, 77}, o, [](const ViewshedRow&) {});
        } catch (const StreamReadError& e) {
            err = e.what();
        }
        CHECK(err.find(cut) != std::string::npos);
        CHECK(err.find("cannot decode") != std::string::npos);
    }
    GDALClose(mem);
}
