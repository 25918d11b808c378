// The exact R3 line of sight (engine/terrain.h: the reference model) and the exact method's
// re-check of the cells the sweep's bracket leaves uncertain.
//
// Ties. The rule is that terrain strictly above the sight line blocks. A crossing of the vertical
// grid line a cells from the observer (of n = |t.x - o.x| to the target) lies at the fraction
// a/n of the way, at the row offset a |dy| / n, i.e. between rows y0 and y0 + 1 at the weight
// k/n (k an integer remainder): the crossing's height is ((n - k) z0 + k z1) / n and the sight
// line's there is zo + (a/n)(zt - zo). Multiplied by n the comparison is
//     P = (n - k) z0 + k z1 - n c - n zo - a zt + a zo > 0
// (c the curvature drop at the crossing, zt the target's altitude less its own drop): a sum of
// six products of an integer and a double. On integer-height DEMs many sight lines touch a
// crossing exactly (P = 0), where the old slope comparison in double let rounding decide. First
// the height of the terrain above the sight line, P / n, is computed in double (a handful of
// operations, error below 10 u (|z0| + |z1| + |c| + |zo| + |zt|)) and decides when it is outside
// 1e-12 times that sum; otherwise P is evaluated in double with an error bound (recursive summation: |error| <= 6 u sum |terms|,
// u = 2^-53; the bound used is 1e-15 sum |terms|); only when |P| is inside the bound is its sign
// taken exactly, from the products split by fma (TwoProduct) and summed as a floating-point
// expansion (Shewchuk's Grow-Expansion: the sign of a non-overlapping expansion is the sign of
// its largest component). The doubles zo, zt and c are the inputs the predicate is exact for:
// with no curvature (c = 0) and float heights plus a height offset they are the data itself.
// Crossings are located with integer arithmetic (no floor of a rounded fraction).
#include "engine/terrain.h"
#include "engine/terrain_sweep.h"

#include "engine/parallel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace vantage {

