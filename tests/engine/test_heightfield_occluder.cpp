// Heightfield occluders (engine/level_set.h, scene type "heightfield"): the same engine through
// the 3D path. psi (eq. 2.2, swept by Alg. 2.1 / eq. 2.3) is solved on a volume above a terrain,
// and the shadow height of each column (the lowest altitude where psi >= 0) is compared with the
// 2D terrain sweep's lowestVisible (engine/terrain.h) and with exact answers on analytic scenes.
#include "engine/error.h"
#include "engine/io/raster_io.h"
#include "engine/io/scene.h"
#include "engine/level_set.h"
#include "engine/terrain.h"
#include "engine/visibility.h"
#include "tests/engine/raster_fixtures.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace vantage;
using testing::makeRaster;
using testing::writeAsc;
using testing::writeText;
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

HeightfieldOccluder occluderOf(const Heightfield& h, glm::dvec3 origin = glm::dvec3(0.0)) {
    HeightfieldOccluder o;
    o.field = std::make_shared<Heightfield>(h);
    o.origin = origin;
    return o;
}

// 3D grid over the rectangle of cell centres with `refine` nodes per cell in x and y (nodes on
// every cell centre) and nz nodes in [zmin, zmax].
Grid3 gridOver(const Heightfield& h, int refine, double zmin, double zmax, int nz) {
    return Grid3::fromDomain({0.0, 0.0, zmin}, {(h.nx - 1) * h.cellX, (h.ny - 1) * h.cellY, zmax},
                             {refine * (h.nx - 1) + 1, refine * (h.ny - 1) + 1, nz});
}

// The 3D shadow height above the grid node column (i, j): scanning down from the top, the first
// node with psi < 0 and the node above it bracket the crossing psi = 0, interpolated linearly.
// NaN when the top node is already hidden (the shadow leaves the volume).
double shadowHeight(const Field3& psi, int i, int j) {
    const Grid3& g = psi.grid;
    const int nz = g.n[2];
    if (psi.at({i, j, nz - 1}) < 0.0f) return kNaN;
    for (int k = nz - 2; k >= 0; --k) {
        const double a = psi.at({i, j, k}), b = psi.at({i, j, k + 1});
        if (a < 0.0) return g.origin.z + g.spacing.z * (k + (-a) / (b - a));
    }
    return g.origin.z;
}

struct ErrorStats {
    std::size_t count = 0;
    double median = 0, p95 = 0, max = 0, mean = 0;  // of |error|, in the unit given to summarize
};

ErrorStats summarize(std::vector<double> e, double unit) {
    ErrorStats s;
    s.count = e.size();
    if (e.empty()) return s;
    for (double& x : e) x = std::abs(x) / unit;
    std::sort(e.begin(), e.end());
    s.median = e[e.size() / 2];
    s.p95 = e[std::min(e.size() - 1, std::size_t(0.95 * double(e.size())))];
    s.max = e.back();
    for (double x : e) s.mean += x / double(e.size());
    return s;
}

// Per cell (col, row) of the raster: the 3D shadow height minus a reference, over the columns
// that count: valid cells more than `skipCells` cells from the observer whose reference lies
// below the top of the volume by 2 dz (above that the 3D shadow leaves the volume).
std::vector<double> shadowErrors(const Field3& psi, const Heightfield& h, int refine, glm::ivec2 obs,
                                 const std::function<double(int, int)>& reference, double skipCells = 2.5) {
    std::vector<double> err;
    const Grid3& g = psi.grid;
    const double top = g.maxCorner().z - 2.0 * g.spacing.z;
    for (int r = 0; r < h.ny; ++r)
        for (int c = 0; c < h.nx; ++c) {
            if (!h.valid(c, r)) continue;
            if (std::hypot(c - obs.x, r - obs.y) <= skipCells) continue;
            double ref = reference(c, r);
            if (!(ref < top)) continue;
            double z3 = shadowHeight(psi, refine * c, refine * (h.ny - 1 - r));
            // A 3D shadow above the top node: its error is at least top - ref.
            err.push_back(std::isfinite(z3) ? z3 - ref : g.maxCorner().z - ref);
        }
    return err;
}

