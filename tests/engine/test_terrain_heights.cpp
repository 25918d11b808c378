// Exact heights (issue 12, "Exact heights: the shadow surface on terrain"): with
// ViewshedMethod::Exact every valid cell's lowest visible altitude (and, with it, the shadow
// altitude) equals R3's, to float32 rounding, on small real-DEM crops and on synthetic grids
// built to be hard (integer-height ties, nodata, flat, spikes, walls).
//
// The reference is an independent brute-force R3 in double, written here from the model in
// engine/terrain.h: every crossing of a grid line strictly between observer and target, the
// terrain linear along the grid line, nodata never blocks; the lowest visible altitude is
// max(z, z_o + S d + c(d)) with S the max over crossings of (z(c) - c(d_c) - z_o) / d_c.
#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "raster_fixtures.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>

using namespace vantage;

using vantage::testing::cropAround;
using vantage::testing::nearestValid;

namespace {

constexpr double kEarthDiameter = 12741994.0;

Heightfield flat(int nx, int ny, float z, double cell) {
    Heightfield h;
    h.nx = nx;
    h.ny = ny;
    h.cellX = h.cellY = cell;
    h.z.assign(h.count(), z);
    return h;
}

struct RefHeight {
    double lowest;  // lowest visible altitude
    double shadow;  // z_o + S d + c(d), -inf with no crossing
};

// Brute-force R3, crossing by crossing: vertical lines x = o.x + sx a (a = 1 .. |dx| - 1), at the
// fraction a/|dx| of the way, and horizontal lines likewise.
RefHeight referenceHeight(const Heightfield& f, glm::ivec2 o, double zo, glm::ivec2 t, double cc) {
    const double ccd = cc / kEarthDiameter;
    const int dx = t.x - o.x, dy = t.y - o.y;
    const double D = std::hypot(dx * f.cellX, dy * f.cellY);
    double S = -std::numeric_limits<double>::infinity();
    auto cross = [&](double frac, double z) {
        if (z != z) return;  // nodata never blocks
        const double d = frac * D;
        S = std::max(S, (z - ccd * d * d - zo) / d);
    };
    auto along = [&](int i0, int j0, bool vertical, double pos) {  // linear between two nodes
        const double p0 = std::floor(pos);
        const double w = pos - p0;
        const int k = int(p0);
        const float z0 = vertical ? f.z[f.index(i0, k)] : f.z[f.index(k, j0)];
        if (w == 0.0) return double(z0);
        const float z1 = vertical ? f.z[f.index(i0, k + 1)] : f.z[f.index(k + 1, j0)];
        return (1.0 - w) * double(z0) + w * double(z1);
    };
    const int nxl = std::abs(dx), nyl = std::abs(dy);
    for (int a = 1; a < nxl; ++a) {
        const double frac = double(a) / nxl;
        cross(frac, along(o.x + (dx > 0 ? a : -a), 0, true, o.y + frac * dy));
    }
    for (int b = 1; b < nyl; ++b) {
        const double frac = double(b) / nyl;
        cross(frac, along(0, o.y + (dy > 0 ? b : -b), false, o.x + frac * dx));
    }
    const double zc = f.z[f.index(t.x, t.y)];
    const double curv = ccd * D * D;
    if (!std::isfinite(S)) return {zc, -std::numeric_limits<double>::infinity()};
    const double sh = zo + S * D + curv;
    return {std::max(zc, sh), sh};
}

// float32 rounding of an altitude (a few units in the last place, the reference being in double
// and the crossings located in a different but equivalent way).
bool sameAltitude(double a, double ref) {
    if (std::isinf(ref)) return a == ref;
    return std::abs(a - ref) <= 4.0 * std::ldexp(1.0, std::ilogb(std::max(1.0, std::abs(ref))) - 23);
}

struct Comparison {
    std::size_t valid = 0, wrongExact = 0, wrongShadow = 0, wrongState = 0, sweepOff1cm = 0;
    double sweepMeanErr = 0.0;
};

Comparison compareHeights(const Heightfield& f, glm::ivec2 obs, ViewshedOptions o) {
    o.lowestVisible = true;
    o.shadowAltitude = true;
    o.exactHeights = true;
    o.method = ViewshedMethod::Exact;
    const Viewshed ex = computeViewshed(f, obs, o);
    o.method = ViewshedMethod::Sweep;
    const Viewshed sw = computeViewshed(f, obs, o);
    Comparison r;
    double sumErr = 0.0;
    for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
            const std::size_t c = f.index(i, j);
            if (!f.valid(i, j)) {
                CHECK(std::isnan(ex.lowestVisible[c]));
                continue;
            }
            if (ex.state[c] == CellState::OutOfRange) continue;
            ++r.valid;
            const RefHeight ref = referenceHeight(f, obs, ex.observerAltitude, {i, j}, o.curvatureCoefficient);
            const bool ok = sameAltitude(ex.lowestVisible[c], ref.lowest);
            if (!ok && r.wrongExact < 5)
                MESSAGE("cell (" << i << ", " << j << "): exact " << ex.lowestVisible[c] << ", R3 " << ref.lowest);
            r.wrongExact += !ok;
            // The verdict, taken from the walk's max slope (ties by the exact predicate), is R3's.
            r.wrongState += (ex.state[c] == CellState::Visible) !=
                            lineOfSightR3(f, obs, ex.observerAltitude, {i, j}, o.targetHeight, o.curvatureCoefficient);
            // The shadow altitude is R3's where it is above the ground (the cell is hidden at the
            // ground: re-checked); elsewhere it may be the sweep's, below the ground as R3's is.
            r.wrongShadow += ref.shadow >= double(f.z[c]) ? !sameAltitude(ex.shadowAltitude[c], ref.shadow)
                                                          : !(double(ex.shadowAltitude[c]) <= double(f.z[c]));
            const double e = std::abs(double(sw.lowestVisible[c]) - ref.lowest);
            sumErr += e;
            r.sweepOff1cm += e > 0.01;
        }
    r.sweepMeanErr = r.valid ? sumErr / double(r.valid) : 0.0;
    return r;
}

