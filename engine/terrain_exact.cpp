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
#include "engine/terrain_exact_pyramid.h"
#include "engine/terrain_sweep.h"

#include "engine/parallel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <utility>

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

// The double quantities of one crossing (the inputs of the predicate): its fraction a/n of the way
// from the observer, its terrain height (linear between the two nodes; k/n the weight of z1), its
// distance and its curvature drop. One function for every walk, so that each walk gives every
// crossing the same doubles (the verdict at an exact tie depends on them).
struct CrossingValues {
    double frac, zc, d, curv;
};
inline CrossingValues crossingValues(long long num, long long k, float z0, float z1, double invN, double D,
                                     double ccOverD) {
    const double numd = double(num), kd = double(k);
    const double frac = numd * invN;
    const double zc = k == 0 ? double(z0) : double(z0) + (kd * invN) * (double(z1) - double(z0));
    const double d = frac * D;
    return {frac, zc, d, ccOverD * d * d};  // the crossing's curvature drop: an input of the predicate
}

// Whether the crossing's terrain lies strictly above the sight line from zo to the target
// altitude zt (rise = zt - zo), exactly: the height above the sight line in double decides unless
// it is within a bound far above its rounding error (a few units in the last place of the heights
// involved), then the exact predicate (top of the file).
inline bool crossingAbove(const CrossingValues& v, long long n, long long num, long long k, float z0, float z1,
                          double zo, double zt, double rise) {
    const double above = v.zc - v.curv - (zo + v.frac * rise);
    const double tol =
        1e-12 * (std::abs(double(z0)) + std::abs(double(z1)) + std::abs(v.curv) + std::abs(zo) + std::abs(zt));
    return above > tol || (above >= -tol && crossingAboveSign(double(n), double(num), double(k), double(z0),
                                                              double(z1), v.curv, zo, zt) > 0);
}

struct WalkResult {
    double maxSlope = -std::numeric_limits<double>::infinity();
    bool blocked = false;
    bool complete = true;  // false: stopped after maxCrossings crossings, neither blocked nor done
    long long crossings = 0;  // crossings visited
};

// Walks the crossings of the grid lines strictly between o and t, outward from the observer
// (vertical and horizontal lines merged by their fraction a/n, compared as integers), in R3:
// heights linear along the grid lines, nodata never blocks. Tracks the max crossing slope
// (double: magnitudes, the lowest visible altitude) and whether a crossing lies strictly above
// the sight line to the target altitude zt (exact). Stops at the first blocking crossing when
// stopWhenBlocked, or as soon as the max slope exceeds stopAbove.
template <bool kSlope>
WalkResult walkR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t, double ccOverD, double zt,
                  bool decide, bool stopWhenBlocked, double stopAbove,
                  long long maxCrossings = std::numeric_limits<long long>::max()) {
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
    for (long long visited = 0;; ++visited) {
        const bool haveA = a < nxl, haveB = b < nyl;
        if (!haveA && !haveB) break;
        if (visited == maxCrossings) {
            r.complete = false;
            break;
        }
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
        r.crossings = visited + 1;
        if (z0 != z0 || z1 != z1) continue;  // nodata never blocks
        const CrossingValues v = crossingValues(num, k, z0, z1, invN, D, ccOverD);
        if (decide && !r.blocked && crossingAbove(v, n, num, k, z0, z1, zo, zt, rise)) {
            r.blocked = true;
            if (stopWhenBlocked) break;
        }
        if constexpr (kSlope) {
            const double slope = (v.zc - v.curv - zo) / v.d;
            if (slope > r.maxSlope) r.maxSlope = slope;
            if (r.maxSlope > stopAbove) break;
        }
    }
    return r;
}


// Quotient and remainder of p / n (0 <= p < 2^52, n > 0), exactly, from the double quotient
// (p * (1/n) is within one of the true quotient: both operands are exact integers below 2^52 and
// two roundings move the product by less than 1) corrected by the remainder's sign.
inline std::pair<long long, long long> divide(long long p, long long n, double invN) {
    long long q = (long long)(double(p) * invN);
    long long r = p - q * n;
    if (r < 0) {
        --q;
        r += n;
    } else if (r >= n) {
        ++q;
        r -= n;
    }
    return {q, r};
}

