// The exact method's certificate of visibility (engine/terrain_exact.cpp): a max pyramid of
// rigorous upper bounds on the crossing slopes of R3 (engine/terrain.h), and the walk of one sight
// line through it, from the target back to the observer, that skips every block whose bound is
// below the target's slope and decides the crossings of the other blocks exactly. Internal to the
// engine.
//
// Why it is exact. Quadrant (sx, sy) of the observer o has local node coordinates (u, t) >= 0,
// node (u, t) the raster cell (o.x + sx u, o.y + sy t). A block of level l is the closed square
// [bu B, (bu + 1) B] x [bt B, (bt + 1) B] of node coordinates, B = 2^(l+1), clipped to the nodes
// the quadrant needs ([0, umax] x [0, tmax]). Claims, for a target (ux, uy) of the quadrant:
//  (1) Every crossing c of R3 that lies in a block Q is interpolated from nodes of Q: c = (i, y)
//      on a vertical line, i integer and y in Q's rows [Y0, Y1], is interpolated from (i, floor y)
//      and (i, floor y + 1), both in rows [Y0, Y1] (floor y + 1 <= Y1 when y < Y1; y = Y1 is a
//      node, weight 0), and i is in Q's columns; likewise for horizontal lines. So
//      z(c) <= Zmax(Q), the largest valid height of Q's nodes (nodata nodes make a crossing
//      that never blocks, R3's rule, so they are left out; no valid node: nothing in Q blocks).
//  (2) Its distance d from the observer is in [d1, d2], the distances of Q's nearest and farthest
//      corners (distance grows with u and t in the quadrant), and d >= min(cellX, cellY) (the
//      first vertical line is a cell width away, the first horizontal one a cell height).
//  (3) The crossing blocks iff (z(c) - C - zo) / d > (zt - zo) / D =: ts (the predicate at the
//      top of engine/terrain_exact.cpp divided by a D / n > 0; C the curvature drop in double,
//      C >= k d^2 (1 - 1e-14) for the coefficient k = cc / D_earth >= 0, <= for k < 0). So no
//      crossing in Q blocks when g(d) = (Zmax - zo) / d - k d is below ts on all of [d1, d2].
//      The max of g there: for A = Zmax - zo >= 0 and k >= 0, g decreases: g(d1). For A < 0 and
//      k > 0, g is concave with its peak -2 sqrt(-A k) at d* = sqrt(-A / k): the peak when d* is
//      in [d1, d2], else an endpoint. For k < 0 (a negative coefficient) g is convex or monotone:
//      an endpoint. So max(g(d1), g(d2), the peak where d* may lie in the range) bounds every
//      crossing of Q. It is computed in float (vectorised, once per solve) and then raised by
//      4e-6 ((|Zmax| + |zo|) / d1 + |k| d2), which exceeds the rounding of the dozen float
//      operations involved (each 2^-24 relative to those magnitudes; zo and k rounded to float
//      too, k downward so that -k d only grows), and the test "d* in range" is widened by 1e-5.
//  (4) A parent block is the union of its four children's closed squares (clipped), so the max
//      of the children's bounds bounds the parent's crossings; likewise the max of level 0 over
//      blocks (bu', bt') <= (bu, bt) bounds every crossing in [0, 2 bu + 2] x [0, 2 bt + 2].
// The walk keeps a point p of the ray (the target, then block exits), p = s (ux, uy) with s a
// ratio of integers, and a block containing p and the part of the ray just before p (toward the
// observer). A block is skipped when its bound is below ts (minus 1e-12 |ts|, more than the
// rounding of ts): by (1)-(3) none of its crossings blocks. The walk ends, visible, when the
// prefix bound (4) of the rectangle from the observer to the block's far corner is below ts:
// the part of the ray not yet handled lies in that rectangle (the ray runs from (0, 0) to p, and
// p is in the block). A block whose bound is not below ts is, at level > 0, replaced by its
// child containing p (midlines compared in integers); at level 0 it has its
// crossings (on lines u = a, t = b inside it, found by integer comparisons) decided one by one by
// the exact predicate. After a block the walk moves to p' = where the ray leaves it toward the
// observer (through the face u = U0 when U0 uy > T0 ux, the face t = T0 when less, the corner
// when equal: integer products) and to the neighbouring block there; it ends after the block
// that contains the observer (U0 = T0 = 0). The parts of the ray handled cover it from the
// target to the observer, so every crossing is either decided exactly or in a block proven not
// to block: the verdict is R3's. (Crossings decided twice, on a block's boundary, are harmless.)
#pragma once