namespace {

// Exact sign of sum_i a[i] * b[i] for finite doubles (no overflow or underflow assumed).
int exactSignOfProducts(const double (&a)[6], const double (&b)[6]) {
    double e[12];  // non-overlapping expansion, increasing magnitude, zeros removed
    int m = 0;
    auto grow = [&](double x) {
        double q = x;
        int k = 0;
        for (int i = 0; i < m; ++i) {
            const double s = q + e[i];
            const double bv = s - q;
            const double h = (q - (s - bv)) + (e[i] - bv);  // TwoSum(q, e[i]) = (s, h)
            if (h != 0.0) e[k++] = h;
            q = s;
        }
        if (q != 0.0) e[k++] = q;
        m = k;
    };
    for (int i = 0; i < 6; ++i) {
        // The rounded product must stay a rounded product: the barrier keeps the compiler from
        // contracting it into the additions below (an fma there would break TwoSum's exactness;
        // GNU mode contracts by default).
        double p = a[i] * b[i];
        asm volatile("" : "+m"(p));
        const double err = std::fma(a[i], b[i], -p);  // TwoProduct: a b = p + err exactly
        grow(p);
        grow(err);
    }
    if (m == 0) return 0;
    return e[m - 1] > 0 ? 1 : -1;
}

// The sign of P (see the top of the file), filtered.
int crossingAboveSign(double n, double a, double k, double z0, double z1, double c, double zo, double zt) {
    const double ca[6] = {n - k, k, -n, -n, -a, a};
    const double cb[6] = {z0, k != 0.0 ? z1 : 0.0, c, zo, zt, zo};
    double v = 0.0, mag = 0.0;
    for (int i = 0; i < 6; ++i) {
        const double p = ca[i] * cb[i];
        v += p;
        mag += std::abs(p);
    }
    const double bound = 1e-15 * mag;
    if (v > bound) return 1;
    if (v < -bound) return -1;
    return exactSignOfProducts(ca, cb);
}

struct WalkResult {
    double maxSlope = -std::numeric_limits<double>::infinity();
    bool blocked = false;
};

// Walks the crossings of the grid lines strictly between o and t, outward from the observer
// (vertical and horizontal lines merged by their fraction a/n, compared as integers), in R3:
// heights linear along the grid lines, nodata never blocks. Tracks the max crossing slope
// (double: magnitudes, the lowest visible altitude) and whether a crossing lies strictly above
// the sight line to the target altitude zt (exact). Stops at the first blocking crossing when
// stopWhenBlocked, or as soon as the max slope exceeds stopAbove.
template <bool kSlope>
WalkResult walkR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t, double ccOverD, double zt,
                  bool decide, bool stopWhenBlocked, double stopAbove) {
    WalkResult r;
    const long long dx = t.x - o.x, dy = t.y - o.y;
    const long long nxl = std::llabs(dx), nyl = std::llabs(dy);
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double D2 = double(dx) * double(dx) * dem.cellX * dem.cellX + double(dy) * double(dy) * dem.cellY * dem.cellY;
    const double D = std::sqrt(D2);
    const double invNx = nxl > 0 ? 1.0 / double(nxl) : 0.0, invNy = nyl > 0 ? 1.0 / double(nyl) : 0.0;
    const double rise = zt - zo;
    // Vertical line a (a = 1 .. nxl - 1): x = o.x + sx a, row offset a nyl / nxl = qa + ra / nxl.
    // Horizontal line b (b = 1 .. nyl - 1): y = o.y + sy b, column offset b nxl / nyl = qb + rb / nyl.
    long long a = 1, b = 1;
    long long qa = nxl > 0 ? nyl / nxl : 0, ra = nxl > 0 ? nyl % nxl : 0;
    long long qb = nyl > 0 ? nxl / nyl : 0, rb = nyl > 0 ? nxl % nyl : 0;
    const long long stepQa = qa, stepRa = ra, stepQb = qb, stepRb = rb;
    while (true) {
        const bool haveA = a < nxl, haveB = b < nyl;
        if (!haveA && !haveB) break;
        // Fraction a/nxl vs b/nyl: vertical first on a tie (both lines through one node).
        const bool vertical = haveA && (!haveB || a * nyl <= b * nxl);
        long long n, num, k;
        double invN;
        float z0, z1 = 0.0f;
        if (vertical) {
            n = nxl;
            invN = invNx;
            num = a;
            // Row: o.y + sy (qa + ra/nxl); the lower row of the pair and the weight k/n of the upper.
            long long y0;
            if (sy > 0 || ra == 0) {
                y0 = o.y + sy * qa;
                k = ra;
            } else {
                y0 = o.y - qa - 1;
                k = nxl - ra;
            }
            const int i = o.x + sx * int(a);
            z0 = dem.z[dem.index(i, int(y0))];
            if (k != 0) z1 = dem.z[dem.index(i, int(y0) + 1)];
            ++a;
            qa += stepQa;
            ra += stepRa;
            if (ra >= nxl) {
                ra -= nxl;
                ++qa;
            }
        } else {
            n = nyl;
            invN = invNy;
            num = b;
            long long x0;
            if (sx > 0 || rb == 0) {
                x0 = o.x + sx * qb;
                k = rb;
            } else {
                x0 = o.x - qb - 1;
                k = nyl - rb;
            }
            const int j = o.y + sy * int(b);
            z0 = dem.z[dem.index(int(x0), j)];
            if (k != 0) z1 = dem.z[dem.index(int(x0) + 1, j)];
            ++b;
            qb += stepQb;
            rb += stepRb;
            if (rb >= nyl) {
                rb -= nyl;
                ++qb;
            }
        }
        if (z0 != z0 || z1 != z1) continue;  // nodata never blocks
        const double numd = double(num), kd = double(k);
        const double frac = numd * invN;
        const double zc = k == 0 ? double(z0) : double(z0) + (kd * invN) * (double(z1) - double(z0));
        const double d = frac * D;
        const double curv = ccOverD * d * d;  // the crossing's curvature drop: an input of the predicate
        if (decide && !r.blocked) {
            // The terrain's height above the sight line, in double: decided here unless it is
            // within a bound far above its rounding error (a few units in the last place of the
            // heights involved), then by the exact predicate.
            const double above = zc - curv - (zo + frac * rise);
            const double tol =
                1e-12 * (std::abs(double(z0)) + std::abs(double(z1)) + std::abs(curv) + std::abs(zo) + std::abs(zt));
            const bool blocks = above > tol ||
                                (above >= -tol && crossingAboveSign(double(n), numd, kd, double(z0), double(z1), curv,
                                                                    zo, zt) > 0);
            if (blocks) {
                r.blocked = true;
                if (stopWhenBlocked) break;
            }
        }
        if constexpr (kSlope) {
            const double slope = (zc - curv - zo) / d;
            if (slope > r.maxSlope) r.maxSlope = slope;
            if (r.maxSlope > stopAbove) break;
        }
    }
    return r;
}

}  // namespace

// Max slope (z(c) - c(d) - z_o)/d over crossings c of grid lines strictly between observer and
// target, in double precision; -inf when there is none. Crossings are visited outward from the
// observer (vertical and horizontal lines merged by distance, where the steepest ones usually
// are); the walk stops early, returning a slope > stopAbove, as soon as one exceeds stopAbove.
double terrain_sweep::maxCrossingSlopeR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t,
                                         double ccOverD, double stopAbove) {
    return walkR3<true>(dem, o, zo, t, ccOverD, 0.0, false, false, stopAbove).maxSlope;
}