std::string sharedDems() { return std::string(VANTAGE_SHARED_DIR) + "/data/dems"; }

}  // namespace

TEST_CASE("exact heights equal R3's on every valid cell: synthetic hard grids") {
    struct Grid {
        std::string name;
        Heightfield f;
        glm::ivec2 obs;
        double oz, tz, cc;
    };
    std::vector<Grid> grids;
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    {  // integer heights on a staircase of terraces: many sight lines touch crossings exactly
        Heightfield f = flat(71, 59, 0.0f, 1.0);
        for (int j = 0; j < f.ny; ++j)
            for (int i = 0; i < f.nx; ++i) f.z[f.index(i, j)] = float((i / 5 + j / 7) % 4);
        grids.push_back({"integer terraces (ties)", f, {20, 30}, 1.0, 0.0, 0.0});
    }
    {  // flat: every crossing exactly on the plane; with curvature, the horizon
        grids.push_back({"flat, no curvature", flat(64, 40, 100.0f, 10.0), {10, 12}, 0.0, 0.0, 0.0});
        grids.push_back({"flat, curvature, 50 m cells", flat(90, 70, 0.0f, 50.0), {45, 3}, 2.0, 0.0, 0.85714});
    }
    {  // spikes: isolated tall cells on a low noise floor
        Heightfield f = flat(83, 77, 0.0f, 5.0);
        for (float& z : f.z) z = float(U(rng));
        for (int k = 0; k < 40; ++k) f.z[f.index(int(U(rng) * 83), int(U(rng) * 77))] = float(10 + 40 * U(rng));
        grids.push_back({"spikes", f, {41, 38}, 2.0, 1.5, 0.85714});
    }
    {  // nodata holes and strips next to walls of integer height
        Heightfield f = flat(75, 66, 0.0f, 2.0);
        for (int j = 0; j < f.ny; ++j)
            for (int i = 0; i < f.nx; ++i) f.z[f.index(i, j)] = float(int(8 * std::sin(i * 0.3) + 5 * std::cos(j * 0.2)));
        for (int j = 10; j < 40; ++j) f.z[f.index(30, j)] = 20.0f;
        for (int i = 40; i < 60; ++i) f.z[f.index(i, 20)] = std::numeric_limits<float>::quiet_NaN();
        for (int k = 0; k < 150; ++k)
            f.z[f.index(int(U(rng) * 75), int(U(rng) * 66))] = std::numeric_limits<float>::quiet_NaN();
        f.z[f.index(10, 33)] = 3.0f;
        grids.push_back({"walls and nodata", f, {10, 33}, 1.0, 0.0, 0.0});
    }
    {  // smooth bumps with a large constant offset (altitudes near 3000 m: float rounding matters)
        Heightfield f = flat(97, 83, 3000.0f, 5.0);
        for (int b = 0; b < 12; ++b) {
            const double cx = U(rng) * 97, cy = U(rng) * 83, r = 3 + U(rng) * 24, a = U(rng) * 60;
            for (int j = 0; j < f.ny; ++j)
                for (int i = 0; i < f.nx; ++i)
                    f.z[f.index(i, j)] += float(a * std::exp(-((i - cx) * (i - cx) + (j - cy) * (j - cy)) / (r * r)));
        }
        grids.push_back({"bumps at 3000 m", f, {60, 20}, 1.7, 0.0, 0.85714});
    }
    for (const Grid& g : grids) {
        CAPTURE(g.name);
        ViewshedOptions o;
        o.observerHeight = g.oz;
        o.targetHeight = g.tz;
        o.curvatureCoefficient = g.cc;
        const Comparison r = compareHeights(g.f, g.obs, o);
        MESSAGE(g.name << ": " << r.valid << " valid cells; exact wrong " << r.wrongExact << "; sweep mean |error| "
                       << r.sweepMeanErr << " m, " << r.sweepOff1cm << " cells off by > 1 cm");
        CHECK(r.valid > 1000);
        CHECK(r.wrongExact == 0);
        CHECK(r.wrongShadow == 0);
        CHECK(r.wrongState == 0);
    }
}

