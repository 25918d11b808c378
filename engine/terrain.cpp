// Heightfield viewsheds: the slope sweep (eq. 2.3 with max) and the exact R3 line of sight.
// See terrain.h for the model.
//
// Layout of the sweep. The observer sits on the cell centre (oc, or). Cells are visited in a
// star-shaped order (App. A.2) adapted to an observer on a node: the observer and its 8
// neighbours (no grid line strictly between them and the observer: S = -inf), the four axis
// half-lines (x' is the previous node on the line), then the four quadrants row by row outward
// from the observer's row, each row outward from the observer's column. In quadrant (sx, sy), a
// cell at offsets (u, t) = (|i - oc|, |j - or|), u, t >= 1, has its upwind point x'
//   t > u (y dominant): on row j - sy, at fraction w = u/t from (i, j-sy) toward (i-sx, j-sy);
//   u >= t (x dominant): on column i - sx, at w = t/u from (i-sx, j) toward (i-sx, j-sy);
// at distance d' = D (1 - 1/max(u, t)) from the observer, D = |x - x_o| in metres. Then
//   S(x) = max( slope(x'), (1-w) S(n1) + w S(n2) ),  slope(x') = (z(x') - c(d') - z_o) / d'
// with z(x') = (1-w) z(n1) + w z(n2) (linear along the grid line: the R3 model) and the earth
// curvature drop c(d) = cc d^2 / 12741994. A nodata node makes z(x') NaN: that crossing never
// blocks (the NaN comparison drops it), but S still flows through nodata cells.
//
// Exact method. The sweep also carries a bracket [S_lo, S_hi] (min / max instead of the linear
// interpolation of S); cells whose own slope falls inside the bracket (widened by a float
// tolerance) are re-checked by the exact R3 line of sight. The bracket is a heuristic, not a
// proven bound; tests/engine/test_terrain.cpp checks exact == brute-force R3 on every cell of
// real DEMs and synthetic worst cases.
#include "engine/terrain.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"
#include "engine/scratch_buffer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>

namespace vantage {

namespace {

constexpr double kEarthDiameter = 12741994.0;  // as gdal_viewshed
constexpr float kNoCrossing = -1e30f;          // S where no grid line lies before the cell

using parallel::resolveThreads;
using parallel::runThreads;

// Per-thread results of the classification (one cache line each: no false sharing).
struct alignas(64) Tally {
    std::size_t visible = 0;
    std::vector<std::size_t> uncertain;  // Exact: cells to re-check by R3
};

// The swept slopes of one quadrant (sx, sy), kept for a ring of rows only. Row t (t = |j - or|)
// reads row t - 1 alone, so `rows` = threads + 1 slots are enough: row t + rows reuses the slot
// of row t, and it is started by a thread that has finished row t + rows - threads >= t + 1,
// which (rows of a quadrant finish in order: each waits for the whole previous row) means the
// only reader of row t is done. Position u (u = |i - oc|) 0..uMax; u = 0 is the cell on the
// observer's column (the y half-line), row 0 is the x half-line. The ring stays in cache, where
// a full-raster S array would cost 4 bytes a cell of fresh memory (page faults) per solve.
struct QuadrantRing {
    int sx = 1, sy = 1, uMax = 0, tMax = 0, rows = 0;
    std::size_t stride = 0;
    SweepVector<float> s, lo, hi;  // rows x stride; lo/hi: Exact only
    std::size_t slot(int t) const { return std::size_t(t % rows) * stride; }
};

// Per-solve constants and outputs of the sweep kernels.
struct SlopeSweep {
    const Heightfield& dem;
    int oc, orow;
    double zo;       // observer altitude
    double cx, cy;   // cell size in metres
    double ccd;      // curvature coefficient / earth diameter
    double ht;       // target height
    double md2;      // squared max distance, < 0 when unlimited
    float* alt;      // lowest visible altitude (output; null when not wanted)
    CellState* state;
    const float* invU;      // 1/u, u = 0..max(nx, ny) (entry 0 unused)
    const float* fracU;     // (u - 1)/u = 1 - 1/u (entry 0 unused)
    const float* invFracU;  // u/(u - 1) (entries 0, 1 unused)

    double dist2(int i, int j) const {
        double dx = (i - oc) * cx, dy = (j - orow) * cy;
        return dx * dx + dy * dy;
    }

    // Classify cell c with max crossing slope s (kNoCrossing when none), in double precision
    // (the few cells on the axes and next to the observer):
    //   visible iff (z + h_t - c(d) - z_o) / d >= S,
    //   lowest visible altitude = max(z, z_o + S d + c(d)).
    template <bool kBracket>
    void classify(std::size_t c, double d2, double D, float s, float slo, float shi, Tally& tally) const {
        const float zc = dem.z[c];
        const float nan = std::numeric_limits<float>::quiet_NaN();
        if (zc != zc) {
            state[c] = CellState::NoData;
            if (alt) alt[c] = nan;
            return;
        }
        if (md2 >= 0 && d2 > md2) {
            state[c] = CellState::OutOfRange;
            if (alt) alt[c] = nan;
            return;
        }
        if (s <= kNoCrossing || D == 0.0) {
            state[c] = CellState::Visible;
            if (alt) alt[c] = zc;
            ++tally.visible;
            return;
        }
        const double curv = ccd * d2;
        const double targetSlope = (double(zc) + ht - curv - zo) / D;
        const bool vis = targetSlope >= double(s);
        state[c] = vis ? CellState::Visible : CellState::Invisible;
        tally.visible += vis;
        if (alt) alt[c] = float(std::max(double(zc), zo + double(s) * D + curv));
        if constexpr (kBracket) {
            const double tol = 1e-5 * (1.0 + std::abs(targetSlope));
            if (targetSlope >= double(slo) - tol && targetSlope <= double(shi) + tol) tally.uncertain.push_back(c);
        }
    }