// The observer of the 2D viewshed (cell centre, ground + eye height) as a 3D point.
glm::dvec3 observerAt(const Heightfield& h, glm::ivec2 cell, double eye) {
    return {cell.x * h.cellX, (h.ny - 1 - cell.y) * h.cellY, double(h.z[h.index(cell.x, cell.y)]) + eye};
}

Viewshed viewshed2d(const Heightfield& h, glm::ivec2 cell, double eye) {
    ViewshedOptions o;
    o.observerHeight = eye;
    o.curvatureCoefficient = 0.0;  // the 3D volume is flat
    return computeViewshed(h, cell, o);
}

// The exact R3 shadow height of cell t: the lowest target height at which lineOfSightR3 sees it
// (monotone in the target height), by bisection to 1e-4 m.
double exactShadowR3(const Heightfield& h, glm::ivec2 obs, double zo, glm::ivec2 t) {
    const double ground = h.z[h.index(t.x, t.y)];
    if (lineOfSightR3(h, obs, zo, t, 0.0, 0.0)) return ground;
    double lo = 0.0, hi = 1.0;
    while (!lineOfSightR3(h, obs, zo, t, hi, 0.0)) hi *= 2.0;
    while (hi - lo > 1e-4) {
        double mid = 0.5 * (lo + hi);
        (lineOfSightR3(h, obs, zo, t, mid, 0.0) ? hi : lo) = mid;
    }
    return ground + hi;
}

std::string sharedDems() { return std::string(VANTAGE_SHARED_DIR) + "/data/dems"; }

// Tolerance. The 3D sweep interpolates psi on the upwind cell face (App. A.1), so the shadow
// boundary {psi = 0} is smeared by about one cell of the 3D grid; across a column that is dz,
// plus the horizontal smear times the slope of the shadow surface (a shadow that rises by s per
// unit of ground distance moves by s * h when it shifts by a cell h). The 2D sweep's own
// interpolation error is of the same kind. So "within about one cell" is measured in
// dz_eff = max(dz, h * slope): median < 0.5 and 95th percentile < 1.5, as issue 4 asks.
double effectiveDz(const Grid3& g, double slope) { return std::max(g.spacing.z, g.spacing.x * slope); }

}  // namespace

// ------------------------------------------------------------------------------ surface model

TEST_CASE("heightfield surface: cell centres, bilinear in between, clamped outside, nodata free") {
    // z = 3 + 0.5 x - 0.25 y + 0.1 x y is bilinear: the surface reproduces it exactly everywhere.
    auto f = [](double x, double y) { return 3 + 0.5 * x - 0.25 * y + 0.1 * x * y; };
    Heightfield h = makeRaster(6, 4, 2.0, f);
    HeightfieldOccluder o = occluderOf(h, {10.0, -5.0, 1.0});
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ux(0.0, 10.0), uy(0.0, 6.0);
    for (int n = 0; n < 200; ++n) {
        double x = ux(rng), y = uy(rng);
        CHECK(o.height(10.0 + x, -5.0 + y) == doctest::Approx(1.0 + f(x, y)).epsilon(1e-6));
    }
    // Cell centres: row 0 is the north edge (largest y).
    CHECK(o.cellCentre(0, 3) == glm::dvec3(10.0, -5.0, 1.0 + f(0, 0)));
    CHECK(o.cellCentre(5, 0).y == doctest::Approx(1.0));
    CHECK(o.boundsMax().x == doctest::Approx(20.0));
    CHECK(o.boundsMax().y == doctest::Approx(1.0));
    // Outside: the nearest edge point's height.
    CHECK(o.height(0.0, -5.0) == doctest::Approx(o.height(10.0, -5.0)));
    CHECK(o.height(100.0, 100.0) == doctest::Approx(o.height(20.0, 1.0)));
    // A plane has phi = exact signed distance.
    Heightfield plane = makeRaster(5, 5, 1.0, [](double x, double y) { return 0.3 * x + 0.4 * y; });
    HeightfieldOccluder p = occluderOf(plane);
    glm::dvec3 q(2.2, 1.7, 5.0);
    CHECK(p.phi(q) == doctest::Approx((5.0 - 0.3 * 2.2 - 0.4 * 1.7) / std::sqrt(1.25)));
    // Nodata: the four cells of centres around it have no terrain, edges between valid centres do.
    h.z[h.index(2, 1)] = std::numeric_limits<float>::quiet_NaN();  // centre x = 4, y = 4 (scene 14, -1)
    o = occluderOf(h, {10.0, -5.0, 1.0});
    CHECK(o.height(14.5, -1.5) == -std::numeric_limits<double>::infinity());
    CHECK(o.phi({14.5, -1.5, -100.0}) == std::numeric_limits<double>::infinity());
    CHECK(o.height(15.0, -1.0) == -std::numeric_limits<double>::infinity());  // between the nodata centre and a valid one
    CHECK(o.height(16.0, -2.0) == doctest::Approx(1.0 + f(6.0, 3.0)));          // on valid grid lines
    CHECK(std::isfinite(o.height(13.0, -5.0)));
}

