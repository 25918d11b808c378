// engine/heightfield_lod.h: the level-k rasters the viewer solves on while the observer is dragged
// (block means over valid cells), their georeferencing, the factor for a cell budget, and the
// observer restated on a level; and the ray pick with a known height range (the drag's pick).
#include "engine/heightfield_lod.h"

#include "engine/error.h"
#include "engine/terrain_mesh.h"
#include "tests/engine/raster_fixtures.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace vantage;
using vantage::testing::makeRasterCells;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// The block mean by its definition, cell by cell (the reference for the row-wise implementation).
double referenceMean(const Heightfield& f, int k, int C, int R) {
    double s = 0.0;
    int n = 0;
    for (int r = R * k; r < std::min((R + 1) * k, f.ny); ++r)
        for (int c = C * k; c < std::min((C + 1) * k, f.nx); ++c)
            if (f.valid(c, r)) s += double(f.z[f.index(c, r)]), ++n;
    return n > 0 ? s / n : std::nan("");
}

}  // namespace

TEST_CASE("decimateByFactor: sizes, cell sizes and a constant raster kept exactly") {
    for (int k : {1, 2, 3, 4, 7, 64}) {
        const Heightfield f = makeRasterCells(23, 10, 30.0, [](int, int) { return 1234.5; });
        const Heightfield d = decimateByFactor(f, k);
        CHECK(d.nx == (23 + k - 1) / k);
        CHECK(d.ny == (10 + k - 1) / k);
        CHECK(d.cellX == 30.0 * k);
        CHECK(d.cellY == 30.0 * k);
        REQUIRE(d.z.size() == d.count());
        for (float z : d.z) CHECK(z == 1234.5f);
    }
}

TEST_CASE("decimateByFactor: a plane stays the plane at the block centres (full blocks) or centroids (clipped)") {
    // z = a c + b r + z0 in raster coordinates (cell centres at integers); 4096-sized values so the
    // float heights are exact and the comparison tight.
    const double a = 0.25, b = -0.5, z0 = 1000.0;
    const Heightfield f = makeRasterCells(29, 17, 10.0, [&](int c, int r) { return a * c + b * r + z0; });
    for (int k : {2, 3, 4, 5}) {
        const Heightfield d = decimateByFactor(f, k);
        for (int R = 0; R < d.ny; ++R)
            for (int C = 0; C < d.nx; ++C) {
                const int c1 = std::min((C + 1) * k, f.nx), r1 = std::min((R + 1) * k, f.ny);
                const double cc = 0.5 * (C * k + c1 - 1), rc = 0.5 * (R * k + r1 - 1);  // centroid
                CHECK(double(d.z[d.index(C, R)]) == doctest::Approx(a * cc + b * rc + z0).epsilon(1e-7));
                if (c1 == (C + 1) * k && r1 == (R + 1) * k) {
                    // A full block: its centroid is the coarse cell's centre in fine coordinates.
                    const glm::dvec2 centre = fineRasterCoordinates(glm::dvec2(C, R), k);
                    CHECK(centre.x == cc);
                    CHECK(centre.y == rc);
                }
            }
    }
}