// The ray from observer cell o to target t, for the pyramid walks: its crossing with the grid's
// column a (the vertical line a cells from o along x) and row b, found with walkR3's integer
// arithmetic and interpolated with its doubles. `column` and `row` return false at a crossing
// with nodata (it never blocks and has no slope), else what f(v, n, num, k, z0, z1) returns.
struct RayCrossings {
    const Heightfield& dem;
    glm::ivec2 o;
    long long nxl = 0, nyl = 0;
    int sx = 1, sy = 1;
    double D = 0.0, invNx = 0.0, invNy = 0.0, ccOverD = 0.0;

    RayCrossings(const Heightfield& f, glm::ivec2 obs, glm::ivec2 t, double ccOverDIn) : dem(f), o(obs), ccOverD(ccOverDIn) {
        const long long dx = t.x - o.x, dy = t.y - o.y;
        nxl = std::llabs(dx);
        nyl = std::llabs(dy);
        sx = dx > 0 ? 1 : -1;
        sy = dy > 0 ? 1 : -1;
        const double D2 =
            double(dx) * double(dx) * dem.cellX * dem.cellX + double(dy) * double(dy) * dem.cellY * dem.cellY;
        D = std::sqrt(D2);
        invNx = nxl > 0 ? 1.0 / double(nxl) : 0.0;
        invNy = nyl > 0 ? 1.0 / double(nyl) : 0.0;
    }
    template <class F>
    bool column(long long a, F&& f) const {
        const auto [qa, ra] = divide(a * nyl, nxl, invNx);
        long long y0, k;
        if (sy > 0 || ra == 0) {
            y0 = o.y + sy * qa;
            k = ra;
        } else {
            y0 = o.y - qa - 1;
            k = nxl - ra;
        }
        const int i = o.x + sx * int(a);
        const float z0 = dem.z[dem.index(i, int(y0))];
        const float z1 = k != 0 ? dem.z[dem.index(i, int(y0) + 1)] : 0.0f;
        if (z0 != z0 || z1 != z1) return false;  // nodata never blocks
        return f(crossingValues(a, k, z0, z1, invNx, D, ccOverD), nxl, a, k, z0, z1);
    }
    template <class F>
    bool row(long long b, F&& f) const {
        const auto [qb, rb] = divide(b * nxl, nyl, invNy);
        long long x0, k;
        if (sx > 0 || rb == 0) {
            x0 = o.x + sx * qb;
            k = rb;
        } else {
            x0 = o.x - qb - 1;
            k = nyl - rb;
        }
        const int j = o.y + sy * int(b);
        const float z0 = dem.z[dem.index(int(x0), j)];
        const float z1 = k != 0 ? dem.z[dem.index(int(x0) + 1, j)] : 0.0f;
        if (z0 != z0 || z1 != z1) return false;
        return f(crossingValues(b, k, z0, z1, invNy, D, ccOverD), nyl, b, k, z0, z1);
    }
};

// The verdict of target t by the pyramid walk (engine/terrain_exact_pyramid.h): true if visible.
// The crossings it decides exactly are R3's (walkR3's arithmetic: the same doubles).
bool visibleByPyramid(const Heightfield& dem, const terrain_exact::SlopePyramid& pyr, glm::ivec2 o, double zo,
                      glm::ivec2 t, double ccOverD, double zt, terrain_exact::WalkCount& count) {
    const RayCrossings ray(dem, o, t, ccOverD);
    const double rise = zt - zo;
    const double ts = rise / ray.D;
    const double thr = ts - 1e-12 * std::abs(ts);
    auto above = [&](const CrossingValues& v, long long n, long long num, long long k, float z0, float z1) {
        return crossingAbove(v, n, num, k, z0, z1, zo, zt, rise);
    };
    auto blocksV = [&](long long a) { return ray.column(a, above); };
    auto blocksH = [&](long long b) { return ray.row(b, above); };
    const terrain_exact::QuadrantPyramid& q = pyr.quad[terrain_exact::quadrantOf(t.x - o.x, t.y - o.y)];
    return !terrain_exact::pyramidBlocked(q, ray.nxl, ray.nyl, thr, blocksV, blocksH, count);
}