TEST_CASE("minGapOnSegment: exact min of the vertical gap, against dense sampling") {
    auto f = [](double x, double y) { return 8.0 * std::exp(-((x - 10) * (x - 10) + (y - 8) * (y - 8)) / 18.0) + 0.2 * x; };
    Heightfield h = makeRaster(21, 17, 1.0, f);
    h.z[h.index(3, 3)] = std::numeric_limits<float>::quiet_NaN();
    HeightfieldOccluder o = occluderOf(h);
    Occluders<3> occ;
    occ.heightfields.push_back(o);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> ux(-2.0, 22.0), uy(-2.0, 18.0), uz(-1.0, 14.0);
    int negative = 0;
    for (int n = 0; n < 300; ++n) {
        glm::dvec3 a(ux(rng), uy(rng), uz(rng)), b(ux(rng), uy(rng), uz(rng));
        double exact = o.minGapOnSegment(a, b);
        double dense = std::numeric_limits<double>::infinity();
        const int M = 20000;
        for (int k = 0; k <= M; ++k) {
            glm::dvec3 p = a + (double(k) / M) * (b - a);
            dense = std::min(dense, p.z - o.height(p.x, p.y));
        }
        // The exact minimum is never above a sampled value and the dense sampling comes close.
        CHECK(exact <= dense + 1e-9);
        CHECK(exact >= dense - 1e-3);
        CHECK(occ.minOnSegment(a, b) == exact);
        negative += exact < 0;
    }
    CHECK(negative > 30);
    CHECK(negative < 270);
}