    // Axis half-line from the observer in direction (sx, sy) (one of them 0), cells at distance
    // k = 1..n - 1 (n = cells on the half-line, the observer included): x' is the previous node
    // on the line, S(k) = max(S(k - 1), slope(k - 1)); S(0) = S(1) = no crossing. Writes S into
    // line[0..n) and classifies the cells k >= 1.
    template <bool kBracket>
    void axisLine(int sx, int sy, int n, float* line, Tally& tally) const {
        line[0] = kNoCrossing;
        for (int k = 1; k < n; ++k) {
            const int i = oc + sx * k, j = orow + sy * k;
            if (k >= 2) {
                const int pi = i - sx, pj = j - sy;
                const double dp = std::sqrt(dist2(pi, pj));
                const float slope = float((double(dem.z[dem.index(pi, pj)]) - ccd * dp * dp - zo) / dp);
                line[k] = slope > line[k - 1] ? slope : line[k - 1];  // NaN (nodata) never blocks
            } else {
                line[k] = kNoCrossing;
            }
            const double d2 = dist2(i, j);
            classify<kBracket>(dem.index(i, j), d2, std::sqrt(d2), line[k], line[k], line[k], tally);
        }
    }

    // The sweep with K >= 2 grid lines walked exactly (ViewshedOptions::sweepLines): the ray from
    // (u, t) back to the observer is intersected exactly (R3) with every grid line, of both
    // families, up to the K-th line of the dominant family, k = min(K, max(u, t) - 1), and S is
    // interpolated only there:
    //     S(x) = max( max over those crossings c of slope(c), S interpolated at the k-th line ),
    // i.e. eq. (2.3) taken k lines at a time. The interpolation of S, the scheme's one source of
    // error, is then met once every k lines instead of at every line. K = 1 is rowSegment. A
    // crossing at parameter s (0 at the cell, 1 at the observer) lies at distance D (1 - s):
    // column u - a at s = a/u, row t - b at s = b/t, kept when s <= k/m (m = max(u, t)).
    template <int kSx>
    void rowSegmentLines(QuadrantRing& q, int t, int u0, int u1, int K, const float* axisY, Tally& tally) const {
        const int nx = dem.nx;
        const int sy = q.sy;
        const float* Z = dem.z.data();
        auto zAt = [&](int uu, int tt) { return Z[std::size_t(orow + sy * tt) * std::size_t(nx) + std::size_t(oc + kSx * uu)]; };
        auto sAt = [&](int uu, int tt) { return q.s[q.slot(tt) + std::size_t(uu)]; };
        float* Sc = q.s.data() + q.slot(t);
        const float fzo = float(zo), fccd = float(ccd);
        if (u0 == 1) Sc[0] = axisY[t];
        const int j = orow + sy * t;
        for (int u = u0; u < u1; ++u) {
            const std::size_t c = dem.index(oc + kSx * u, j);
            const double d2 = dist2(oc + kSx * u, j);
            const double Dd = std::sqrt(d2);
            const float D = float(Dd);
            const int m = std::max(u, t);
            if (m == 1) {  // the diagonal neighbour: no grid line strictly between
                Sc[u] = kNoCrossing;
                classify<false>(c, d2, Dd, kNoCrossing, kNoCrossing, kNoCrossing, tally);
                continue;
            }
            const int k = std::min(K, m - 1);
            float best = kNoCrossing;
            auto cross = [&](float z, float sParam) {
                const float d = D * (1.0f - sParam);
                const float slope = (z - fccd * d * d - fzo) / d;
                if (slope > best) best = slope;  // NaN (nodata) never blocks
            };
            // Columns u - a, s = a/u <= k/m  <=>  a m <= k u.
            for (int a = 1; a < u && a * m <= k * u; ++a) {
                const float sParam = float(a) / float(u);
                const float y = float(t) - sParam * float(t);
                const int y0 = std::min(int(std::floor(y)), t);
                const float w = y - float(y0);
                const float z0 = zAt(u - a, y0);
                cross(w == 0.0f ? z0 : (1.0f - w) * z0 + w * zAt(u - a, y0 + 1), sParam);
            }
            // Rows t - b, s = b/t <= k/m.
            for (int b = 1; b < t && b * m <= k * t; ++b) {
                const float sParam = float(b) / float(t);
                const float x = float(u) - sParam * float(u);
                const int x0 = std::min(int(std::floor(x)), u);
                const float w = x - float(x0);
                const float z0 = zAt(x0, t - b);
                cross(w == 0.0f ? z0 : (1.0f - w) * z0 + w * zAt(x0 + 1, t - b), sParam);
            }
            // S at the k-th line of the dominant family.
            float si;
            if (t > u) {
                const float x = float(u) - float(k) * float(u) / float(t);
                const int x0 = std::min(int(std::floor(x)), u);
                const float w = x - float(x0);
                const float a0 = sAt(x0, t - k);
                si = w == 0.0f ? a0 : (1.0f - w) * a0 + w * sAt(x0 + 1, t - k);
            } else {
                const float y = float(t) - float(k) * float(t) / float(u);
                const int y0 = std::min(int(std::floor(y)), t);
                const float w = y - float(y0);
                const float a0 = sAt(u - k, y0);  // rows t - k .. t (row t: computed earlier in this row)
                si = w == 0.0f ? a0 : (1.0f - w) * a0 + w * sAt(u - k, y0 + 1);
            }
            const float sc = best > si ? best : si;
            Sc[u] = sc;
            classify<false>(c, d2, Dd, sc, sc, sc, tally);
        }
    }