// R3's max crossing slope of target t (walkR3<true>'s double, bit for bit) by the pyramid walk as a
// branch and bound: m starts at m0, the max slope of some of the ray's crossings (walkR3<true> over
// the first ones outward: the same doubles), and each crossing decided exactly raises it; a
// block is skipped when its bound is below thr = max(guess, m - margin). margin exceeds the
// difference between a crossing's slope in double and the real slope the bound is for (a few
// units in the last place of (|z| + |c| + |zo|) / d, d >= one cell). Returns m and whether it is
// the max: when m >= guess + margin every skip used thr <= m - margin, so each skipped crossing's
// double slope is below m, and m is the max over all crossings (-inf when none counts).
// Otherwise every crossing's slope is below guess + margin (skipped ones below thr <= guess or
// <= m - margin; decided ones <= m < guess + margin), which the caller may use as a bound.
std::pair<double, bool> maxSlopeByPyramid(const Heightfield& dem, const terrain_exact::SlopePyramid& pyr,
                                          glm::ivec2 o, double zo, glm::ivec2 t, double ccOverD, double m0,
                                          double margin, double guess, terrain_exact::WalkCount& count) {
    const RayCrossings ray(dem, o, t, ccOverD);
    double m = m0, thr = std::max(guess, m0 - margin);
    auto take = [&](const CrossingValues& v, long long, long long, long long, float, float) {
        const double slope = (v.zc - v.curv - zo) / v.d;  // as walkR3<true>
        if (slope > m) {
            m = slope;
            thr = std::max(guess, m - margin);
        }
        return false;
    };
    auto slopeV = [&](long long a) { return ray.column(a, take); };
    auto slopeH = [&](long long b) { return ray.row(b, take); };
    const terrain_exact::QuadrantPyramid& q = pyr.quad[terrain_exact::quadrantOf(t.x - o.x, t.y - o.y)];
    terrain_exact::pyramidBlocked(q, ray.nxl, ray.nyl, thr, slopeV, slopeH, count);
    return {m, m >= guess + margin};
}

// Whether the pyramid pays for these targets: its build reads the rectangle from the observer to
// the farthest target of each quadrant (about 1 ns a node), a full walk costs about 5 ns a
// crossing (|dx| + |dy| - 2 of them), measured on N48W125. Few scattered targets (N48W125 oz 2:
// 960 left after their first crossings, over the whole raster) are cheaper walked.
bool pyramidPays(glm::ivec2 o, int nx, const std::vector<std::size_t>& targets) {
    long long umax[4] = {-1, -1, -1, -1}, tmax[4] = {-1, -1, -1, -1};
    double crossings = 0.0;
    for (std::size_t c : targets) {
        const int dx = int(c % std::size_t(nx)) - o.x, dy = int(c / std::size_t(nx)) - o.y;
        const int q = terrain_exact::quadrantOf(dx, dy);
        umax[q] = std::max<long long>(umax[q], std::abs(dx));
        tmax[q] = std::max<long long>(tmax[q], std::abs(dy));
        crossings += double(std::abs(dx) + std::abs(dy));
    }
    double area = 0.0;
    for (int q = 0; q < 4; ++q)
        if (umax[q] >= 0) area += double(umax[q] + 1) * double(tmax[q] + 1);
    return 5.0 * crossings > area;
}