TEST_CASE("sampleLevelSet: heightfield phi is a signed distance (plane exact, |grad phi| ~ 1)") {
    // An inclined plane: the redistanced phi is its exact distance up to the first-order interface
    // estimate (exact for a plane) and the sweeping's O(h) error.
    Heightfield plane = makeRaster(17, 17, 1.0, [](double x, double y) { return 2.0 + 0.3 * x - 0.2 * y; });
    Occluders<3> occ;
    occ.heightfields.push_back(occluderOf(plane));
    Grid3 g = gridOver(plane, 1, -2.0, 14.0, 17);
    Field3 phi = sampleLevelSet(g, occ);
    const double n = std::sqrt(1.0 + 0.09 + 0.04);
    double worst = 0.0;
    for (std::size_t idx = 0; idx < g.count(); ++idx) {
        glm::dvec3 p = g.node(g.coord(idx));
        double exact = (p.z - (2.0 + 0.3 * p.x - 0.2 * p.y)) / n;
        if (std::abs(exact) > 1e-6) CHECK((phi[idx] < 0) == (exact < 0));
        // Redistancing measures the distance to the part of the surface inside the grid: compare
        // where the nearest point of the plane (the foot of the normal) is inside it.
        glm::dvec3 foot = p - exact * glm::dvec3(-0.3, 0.2, 1.0) / n;
        bool inside = foot.x >= 0 && foot.x <= 16 && foot.y >= 0 && foot.y <= 16;
        if (inside && std::abs(exact) < 6.0) worst = std::max(worst, std::abs(phi[idx] - exact));
    }
    MESSAGE("plane: max |phi - distance| within 6 cells = " << worst << " cells");
    CHECK(worst < 0.1);
    // A primitive and the terrain together: the union is the min.
    occ.primitives.push_back(Box<3>{{4.0, 4.0, 0.0}, {6.0, 6.0, 9.0}});
    Field3 both = sampleLevelSet(g, occ);
    for (std::size_t idx = 0; idx < g.count(); ++idx)
        CHECK(both[idx] == doctest::Approx(std::min(double(phi[idx]),
                                                    signedDistance<3>(occ.primitives[0], g.node(g.coord(idx))))));
    // 2D has no heightfields.
    Occluders<2> occ2;
    occ2.heightfields.push_back(occluderOf(plane));
    CHECK_THROWS_AS(sampleLevelSet(Grid2::fromDomain({0, 0}, {1, 1}, {3, 3}), occ2), std::invalid_argument);
}

// ------------------------------------------------------------------------------ 3D vs 2D

TEST_CASE("Gaussian hill: 3D shadow heights agree with the 2D sweep and converge to exact R3") {
    // A broad smooth hill seen from 5 m above the plain. Behind it the shadow is cast by a grazing
    // sight line over a long, nearly tangent stretch of slope. The sweep (eq. 2.3) interpolates
    // psi = min(...) on upwind faces; interpolating a min under-estimates it, so each step of the
    // grazing stretch raises the effective silhouette a little (first order in h), and a silhouette
    // raised by delta raises the shadow at distance D by delta * D / D_silhouette (the lever arm,
    // up to ~2.5 here). So on cubic 10 m cells the shadow is ~1.3 dz high (median) and up to ~4.5 dz
    // at the far edge; the check is that this is first-order discretisation error: against the
    // exact R3 shadow (lineOfSightR3 bisected on the target height) it halves as the 3D grid is
    // refined, and on the 3x grid it is within the issue's "about one cell" of the base grid.
    const double cell = 10.0;
    auto hill = [](double x, double y) {
        return 120.0 * std::exp(-((x - 320) * (x - 320) + (y - 320) * (y - 320)) / (2 * 90.0 * 90.0));
    };
    Heightfield h = makeRaster(65, 65, cell, hill);
    const glm::ivec2 obs(8, 40);
    const double eye = 5.0;
    const glm::dvec3 o = observerAt(h, obs, eye);
    Viewshed v2 = viewshed2d(h, obs, eye);
    std::vector<double> exact(h.count());
    std::vector<double> e2;
    for (int r = 0; r < h.ny; ++r)
        for (int c = 0; c < h.nx; ++c) {
            exact[h.index(c, r)] = glm::ivec2(c, r) == obs ? double(h.z[h.index(c, r)])
                                                           : exactShadowR3(h, obs, o.z, {c, r});
            e2.push_back(v2.lowestVisible[h.index(c, r)] - exact[h.index(c, r)]);
        }
    ErrorStats s2 = summarize(e2, cell);
    MESSAGE("hill: 2D sweep vs exact R3, |error| / 10 m: median " << s2.median << " p95 " << s2.p95 << " max "
                                                                  << s2.max);
    CHECK(s2.p95 < 0.5);
    Occluders<3> occ;
    occ.heightfields.push_back(occluderOf(h));
    double previousMean = std::numeric_limits<double>::infinity();
    for (int refine : {1, 2, 3}) {
        Grid3 g = gridOver(h, refine, -10.0, 300.0, 31 * refine + 1);  // dz = cell / refine
        Field3 psi = computeVisibility(sampleLevelSet(g, occ), o);
        auto vsExact = shadowErrors(psi, h, refine, obs, [&](int c, int r) { return exact[h.index(c, r)]; });
        auto vs2d = shadowErrors(psi, h, refine, obs, [&](int c, int r) { return double(v2.lowestVisible[h.index(c, r)]); });
        ErrorStats x = summarize(vsExact, cell), m = summarize(vsExact, 1.0), d = summarize(vs2d, cell);
        MESSAGE("hill refine " << refine << " (" << g.n[0] << "x" << g.n[1] << "x" << g.n[2] << ", dz " << g.spacing.z
                               << " m), |error| in base dz (10 m): vs exact R3 median " << x.median << " p95 " << x.p95
                               << " max " << x.max << " (mean " << m.mean << " m); vs 2D sweep median " << d.median
                               << " p95 " << d.p95 << " max " << d.max << ", " << x.count << " columns");
        CHECK(x.count > 3000);
        CHECK(m.mean < 0.65 * previousMean);  // first order: 1/2 at 2x, 2/3 from 2x to 3x
        previousMean = m.mean;
        if (refine == 1) {
            CHECK(d.median < 1.5);  // the lever-arm-amplified first-order error described above
            CHECK(d.p95 < 4.0);
        }
        if (refine == 3) {
            CHECK(x.median < 0.5);
            CHECK(x.p95 < 1.5);
            CHECK(d.median < 0.5);
            CHECK(d.p95 < 1.5);
        }
    }
}

