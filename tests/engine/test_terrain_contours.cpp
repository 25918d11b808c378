// Tests of engine/terrain_contours.h: horizon and terminator lines of a heightfield. Analytic
// cases whose lines are known in closed form (a ridge seen from above its crest, a wall on a
// plain), the property on the shipped terrain and on real DEMs (every visible horizon
// point sits on a visible-to-hidden transition of the exact viewshed along the ray, every such
// transition has a line), the sweep's shadow-altitude output, and the option checks.
#include "engine/default_terrain.h"
#include "engine/error.h"
#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "engine/terrain_contours.h"

#include "input_error_of.h"
#include "raster_fixtures.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

using namespace vantage;

using vantage::testing::cropAround;
using vantage::testing::nearestValid;

namespace {

using testing::makeRasterCells;

std::size_t countKind(const TerrainContours& tc, TerrainLineKind k) {
    return std::size_t(std::count_if(tc.lines.begin(), tc.lines.end(), [&](const TerrainLine& l) { return l.kind == k; }));
}

bool isVis(const Viewshed& v, int c, int r) { return v.state[std::size_t(c) + std::size_t(v.nx) * std::size_t(r)] == CellState::Visible; }
bool isHid(const Viewshed& v, int c, int r) { return v.state[std::size_t(c) + std::size_t(v.nx) * std::size_t(r)] == CellState::Invisible; }

// A visible-to-hidden transition along the ray within one cell of p: 8-neighbours a (visible) and
// b (hidden), b farther along the ray from the observer than a, the midpoint of a b within one
// cell of p.
bool nearTransition(const Viewshed& v, glm::dvec2 p) {
    const glm::dvec2 o(v.observerCell);
    const glm::dvec2 ray = p - o;
    const int c0 = int(std::floor(p.x)) - 1, r0 = int(std::floor(p.y)) - 1;
    for (int r = r0; r <= r0 + 3; ++r)
        for (int c = c0; c <= c0 + 3; ++c) {
            if (c < 0 || r < 0 || c >= v.nx || r >= v.ny || !isVis(v, c, r)) continue;
            for (int dr = -1; dr <= 1; ++dr)
                for (int dc = -1; dc <= 1; ++dc) {
                    const int c2 = c + dc, r2 = r + dr;
                    if ((dc == 0 && dr == 0) || c2 < 0 || r2 < 0 || c2 >= v.nx || r2 >= v.ny || !isHid(v, c2, r2)) continue;
                    if (glm::dot(glm::dvec2(dc, dr), ray) <= 0) continue;
                    const glm::dvec2 mid(c + 0.5 * dc, r + 0.5 * dr);
                    if (glm::length(mid - p) <= 1.0) return true;
                }
        }
    return false;
}

// Buckets of line vertices (one per cell) for "is there a reported line near q".
struct VertexIndex {
    int nx = 0, ny = 0;
    std::vector<std::vector<glm::dvec2>> b;
    explicit VertexIndex(const TerrainContours& tc) : nx(tc.viewshed.nx), ny(tc.viewshed.ny), b(std::size_t(nx) * std::size_t(ny)) {
        for (const auto& l : tc.lines)
            for (const auto& p : l.points) {
                const int c = std::clamp(int(std::floor(p.x)), 0, nx - 1), r = std::clamp(int(std::floor(p.y)), 0, ny - 1);
                b[std::size_t(c) + std::size_t(nx) * std::size_t(r)].emplace_back(p.x, p.y);
            }
    }
    bool near(glm::dvec2 q, double rad) const {
        const int c0 = int(std::floor(q.x - rad)), c1 = int(std::floor(q.x + rad));
        const int r0 = int(std::floor(q.y - rad)), r1 = int(std::floor(q.y + rad));
        for (int r = std::max(r0, 0); r <= std::min(r1, ny - 1); ++r)
            for (int c = std::max(c0, 0); c <= std::min(c1, nx - 1); ++c)
                for (const auto& p : b[std::size_t(c) + std::size_t(nx) * std::size_t(r)])
                    if (glm::length(p - q) <= rad) return true;
        return false;
    }
};

struct PropertyResult {
    std::size_t horizonPoints = 0, horizonOff = 0;
    std::size_t transitions = 0, transitionsMissed = 0;
    std::vector<glm::dvec2> off, missed;  // the first few, for the messages
};

// The property. Rays from the observer to every border cell, sampled every 1/4 cell
// (nearest cell): a transition is a visible sample followed by hidden samples over at least
// `run` cells, away from nodata and out-of-range cells (no line is drawn across those).
PropertyResult checkProperty(const TerrainContours& tc, double run = 3.0) {
    PropertyResult res;
    const Viewshed& v = tc.viewshed;
    for (const auto& l : tc.lines) {
        if (l.kind != TerrainLineKind::Horizon || !l.visible) continue;
        for (const auto& p : l.points) {
            ++res.horizonPoints;
            if (nearTransition(v, glm::dvec2(p))) continue;
            ++res.horizonOff;
            if (res.off.size() < 5) res.off.emplace_back(p);
        }
    }
    const VertexIndex index(tc);
    const glm::dvec2 o(v.observerCell);
    auto field = [&](int c, int r) {
        const CellState s = v.state[std::size_t(c) + std::size_t(v.nx) * std::size_t(r)];
        return s == CellState::Visible || s == CellState::Invisible;
    };
    auto clean = [&](glm::dvec2 q) {  // no nodata / out of range cell within 2 cells
        for (int r = int(std::floor(q.y)) - 2; r <= int(std::floor(q.y)) + 3; ++r)
            for (int c = int(std::floor(q.x)) - 2; c <= int(std::floor(q.x)) + 3; ++c)
                if (c < 0 || r < 0 || c >= v.nx || r >= v.ny || !field(c, r)) return false;
        return true;
    };
    std::vector<glm::ivec2> border;
    for (int c = 0; c < v.nx; ++c) border.push_back({c, 0}), border.push_back({c, v.ny - 1});
    for (int r = 1; r + 1 < v.ny; ++r) border.push_back({0, r}), border.push_back({v.nx - 1, r});
    const double step = 0.25;
    const int need = int(std::ceil(run / step));
    for (glm::ivec2 e : border) {
        const glm::dvec2 d = glm::dvec2(e) - o;
        const double len = glm::length(d);
        if (len < 1) continue;
        const glm::dvec2 u = d / len;
        std::vector<int> s;  // 1 visible, 0 hidden, -1 other
        for (double t = 0; t <= len; t += step) {
            const glm::dvec2 q = o + t * u;
            const int c = int(std::lround(q.x)), r = int(std::lround(q.y));
            s.push_back(isVis(v, c, r) ? 1 : (isHid(v, c, r) ? 0 : -1));
        }
        for (std::size_t k = 1; k + std::size_t(need) < s.size(); ++k) {
            if (!(s[k - 1] == 1 && s[k] == 0)) continue;
            bool longRun = true;
            for (int m = 0; m < need; ++m) longRun = longRun && s[k + std::size_t(m)] == 0;
            const glm::dvec2 q = o + (double(k) - 0.5) * step * u;
            if (!longRun || !clean(q)) continue;
            ++res.transitions;
            if (index.near(q, 1.5)) continue;
            ++res.transitionsMissed;
            if (res.missed.size() < 5) res.missed.push_back(q);
        }
    }
    return res;
}

std::string describe(const PropertyResult& p) {
    std::string s;
    for (auto q : p.off) s += " off (" + std::to_string(q.x) + ", " + std::to_string(q.y) + ")";
    for (auto q : p.missed) s += " missed (" + std::to_string(q.x) + ", " + std::to_string(q.y) + ")";
    return s;
}

std::string sharedDems() { return std::string(VANTAGE_SHARED_DIR) + "/data/dems"; }

}  // namespace