TEST_CASE("exact heights equal R3's on every valid cell: real-DEM crops") {
    struct Case {
        std::string file;
        double fx, fy, height;
    };
    const Case cases[] = {
        {"n43_utm17.tif", 0.3, 0.6, 2.0},
        {"dsm.tif", 0.5, 0.5, 2.0},
        {"r_volcano_northup_10m.tif", 0.5, 0.5, 2.0},
        {"srtm_bigtujunga30m_utm11.tif", 0.2, 0.7, 50.0},
        {"Kilauea_utm.tif", 0.7, 0.6, 30.0},
        {"N42E001_filled_utm31n_90m.tif", 0.5, 0.5, 2.0},
        {"N55W003_utm30n_90m.tif", 0.5, 0.5, 10.0},
        {"N48W125_south_utm10n_30m.tif", 0.3, 0.6, 20.0},
        {"jacksboro_fault_dem.tif", 0.5, 0.5, 2.0},
    };
    int ran = 0;
    for (const Case& cs : cases) {
        const std::string path = sharedDems() + "/" + cs.file;
        if (!std::filesystem::exists(path)) {
            MESSAGE("skipped: " << path << " not found (the shared DEMs are not part of a fresh clone)");
            continue;
        }
        CAPTURE(cs.file);
        const Dem dem = readDem(path);
        const Heightfield f = cropAround(dem.field, cs.fx, cs.fy, 200);  // at most 200 x 200 cells
        const glm::ivec2 obs = nearestValid(f, {f.nx / 3, f.ny / 2});
        ViewshedOptions o;
        o.observerHeight = cs.height;
        const Comparison r = compareHeights(f, obs, o);
        MESSAGE(cs.file << ": " << r.valid << " valid cells; exact wrong " << r.wrongExact << "; sweep mean |error| "
                        << r.sweepMeanErr << " m, " << r.sweepOff1cm << " cells off by > 1 cm");
        CHECK(r.wrongExact == 0);
        CHECK(r.wrongShadow == 0);
        CHECK(r.wrongState == 0);
        ++ran;
    }
    if (ran == 0) MESSAGE("no shared DEM found: nothing compared");
}