TEST_CASE("ridge: shadow heights converge to the exact R3 answer as the 3D grid is refined") {
    // A ridge H(x) (constant in y): along any ray H is piecewise linear between the crossings of
    // the column lines, so the exact shadow of both the bilinear surface and the R3 model is
    //   z*(x) = max( H(x), z_o + max_{x_c in (x_o, x)} (H(x_c) - z_o) (x - x_o) / (x_c - x_o) )
    // over the column centres x_c strictly between (the ratio of horizontal distances is the same
    // along the ray whatever its y direction).
    const double cell = 10.0;
    auto ridge = [](double x, double) { return 80.0 * std::exp(-(x - 200) * (x - 200) / (2 * 40.0 * 40.0)); };
    Heightfield h = makeRaster(49, 17, cell, ridge);
    const glm::ivec2 obs(6, 8);
    const double eye = 4.0;
    const glm::dvec3 o = observerAt(h, obs, eye);
    auto exact = [&](int c, int) {
        double x = c * cell, best = -std::numeric_limits<double>::infinity();
        for (int k = obs.x + 1; k < c; ++k)
            best = std::max(best, (ridge(k * cell, 0) - o.z) / (k * cell - o.x));
        double ground = double(h.z[h.index(c, 0)]);
        return std::isfinite(best) ? std::max(ground, o.z + best * (x - o.x)) : ground;
    };
    Occluders<3> occ;
    occ.heightfields.push_back(occluderOf(h));
    // The 2D sweep against the same exact answer, for scale.
    Viewshed v2 = viewshed2d(h, obs, eye);
    std::vector<double> e2;
    for (int r = 0; r < h.ny; ++r)
        for (int c = obs.x + 3; c < h.nx; ++c) e2.push_back(v2.lowestVisible[h.index(c, r)] - exact(c, r));
    ErrorStats s2 = summarize(e2, 1.0);
    MESSAGE("ridge, 2D sweep vs exact: mean " << s2.mean << " m, max " << s2.max << " m");

    double previousMean = std::numeric_limits<double>::infinity();
    for (int refine : {1, 2, 4}) {
        Grid3 g = gridOver(h, refine, -8.0, 184.0, refine * 24 + 1);  // dz = 8 m / refine
        Field3 psi = computeVisibility(sampleLevelSet(g, occ), o);
        auto err = shadowErrors(psi, h, refine, obs, exact);
        ErrorStats m = summarize(err, 1.0), d = summarize(err, g.spacing.z);
        MESSAGE("ridge refine " << refine << " (" << g.n[0] << "x" << g.n[1] << "x" << g.n[2] << ", dz " << g.spacing.z
                                << " m): mean " << m.mean << " m, median " << d.median << " dz, p95 " << d.p95
                                << " dz, max " << d.max << " dz");
        CHECK(d.median < 0.5);
        CHECK(d.p95 < 1.5);
        CHECK(m.mean < 0.75 * previousMean);  // first order: about halves with each refinement
        previousMean = m.mean;
    }
}