// Builds the pyramids of the quadrants that hold targets, over the nodes their sight lines cross
// (the rectangle from the observer to the farthest target of each quadrant), on T threads.
void buildPyramid(const Heightfield& dem, glm::ivec2 o, double zo, double ccOverD,
                  const std::vector<std::size_t>& targets, int T, terrain_exact::SlopePyramid& pyr) {
    for (int qi = 0; qi < 4; ++qi) {
        pyr.quad[qi] = {};
        pyr.quad[qi].sx = (qi & 1) ? -1 : 1;
        pyr.quad[qi].sy = (qi & 2) ? -1 : 1;
    }
    const int nx = dem.nx;
    for (std::size_t c : targets) {
        const int dx = int(c % std::size_t(nx)) - o.x, dy = int(c / std::size_t(nx)) - o.y;
        terrain_exact::QuadrantPyramid& q = pyr.quad[terrain_exact::quadrantOf(dx, dy)];
        q.umax = std::max(q.umax, std::abs(dx));
        q.tmax = std::max(q.tmax, std::abs(dy));
    }
    struct Job {
        int q, bt;
    };
    std::vector<Job> jobs;
    for (int qi = 0; qi < 4; ++qi) {
        terrain_exact::QuadrantPyramid& q = pyr.quad[qi];
        if (q.umax < 0) continue;
        terrain_exact::sizeLevels(q);
        for (int bt = 0; bt < q.nbt[0]; ++bt) jobs.push_back({qi, bt});
    }
    std::atomic<std::size_t> next{0};
    parallel::runThreads(T, [&](int) {
        std::vector<float> rowMax;
        for (std::size_t k; (k = next.fetch_add(1)) < jobs.size();)
            terrain_exact::buildBaseRow(dem, o, zo, ccOverD, pyr.quad[jobs[k].q], jobs[k].bt, rowMax);
    });
    std::atomic<int> nextQ{0};
    parallel::runThreads(std::min(T, 4), [&](int) {
        for (int qi; (qi = nextQ.fetch_add(1)) < 4;)
            if (pyr.quad[qi].umax >= 0) terrain_exact::buildUpperLevels(pyr.quad[qi]);
    });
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

std::vector<std::uint8_t> terrain_exact::pyramidVisibility(const Heightfield& dem, glm::ivec2 o, double observerHeight,
                                                         double targetHeight, double curvatureCoefficient,
                                                         int threads, WalkCount* total) {
    const double zo = double(dem.z[dem.index(o.x, o.y)]) + observerHeight;
    const double ccOverD = curvatureCoefficient / terrain_sweep::kEarthDiameter;
    std::vector<std::size_t> targets;
    for (int j = 0; j < dem.ny; ++j)
        for (int i = 0; i < dem.nx; ++i)
            if (dem.valid(i, j) && glm::ivec2(i, j) != o) targets.push_back(dem.index(i, j));
    std::vector<std::uint8_t> vis(dem.count(), 2);
    vis[dem.index(o.x, o.y)] = 1;
    if (targets.empty()) return vis;
    const int T = parallel::resolveThreads(threads);
    SlopePyramid pyr;
    buildPyramid(dem, o, zo, ccOverD, targets, T, pyr);
    std::atomic<std::size_t> next{0};
    std::vector<WalkCount> counts(static_cast<std::size_t>(T));
    parallel::runThreads(T, [&](int tid) {
        WalkCount& count = counts[std::size_t(tid)];
        for (std::size_t k; (k = next.fetch_add(1)) < targets.size();) {
            const std::size_t c = targets[k];
            const glm::ivec2 t(int(c % std::size_t(dem.nx)), int(c / std::size_t(dem.nx)));
            const double dx = (t.x - o.x) * dem.cellX, dy = (t.y - o.y) * dem.cellY;
            const double zt = double(dem.z[c]) + targetHeight - ccOverD * (dx * dx + dy * dy);
            vis[c] = visibleByPyramid(dem, pyr, o, zo, t, ccOverD, zt, count) ? 1 : 0;
        }
    });
    if (total) {
        *total = {};
        for (const WalkCount& w : counts) {
            total->blocks += w.blocks;
            total->crossings += w.crossings;
        }
    }
    return vis;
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
    std::vector<std::vector<std::size_t>> later(static_cast<std::size_t>(T));
    std::vector<terrain_exact::WalkCount> counts(static_cast<std::size_t>(T));
    auto setState = [&](int tid, std::size_t c, bool vis) {
        const bool was = out.state[c] == CellState::Visible;
        if (vis != was) delta[std::size_t(tid)] += vis ? 1 : -1;
        out.state[c] = vis ? CellState::Visible : CellState::Invisible;
    };
    auto targetAltitude = [&](std::size_t c, glm::ivec2 t) {  // z_t less its curvature drop, as lineOfSightR3
        const double dx = (t.x - obs.x) * dem.cellX, dy = (t.y - obs.y) * dem.cellY;
        return double(dem.z[c]) + targetHeight - ccOverD * (dx * dx + dy * dy);
    };
    // Cells taken in chunks from a shared counter: walk lengths differ from cell to cell.
    constexpr std::size_t kChunk = 256;
    // Visibility alone, three ways, all exact: a ray of at most kShortRay crossings is walked
    // outward in full (walkR3). A longer one the sweep found hidden is walked outward for
    // kFirstCrossings crossings first (the blockers of hidden cells are mostly next to the
    // observer: N48W125 oz 2, 99 % within 5). The rest (long rays the sweep found visible, whose
    // R3 walk would run to the observer, and hidden ones not decided early) take the pyramid walk
    // from the target (engine/terrain_exact_pyramid.h, where the proof is), the pyramid built
    // once over their rectangles only, after the first pass, when it pays (pyramidPays; else
    // they are walked in full). With the altitude, long rays take the pyramid's branch and bound
    // for their max slope (maxSlopeByPyramid) after their first crossings outward.
    constexpr long long kFirstCrossings = 6;
    constexpr long long kShortRay = 48;
    // With the altitude the pyramid is needed in the first pass (over all the re-checked cells).
    terrain_exact::SlopePyramid pyr;
    const bool pyrAlt = wantAlt && pyramidPays(obs, nx, uncertain);
    if (pyrAlt) buildPyramid(dem, obs, zo, ccOverD, uncertain, T, pyr);
    std::atomic<std::size_t> next{0};
    parallel::runThreads(T, [&](int tid) {
        for (std::size_t k0; (k0 = next.fetch_add(kChunk)) < uncertain.size();) {
            const std::size_t k1 = std::min(uncertain.size(), k0 + kChunk);
            for (std::size_t k = k0; k < k1; ++k) {
                const std::size_t c = uncertain[k];
                const glm::ivec2 t(int(c % nx), int(c / nx));
                const double zt = targetAltitude(c, t);
                if (!wantAlt) {
                    // A short ray is walked whole: its crossings cost less than the pyramid's
                    // blocks. A longer one that the sweep found visible is likely visible: its
                    // walk would not stop early, so it goes to the pyramid at once.
                    const long long crossings = std::llabs(t.x - obs.x) + std::llabs(t.y - obs.y);
                    if (crossings <= kShortRay) {
                        const WalkResult w = walkR3<false>(dem, obs, zo, t, ccOverD, zt, true, true, inf);
                        setState(tid, c, !w.blocked);
                        continue;
                    }
                    if (out.state[c] == CellState::Visible) {
                        later[std::size_t(tid)].push_back(c);
                        continue;
                    }
                    const WalkResult w =
                        walkR3<false>(dem, obs, zo, t, ccOverD, zt, true, true, inf, kFirstCrossings);
                    if (w.complete) setState(tid, c, !w.blocked);
                    else later[std::size_t(tid)].push_back(c);
                    continue;
                }
                // Every crossing walked: the max slope, the altitudes exact on every re-checked
                // cell. (The shadow altitude alone does not ask for the full walk: its user, the
                // terrain contours, walks the cells next to its lines itself, far fewer.)
                const double dx = (t.x - obs.x) * dem.cellX, dy = (t.y - obs.y) * dem.cellY;
                const double d2 = dx * dx + dy * dy, d = std::sqrt(d2);
                const double curv = ccOverD * d2;
                const double zc = dem.z[c];
                const double targetSlope = (zt - zo) / d;
                const double margin =
                    1e-12 * ((maxAbsZ + std::abs(curv) + std::abs(zo) + std::abs(targetHeight)) / cellMin + std::abs(targetSlope));
                // The max slope: a short ray walked whole; a long one walked outward for its
                // first crossings (steep ground near the observer gives a high m at once), the
                // rest by the pyramid's branch and bound (maxSlopeByPyramid): the same double.
                // The guess is the sweep's swept slope (from its altitude, or the ground's slope
                // where its altitude is the ground), less 1e-5 (1 + |S|): a near guess lets the
                // bound skip all but the crossings near the max. If the max is below it, the
                // bound still settles a cell whose max is then clearly below both its ground's
                // and its target's slope (altitude the ground, visible); else the full walk.
                const long long crossings = std::llabs(t.x - obs.x) + std::llabs(t.y - obs.y);
                double s = -inf;
                bool known = true;
                if (crossings <= kShortRay || !pyrAlt) {
                    s = walkR3<true>(dem, obs, zo, t, ccOverD, zt, false, false, inf).maxSlope;
                } else {
                    const WalkResult w = walkR3<true>(dem, obs, zo, t, ccOverD, zt, false, false, inf, kFirstCrossings);
                    if (w.complete) {
                        s = w.maxSlope;
                    } else {
                        const double groundSlope = (zc - curv - zo) / d;
                        const double altSweep = double(out.lowestVisible[c]);
                        double guess = altSweep > zc ? (altSweep - curv - zo) / d : groundSlope;
                        guess -= 1e-5 * (1.0 + std::abs(guess));
                        const auto [m, exactMax] = maxSlopeByPyramid(dem, pyr, obs, zo, t, ccOverD, w.maxSlope, margin,
                                                                     guess, counts[std::size_t(tid)]);
                        if (exactMax) {
                            s = m;
                        } else if (!wantShadow && guess + 2 * margin <= groundSlope &&
                                   guess + 2 * margin <= targetSlope) {
                            known = false;  // max < guess + margin: altitude the ground, visible
                        } else {
                            s = walkR3<true>(dem, obs, zo, t, ccOverD, zt, false, false, inf).maxSlope;
                        }
                    }
                }
                if (!known) {
                    setState(tid, c, true);
                    out.lowestVisible[c] = float(zc);
                    continue;
                }
                bool vis;
                if (!std::isfinite(s) || s < targetSlope - margin) vis = true;
                else if (s > targetSlope + margin) vis = false;
                else vis = !walkR3<false>(dem, obs, zo, t, ccOverD, zt, true, true, inf).blocked;
                setState(tid, c, vis);
                out.lowestVisible[c] = std::isfinite(s) ? float(std::max(zc, zo + s * d + curv)) : float(zc);
                if (wantShadow)
                    out.shadowAltitude[c] = std::isfinite(s) ? float(zo + s * d + curv)
                                                             : -std::numeric_limits<float>::infinity();
            }
        }
    });
    std::vector<std::size_t> rest;
    for (auto& l : later) rest.insert(rest.end(), l.begin(), l.end());
    if (!rest.empty()) {
        const bool usePyr = pyramidPays(obs, nx, rest);
        if (usePyr) buildPyramid(dem, obs, zo, ccOverD, rest, T, pyr);
        next = 0;
        parallel::runThreads(T, [&](int tid) {
            for (std::size_t k0; (k0 = next.fetch_add(kChunk)) < rest.size();) {
                const std::size_t k1 = std::min(rest.size(), k0 + kChunk);
                for (std::size_t k = k0; k < k1; ++k) {
                    const std::size_t c = rest[k];
                    const glm::ivec2 t(int(c % nx), int(c / nx));
                    const double zt = targetAltitude(c, t);
                    setState(tid, c,
                             usePyr ? visibleByPyramid(dem, pyr, obs, zo, t, ccOverD, zt, counts[std::size_t(tid)])
                                    : !walkR3<false>(dem, obs, zo, t, ccOverD, zt, true, true, inf).blocked);
                }
            }
        });
    }
    long long sum = 0;
    for (long long dlt : delta) sum += dlt;
    return sum;
}

}  // namespace vantage