TEST_CASE("decimateByFactor: nodata only where a whole block is nodata, the mean of the valid cells elsewhere") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> height(-50.0, 3000.0);
    std::bernoulli_distribution hole(0.6);
    Heightfield f = makeRasterCells(31, 26, 5.0, [&](int, int) { return height(rng); });
    for (float& z : f.z)
        if (hole(rng)) z = kNaN;
    for (int c = 0; c < 4; ++c)  // one whole 4 x 4 block of nodata
        for (int r = 0; r < 4; ++r) f.z[f.index(c, r)] = kNaN;
    for (int k : {2, 3, 4, 8}) {
        const Heightfield d = decimateByFactor(f, k);
        int nodataBlocks = 0;
        for (int R = 0; R < d.ny; ++R)
            for (int C = 0; C < d.nx; ++C) {
                const double ref = referenceMean(f, k, C, R);
                if (std::isnan(ref)) {
                    CHECK_FALSE(d.valid(C, R));
                    ++nodataBlocks;
                } else {
                    REQUIRE(d.valid(C, R));
                    CHECK(double(d.z[d.index(C, R)]) == doctest::Approx(ref).epsilon(1e-6));
                }
            }
        if (k <= 4) CHECK(nodataBlocks >= 1);
        // The same bits on any thread count.
        for (int threads : {1, 3}) {
            const Heightfield t = decimateByFactor(f, k, threads);
            REQUIRE(t.z.size() == d.z.size());
            for (std::size_t i = 0; i < d.z.size(); ++i)
                CHECK((t.z[i] == d.z[i] || (std::isnan(t.z[i]) && std::isnan(d.z[i]))));
        }
        // Every valid fine cell lies in a valid coarse one.
        for (int r = 0; r < f.ny; ++r)
            for (int c = 0; c < f.nx; ++c)
                if (f.valid(c, r)) CHECK(d.valid(c / k, r / k));
    }
}

TEST_CASE("decimateByFactor: factor 1 is the raster itself, a factor over the size is one cell, bad input refused") {
    Heightfield f = makeRasterCells(6, 4, 2.0, [](int c, int r) { return c * 10 + r; });
    f.z[3] = kNaN;
    const Heightfield same = decimateByFactor(f, 1);
    CHECK(same.nx == f.nx);
    CHECK(same.ny == f.ny);
    for (std::size_t i = 0; i < f.z.size(); ++i) CHECK((same.z[i] == f.z[i] || (std::isnan(same.z[i]) && std::isnan(f.z[i]))));
    const Heightfield one = decimateByFactor(f, 100);
    REQUIRE(one.count() == 1);
    CHECK(double(one.z[0]) == doctest::Approx(referenceMean(f, 100, 0, 0)));
    CHECK_THROWS_AS(decimateByFactor(f, 0), InputError);
    Heightfield broken = f;
    broken.z.pop_back();
    CHECK_THROWS_AS(decimateByFactor(broken, 2), InputError);
}

TEST_CASE("decimateDem: coarse corner (C, R) is the fine raster's corner (kC, kR), the rest of the info kept") {
    Dem dem;
    dem.field = makeRasterCells(10, 7, 30.0, [](int c, int r) { return c + r; });
    const double gt[6] = {500000.0, 30.0, 0.5, 5300000.0, -0.25, -30.0};  // with rotation terms
    std::copy(gt, gt + 6, dem.info.geoTransform);
    dem.info.hasNoData = true;
    dem.info.noData = -32768.0;
    dem.info.crsWkt = "LOCAL_CS[\"test\"]";
    dem.info.path = "x.tif";
    for (int k : {2, 3, 4}) {
        const Dem d = decimateDem(dem, k);
        CHECK(d.field.nx == (10 + k - 1) / k);
        CHECK(d.info.hasNoData);
        CHECK(d.info.noData == -32768.0);
        CHECK(d.info.crsWkt == dem.info.crsWkt);
        CHECK(d.info.path == dem.info.path);
        auto corner = [](const double* g, double col, double row) {
            return glm::dvec2(g[0] + col * g[1] + row * g[2], g[3] + col * g[4] + row * g[5]);
        };
        for (int R = 0; R <= d.field.ny; ++R)
            for (int C = 0; C <= d.field.nx; ++C) {
                const glm::dvec2 coarse = corner(d.info.geoTransform, C, R), fine = corner(gt, k * C, k * R);
                CHECK(coarse.x == doctest::Approx(fine.x).epsilon(1e-12));
                CHECK(coarse.y == doctest::Approx(fine.y).epsilon(1e-12));
            }
        // The coarse raster covers the fine one, and less than one coarse cell more per axis.
        CHECK(d.field.nx * k >= dem.field.nx);
        CHECK((d.field.nx - 1) * k < dem.field.nx);
        CHECK(d.field.ny * k >= dem.field.ny);
        CHECK((d.field.ny - 1) * k < dem.field.ny);
    }
}