TEST_CASE("city wall from a scene file: the shadow line behind a box on flat ground") {
    // Flat ground (an .asc heightfield at z = 0) and a wall (a box primitive) of height Hw whose
    // near face is at x1, seen from eye height e at x_o: a sight line grazing the near top edge
    // gives the shadow height z(x) = e + (Hw - e) (x - x_o) / (x1 - x_o) behind the wall, whatever
    // the ray's direction in y (a wall spanning the domain). The 2D sweep on the same ground with
    // the wall's cells raised to Hw has the same answer exactly (x1 is a cell centre).
    testing::TempDir dir("vantage-hf");
    const double cell = 2.0, Hw = 8.0, e = 2.0, x1 = 20.0, x2 = 24.0;
    Heightfield ground = makeRaster(41, 21, cell, [](double, double) { return 0.0; });
    writeAsc(dir / "flat.asc", ground);
    writeText(dir / "wall.json", R"({
      "dimension": 3,
      "domain": {"min": [0, 0, -2], "max": [80, 40, 40]},
      "resolution": [41, 21, 22],
      "occluders": [
        {"type": "heightfield", "file": "flat.asc"},
        {"type": "box", "min": [20, -10, -5], "max": [24, 50, 8]}
      ],
      "observer": [4, 20, 2]
    })");
    Scene scene = loadScene(dir / "wall.json");
    REQUIRE(scene.occluders3.heightfields.size() == 1);
    CHECK(scene.occluderCount() == 2);
    const glm::ivec2 obs(2, 10);  // x_o = 4, y_o = 20
    const double xo = 4.0;
    auto line = [&](int c, int) {
        double x = c * cell;
        return x > x2 ? e + (Hw - e) * (x - xo) / (x1 - xo) : (x < x1 ? 0.0 : Hw);
    };
    Grid3 g = scene.grid<3>();
    Field3 phi = sampleLevelSet(g, scene.occluders3);
    Field3 psi = computeVisibility(phi, scene.observerVec<3>());
    auto behind = [&](const std::vector<double>& all, const Heightfield& h) {
        // keep the columns behind the wall (x > x2) and the open ground in front (x < x1)
        std::vector<double> out;
        std::size_t k = 0;
        for (int r = 0; r < h.ny; ++r)
            for (int c = 0; c < h.nx; ++c) {
                if (std::hypot(c - obs.x, r - obs.y) <= 2.5) continue;
                if (!(line(c, r) < g.maxCorner().z - 2.0 * g.spacing.z)) continue;
                double v = all[k++];
                if (c * cell > x2 || c * cell < x1) out.push_back(v);
            }
        return out;
    };
    auto err3 = behind(shadowErrors(psi, ground, 1, obs, line), ground);
    // The shadow line rises by (Hw - e) / (x1 - x_o) = 0.375 per metre: a cell's smear is 0.75 m < dz.
    ErrorStats s = summarize(err3, effectiveDz(g, (Hw - e) / (x1 - xo)));
    MESSAGE("wall 41x21x22 (dz " << g.spacing.z << "): |error| / dz median " << s.median << " p95 " << s.p95
                                 << " max " << s.max << " over " << s.count << " columns");
    CHECK(s.count > 500);
    CHECK(s.median < 0.5);
    CHECK(s.p95 < 1.5);

    // The 2D reference has the analytic line too, and 3D agrees with it.
    Heightfield city = ground;
    for (int r = 0; r < city.ny; ++r)
        for (int c = 0; c < city.nx; ++c)
            if (c * cell >= x1 && c * cell <= x2) city.z[city.index(c, r)] = float(Hw);
    Viewshed v2 = viewshed2d(city, obs, e);
    double worst2 = 0.0;
    for (int r = 0; r < city.ny; ++r)
        for (int c = 0; c < city.nx; ++c)
            if (c * cell > x2) worst2 = std::max(worst2, std::abs(v2.lowestVisible[city.index(c, r)] - line(c, r)));
    MESSAGE("wall: 2D sweep vs the analytic line: max " << worst2 << " m");
    CHECK(worst2 < 0.5 * cell);
    auto err2 = behind(shadowErrors(psi, ground, 1, obs,
                                    [&](int c, int r) { return double(v2.lowestVisible[city.index(c, r)]); }),
                       ground);
    ErrorStats s2 = summarize(err2, effectiveDz(g, (Hw - e) / (x1 - xo)));
    MESSAGE("wall: 3D vs 2D sweep |error| / dz median " << s2.median << " p95 " << s2.p95 << " max " << s2.max);
    CHECK(s2.median < 0.5);
    CHECK(s2.p95 < 1.5);
}