TEST_CASE("terrain contours: a ridge seen from above its crest, horizon on the crest, terminator where the grazing ray lands") {
    // Plain z = 0; ridge along the rows, crest on column 40 at height 20, front face rising 1 per
    // cell from column 20, back face falling 2 per cell. Observer on column 10 at altitude 30
    // (no curvature). Every sight line over the crest lies in the plane through the observer and
    // the crest line, which meets the plain on the column x_l = 10 + 30 * 30 / (30 - 20) = 100;
    // the back face falls faster than that plane (1/3 per cell), so the hidden region is
    // 40 < x < 100: the horizon is the crest (x in [40, 41]: the hidden cells start at 41) and
    // the terminator is x = 100, which the sight line meets exactly (a tie: visible by the rule).
    auto h = makeRasterCells(120, 80, 1.0, [](int c, int) {
        if (c <= 40) return std::max(0.0, 20.0 - (40 - c));
        return std::max(0.0, 20.0 - 2.0 * (c - 40));
    });
    TerrainContourOptions o;
    o.viewshed.observerHeight = 30.0;
    o.viewshed.curvatureCoefficient = 0.0;
    for (ViewshedMethod m : {ViewshedMethod::Exact, ViewshedMethod::Sweep}) {
        CAPTURE(viewshedMethodName(m));
        o.viewshed.method = m;
        const TerrainContours tc = computeTerrainContours(h, {10, 40}, o);
        CHECK(countKind(tc, TerrainLineKind::Horizon) == 1);
        CHECK(countKind(tc, TerrainLineKind::Terminator) == 1);
        double horizonRows = 0, terminatorRows = 0;
        for (const auto& l : tc.lines) {
            CHECK(l.visible);
            CHECK_FALSE(l.closed);
            const double span = std::abs(l.points.back().y - l.points.front().y);
            for (const auto& p : l.points) {
                if (l.kind == TerrainLineKind::Horizon) {
                    CHECK(p.x >= 40.0);
                    CHECK(p.x <= 41.0);
                    CHECK(p.z >= 18.0);
                    CHECK(p.z <= 20.0);
                } else if (m == ViewshedMethod::Exact) {
                    CHECK(p.x == doctest::Approx(100.0).epsilon(1e-9));
                    CHECK(p.z == 0.0);
                } else {
                    CHECK(std::abs(p.x - 100.0) <= 1.0);
                }
            }
            (l.kind == TerrainLineKind::Horizon ? horizonRows : terminatorRows) = span;
        }
        // Both lines run across the raster (rows 0 .. 79).
        CHECK(horizonRows == doctest::Approx(79.0));
        CHECK(terminatorRows == doctest::Approx(79.0));
        // The same from the reusable solver, twice (buffers reused).
        TerrainContourSolver solver;
        TerrainContours again;
        for (int k = 0; k < 2; ++k) {
            solver.solve(h, {10, 40}, o, again);
            REQUIRE(again.lines.size() == tc.lines.size());
            for (std::size_t i = 0; i < tc.lines.size(); ++i) CHECK(again.lines[i].points == tc.lines[i].points);
        }
    }
}