TEST_CASE("lodFactorFor: the smallest power of two within the budget") {
    // Plain variables, not a structured binding: clang 14 (the sanitizer build's compiler) cannot
    // capture a binding in a lambda or CAPTURE() it.
    for (const auto& size : {std::pair{10048, 7612}, {3601, 3601}, {1000, 1}, {5, 5}, {1, 1}, {4097, 4095}})
        for (std::size_t budget : {std::size_t(0), std::size_t(1), std::size_t(100), std::size_t(1) << 20,
                                   std::size_t(2) << 20, std::size_t(100000000)}) {
            const int nx = size.first, ny = size.second;
            const int k = lodFactorFor(nx, ny, budget);
            CAPTURE(nx);
            CAPTURE(ny);
            CAPTURE(budget);
            REQUIRE(k >= 1);
            CHECK((k & (k - 1)) == 0);
            auto cells = [&](int f) { return std::size_t((nx + f - 1) / f) * std::size_t((ny + f - 1) / f); };
            CHECK(cells(k) <= std::max<std::size_t>(budget, 1));
            if (k > 1) CHECK(cells(k / 2) > std::max<std::size_t>(budget, 1));
        }
}

TEST_CASE("lodRequest: the coarse cell holds the observer, the eye stays at its altitude unless buried in its block") {
    // A slope: the observer's own cell is below or above its block's mean depending on where it is.
    const Heightfield f = makeRasterCells(16, 16, 10.0, [](int c, int r) { return 100.0 + 3.0 * c + 0.5 * r; });
    const int k = 4;
    const Heightfield d = decimateByFactor(f, k);
    ViewshedOptions o;
    o.observerHeight = 2.0;
    o.targetHeight = 1.5;
    o.maxDistance = 300.0;
    for (int r = 0; r < 16; ++r)
        for (int c = 0; c < 16; ++c) {
            const LodRequest q = lodRequest(f, d, k, {c, r}, o);
            CHECK(q.cell == glm::ivec2(c / k, r / k));
            const double fineEye = double(f.z[f.index(c, r)]) + o.observerHeight;
            const double coarseGround = double(d.z[d.index(q.cell.x, q.cell.y)]);
            const double eye = coarseGround + q.options.observerHeight;
            CHECK(eye == doctest::Approx(std::max(fineEye, coarseGround + o.observerHeight)));
            CHECK(q.options.observerHeight >= o.observerHeight - 1e-9);
            CHECK(q.options.targetHeight == o.targetHeight);
            CHECK(q.options.maxDistance == o.maxDistance);
            CHECK(q.options.curvatureCoefficient == o.curvatureCoefficient);
            CHECK_NOTHROW(checkObserverCell(d, q.cell));
        }
    const LodRequest same = lodRequest(f, f, 1, {5, 6}, o);
    CHECK(same.cell == glm::ivec2(5, 6));
    CHECK(same.options.observerHeight == o.observerHeight);
}

TEST_CASE("intersectHeightfield: a height range given by the caller gives the hits of the scanned one") {
    // (The viewer passes the model's range: a drag over a big raster no longer scans every cell per
    // mouse move.)
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Heightfield f = makeRasterCells(50, 40, 5.0, [](int c, int r) { return 30.0 * std::sin(0.3 * c) + 0.5 * r; });
    const glm::dvec2 range = heightRange(f);
    for (int i = 0; i < 200; ++i) {
        const glm::dvec3 o(u(rng) * 250.0, u(rng) * 200.0, 100.0 + 200.0 * u(rng));
        const glm::dvec3 d = glm::normalize(glm::dvec3(u(rng) - 0.5, u(rng) - 0.5, -u(rng)));
        for (double e : {1.0, 2.5}) {
            const auto a = intersectHeightfield(f, Ray{o, d}, e), b = intersectHeightfield(f, Ray{o, d}, e, &range);
            REQUIRE(a.has_value() == b.has_value());
            if (a) {
                CHECK(a->cell == b->cell);
                CHECK(a->t == b->t);
            }
        }
    }
}