TEST_CASE("real DEM (../shared n43_utm17.tif): 3D shadow heights agree with the 2D sweep") {
    const std::string path = sharedDems() + "/n43_utm17.tif";
    if (!fs::exists(path)) {
        MESSAGE("skipped: " << path << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    testing::TempDir dir("vantage-hf");
    writeText(dir / "n43.json", R"({"dimension": 3, "occluders": [{"type": "heightfield", "file": ")" + path +
                                    R"("}], "observer": [0, 0, 0]})");
    Scene scene = loadScene(dir / "n43.json");  // default domain and resolution
    const HeightfieldOccluder& hf = scene.occluders3.heightfields.at(0);
    const Heightfield& h = *hf.field;
    REQUIRE(h.nx == 103);
    REQUIRE(h.ny == 140);
    Grid3 g = scene.grid<3>();
    CHECK(g.n[0] == h.nx);
    CHECK(g.n[1] == h.ny);
    CHECK(g.n[2] >= 49);
    // The observer: 30 m above a valid cell near the middle.
    glm::ivec2 obs(50, 70);
    REQUIRE(h.valid(obs.x, obs.y));
    const double eye = 30.0;
    glm::dvec3 o = hf.cellCentre(obs.x, obs.y) + glm::dvec3(0, 0, eye);
    Viewshed v2 = viewshed2d(h, obs, eye);
    Field3 phi = sampleLevelSet(g, scene.occluders3);
    Field3 psi = computeVisibility(phi, o);
    std::vector<double> err, hiddenErr;
    for (int r = 0; r < h.ny; ++r)
        for (int c = 0; c < h.nx; ++c) {
            if (!h.valid(c, r) || std::hypot(c - obs.x, r - obs.y) <= 2.5) continue;
            double ref = v2.lowestVisible[h.index(c, r)];
            if (!(ref < g.maxCorner().z - 2.0 * g.spacing.z)) continue;
            double z3 = shadowHeight(psi, c, h.ny - 1 - r);
            // Local tolerance unit: the larger of dz and a cell times the local slope of the
            // surface being compared (the terrain where visible, the shadow where hidden; central
            // differences of the reference over valid neighbours).
            double slope = 0.0;
            for (auto [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
                int cc = c + dc, rr = r + dr;
                if (cc < 0 || rr < 0 || cc >= h.nx || rr >= h.ny || !h.valid(cc, rr)) continue;
                slope = std::max(slope, std::abs(double(v2.lowestVisible[h.index(cc, rr)]) - ref) / h.cellX);
            }
            err.push_back((z3 - ref) / std::max(g.spacing.z, h.cellX * slope));
            if (v2.state[h.index(c, r)] == CellState::Invisible) hiddenErr.push_back(err.back());
        }
    ErrorStats s = summarize(err, 1.0), sh = summarize(hiddenErr, 1.0);
    std::size_t hidden = std::size_t(std::count(v2.state.begin(), v2.state.end(), CellState::Invisible));
    MESSAGE("n43 " << g.n[0] << "x" << g.n[1] << "x" << g.n[2] << " (cell " << h.cellX << " m, dz " << g.spacing.z
                   << " m), " << hidden << " hidden cells in 2D: |error| / max(dz, cell*slope) median " << s.median
                   << " p95 " << s.p95 << " max " << s.max << " over " << s.count << " columns; hidden columns only: median "
                   << sh.median << " p95 " << sh.p95 << " max " << sh.max << " over " << sh.count);
    CHECK(s.count > 10000);
    CHECK(sh.count > 3000);
    CHECK(sh.median < 0.5);
    CHECK(sh.p95 < 1.5);
    CHECK(s.median < 0.5);
    CHECK(s.p95 < 1.5);
}