TEST_CASE("terrain contours: a wall on a plain, its top the horizon and the shadow's far edge the terminator") {
    // Plain z = 0, a wall of height 5 on column 40, rows 40 .. 60; observer at (20, 50), eye at
    // 10. The sight line over the wall's top lands at x = 20 + 20 * 10 / (10 - 5) = 60 (exactly:
    // visible by the tie rule), on the rows the wall shadows there, 30 .. 70.
    auto h = makeRasterCells(100, 100, 1.0, [](int c, int r) { return c == 40 && r >= 40 && r <= 60 ? 5.0 : 0.0; });
    TerrainContourOptions o;
    o.viewshed.observerHeight = 10.0;
    o.viewshed.curvatureCoefficient = 0.0;
    o.viewshed.method = ViewshedMethod::Exact;
    const TerrainContours tc = computeTerrainContours(h, {20, 50}, o);
    double farLo = 1e9, farHi = -1e9;
    std::size_t horizonPoints = 0;
    for (const auto& l : tc.lines) {
        CHECK(l.visible);
        for (const auto& p : l.points) {
            if (l.kind == TerrainLineKind::Horizon) {
                ++horizonPoints;
                // On the wall's top or just behind it; at its ends around the R3 ramps down to the
                // plain on rows 39 and 61 (the ramps' tops, rows 40 and 60, shadow a cell or two).
                CHECK(p.x >= 40.0);
                CHECK(p.x <= (p.y >= 40.0 && p.y <= 60.0 ? 41.0 : 42.5));
                CHECK(p.y >= 37.5);
                CHECK(p.y <= 62.5);
            } else if (std::abs(p.x - 60.0) < 1e-9) {
                farLo = std::min(farLo, p.y);
                farHi = std::max(farHi, p.y);
            } else {
                // The shadow's lateral edges: between the wall's ends and the far edge, inside the
                // wedge of the rays through the wall's ends (widened by one cell: the ramps of the
                // R3 terrain at rows 39 and 61).
                CHECK(p.x > 40.0);
                CHECK(p.x < 61.0);
                const double t = (p.x - 20.0) / 20.0;  // the ray's row offset grows by t per row offset at the wall
                CHECK(std::abs(p.y - 50.0) <= 12.0 * t + 1.0);
                CHECK(std::abs(p.y - 50.0) >= 9.0 * t - 1.0);
            }
        }
    }
    CHECK(horizonPoints >= 20);
    // The far edge spans about rows 30 .. 70 (the wall's R3 ramps reach rows 39 and 61).
    CHECK(farLo <= 32.0);
    CHECK(farHi >= 68.0);
    CHECK(farLo >= 27.0);
    CHECK(farHi <= 73.0);
}