    // Positions u in [u0, u1) (u >= 1) of row t >= 1 of quadrant q. Upwind point x' of (u, t):
    //   u < t  (y dominant): on row t - 1 between (u, t-1) [weight 1 - w] and (u-1, t-1) [w],
    //                        w = u/t;
    //   u = t  (diagonal):   the node (u-1, t-1) itself (w = 1);
    //   u > t  (x dominant): on column u - 1 between (u-1, t) [1 - w] and (u-1, t-1) [w], w = t/u;
    // at distance d' = D (1 - 1/max(u, t)). The y-dominant part reads the previous row only: no
    // dependence along the row, so it vectorises; the x-dominant part carries S(u-1, t) in a
    // register. Single precision with per-solve tables; the exact method re-checks, in double,
    // every cell whose slope is within the bracket, which is far wider than the rounding here.
    template <int kSx, bool kBracket, bool kAlt>
    void rowSegment(QuadrantRing& q, int t, int u0, int u1, const float* axisY, Tally& tally) const {
        const int nx = dem.nx;
        const int j = orow + q.sy * t;
        const std::ptrdiff_t rowOff = std::ptrdiff_t(j) * nx + oc;
        const std::ptrdiff_t prevOff = std::ptrdiff_t(j - q.sy) * nx + oc;
        const float* __restrict Zc = dem.z.data() + rowOff;
        const float* __restrict Zp = dem.z.data() + prevOff;
        CellState* __restrict st = state + rowOff;
        float* __restrict al = kAlt ? alt + rowOff : nullptr;
        float* __restrict Sc = q.s.data() + q.slot(t);
        const float* __restrict Sp = q.s.data() + q.slot(t - 1);
        float* __restrict Lc = kBracket ? q.lo.data() + q.slot(t) : nullptr;
        float* __restrict Hc = kBracket ? q.hi.data() + q.slot(t) : nullptr;
        const float* __restrict Lp = kBracket ? q.lo.data() + q.slot(t - 1) : nullptr;
        const float* __restrict Hp = kBracket ? q.hi.data() + q.slot(t - 1) : nullptr;
        const float fcx = float(cx), fccd = float(ccd), fzo = float(zo), fht = float(ht);
        const float fmd2 = md2 >= 0 ? float(md2) : std::numeric_limits<float>::infinity();
        const float dyf = float(t * cy), dy2 = dyf * dyf;
        const float nan = std::numeric_limits<float>::quiet_NaN();
        std::size_t vis = 0;

        // Classification of (u, t) with swept slope sc: see classify(); branch-free.
        auto finish = [&](int u, float d2, float D, float invD, float sc, std::size_t& visCount) {
            const float zc = Zc[kSx * u];
            const float curv = fccd * d2;
            const float targetSlope = (zc + fht - curv - fzo) * invD;
            const bool valid = zc == zc;
            const bool inRange = d2 <= fmd2;
            const bool v = targetSlope >= sc;
            const std::uint8_t code = !valid ? std::uint8_t(CellState::NoData)
                                             : (!inRange ? std::uint8_t(CellState::OutOfRange)
                                                         : (v ? std::uint8_t(CellState::Visible)
                                                              : std::uint8_t(CellState::Invisible)));
            st[kSx * u] = CellState(code);
            if constexpr (kAlt) {
                const float a = std::max(zc, fzo + sc * D + curv);
                al[kSx * u] = valid && inRange ? a : nan;
            }
            visCount += std::size_t(valid & inRange & v);
            if constexpr (kBracket) {
                if (valid && inRange) {
                    const float tol = 1e-5f * (1.0f + std::abs(targetSlope));
                    if (targetSlope >= Lc[u] - tol && targetSlope <= Hc[u] + tol)
                        tally.uncertain.push_back(std::size_t(rowOff + kSx * u));
                }
            }
        };
        auto bracket = [&](int u, float zlo, float zhi, float lo, float hi, float curvP, float invDp) {
            if constexpr (kBracket) {
                const float slopeLo = (zlo - curvP - fzo) * invDp;
                const float slopeHi = (zhi - curvP - fzo) * invDp;
                Lc[u] = slopeLo > lo ? slopeLo : lo;
                Hc[u] = slopeHi > hi ? slopeHi : hi;
            }
        };

        if (u0 == 1) {  // the cell on the observer's column (the y half-line), read by u = 1
            Sc[0] = axisY[t];
            if constexpr (kBracket) Lc[0] = Hc[0] = axisY[t];
        }

        // y dominant: u in [u0, min(u1, t)).
        const int yEnd = std::min(u1, t);
        if (u0 < yEnd) {
            const float invT = invU[t], rf = fracU[t], rif = invFracU[t];
            for (int u = u0; u < yEnd; ++u) {
                const float w = float(u) * invT, w1 = 1.0f - w;
                const float dx = float(u) * fcx;
                const float d2 = dx * dx + dy2;
                const float D = std::sqrt(d2);
                const float invD = 1.0f / D;
                const float dp = D * rf, invDp = invD * rif;
                const float zA = Zp[kSx * u], zB = Zp[kSx * (u - 1)];
                const float zx = w1 * zA + w * zB;  // linear along the crossed grid line (R3)
                const float curvP = fccd * dp * dp;
                const float slope = (zx - curvP - fzo) * invDp;
                const float si = w1 * Sp[u] + w * Sp[u - 1];
                const float sc = slope > si ? slope : si;  // NaN slope (nodata crossing) never blocks
                Sc[u] = sc;
                if constexpr (kBracket)
                    bracket(u, std::min(zA, zB), std::max(zA, zB), std::min(Lp[u], Lp[u - 1]),
                            std::max(Hp[u], Hp[u - 1]), curvP, invDp);
                finish(u, d2, D, invD, sc, vis);
            }
        }

        // Diagonal u = t: the crossing is the node (t-1, t-1); for t = 1 there is none.
        if (t >= u0 && t < u1) {
            const int u = t;
            const float dx = float(u) * fcx;
            const float d2 = dx * dx + dy2;
            const float D = std::sqrt(d2);
            const float invD = 1.0f / D;
            if (t == 1) {
                Sc[u] = kNoCrossing;
                if constexpr (kBracket) Lc[u] = Hc[u] = kNoCrossing;
                const std::size_t c = std::size_t(rowOff + kSx * u);
                const double dd2 = dist2(oc + kSx * u, j);
                classify<kBracket>(c, dd2, std::sqrt(dd2), kNoCrossing, kNoCrossing, kNoCrossing, tally);
            } else {
                const float dp = D * fracU[u], invDp = invD * invFracU[u];
                const float z = Zp[kSx * (u - 1)];
                const float curvP = fccd * dp * dp;
                const float slope = (z - curvP - fzo) * invDp;
                const float si = Sp[u - 1];
                const float sc = slope > si ? slope : si;
                Sc[u] = sc;
                if constexpr (kBracket) bracket(u, z, z, Lp[u - 1], Hp[u - 1], curvP, invDp);
                finish(u, d2, D, invD, sc, vis);
            }
        }

        // x dominant: u in [max(u0, t + 1), u1).
        const int xBegin = std::max(u0, t + 1);
        if (xBegin < u1) {
            const float ft = float(t);
            float sPrev = Sc[xBegin - 1];  // S(u - 1, t), carried along the row
            for (int u = xBegin; u < u1; ++u) {
                const float w = std::min(1.0f, ft * invU[u]), w1 = 1.0f - w;
                const float dx = float(u) * fcx;
                const float d2 = dx * dx + dy2;
                const float D = std::sqrt(d2);
                const float invD = 1.0f / D;
                const float dp = D * fracU[u], invDp = invD * invFracU[u];
                const float zA = Zc[kSx * (u - 1)], zB = Zp[kSx * (u - 1)];
                const float zx = w1 * zA + w * zB;
                const float curvP = fccd * dp * dp;
                const float slope = (zx - curvP - fzo) * invDp;
                const float si = w1 * sPrev + w * Sp[u - 1];
                const float sc = slope > si ? slope : si;
                Sc[u] = sc;
                sPrev = sc;
                if constexpr (kBracket)
                    bracket(u, std::min(zA, zB), std::max(zA, zB), std::min(Lc[u - 1], Lp[u - 1]),
                            std::max(Hc[u - 1], Hp[u - 1]), curvP, invDp);
                finish(u, d2, D, invD, sc, vis);
            }
        }
        tally.visible += vis;
    }
};

void checkDem(const Heightfield& dem) {
    if (dem.nx <= 0 || dem.ny <= 0 || dem.z.size() != dem.count())
        throw InputError("DEM: empty raster or size mismatch", "dem");
    if (!(dem.cellX > 0 && dem.cellY > 0 && std::isfinite(dem.cellX) && std::isfinite(dem.cellY)))
        throw InputError("DEM: cell size must be positive", "dem");
}

}  // namespace

void checkOptions(const ViewshedOptions& o) {
    auto finite = [](double v, const char* field, const char* name) {
        if (!std::isfinite(v)) throw InputError(field, name, "expected a finite number, got " + formatNumber(v));
    };
    finite(o.observerHeight, "observerHeight", "observer height");
    finite(o.targetHeight, "targetHeight", "target height");
    finite(o.maxDistance, "maxDistance", "maximum distance");
    finite(o.curvatureCoefficient, "curvatureCoefficient", "curvature coefficient");
    if (o.maxDistance < 0)
        throw InputError("maxDistance", "maximum distance",
                         "expected 0 (unlimited) or a positive distance in metres, got " + formatNumber(o.maxDistance));
    if (o.sweepLines < 1 || o.sweepLines > 64)
        throw InputError("sweepLines", "sweep lines", "expected 1 .. 64, got " + std::to_string(o.sweepLines));
    if (o.threads < 0)
        throw InputError("threads", "threads", "expected 0 (all hardware threads) or more, got " + std::to_string(o.threads));
}

void checkObserverCell(const Heightfield& dem, glm::ivec2 oc) {
    const std::string cell = "observer cell (" + std::to_string(oc.x) + ", " + std::to_string(oc.y) + ")";
    if (oc.x < 0 || oc.y < 0 || oc.x >= dem.nx || oc.y >= dem.ny)
        throw InputError(cell + " is outside the raster (" + std::to_string(dem.nx) + " x " + std::to_string(dem.ny) +
                             " cells: columns 0 .. " + std::to_string(dem.nx - 1) + ", rows 0 .. " +
                             std::to_string(dem.ny - 1) + ")",
                         "observer");
    if (!dem.valid(oc.x, oc.y))
        throw InputError(cell + " is nodata; the observer must stand on a valid cell", "observer");
}

std::string_view viewshedMethodName(ViewshedMethod m) {
    return m == ViewshedMethod::Exact ? "exact" : "sweep";
}

ViewshedMethod parseViewshedMethod(std::string_view s) {
    if (s == "sweep") return ViewshedMethod::Sweep;
    if (s == "exact") return ViewshedMethod::Exact;
    throw InputError("method", "method", "expected sweep or exact, got '" + std::string(s) + "'");
}

// Max slope (z(c) - c(d) - z_o)/d over crossings c of grid lines strictly between observer and
// target, in double precision; -inf when there is none. Crossings are visited outward from the
// observer (vertical and horizontal lines merged by distance, where the steepest ones usually
// are); the walk stops early, returning a slope > stopAbove, as soon as one exceeds stopAbove.
static double maxCrossingSlopeR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t,
                                 double ccOverD,
                                 double stopAbove = std::numeric_limits<double>::infinity()) {
    const double dx = t.x - o.x, dy = t.y - o.y;
    const double D = std::sqrt(dx * dx * dem.cellX * dem.cellX + dy * dy * dem.cellY * dem.cellY);
    double best = -std::numeric_limits<double>::infinity();
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    int i = o.x + sx, j = o.y + sy;  // next vertical line x = i, next horizontal line y = j
    const bool hasX = dx != 0, hasY = dy != 0;
    auto fracX = [&] { return hasX && i != t.x ? (i - o.x) / dx : 2.0; };
    auto fracY = [&] { return hasY && j != t.y ? (j - o.y) / dy : 2.0; };
    while (true) {
        const double fx = fracX(), fy = fracY();
        if (fx >= 1.0 && fy >= 1.0) break;
        double frac, zc;
        if (fx <= fy) {  // crossing of the vertical line x = i
            frac = fx;
            double y = o.y + frac * dy;
            int y0 = int(std::floor(y));
            double w = y - y0;
            zc = w == 0.0 ? dem.z[dem.index(i, y0)]
                          : (1 - w) * dem.z[dem.index(i, y0)] + w * dem.z[dem.index(i, y0 + 1)];
            i += sx;
        } else {  // crossing of the horizontal line y = j
            frac = fy;
            double x = o.x + frac * dx;
            int x0 = int(std::floor(x));
            double w = x - x0;
            zc = w == 0.0 ? dem.z[dem.index(x0, j)]
                          : (1 - w) * dem.z[dem.index(x0, j)] + w * dem.z[dem.index(x0 + 1, j)];
            j += sy;
        }
        if (zc != zc) continue;  // nodata never blocks
        const double d = frac * D;
        const double slope = (zc - ccOverD * d * d - zo) / d;
        if (slope > best) {
            best = slope;
            if (best > stopAbove) break;
        }
    }
    return best;
}

