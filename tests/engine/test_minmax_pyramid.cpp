// Tests of engine/minmax_pyramid.h: the min/max pyramid of a heightfield really bounds the
// surface (against dense sampling of HeightfieldOccluder::height and ::phi, nodata and the clamped
// extension outside the raster included), its distance bound is never above the distance to any
// surface point, and it is exact where it can be (a flat raster).
#include "engine/minmax_pyramid.h"
#include "tests/engine/raster_fixtures.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

using namespace vantage;

namespace {

HeightfieldOccluder bumpyOccluder(bool holes) {
    // Rough terrain: a hill, a ridge, noise, a one-cell spike and (optionally) nodata cells.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> noise(-3.0, 3.0);
    Heightfield h = testing::makeRasterCells(23, 17, 2.0, [&](int c, int r) {
        double z = 10.0 * std::exp(-((c - 8) * (c - 8) + (r - 6) * (r - 6)) / 12.0) + 4.0 * std::sin(0.7 * c) + noise(rng);
        if (c == 15 && r == 11) z += 25.0;  // a spike
        return z;
    });
    if (holes) {
        h.z[h.index(3, 12)] = std::numeric_limits<float>::quiet_NaN();
        h.z[h.index(4, 12)] = std::numeric_limits<float>::quiet_NaN();
        h.z[h.index(19, 2)] = std::numeric_limits<float>::quiet_NaN();
    }
    HeightfieldOccluder o;
    o.field = std::make_shared<Heightfield>(h);
    o.origin = {5.0, -3.0, 1.5};
    return o;
}

}  // namespace

TEST_CASE("min/max pyramid: the bounds of a rectangle hold every height and slope sampled in it") {
    for (bool holes : {false, true}) {
        CAPTURE(holes);
        const HeightfieldOccluder hf = bumpyOccluder(holes);
        const MinMaxPyramid pyr(hf);
        CHECK(pyr.blocksX(pyr.levels() - 1) == 1);
        CHECK(pyr.blocksY(pyr.levels() - 1) == 1);
        std::mt19937 rng(11);
        // Rectangles inside, across the border of and outside the rectangle of cell centres.
        std::uniform_real_distribution<double> ux(-8.0, 60.0), uy(-14.0, 40.0), ext(0.0, 20.0);
        std::size_t samples = 0, bad = 0, badSlope = 0, missedHole = 0;
        for (int t = 0; t < 300; ++t) {
            const double x0 = ux(rng), y0 = uy(rng), x1 = x0 + (t % 3 == 0 ? 0.0 : ext(rng)), y1 = y0 + ext(rng);
            const MinMaxPyramid::Bounds b = pyr.bounds(x0, x1, y0, y1);
            for (int i = 0; i <= 24; ++i)
                for (int j = 0; j <= 24; ++j) {
                    const double x = x0 + (x1 - x0) * i / 24.0, y = y0 + (y1 - y0) * j / 24.0;
                    const double H = hf.height(x, y);
                    ++samples;
                    if (H == -std::numeric_limits<double>::infinity()) {
                        missedHole += !(b.lo == H);
                        continue;
                    }
                    bad += !(H >= b.lo && H <= b.hi);
                    // |grad H|^2 from phi one unit above the surface: phi = 1 / sqrt(1 + |grad H|^2).
                    const double p = hf.phi({x, y, H + 1.0});
                    badSlope += !(1.0 / (p * p) - 1.0 <= b.slope2 * (1 + 1e-9) + 1e-9);
                }
        }
        CHECK(samples > 100000);
        CHECK(bad == 0);
        CHECK(badSlope == 0);
        CHECK(missedHole == 0);
    }
}

TEST_CASE("min/max pyramid: the distance bound is below the distance to every surface point") {
    for (bool holes : {false, true}) {
        CAPTURE(holes);
        const HeightfieldOccluder hf = bumpyOccluder(holes);
        const MinMaxPyramid pyr(hf);
        // The surface sampled densely (10 points per cell and axis, 3 cells beyond the border).
        std::vector<glm::dvec3> surf;
        for (double x = -1.0; x <= 54.0; x += 0.2)
            for (double y = -9.0; y <= 38.0; y += 0.2) {
                const double H = hf.height(x, y);
                if (std::isfinite(H)) surf.push_back({x, y, H});
            }
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> ux(-5.0, 58.0), uy(-12.0, 40.0), uz(-30.0, 70.0);
        std::size_t bad = 0, overCap = 0;
        double sumRatio = 0.0;
        const int n = 400;
        for (int t = 0; t < n; ++t) {
            const glm::dvec3 p(ux(rng), uy(rng), uz(rng));
            double dmin = std::numeric_limits<double>::infinity();
            for (const auto& s : surf) dmin = std::min(dmin, glm::length(p - s));
            const double lb = pyr.distanceLowerBound(p, std::numeric_limits<double>::infinity());
            bad += !(lb <= dmin);
            sumRatio += dmin > 0.0 ? lb / dmin : 1.0;
            const double cap = 0.5 * dmin;
            overCap += !(pyr.distanceLowerBound(p, cap) <= cap);
        }
        CHECK(bad == 0);
        CHECK(overCap == 0);
        // Not a trivial bound: on average within a factor 2 of the sampled distance.
        MESSAGE("mean lower bound / sampled distance: " << sumRatio / n);
        CHECK(sumRatio / n > 0.5);
    }
}

TEST_CASE("min/max pyramid: exact on a flat raster") {
    Heightfield h = testing::makeRasterCells(9, 6, 3.0, [](int, int) { return 4.0; });
    HeightfieldOccluder hf;
    hf.field = std::make_shared<Heightfield>(h);
    const MinMaxPyramid pyr(hf);
    for (const glm::dvec3 p : {glm::dvec3(1.0, 2.0, 7.5), glm::dvec3(-20.0, 50.0, 0.5), glm::dvec3(10.0, 10.0, 4.0)})
        CHECK(pyr.distanceLowerBound(p, 1e9) == doctest::Approx(std::abs(p.z - 4.0)).epsilon(1e-12));
    const MinMaxPyramid::Bounds b = pyr.bounds(-100.0, 100.0, -100.0, 100.0);
    CHECK(b.lo == 4.0);
    CHECK(b.hi == 4.0);
    CHECK(b.slope2 == 0.0);
}