TEST_CASE("terrain contours: a ring wall around the observer gives two closed lines, the crest and the shadow's far edge") {
    // Ground 0, a ring wall of height 5 where the distance to (50, 50) is within 0.75 of 20
    // (4-connected, so no ray slips through), the observer at its centre with the eye at 10. Every
    // sight line over the wall (top at radius 19.25 .. 20.75) lands at twice the radius of its
    // last blocking crossing: 38.5 .. 41.5.
    auto h = makeRasterCells(100, 100, 1.0, [](int c, int r) {
        const double d = std::hypot(c - 50.0, r - 50.0);
        return std::abs(d - 20.0) <= 0.75 ? 5.0 : 0.0;
    });
    TerrainContourOptions o;
    o.viewshed.observerHeight = 10.0;
    o.viewshed.curvatureCoefficient = 0.0;
    // The one-line sweep (the default when this test was written): with more lines the sweep
    // leaves a few false-visible islands in the ring's shadow here (16 cells with 4 lines, as
    // the kernel before vectorisation), each its own small closed line.
    o.viewshed.sweepLines = 1;
    for (ViewshedMethod m : {ViewshedMethod::Exact, ViewshedMethod::Sweep}) {
        CAPTURE(viewshedMethodName(m));
        o.viewshed.method = m;
        const TerrainContours tc = computeTerrainContours(h, {50, 50}, o);
        REQUIRE(tc.lines.size() == 2);
        for (const auto& l : tc.lines) {
            CHECK(l.closed);
            CHECK(l.visible);
            CHECK(l.points.front() == l.points.back());
            const bool horizon = l.kind == TerrainLineKind::Horizon;
            // The sweep interpolates the swept slope between rays (App. A.1): its shadow's far
            // edge wanders by a few cells (that is the viewshed's error, not the lines').
            const bool exact = m == ViewshedMethod::Exact;
            for (const auto& p : l.points) {
                const double rad = std::hypot(p.x - 50.0, p.y - 50.0);
                CHECK(rad >= (horizon ? 19.0 : (exact ? 37.5 : 33.0)));
                CHECK(rad <= (horizon ? 22.0 : (exact ? 42.5 : 43.0)));
            }
        }
        CHECK(countKind(tc, TerrainLineKind::Horizon) == 1);
    }
}

TEST_CASE("terrain contours: the sweep's shadow altitude is the un-clamped sight line, empty unless asked") {
    auto h = makeRasterCells(100, 100, 1.0, [](int c, int r) { return c == 40 && r >= 40 && r <= 60 ? 5.0 : 0.0; });
    ViewshedOptions o;
    o.observerHeight = 10.0;
    o.curvatureCoefficient = 0.0;
    for (ViewshedMethod m : {ViewshedMethod::Sweep, ViewshedMethod::Exact}) {
        o.method = m;
        o.shadowAltitude = false;
        const Viewshed plain = computeViewshed(h, {20, 50}, o);
        CHECK(plain.shadowAltitude.empty());
        o.shadowAltitude = true;
        const Viewshed v = computeViewshed(h, {20, 50}, o);
        REQUIRE(v.shadowAltitude.size() == h.count());
        CHECK(v.state == plain.state);
        CHECK(v.lowestVisible == plain.lowestVisible);
        std::size_t signAgrees = 0, cells = 0;
        for (int r = 0; r < h.ny; ++r)
            for (int c = 0; c < h.nx; ++c) {
                const std::size_t i = h.index(c, r);
                const float a = v.shadowAltitude[i];
                // lowestVisible = max(z, shadow altitude).
                if (std::isfinite(a)) CHECK(v.lowestVisible[i] == doctest::Approx(std::max(double(h.z[i]), double(a))));
                // Behind the wall's middle the sight line over the top: 10 - 5 (x - 20) / 20.
                if (r == 50 && c > 41 && c < 60) CHECK(a == doctest::Approx(10.0 - 5.0 * (c - 20) / 20.0).epsilon(1e-5));
                if (!std::isfinite(a)) continue;
                ++cells;
                const double margin = double(h.z[i]) - double(a);
                signAgrees += (margin >= -1e-4) == (v.state[i] == CellState::Visible);
            }
        CHECK(signAgrees == cells);
    }
}