bool lineOfSightR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t,
                   double targetHeight, double curvatureCoefficient) {
    if (t == o) return true;
    const double ccOverD = curvatureCoefficient / kEarthDiameter;
    double D = std::sqrt(std::pow((t.x - o.x) * dem.cellX, 2) + std::pow((t.y - o.y) * dem.cellY, 2));
    double target = double(dem.z[dem.index(t.x, t.y)]) + targetHeight - ccOverD * D * D;
    double targetSlope = (target - zo) / D;
    // Hidden iff some crossing's terrain rises strictly above the sight line.
    return !(maxCrossingSlopeR3(dem, o, zo, t, ccOverD) > targetSlope);
}

struct ViewshedSolver::Impl {
    struct Item {
        int quadrant, t;
    };
    std::vector<Tally> tallies;
    std::vector<float> invU, fracU, invFracU;
    std::vector<float> axis[4];  // S on the half-lines +x, -x, +y, -y (index: distance)
    QuadrantRing rings[4];
    std::vector<Item> items;
    std::unique_ptr<parallel::ProgressCounter[]> progress;
    std::size_t progressCapacity = 0;
    std::vector<std::size_t> uncertain;

    void solve(const Heightfield& dem, glm::ivec2 obs, const ViewshedOptions& opt, Viewshed& out);
};