#include "engine/heightfield.h"
#include "engine/scratch_buffer.h"

#include <glm/glm.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace vantage::terrain_exact {

// One quadrant's pyramid of bounds.
struct QuadrantPyramid {
    int sx = 1, sy = 1;
    int umax = -1, tmax = -1;           // node coordinates covered; -1: not built (no target here)
    std::vector<int> nbu, nbt;          // blocks per level
    std::vector<SweepVector<float>> g;  // bounds per level, row-major (bt nbu + bu)
    // prefix[bt nbu0 + bu]: the max of level 0 over blocks (bu', bt') <= (bu, bt), which bounds
    // every crossing in the rectangle [0, 2 bu + 2] x [0, 2 bt + 2] from the observer (claim (4)).
    SweepVector<float> prefix;

    // For the walk: level l's bounds and row length without the vectors' indirections.
    static constexpr int kMaxLevels = 40;
    const float* level[kMaxLevels] = {};
    std::ptrdiff_t rowLength[kMaxLevels] = {};

    int levels() const { return int(g.size()); }
    float at(int l, long long bu, long long bt) const { return level[l][bt * rowLength[l] + bu]; }
    // Bound on every crossing between the observer and block (l, bu, bt)'s far corner.
    float before(int l, long long bu, long long bt) const {
        const long long u = std::min<long long>(((bu + 1) << l) - 1, rowLength[0] - 1);
        const long long t = std::min<long long>(((bt + 1) << l) - 1, nbt[0] - 1);
        return prefix[std::size_t(t * rowLength[0] + u)];
    }
};

struct SlopePyramid {
    QuadrantPyramid quad[4];  // index: (sx < 0) + 2 (sy < 0)
};

// Quadrant of a target offset (dx, dy): the axes go to the + side.
inline int quadrantOf(int dx, int dy) { return (dx < 0 ? 1 : 0) + (dy < 0 ? 2 : 0); }

// Builds level 0 (blocks of 2 x 2 cells, 3 x 3 nodes) of block row bt of quadrant q, and nothing
// else: rows of a quadrant are independent (the threads split them).
inline void buildBaseRow(const Heightfield& dem, glm::ivec2 o, double zo, double ccOverD, QuadrantPyramid& q, int bt,
                         std::vector<float>& rowMax) {
    const int umax = q.umax, tmax = q.tmax;
    const int t0 = 2 * bt, t1 = std::min(t0 + 2, tmax);
    const float ninf = -std::numeric_limits<float>::infinity();
    rowMax.assign(std::size_t(umax) + 1, ninf);
    for (int t = t0; t <= t1; ++t) {
        const float* zr = dem.z.data() + std::size_t(o.y + q.sy * t) * std::size_t(dem.nx) + std::size_t(o.x);
        float* rm = rowMax.data();
        if (q.sx > 0)
            for (int u = 0; u <= umax; ++u) rm[u] = zr[u] > rm[u] ? zr[u] : rm[u];  // NaN (nodata) left out
        else
            for (int u = 0; u <= umax; ++u) rm[u] = zr[-u] > rm[u] ? zr[-u] : rm[u];
    }
    const int nb = q.nbu[0];
    // Padded to 2 nb + 3 entries (-inf: no node) so that the block maxima below read without
    // branches and the bound loop vectorises.
    rowMax.resize(std::size_t(2 * nb + 3), ninf);
    for (std::size_t u = std::size_t(umax) + 1; u < rowMax.size(); ++u) rowMax[u] = ninf;
    float* out = q.g[0].data() + std::size_t(bt) * std::size_t(nb);
    const float* rm = rowMax.data();
    for (int bu = 0; bu < nb; ++bu) {
        const float a = rm[2 * bu], b = rm[2 * bu + 1], c = rm[2 * bu + 2];
        const float m = a > b ? a : b;
        out[bu] = m > c ? m : c;
    }
    const float fzo = float(zo);
    float fk = float(ccOverD);
    if (double(fk) > ccOverD) fk = std::nextafter(fk, ninf);  // k rounded down: -k d only grows
    const float cx = float(dem.cellX), cy = float(dem.cellY);
    const float dmin = float(std::min(dem.cellX, dem.cellY)) * (1.0f - 1e-6f);
    const float dy1 = float(t0) * cy, dy2 = float(t1) * cy;
    const float dy1s = dy1 * dy1, dy2s = dy2 * dy2;
    const float absk = std::abs(fk), afzo = std::abs(fzo);
    const float fumax = float(umax);
    for (int bu = 0; bu < nb; ++bu) {
        const float zm = out[bu];
        const float u0 = float(2 * bu), u1 = std::min(u0 + 2.0f, fumax);
        const float dx1 = u0 * cx, dx2 = u1 * cx;
        const float d1 = std::max(std::sqrt(dx1 * dx1 + dy1s), dmin), d2 = std::sqrt(dx2 * dx2 + dy2s);
        const float i1 = 1.0f / d1, i2 = 1.0f / d2;
        const float A = zm - fzo;
        const float g1 = A * i1 - fk * d1, g2 = A * i2 - fk * d2;
        const float negA = -A;
        const bool inside = fk > 0.0f && negA >= fk * d1 * d1 * (1.0f - 1e-5f) && negA <= fk * d2 * d2 * (1.0f + 1e-5f);
        const float peak = -2.0f * std::sqrt(std::max(negA, 0.0f) * fk);
        float G = g1 > g2 ? g1 : g2;
        G = inside && peak > G ? peak : G;
        G += 4e-6f * ((std::abs(zm) + afzo) * i1 + absk * d2);
        out[bu] = zm == ninf ? ninf : G;
    }
}

