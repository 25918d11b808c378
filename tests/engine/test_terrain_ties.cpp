// Ties in the R3 line of sight (engine/terrain.h, engine/terrain_exact.cpp): terrain strictly
// above the sight line blocks, terrain exactly on it does not. On integer-height grids many sight
// lines pass exactly through the height of a crossing; the engine must decide those by the rule,
// not by rounding. The reference here is exact rational arithmetic in integers: heights scaled to
// integers, a crossing at the fraction a/n of the way interpolated with the weight k/n, compared
// multiplied through by n.
#include "engine/terrain.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>

using namespace vantage;

namespace {

struct RefResult {
    bool visible = true;
    bool tie = false;  // the visibility is decided by a crossing exactly on the sight line
};

// Exact R3 (no curvature) for heights that are integers once multiplied by `scale`.
RefResult referenceR3(const Heightfield& f, glm::ivec2 o, double zo, glm::ivec2 t, double zt, double scale) {
    auto I = [&](double v) { return (long long)std::llround(v * scale); };
    const long long Zo = I(zo), Zt = I(zt);
    const long long dx = t.x - o.x, dy = t.y - o.y;
    const long long nxl = std::llabs(dx), nyl = std::llabs(dy);
    bool blocked = false, touch = false;
    auto test = [&](long long n, long long a, float z0, float z1, long long k) {
        if (z0 != z0 || (k > 0 && z1 != z1)) return;
        const long long nz = (n - k) * I(z0) + k * (k > 0 ? I(z1) : 0);  // small grids: no overflow
        const long long p = nz - n * Zo - a * (Zt - Zo);
        blocked = blocked || p > 0;
        touch = touch || p == 0;
    };
    for (long long a = 1; a < nxl; ++a) {  // vertical grid lines between
        const int i = o.x + int(dx > 0 ? a : -a);
        const long long q = a * nyl, rem = q % nxl;
        long long y0, k;
        if (dy >= 0) y0 = o.y + q / nxl, k = rem;
        else y0 = o.y - q / nxl - (rem ? 1 : 0), k = rem ? nxl - rem : 0;
        test(nxl, a, f.z[f.index(i, int(y0))], k ? f.z[f.index(i, int(y0) + 1)] : 0.0f, k);
    }
    for (long long b = 1; b < nyl; ++b) {  // horizontal grid lines between
        const int j = o.y + int(dy > 0 ? b : -b);
        const long long q = b * nxl, rem = q % nyl;
        long long x0, k;
        if (dx >= 0) x0 = o.x + q / nyl, k = rem;
        else x0 = o.x - q / nyl - (rem ? 1 : 0), k = rem ? nyl - rem : 0;
        test(nyl, b, f.z[f.index(int(x0), j)], k ? f.z[f.index(int(x0) + 1, j)] : 0.0f, k);
    }
    return {!blocked, !blocked && touch};
}

// The line of sight as it was decided before the exact predicate: the max crossing slope in
// double (crossings located through a rounded fraction) against the target's slope.
bool plainDoubleR3(const Heightfield& f, glm::ivec2 o, double zo, glm::ivec2 t, double zt) {
    const double dx = t.x - o.x, dy = t.y - o.y;
    const double D = std::sqrt(dx * dx * f.cellX * f.cellX + dy * dy * f.cellY * f.cellY);
    double best = -std::numeric_limits<double>::infinity();
    for (int i = std::min(o.x, t.x) + 1; i < std::max(o.x, t.x); ++i) {
        const double frac = (i - o.x) / dx, y = o.y + frac * dy;
        const int y0 = int(std::floor(y));
        const double w = y - y0;
        const double z = w == 0 ? f.z[f.index(i, y0)] : (1 - w) * f.z[f.index(i, y0)] + w * f.z[f.index(i, y0 + 1)];
        best = std::max(best, (z - zo) / (frac * D));
    }
    for (int j = std::min(o.y, t.y) + 1; j < std::max(o.y, t.y); ++j) {
        const double frac = (j - o.y) / dy, x = o.x + frac * dx;
        const int x0 = int(std::floor(x));
        const double w = x - x0;
        const double z = w == 0 ? f.z[f.index(x0, j)] : (1 - w) * f.z[f.index(x0, j)] + w * f.z[f.index(x0 + 1, j)];
        best = std::max(best, (z - zo) / (frac * D));
    }
    return !(best > (zt - zo) / D);
}

Heightfield integerGrid(int nx, int ny, unsigned seed, int levels, double step, double cell) {
    Heightfield h;
    h.nx = nx;
    h.ny = ny;
    h.cellX = h.cellY = cell;
    h.z.resize(h.count());
    std::mt19937 rng(seed);
    for (float& z : h.z) z = float(double(rng() % unsigned(levels)) * step);
    return h;
}

}  // namespace