ViewshedSolver::ViewshedSolver() : impl_(std::make_unique<Impl>()) {}
ViewshedSolver::~ViewshedSolver() = default;
ViewshedSolver::ViewshedSolver(ViewshedSolver&&) noexcept = default;
ViewshedSolver& ViewshedSolver::operator=(ViewshedSolver&&) noexcept = default;

void ViewshedSolver::solve(const Heightfield& dem, glm::ivec2 observerCell, const ViewshedOptions& opt,
                           Viewshed& out) {
    impl_->solve(dem, observerCell, opt, out);
}

void ViewshedSolver::Impl::solve(const Heightfield& dem, glm::ivec2 obs, const ViewshedOptions& opt, Viewshed& out) {
    checkDem(dem);
    checkOptions(opt);
    checkObserverCell(dem, obs);
    const int nx = dem.nx, ny = dem.ny;
    const std::size_t N = dem.count();
    const bool exact = opt.method == ViewshedMethod::Exact;
    const bool wantAlt = opt.lowestVisible;
    // Grid lines walked exactly per step (sweep only; the exact method's bracket is for 1).
    const int lines = exact ? 1 : opt.sweepLines;
    const double zo = double(dem.z[dem.index(obs.x, obs.y)]) + opt.observerHeight;
    const double ccOverD = opt.curvatureCoefficient / kEarthDiameter;
    const int T = resolveThreads(opt.threads);

    out.nx = nx;
    out.ny = ny;
    out.observerCell = obs;
    out.observerAltitude = zo;
    out.state.resize(N);  // SweepVector: no zero fill, every cell is written below
    if (wantAlt) out.lowestVisible.resize(N);
    else out.lowestVisible = {};
    tallies.assign(T, Tally{});
    const int L = std::max(nx, ny) + 1;
    if (int(invU.size()) != L) {
        invU.assign(L, 0.0f);
        fracU.assign(L, 0.0f);
        invFracU.assign(L, 0.0f);
        for (int u = 1; u < L; ++u) {
            invU[u] = float(1.0 / u);
            fracU[u] = float(double(u - 1) / u);
            if (u > 1) invFracU[u] = float(double(u) / (u - 1));
        }
    }

    SlopeSweep sw{dem, obs.x, obs.y, zo, dem.cellX, dem.cellY, ccOverD, opt.targetHeight,
                  opt.maxDistance > 0 ? opt.maxDistance * opt.maxDistance : -1.0,
                  wantAlt ? out.lowestVisible.data() : nullptr, out.state.data(),
                  invU.data(), fracU.data(), invFracU.data()};

    // Half-line lengths (cells, the observer included) in the directions +x, -x, +y, -y.
    const int len[4] = {nx - obs.x, obs.x + 1, ny - obs.y, obs.y + 1};
    const int dirX[4] = {1, -1, 0, 0}, dirY[4] = {0, 0, 1, -1};
    auto sweep = [&](auto bracketTag, auto altTag) {
        constexpr bool kB = decltype(bracketTag)::value;
        constexpr bool kA = decltype(altTag)::value;
        // The observer, then the four axis half-lines (no grid line strictly between the
        // observer and its 8 neighbours: S = no crossing there).
        {
            const std::size_t c = dem.index(obs.x, obs.y);
            sw.classify<kB>(c, 0.0, 0.0, kNoCrossing, kNoCrossing, kNoCrossing, tallies[0]);
        }
        for (int a = 0; a < 4; ++a) {
            axis[a].resize(std::size_t(len[a]));
            sw.axisLine<kB>(dirX[a], dirY[a], len[a], axis[a].data(), tallies[0]);
        }
        // Quadrants: rows outward (t >= 1); a row depends on the previous row of its quadrant.
        // Threads take rows round-robin and wait on the previous row's progress (pipelined).
        items.clear();
        for (int q = 0; q < 4; ++q) {
            QuadrantRing& r = rings[q];
            r.sx = (q & 1) ? -1 : 1;
            r.sy = (q & 2) ? -1 : 1;
            r.uMax = len[r.sx > 0 ? 0 : 1] - 1;
            r.tMax = len[r.sy > 0 ? 2 : 3] - 1;
            if (r.uMax < 1 || r.tMax < 1) continue;
            r.rows = std::min(T + lines + 1, r.tMax + 1);
            r.stride = (std::size_t(r.uMax) + 1 + 15) & ~std::size_t(15);
            r.s.resize(std::size_t(r.rows) * r.stride);
            if constexpr (kB) {
                r.lo.resize(r.s.size());
                r.hi.resize(r.s.size());
            }
            // Row 0: the x half-line.
            const std::vector<float>& xl = axis[r.sx > 0 ? 0 : 1];
            std::copy(xl.begin(), xl.end(), r.s.begin() + std::ptrdiff_t(r.slot(0)));
            if constexpr (kB) {
                std::copy(xl.begin(), xl.end(), r.lo.begin() + std::ptrdiff_t(r.slot(0)));
                std::copy(xl.begin(), xl.end(), r.hi.begin() + std::ptrdiff_t(r.slot(0)));
            }
            for (int t = 1; t <= r.tMax; ++t) items.push_back({q, t});
        }
        const std::size_t nRows = items.size();
        if (progressCapacity < nRows + 4) {
            progress = std::make_unique<parallel::ProgressCounter[]>(nRows + 4);
            progressCapacity = nRows + 4;
        } else {
            for (std::size_t k = 0; k < nRows + 4; ++k) progress[k].value.store(0, std::memory_order_relaxed);
        }
        // progress[base[q] + t - 1]: positions done on row t of quadrant q (row complete at
        // uMax + 1); progress[nRows + q]: the next row of quadrant q to be claimed, minus 1.
        int base[4] = {0, 0, 0, 0};
        for (std::size_t k = nRows; k-- > 0;) base[items[k].quadrant] = int(k) - (items[k].t - 1);
        constexpr int kChunk = 256;
        // Sleeping: a thread with nothing ready waits on one epoch counter that every progress
        // bumps while anyone sleeps (a thread may wait for any of several rows, so waiting on
        // one row's counter could miss the one that frees it). The sleeper announces itself and
        // scans once more before sleeping; the publisher stores its progress, then checks for
        // sleepers: with a seq_cst fence on both sides one of them sees the other (no lost
        // wake-up), and a solve without sleepers pays one fence per chunk.
        struct Wake {
            alignas(64) std::atomic<int> epoch{0};
            alignas(64) std::atomic<int> sleepers{0};
            void progressed() {
                std::atomic_thread_fence(std::memory_order_seq_cst);
                if (sleepers.load(std::memory_order_relaxed) > 0) {
                    epoch.fetch_add(1, std::memory_order_release);
                    epoch.notify_all();
                }
            }
            void sleep(int seen) {
                for (int spins = 0; spins < 2000; ++spins) {
                    if (epoch.load(std::memory_order_acquire) != seen) return;
#if defined(__x86_64__) || defined(__i386__)
                    _mm_pause();
#endif
                }
                epoch.wait(seen, std::memory_order_acquire);
            }
        } wake;
        // Scheduling: a thread owns at most one row per quadrant and works on whichever of its
        // rows is ready (the previous row done far enough), claiming the next row of a quadrant
        // when it owns none there. The four quadrants are independent chains, so a thread that
        // would wait on a row held by a descheduled thread (cores shared with other processes)
        // works elsewhere; it sleeps only when nothing it owns or can claim is ready (until anything
        // progresses: see Wake above). The first
        // unfinished row of a quadrant is always ready, so this cannot deadlock. A row t may be
        // claimed once row t - rows + 1 is done: then no reader of the ring slot it reuses
        // (row t - rows) is left.
        runThreads(T, [&](int tid) {
            int ownRow[4] = {0, 0, 0, 0}, ownU0[4] = {1, 1, 1, 1};
            bool announced = false;
            while (true) {
                const int epochSeen = wake.epoch.load(std::memory_order_acquire);
                bool worked = false, anyLeft = false;
                for (int k = 0; k < 4; ++k) {
                    const int q = (k + tid) & 3;
                    QuadrantRing& r = rings[q];
                    if (r.uMax < 1 || r.tMax < 1) continue;
                    const int full = r.uMax + 1;
                    if (ownRow[q] == 0) {
                        std::atomic<int>& next = progress[nRows + q].value;
                        int claimed = next.load(std::memory_order_acquire);
                        const int t = claimed + 1;
                        if (t > r.tMax) continue;
                        anyLeft = true;
                        // The slot reused is row t - rows's, read by rows up to t - rows + lines.
                        const int need = t - r.rows + lines;
                        if (need >= 1) {
                            const std::atomic<int>& pn = progress[base[q] + need - 1].value;
                            const int pv = pn.load(std::memory_order_acquire);
                            if (pv < full) continue;
                        }
                        if (!next.compare_exchange_strong(claimed, t, std::memory_order_acq_rel)) continue;
                        ownRow[q] = t;
                        ownU0[q] = 1;
                    }
                    anyLeft = true;
                    const float* axisY = axis[r.sy > 0 ? 2 : 3].data();
                    while (ownRow[q] != 0) {
                        const int t = ownRow[q], u0 = ownU0[q];
                        const int u1 = std::min(full, u0 + kChunk);
                        // Needs the previous row up to u1 - 1 (positions u and u - 1 are read).
                        if (t > 1) {
                            const std::atomic<int>& pp = progress[base[q] + t - 2].value;
                            const int pv = pp.load(std::memory_order_acquire);
                            if (pv < u1) break;
                        }
                        // (Rows t - 1 .. t - lines are read; row t - 1 done up to u1 implies the
                        // earlier ones are: each row waits for the one before it.)
                        if (lines > 1) {
                            if (r.sx > 0) sw.rowSegmentLines<1>(r, t, u0, u1, lines, axisY, tallies[tid]);
                            else sw.rowSegmentLines<-1>(r, t, u0, u1, lines, axisY, tallies[tid]);
                        } else if (r.sx > 0) {
                            sw.rowSegment<1, kB, kA>(r, t, u0, u1, axisY, tallies[tid]);
                        } else {
                            sw.rowSegment<-1, kB, kA>(r, t, u0, u1, axisY, tallies[tid]);
                        }
                        progress[base[q] + t - 1].value.store(u1, std::memory_order_release);
                        wake.progressed();
                        worked = true;
                        ownU0[q] = u1;
                        if (u1 == full) ownRow[q] = 0;
                    }
                }
                if (!anyLeft) {
                    if (announced) wake.sleepers.fetch_sub(1, std::memory_order_relaxed);
                    break;
                }
                if (worked) {
                    if (announced) {
                        wake.sleepers.fetch_sub(1, std::memory_order_relaxed);
                        announced = false;
                    }
                    continue;
                }
                // Nothing ready: announce the sleep and scan once more (a row finished in
                // between is then seen), and only then sleep until anything progresses.
                if (!announced) {
                    wake.sleepers.fetch_add(1, std::memory_order_seq_cst);
                    std::atomic_thread_fence(std::memory_order_seq_cst);
                    announced = true;
                    continue;
                }
                wake.sleep(epochSeen);
                wake.sleepers.fetch_sub(1, std::memory_order_relaxed);
                announced = false;
            }
        });
    };
    if (exact) {
        if (wantAlt) sweep(std::true_type{}, std::true_type{});
        else sweep(std::true_type{}, std::false_type{});
    } else {
        if (wantAlt) sweep(std::false_type{}, std::true_type{});
        else sweep(std::false_type{}, std::false_type{});
    }

    std::size_t visible = 0;
    uncertain.clear();
    for (auto& t : tallies) {
        visible += t.visible;
        uncertain.insert(uncertain.end(), t.uncertain.begin(), t.uncertain.end());
    }

    if (exact && !uncertain.empty()) {
        // Exact R3 on the uncertain cells: the exact max crossing slope decides visibility and
        // gives the exact lowest visible altitude there.
        std::vector<long long> delta(T, 0);
        runThreads(T, [&](int tid) {
            std::size_t k0 = uncertain.size() * tid / T, k1 = uncertain.size() * (tid + 1) / T;
            for (std::size_t k = k0; k < k1; ++k) {
                std::size_t c = uncertain[k];
                glm::ivec2 t(int(c % nx), int(c / nx));
                double dx = (t.x - obs.x) * dem.cellX, dy = (t.y - obs.y) * dem.cellY;
                double d2 = dx * dx + dy * dy, d = std::sqrt(d2);
                double curv = ccOverD * d2;
                double zc = dem.z[c];
                double targetSlope = (zc + opt.targetHeight - curv - zo) / d;
                // Visibility alone: stop at the first crossing above the sight line (then
                // hidden). With the lowest visible altitude wanted every crossing is walked, so
                // the max slope, and the altitude, are exact on every re-checked cell.
                const double stop = wantAlt ? std::numeric_limits<double>::infinity() : targetSlope;
                double s = maxCrossingSlopeR3(dem, obs, zo, t, ccOverD, stop);
                bool vis = !(s > targetSlope);
                bool was = out.state[c] == CellState::Visible;
                if (vis != was) delta[tid] += vis ? 1 : -1;
                out.state[c] = vis ? CellState::Visible : CellState::Invisible;
                if (wantAlt)
                    out.lowestVisible[c] = std::isfinite(s) ? float(std::max(zc, zo + s * d + curv)) : float(zc);
            }
        });
        for (long long dlt : delta) visible = std::size_t((long long)visible + dlt);
    }
    out.visibleCount = visible;
    out.exactChecks = exact ? uncertain.size() : 0;
}

Viewshed computeViewshed(const Heightfield& dem, glm::ivec2 obs, const ViewshedOptions& opt) {
    ViewshedSolver solver;
    Viewshed out;
    solver.solve(dem, obs, opt, out);
    return out;
}

std::vector<std::uint32_t> cumulativeViewshed(const Heightfield& dem,
                                              const std::vector<ObserverSpec>& observers,
                                              const ViewshedOptions& opt) {
    checkDem(dem);
    std::vector<std::uint32_t> counts(dem.count(), 0);
    ViewshedSolver solver;
    Viewshed v;
    for (const auto& ob : observers) {
        ViewshedOptions o = opt;
        o.observerHeight = ob.height;
        o.lowestVisible = false;
        solver.solve(dem, ob.cell, o, v);
        for (std::size_t c = 0; c < counts.size(); ++c) counts[c] += v.state[c] == CellState::Visible;
    }
    return counts;
}

}  // namespace vantage