// Levels 1.. of quadrant q from level 0, and the prefix maxima (claim (4)).
inline void buildUpperLevels(QuadrantPyramid& q) {
    {
        const int nbu = q.nbu[0], nbt = q.nbt[0];
        q.prefix.resize(q.g[0].size());
        const float* c = q.g[0].data();
        float* p = q.prefix.data();
        for (int bt = 0; bt < nbt; ++bt) {
            float run = -std::numeric_limits<float>::infinity();
            for (int bu = 0; bu < nbu; ++bu) {
                const std::size_t i = std::size_t(bt) * std::size_t(nbu) + std::size_t(bu);
                run = c[i] > run ? c[i] : run;
                const float below = bt > 0 ? p[i - std::size_t(nbu)] : -std::numeric_limits<float>::infinity();
                p[i] = run > below ? run : below;
            }
        }
    }
    for (int l = 1; l < q.levels(); ++l) {
        const int nbu = q.nbu[l], nbt = q.nbt[l], cbu = q.nbu[l - 1], cbt = q.nbt[l - 1];
        const float* c = q.g[l - 1].data();
        float* p = q.g[l].data();
        for (int bt = 0; bt < nbt; ++bt)
            for (int bu = 0; bu < nbu; ++bu) {
                float m = -std::numeric_limits<float>::infinity();
                for (int j = 2 * bt; j <= std::min(2 * bt + 1, cbt - 1); ++j)
                    for (int i = 2 * bu; i <= std::min(2 * bu + 1, cbu - 1); ++i) {
                        const float v = c[std::size_t(j) * std::size_t(cbu) + std::size_t(i)];
                        m = v > m ? v : m;
                    }
                p[std::size_t(bt) * std::size_t(nbu) + std::size_t(bu)] = m;
            }
    }
}

// Sizes the levels of q for nodes [0, umax] x [0, tmax] (blocks of 2^(l+1) cells: ceil(umax /
// 2^(l+1)) of them, at least 1, down to one block).
inline void sizeLevels(QuadrantPyramid& q) {
    q.nbu.clear();
    q.nbt.clear();
    q.g.clear();
    for (int l = 0;; ++l) {
        const int B = 2 << l;
        const int nu = std::max(1, (q.umax + B - 1) / B), nt = std::max(1, (q.tmax + B - 1) / B);
        q.nbu.push_back(nu);
        q.nbt.push_back(nt);
        q.g.emplace_back(std::size_t(nu) * std::size_t(nt));
        if (nu == 1 && nt == 1) break;
    }
    for (int l = 0; l < q.levels(); ++l) {
        q.level[l] = q.g[std::size_t(l)].data();
        q.rowLength[l] = q.nbu[std::size_t(l)];
    }
}