TEST_CASE("terrain contours: hidden horizons are local maxima of the elevation angle in the hidden region") {
    // Two ridges across the rays: the first (column 30, height 20) hides the second (column 60,
    // height 15, seen from the observer's altitude 10 its elevation angle peaks there).
    auto h = makeRasterCells(100, 60, 1.0, [](int c, int) {
        return std::max({0.0, 20.0 - 3.0 * std::abs(c - 30), 15.0 - 3.0 * std::abs(c - 60)});
    });
    TerrainContourOptions o;
    o.viewshed.observerHeight = 10.0;
    o.viewshed.curvatureCoefficient = 0.0;
    o.viewshed.method = ViewshedMethod::Exact;
    const TerrainContours without = computeTerrainContours(h, {5, 30}, o);
    for (const auto& l : without.lines) CHECK(l.visible);
    o.hiddenHorizons = true;
    const TerrainContours tc = computeTerrainContours(h, {5, 30}, o);
    std::size_t hidden = 0;
    for (const auto& l : tc.lines) {
        if (l.visible) continue;
        CHECK(l.kind == TerrainLineKind::Horizon);
        for (const auto& p : l.points) {
            ++hidden;
            CHECK(std::abs(p.x - 60.0) <= 1.0);
        }
    }
    CHECK(hidden >= 30);
    CHECK(tc.lines.size() > without.lines.size());
}

TEST_CASE("terrain contours: on the shipped default terrain every horizon is on a visible-to-hidden transition and every transition has a line") {
    const Dem dem = defaultTerrain();
    TerrainContourOptions o;
    o.viewshed.method = ViewshedMethod::Exact;
    const TerrainContours tc = computeTerrainContours(dem.field, defaultTerrainObserver(), o);
    const PropertyResult p = checkProperty(tc);
    MESSAGE("default terrain: " << tc.lines.size() << " lines, " << p.horizonPoints << " horizon points ("
                                << p.horizonOff << " off), " << p.transitions << " transitions (" << p.transitionsMissed
                                << " missed); viewshed " << tc.viewshedMs << " ms, extraction " << tc.extractMs << " ms"
                                << describe(p));
    CHECK(p.horizonPoints > 100);
    CHECK(p.transitions > 50);
    CHECK(p.horizonOff == 0);
    CHECK(p.transitionsMissed == 0);
}

TEST_CASE("terrain contours: on the shipped default city (walls, streets) the same holds, both methods") {
    const Dem dem = defaultCity();
    for (ViewshedMethod m : {ViewshedMethod::Exact, ViewshedMethod::Sweep}) {
        CAPTURE(viewshedMethodName(m));
        TerrainContourOptions o;
        o.viewshed.method = m;
        const TerrainContours tc = computeTerrainContours(dem.field, defaultCityObserver(), o);
        const PropertyResult p = checkProperty(tc);
        MESSAGE("default city, " << viewshedMethodName(m) << ": " << tc.lines.size() << " lines, " << p.horizonPoints
                                 << " horizon points (" << p.horizonOff << " off), " << p.transitions << " transitions ("
                                 << p.transitionsMissed << " missed)" << describe(p));
        CHECK(p.horizonPoints > 100);
        CHECK(p.transitions > 50);
        CHECK(p.horizonOff == 0);
        CHECK(p.transitionsMissed == 0);
    }
}