TEST_CASE("exact method on a heightfield: minOnSegment's sign agrees with the R3 line of sight") {
    // For a ridge the bilinear surface and the R3 model block the same sight lines; a target at the
    // cell centre slightly above the ground is visible in 3D (exactVisibility >= 0) iff R3 says so.
    const double cell = 5.0;
    auto ridge = [](double x, double) { return 30.0 * std::exp(-(x - 100) * (x - 100) / 200.0) + 0.05 * x; };
    Heightfield h = makeRaster(41, 11, cell, ridge);
    Occluders<3> occ;
    occ.heightfields.push_back(occluderOf(h));
    const glm::ivec2 obs(3, 5);
    const double eye = 2.0, target = 0.5;
    const glm::dvec3 o = observerAt(h, obs, eye);
    int agree = 0, total = 0, hidden = 0;
    for (int r = 0; r < h.ny; ++r)
        for (int c = 0; c < h.nx; ++c) {
            if (glm::ivec2(c, r) == obs) continue;
            glm::dvec3 p = occluderOf(h).cellCentre(c, r) + glm::dvec3(0, 0, target);
            bool vis3 = occ.minOnSegment(o, p) >= 0.0;
            bool vis2 = lineOfSightR3(h, obs, o.z, {c, r}, target, 0.0);
            agree += vis3 == vis2;
            hidden += !vis2;
            ++total;
        }
    MESSAGE("exact: " << agree << " of " << total << " agree, " << hidden << " hidden");
    CHECK(hidden > 50);
    CHECK(agree == total);
}

TEST_CASE("the shipped heightfield scene loads and solves (at a coarse resolution)") {
    const fs::path file = fs::path(VANTAGE_SOURCE_DIR) / "assets/scenes/heightfield_terrain.json";
    Scene s = loadScene(file.string());
    REQUIRE(s.occluders3.heightfields.size() == 1);
    const HeightfieldOccluder& hf = s.occluders3.heightfields[0];
    CHECK(s.resolution.x == hf.nx());
    CHECK(s.resolution.y == hf.ny());
    Grid3 full = s.grid<3>();
    CHECK(full.spacing.z <= full.spacing.x);
    // The observer is above the terrain and inside the default domain.
    CHECK(s.observer.z > hf.height(s.observer.x, s.observer.y));
    CHECK(full.contains(s.observerVec<3>()));
    s.resolution = {33, 33, 25};
    Grid3 g = s.grid<3>();
    Field3 psi = computeVisibility(sampleLevelSet(g, s.occluders3), s.observerVec<3>());
    double hidden = hiddenFraction(psi);
    CHECK(hidden > 0.1);
    CHECK(hidden < 0.9);
}