TEST_CASE("R3 ties: integer-height grids, every cell as the exact rational reference decides it") {
    // Heights 0 .. 3 (and quarters: float heights with fractions), observers and targets at
    // integer heights, no curvature: many crossings lie exactly on sight lines.
    std::size_t ties = 0, plainWrong = 0, cells = 0;
    struct Grid {
        unsigned seed;
        int levels;
        double step, scale, cell;
    };
    for (const Grid g : {Grid{1, 4, 1.0, 1.0, 1.0}, Grid{2, 3, 1.0, 1.0, 30.0}, Grid{3, 9, 0.25, 4.0, 1.0},
                         Grid{4, 2, 1.0, 1.0, 10.0}}) {
        const Heightfield h = integerGrid(41, 37, g.seed, g.levels, g.step, g.cell);
        for (const glm::ivec2 obs : {glm::ivec2(20, 18), glm::ivec2(0, 0), glm::ivec2(40, 5)})
            for (const double oh : {0.0, 1.0, 2.0})
                for (const double th : {0.0, 1.0}) {
                    CAPTURE(g.seed);
                    CAPTURE(obs.x);
                    CAPTURE(obs.y);
                    CAPTURE(oh);
                    CAPTURE(th);
                    ViewshedOptions o;
                    o.observerHeight = oh;
                    o.targetHeight = th;
                    o.curvatureCoefficient = 0.0;
                    o.method = ViewshedMethod::Exact;
                    const Viewshed v = computeViewshed(h, obs, o);
                    const double zo = v.observerAltitude;
                    std::size_t wrongLos = 0, wrongExact = 0;
                    for (int r = 0; r < h.ny; ++r)
                        for (int c = 0; c < h.nx; ++c) {
                            if (glm::ivec2(c, r) == obs) continue;
                            const double zt = double(h.z[h.index(c, r)]) + th;
                            const RefResult ref = referenceR3(h, obs, zo, {c, r}, zt, g.scale);
                            ++cells;
                            ties += ref.tie;
                            plainWrong += plainDoubleR3(h, obs, zo, {c, r}, zt) != ref.visible;
                            wrongLos += lineOfSightR3(h, obs, zo, {c, r}, th, 0.0) != ref.visible;
                            wrongExact += (v.state[h.index(c, r)] == CellState::Visible) != ref.visible;
                        }
                    CHECK(wrongLos == 0);
                    CHECK(wrongExact == 0);
                }
    }
    MESSAGE(cells << " cells, " << ties << " decided by a tie, " << plainWrong << " of them wrong in plain double");
    // The grids do exercise the rule: ties are common and rounding gets some of them wrong.
    CHECK(ties > 1000);
    CHECK(plainWrong > 0);
}

TEST_CASE("R3 ties: a sight line through the top of a wall lands exactly on the plain, visible by the rule") {
    // Plain at 0, wall of height 5 on column 40; observer on column 20 at 10 (ground 0, eye 10).
    // The sight line over the wall's top meets the plain exactly at column 60 (10 - 5 * 40/20 = 0):
    // cell 60 is visible (terrain on the line does not block), cell 59 hidden.
    Heightfield h;
    h.nx = 80;
    h.ny = 9;
    h.z.assign(h.count(), 0.0f);
    for (int r = 0; r < h.ny; ++r) h.z[h.index(40, r)] = 5.0f;
    ViewshedOptions o;
    o.observerHeight = 10.0;
    o.curvatureCoefficient = 0.0;
    o.method = ViewshedMethod::Exact;
    const Viewshed v = computeViewshed(h, {20, 4}, o);
    CHECK(lineOfSightR3(h, {20, 4}, 10.0, {60, 4}, 0.0, 0.0));
    CHECK_FALSE(lineOfSightR3(h, {20, 4}, 10.0, {59, 4}, 0.0, 0.0));
    CHECK(v.state[h.index(60, 4)] == CellState::Visible);
    CHECK(v.state[h.index(59, 4)] == CellState::Invisible);
    // Off the axis too: the target (60, 4 + 2k) is reached over the crossing (40, 4 + k).
    for (int k = -2; k <= 2; ++k) {
        CHECK(lineOfSightR3(h, {20, 4}, 10.0, {60, 4 + 2 * k}, 0.0, 0.0));
        CHECK(v.state[h.index(60, 4 + 2 * k)] == CellState::Visible);
    }
    // A hair higher and the wall blocks.
    h.z[h.index(40, 4)] = std::nextafter(5.0f, 6.0f);
    CHECK_FALSE(lineOfSightR3(h, {20, 4}, 10.0, {60, 4}, 0.0, 0.0));
}