bool lineOfSightR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t,
                   double targetHeight, double curvatureCoefficient) {
    if (t == o) return true;
    const double ccOverD = curvatureCoefficient / terrain_sweep::kEarthDiameter;
    const double dx = (t.x - o.x) * dem.cellX, dy = (t.y - o.y) * dem.cellY;
    const double D2 = dx * dx + dy * dy;
    const double target = double(dem.z[dem.index(t.x, t.y)]) + targetHeight - ccOverD * D2;
    // Hidden iff some crossing's terrain rises strictly above the sight line (exact).
    return !walkR3<false>(dem, o, zo, t, ccOverD, target, true, true, std::numeric_limits<double>::infinity()).blocked;
}

long long terrain_sweep::recheckR3(const Heightfield& dem, glm::ivec2 obs, double zo, double ccOverD,
                                   double targetHeight, const std::vector<std::size_t>& uncertain, int T,
                                   Viewshed& out) {
    const int nx = dem.nx;
    const bool wantAlt = !out.lowestVisible.empty();
    const bool wantShadow = !out.shadowAltitude.empty();
    const double inf = std::numeric_limits<double>::infinity();
    // With the altitude wanted every re-checked cell is walked through all its crossings for the
    // max slope S (the exact heights; most cells re-checked are hidden ones whose verdict is not
    // in doubt). The verdict then comes from S itself: blocked iff some crossing's terrain is
    // above the sight line, i.e. iff S > (z_t - c - z_o) / D (a crossing at distance d is above
    // iff its slope exceeds the target's: d = (a/n) D). That comparison in double is trusted
    // when the two differ by more than a bound on the slopes' rounding (a few units in the last
    // place of |z| + |c| + |z_o| over the shortest crossing distance, one cell; the bound is
    // 1e-12 of it, far above); otherwise the walk is repeated with the exact tie predicate.
    double maxAbsZ = 0.0;
    if (wantAlt)
        for (float z : dem.z)
            if (z == z) maxAbsZ = std::max(maxAbsZ, double(std::abs(z)));
    const double cellMin = std::min(dem.cellX, dem.cellY);
    std::vector<long long> delta(T, 0);
    // Cells taken in chunks from a shared counter: walk lengths differ from cell to cell.
    constexpr std::size_t kChunk = 256;
    std::atomic<std::size_t> next{0};
    parallel::runThreads(T, [&](int tid) {
        for (std::size_t k0; (k0 = next.fetch_add(kChunk)) < uncertain.size();) {
            const std::size_t k1 = std::min(uncertain.size(), k0 + kChunk);
            for (std::size_t k = k0; k < k1; ++k) {
                std::size_t c = uncertain[k];
                glm::ivec2 t(int(c % nx), int(c / nx));
                double dx = (t.x - obs.x) * dem.cellX, dy = (t.y - obs.y) * dem.cellY;
                double d2 = dx * dx + dy * dy, d = std::sqrt(d2);
                double curv = ccOverD * d2;
                double zc = dem.z[c];
                const double zt = zc + targetHeight - curv;
                bool vis;
                double s = -inf;
                if (wantAlt) {
                    // Every crossing walked: the max slope, the altitudes exact on every
                    // re-checked cell. (The shadow altitude alone does not ask for the full
                    // walk: its user, the terrain contours, walks the cells next to its lines
                    // itself, far fewer.)
                    s = walkR3<true>(dem, obs, zo, t, ccOverD, zt, false, false, inf).maxSlope;
                    const double targetSlope = (zt - zo) / d;
                    const double curvMax = ccOverD * d2;
                    const double margin =
                        1e-12 * ((maxAbsZ + curvMax + std::abs(zo) + std::abs(targetHeight)) / cellMin + std::abs(targetSlope));
                    if (!std::isfinite(s) || s < targetSlope - margin) vis = true;
                    else if (s > targetSlope + margin) vis = false;
                    else vis = !walkR3<false>(dem, obs, zo, t, ccOverD, zt, true, true, inf).blocked;
                } else {
                    // Visibility alone: stop at the first crossing above the sight line.
                    vis = !walkR3<false>(dem, obs, zo, t, ccOverD, zt, true, true, inf).blocked;
                }
                bool was = out.state[c] == CellState::Visible;
                if (vis != was) delta[tid] += vis ? 1 : -1;
                out.state[c] = vis ? CellState::Visible : CellState::Invisible;
                if (wantAlt)
                    out.lowestVisible[c] = std::isfinite(s) ? float(std::max(zc, zo + s * d + curv)) : float(zc);
                if (wantShadow && wantAlt)
                    out.shadowAltitude[c] = std::isfinite(s) ? float(zo + s * d + curv)
                                                             : -std::numeric_limits<float>::infinity();
            }
        }
    });
    long long sum = 0;
    for (long long dlt : delta) sum += dlt;
    return sum;
}

}  // namespace vantage