TEST_CASE("terrain contours: on real DEMs every horizon is on a visible-to-hidden transition and every transition has a line") {
    struct Case {
        std::string file;
        double fx, fy, height;
    };
    const Case cases[] = {
        {"Kilauea_utm.tif", 0.5, 0.4, 2.0},
        {"srtm_bigtujunga30m_utm11.tif", 0.5, 0.5, 10.0},
        {"N42E001_filled_utm31n_90m.tif", 0.3, 0.3, 100.0},
        {"dsm.tif", 0.5, 0.5, 2.0},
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
        const Heightfield f = cropAround(dem.field, cs.fx, cs.fy, 320);  // at most 320 x 320 cells
        const glm::ivec2 obs = nearestValid(f, {f.nx / 2, f.ny / 2});
        TerrainContourOptions o;
        o.viewshed.method = ViewshedMethod::Exact;
        o.viewshed.observerHeight = cs.height;
        const TerrainContours tc = computeTerrainContours(f, obs, o);
        const PropertyResult p = checkProperty(tc);
        MESSAGE(cs.file << ": " << tc.lines.size() << " lines, " << p.horizonPoints << " horizon points (" << p.horizonOff
                        << " off), " << p.transitions << " transitions (" << p.transitionsMissed << " missed)" << describe(p));
        CHECK(p.horizonPoints > 50);
        CHECK(p.transitions > 20);
        CHECK(p.horizonOff == 0);
        CHECK(p.transitionsMissed == 0);
        ++ran;
    }
    if (ran == 0) MESSAGE("skipped: no shared DEMs");
}

TEST_CASE("terrain contours: the lines do not depend on the thread count") {
    const Dem dem = defaultTerrain();
    for (ViewshedMethod m : {ViewshedMethod::Sweep, ViewshedMethod::Exact}) {
        CAPTURE(viewshedMethodName(m));
        TerrainContourOptions o;
        o.viewshed.method = m;
        o.hiddenHorizons = true;
        o.viewshed.threads = 1;
        const TerrainContours one = computeTerrainContours(dem.field, defaultTerrainObserver(), o);
        for (int t : {2, 3, 7}) {
            o.viewshed.threads = t;
            const TerrainContours many = computeTerrainContours(dem.field, defaultTerrainObserver(), o);
            REQUIRE(many.lines.size() == one.lines.size());
            std::size_t same = 0;
            for (std::size_t i = 0; i < one.lines.size(); ++i)
                same += many.lines[i].points == one.lines[i].points && many.lines[i].kind == one.lines[i].kind &&
                        many.lines[i].visible == one.lines[i].visible;
            CHECK(same == one.lines.size());
        }
    }
}

TEST_CASE("terrain contours: bad options are InputErrors naming the field") {
    auto h = makeRasterCells(10, 10, 1.0, [](int, int) { return 0.0; });
    TerrainContourOptions o;
    o.minLengthCells = -1.0;
    CHECK(testing::inputErrorOf([&] { checkOptions(o); }).field == "minLengthCells");
    CHECK(testing::inputErrorOf([&] { computeTerrainContours(h, {5, 5}, o); }).field == "minLengthCells");
    o.minLengthCells = std::nan("");
    CHECK(testing::inputErrorOf([&] { computeTerrainContours(h, {5, 5}, o); }).field == "minLengthCells");
    o.minLengthCells = 0.0;
    o.viewshed.observerHeight = std::nan("");
    CHECK(testing::inputErrorOf([&] { computeTerrainContours(h, {5, 5}, o); }).field == "observerHeight");
    o.viewshed.observerHeight = 2.0;
    o.viewshed.sweepLines = 0;
    CHECK(testing::inputErrorOf([&] { computeTerrainContours(h, {5, 5}, o); }).field == "sweepLines");
    o.viewshed.sweepLines = 1;
    CHECK(testing::inputErrorOf([&] { computeTerrainContours(h, {10, 5}, o); }).field == "observer");
    // minLengthCells drops the short lines only.
    auto wall = makeRasterCells(100, 100, 1.0, [](int c, int r) { return c == 40 && r >= 40 && r <= 60 ? 5.0 : 0.0; });
    o.viewshed.observerHeight = 10.0;
    o.viewshed.curvatureCoefficient = 0.0;
    const TerrainContours all = computeTerrainContours(wall, {20, 50}, o);
    o.minLengthCells = 30.0;  // the horizon (about 25 cells) goes, the terminator (about 90) stays
    const TerrainContours longOnes = computeTerrainContours(wall, {20, 50}, o);
    CHECK(longOnes.lines.size() < all.lines.size());
    CHECK_FALSE(longOnes.lines.empty());
    for (const auto& l : longOnes.lines) {
        double len = 0;
        for (std::size_t k = 1; k < l.points.size(); ++k) len += glm::length(glm::dvec2(l.points[k]) - glm::dvec2(l.points[k - 1]));
        CHECK(len >= 30.0);
    }
}