// Walk counters (for the report of engine/terrain_exact.cpp's re-check).
struct WalkCount {
    long long blocks = 0;     // pyramid blocks visited
    long long crossings = 0;  // crossings decided exactly
};

// The walk of the sight line to target (ux, uy) of quadrant q (see the top of the file): true
// when a crossing blocks. thr: the target's slope less its rounding bound; blocks whose bound is
// below it are skipped. blocksV(a) / blocksH(b): the exact verdict of the crossing of vertical
// line u = a (1 <= a < ux) / horizontal line t = b (1 <= b < uy). thr is read at every block, so
// the callbacks may raise it (the max-slope walk of engine/terrain_exact.cpp does, returning
// false always).
template <class FV, class FH>
bool pyramidBlocked(const QuadrantPyramid& q, long long ux, long long uy, const double& thr, FV&& blocksV,
                    FH&& blocksH, WalkCount& count) {
    const int L = q.levels();
    int l = 0;
    long long bu = ux > 0 ? (ux - 1) >> 1 : 0, bt = uy > 0 ? (uy - 1) >> 1 : 0;
    long long num = 1, den = 1;  // p = (num / den) (ux, uy)
    bool refined = false;
    long long blocks = 0, crossings = 0;
    auto done = [&](bool blocked) {
        count.blocks += blocks;
        count.crossings += crossings;
        return blocked;
    };
    while (true) {
        if (!refined)  // coarser while the parent (it contains this block) is proven clear
            while (l + 1 < L && double(q.at(l + 1, bu >> 1, bt >> 1)) < thr) {
                ++l;
                bu >>= 1;
                bt >>= 1;
                ++blocks;
            }
        refined = false;
        ++blocks;
        // Everything left lies between the observer and this block's far corner.
        if (double(q.before(l, bu, bt)) < thr) return done(false);
        if (!(double(q.at(l, bu, bt)) < thr)) {
            if (l > 0) {  // the child holding p and the ray just before it
                const int h = l;  // half the block size is 2^h
                const long long um = ((2 * bu + 1) << h), tm = ((2 * bt + 1) << h);
                --l;
                bu = 2 * bu + (num * ux > um * den ? 1 : 0);
                bt = 2 * bt + (num * uy > tm * den ? 1 : 0);
                refined = true;
                continue;
            }
            // Level 0: the crossings inside the closed block, exactly.
            const long long U0 = 2 * bu, U1 = U0 + 2, T0 = 2 * bt, T1 = T0 + 2;
            for (long long a = std::max(U0, 1LL); a <= std::min(U1, ux - 1); ++a)
                if (T0 * ux <= a * uy && a * uy <= T1 * ux) {
                    ++crossings;
                    if (blocksV(a)) return done(true);
                }
            for (long long b = std::max(T0, 1LL); b <= std::min(T1, uy - 1); ++b)
                if (U0 * uy <= b * ux && b * ux <= U1 * uy) {
                    ++crossings;
                    if (blocksH(b)) return done(true);
                }
        }
        // Leave the block toward the observer.
        const int sh = l + 1;
        const long long U0 = bu << sh, T0 = bt << sh;
        if (U0 == 0 && T0 == 0) return done(false);
        int face;  // 0: u = U0, 1: t = T0, 2: the corner
        if (ux == 0) face = 1;
        else if (uy == 0) face = 0;
        else {
            const long long cu = U0 * uy, ct = T0 * ux;
            face = cu > ct ? 0 : (cu < ct ? 1 : 2);
        }
        if (face == 1) {
            num = T0;
            den = uy;
            --bt;
        } else {
            num = U0;
            den = ux;
            --bu;
            if (face == 2) --bt;
        }
    }
}

// Every cell's R3 verdict by the pyramid walk alone, without the outward first crossings the
// exact method tries first (1 visible, 0 hidden, 2 nodata; the observer's cell 1): for the tests,
// which compare it with lineOfSightR3 on grids built to be hard (engine/terrain_exact.cpp).
// `total`, when given, receives the blocks visited and crossings decided over all cells.
std::vector<std::uint8_t> pyramidVisibility(const Heightfield& dem, glm::ivec2 observerCell, double observerHeight,
                                            double targetHeight, double curvatureCoefficient, int threads = 0,
                                            WalkCount* total = nullptr);

}  // namespace vantage::terrain_exact
