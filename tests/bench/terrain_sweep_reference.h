// A frozen copy of the heightfield slope sweep of engine/terrain_sweep.h and engine/terrain.cpp
// as it was before the 1-line kernel was reorganised (issue 12: rows interleaved, the work that
// does not depend on the row's own chain vectorised; commit 85e346f's kernels), for bench_viewshed
// and tests/engine/test_terrain_reference.cpp: the engine's sweep is timed beside it and its
// output compared byte for byte. Only the sweep is kept, as ref::sweepViewshed(dem, observer,
// options, out) (the option and observer checks are the caller's; the exact method's re-check
// is the engine's recheckR3, called on the bracket's uncertain cells as the engine does).
//
// The arithmetic must be compiled as the engine compiles it: GCC contracts a multiply into a
// fused multiply-add only inside one basic block, and under -fmath-errno (the default) a sqrt is
// a call guarded by a branch, which splits blocks; the lowest visible altitude of the diagonal
// cells then differs by an ulp. So a translation unit that includes this header is compiled with
// -fno-math-errno, as the engine is (tests/CMakeLists.txt; a #pragma GCC optimize is not enough:
// GCC does not inline the library's inline functions across differing options).
//
// One change since it was frozen (session 12): the sequential chains of S at the K-th line
// (u > K t) write out their fused multiply-add, std::fma(w, S(u - K, t), (1 - w) S(u - K, t - 1)),
// the form GCC gives this scalar loop at -O2 and above. The engine's lineChains writes it out
// (its K chains in registers); at -O1 (the sanitizer build), where GCC fuses nothing, the
// reference would otherwise compute it unfused and the altitudes would differ by an ulp.
#pragma once

#include "engine/heightfield.h"
#include "engine/parallel.h"
#include "engine/scratch_buffer.h"
#include "engine/terrain.h"
#include "engine/terrain_sweep.h"  // recheckR3 (the exact method's re-check, unchanged)

#include <algorithm>
#include <atomic>
#include <memory>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#ifndef __NO_MATH_ERRNO__
#error "terrain_sweep_reference.h: compile with -fno-math-errno, as the engine (tests/CMakeLists.txt)"
#endif

namespace vantage::ref {
namespace {


constexpr double kEarthDiameter = 12741994.0;  // as gdal_viewshed
constexpr float kNoCrossing = -1e30f;          // S where no grid line lies before the cell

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
    float* shadow;   // shadow altitude z_o + S d + c(d), un-clamped (output; null when not wanted)
    CellState* state;
    const float* invU;      // 1/u, u = 0..max(nx, ny) (entry 0 unused)
    const float* fracU;     // (u - 1)/u = 1 - 1/u (entry 0 unused)
    const float* invFracU;  // u/(u - 1) (entries 0, 1 unused)
    // Exact method, altitude wanted: also re-check every cell whose altitude the bracket does not
    // settle (ViewshedOptions::exactHeights), not only those whose verdict it does not.
    bool exactAltitude = false;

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
            if (shadow) shadow[c] = nan;
            return;
        }
        if (md2 >= 0 && d2 > md2) {
            state[c] = CellState::OutOfRange;
            if (alt) alt[c] = nan;
            if (shadow) shadow[c] = nan;
            return;
        }
        if (s <= kNoCrossing || D == 0.0) {
            state[c] = CellState::Visible;
            if (alt) alt[c] = zc;
            if (shadow) shadow[c] = -std::numeric_limits<float>::infinity();
            ++tally.visible;
            return;
        }
        const double curv = ccd * d2;
        const double targetSlope = (double(zc) + ht - curv - zo) / D;
        const bool vis = targetSlope >= double(s);
        state[c] = vis ? CellState::Visible : CellState::Invisible;
        tally.visible += vis;
        if (alt) alt[c] = float(std::max(double(zc), zo + double(s) * D + curv));
        if (shadow) shadow[c] = float(zo + double(s) * D + curv);
        if constexpr (kBracket) {
            const double tol = 1e-5 * (1.0 + std::abs(targetSlope));
            const double groundSlope = (double(zc) - curv - zo) / D;
            // As rowSegment's: the verdict uncertain, or (altitude wanted) the altitude.
            if ((targetSlope >= double(slo) - tol && targetSlope <= double(shi) + tol) ||
                (alt && exactAltitude && groundSlope <= double(shi) + 1e-5 * (1.0 + std::abs(groundSlope))))
                tally.uncertain.push_back(c);
        }
    }

    // Axis half-line from the observer in direction (sx, sy) (one of them 0), cells at distance
    // k = 1..n - 1 (n = cells on the half-line, the observer included): x' is the previous node
    // on the line, S(k) = max(S(k - 1), slope(k - 1)); S(0) = S(1) = no crossing. Writes S into
    // line[0..n) and classifies the cells k >= 1. k0 > 1 resumes a line done up to k0 - 1
    // (engine/terrain_stream.cpp, band by band): line[k0 - 1] and the DEM at k0 - 1 are read.
    template <bool kBracket>
    void axisLine(int sx, int sy, int n, float* line, Tally& tally, int k0 = 1) const {
        if (k0 <= 1) line[0] = kNoCrossing;
        for (int k = std::max(k0, 1); k < n; ++k) {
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
    //
    // Layout for speed. Cells with m <= K (next to the observer, k < K) take the per-cell walk
    // (cellLines). Every other cell has k = K, and a row segment is done in blocks, one loop per
    // crossed line: for column u - a the crossing lies at y = t (u - a)/u, between rows
    // t - q and t - q + 1 with q = ceil(a t / u), which is constant on runs of u (columnPieces);
    // for row t - b at x = u (t - b)/t, between columns u - p and u - p + 1, p = ceil(u b / t)
    // constant on runs (rowPieces). On a run every load is contiguous in u, the interpolation
    // weight is exact (the remainder of an integer division, times 1/u or 1/t from a table) and
    // 1/d comes from the tables (1/d = (1/D) u/(u - a) or (1/D) t/(t - b)): no division, no
    // gather, no per-cell branch, so the loops vectorise (AVX2 / AVX-512 under -march=native,
    // SSE2 on the x86-64 baseline). Only S at the K-th line on runs with q = 1 reads the current
    // row (S(u - K, t)): that loop is sequential, K independent chains.
    static constexpr int kLinesBlock = 256;

    // Calls body(lo, hi, q) on the runs of [lo, hi) where q = ceil(a t / u) is constant.
    template <class F>
    static void columnPieces(int a, int t, int lo, int hi, F&& body) {
        for (int u = lo; u < hi;) {
            const int q = (a * t + u - 1) / u;
            const int end = q <= 1 ? hi : std::min(hi, (a * t + q - 2) / (q - 1));  // ceil(a t / (q - 1))
            body(u, end, q);
            u = end;
        }
    }
    // Calls body(lo, hi, p) on the runs of [lo, hi) where p = ceil(u b / t) is constant.
    template <class F>
    static void rowPieces(int b, int t, int lo, int hi, F&& body) {
        for (int u = lo; u < hi;) {
            const int p = (u * b + t - 1) / t;
            const int end = std::min(hi, p * t / b + 1);
            body(u, end, p);
            u = end;
        }
    }

    // One cell (u, t) of the K-line sweep, walked crossing by crossing (the cells with
    // max(u, t) <= K).
    template <int kSx>
    void cellLines(QuadrantRing& q, int t, int u, int K, Tally& tally) const {
        const int nx = dem.nx;
        const int sy = q.sy;
        const float* Z = dem.z.data();
        auto zAt = [&](int uu, int tt) { return Z[std::size_t(orow + sy * tt) * std::size_t(nx) + std::size_t(oc + kSx * uu)]; };
        auto sAt = [&](int uu, int tt) { return q.s[q.slot(tt) + std::size_t(uu)]; };
        float* Sc = q.s.data() + q.slot(t);
        const float fzo = float(zo), fccd = float(ccd);
        const int j = orow + sy * t;
        const std::size_t c = dem.index(oc + kSx * u, j);
        const double d2 = dist2(oc + kSx * u, j);
        const double Dd = std::sqrt(d2);
        const float D = float(Dd);
        const int m = std::max(u, t);
        if (m == 1) {  // the diagonal neighbour: no grid line strictly between
            Sc[u] = kNoCrossing;
            classify<false>(c, d2, Dd, kNoCrossing, kNoCrossing, kNoCrossing, tally);
            return;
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

    // Positions u in [u0, u1) (u >= 1) of row t >= 1 of quadrant q, K >= 2 lines (see above).
    template <int kSx, bool kAlt, bool kShadow>
    void rowSegmentLines(QuadrantRing& q, int t, int u0, int u1, int K, const float* axisY, Tally& tally) const {
        float* Sc = q.s.data() + q.slot(t);
        if (u0 == 1) Sc[0] = axisY[t];
        int u = u0;
        if (t <= K)
            for (; u < std::min(u1, K + 1); ++u) cellLines<kSx>(q, t, u, K, tally);
        for (; u < u1; u += kLinesBlock) linesBlock<kSx, kAlt, kShadow>(q, t, u, std::min(u1, u + kLinesBlock), K, tally);
    }

    // Cells [ub, ue) of row t, all with max(u, t) > K (so k = K), ue - ub <= kLinesBlock.
    template <int kSx, bool kAlt, bool kShadow>
    void linesBlock(QuadrantRing& q, int t, int ub, int ue, int K, Tally& tally) const {
        const int nx = dem.nx;
        const std::ptrdiff_t rowOff = std::ptrdiff_t(orow + q.sy * t) * nx + oc;
        const std::ptrdiff_t down = -std::ptrdiff_t(q.sy) * nx;  // row t -> row t - 1 in the raster
        const float* __restrict Zc = dem.z.data() + rowOff;      // Zc[b down + kSx x]: z at (x, t - b)
        CellState* __restrict st = state + rowOff;
        float* __restrict al = kAlt ? alt + rowOff : nullptr;
        float* __restrict sh = kShadow ? shadow + rowOff : nullptr;
        float* __restrict Sc = q.s.data() + q.slot(t);
        const float* __restrict iu = invU;
        const float fcx = float(cx), fccd = float(ccd), fzo = float(zo), fht = float(ht);
        const float fmd2 = md2 >= 0 ? float(md2) : std::numeric_limits<float>::infinity();
        const float dyf = float(t * cy), dy2 = dyf * dyf;
        const float invT = invU[t], ft = float(t);
        const float nan = std::numeric_limits<float>::quiet_NaN();
        alignas(64) float Dv[kLinesBlock], invDv[kLinesBlock], d2v[kLinesBlock], best[kLinesBlock], si[kLinesBlock];

        for (int u = ub; u < ue; ++u) {
            const float dx = float(u) * fcx;
            const float d2 = dx * dx + dy2;
            const float D = std::sqrt(d2);
            d2v[u - ub] = d2;
            Dv[u - ub] = D;
            invDv[u - ub] = 1.0f / D;
            best[u - ub] = kNoCrossing;
        }
        // Columns u - a, a = 1 .. K: kept when a < u and a m <= K u, i.e. u >= max(a + 1, ceil(a t / K)).
        for (int a = 1; a <= K; ++a) {
            const int lo = std::max({ub, a + 1, (a * t + K - 1) / K});
            columnPieces(a, t, lo, ue, [&](int s, int e, int qq) {
                // z at (u - a, t - qq) and (u - a, t - qq + 1): z0p[kSx u], z1p[kSx u]
                const float* __restrict z0p = Zc + qq * down - kSx * a;
                const float* __restrict z1p = Zc + (qq - 1) * down - kSx * a;
                for (int u = s; u < e; ++u) {
                    const int r = qq * u - a * t;  // y = t (u - a)/u = y0 + r/u exactly
                    const float w = float(r) * iu[u];
                    const float z0 = z0p[kSx * u], z1 = z1p[kSx * u];
                    const float zx = (1.0f - w) * z0 + w * (r == 0 ? z0 : z1);  // r = 0: the node (z1 may be nodata)
                    const float d = Dv[u - ub] * (float(u - a) * iu[u]);
                    const float invd = invDv[u - ub] * (float(u) * iu[u - a]);
                    // zx - fccd d d as the one fused multiply-add GCC forms here at -O2 and above
                    // (written out when the engine's copy of this loop was shared by the
                    // quadrants; the -O1 sanitizer build forms none, so without it the two copies
                    // would differ there only): the same operation as frozen at -O3.
                    const float slope = (std::fma(-(fccd * d), d, zx) - fzo) * invd;
                    best[u - ub] = slope > best[u - ub] ? slope : best[u - ub];  // NaN (nodata) never blocks
                }
            });
        }
        // Rows t - b, b = 1 .. min(K, t - 1): kept when b m <= K t, i.e. u <= K t / b.
        for (int b = 1; b <= std::min(K, t - 1); ++b) {
            const int hi = std::min(ue, K * t / b + 1);
            const float fr = float(t - b) * invT, rInv = ft * invU[t - b];  // (t - b)/t, t/(t - b)
            const float* __restrict zr = Zc + b * down;
            rowPieces(b, t, ub, hi, [&](int s, int e, int p) {
                for (int u = s; u < e; ++u) {
                    const int r = p * t - u * b;  // x = u (t - b)/t = u - p + r/t exactly
                    const float w = float(r) * invT;
                    const float z0 = zr[kSx * (u - p)], z1 = zr[kSx * (u - p + 1)];
                    const float zx = (1.0f - w) * z0 + w * (r == 0 ? z0 : z1);  // r = 0: the node (z1 may be nodata)
                    const float d = Dv[u - ub] * fr;
                    const float slope = (std::fma(-(fccd * d), d, zx) - fzo) * (invDv[u - ub] * rInv);  // as above
                    best[u - ub] = slope > best[u - ub] ? slope : best[u - ub];
                }
            });
        }
        // S at the K-th line. u < t: row t - K, between columns u - p and u - p + 1.
        const int yEnd = std::min(ue, t);
        if (ub < yEnd) {
            const float* __restrict sr = q.s.data() + q.slot(t - K);
            rowPieces(K, t, ub, yEnd, [&](int s, int e, int p) {
                for (int u = s; u < e; ++u) {
                    const int r = p * t - u * K;
                    const float w = float(r) * invT;
                    const float s0 = sr[u - p], s1 = sr[u - p + 1];
                    si[u - ub] = (1.0f - w) * s0 + w * (r == 0 ? s0 : s1);
                }
            });
        }
        // u >= t: column u - K, between rows t - q and t - q + 1; q = 1 (u > K t) reads row t itself.
        const int xBegin = std::max(ub, t);
        const int seqBegin = std::min(ue, std::max(xBegin, K * t + 1));
        if (xBegin < seqBegin) {
            columnPieces(K, t, xBegin, seqBegin, [&](int s, int e, int qq) {
                const int y0 = t - qq;
                const float* __restrict s0p = q.s.data() + q.slot(y0);
                const float* __restrict s1p = q.s.data() + q.slot(y0 + 1);
                for (int u = s; u < e; ++u) {
                    const int r = qq * u - K * t;
                    const float w = float(r) * iu[u];
                    const float s0 = s0p[u - K], s1 = s1p[u - K];
                    si[u - ub] = (1.0f - w) * s0 + w * (r == 0 ? s0 : s1);
                }
            });
        }
        for (int u = ub; u < seqBegin; ++u) Sc[u] = best[u - ub] > si[u - ub] ? best[u - ub] : si[u - ub];
        if (seqBegin < ue) {
            const float* __restrict sp = q.s.data() + q.slot(t - 1);
            for (int u = seqBegin; u < ue; ++u) {  // S(u, t) from S(u - K, t): K independent chains
                const int r = u - K * t;
                const float w = float(r) * iu[u];
                const float s0 = sp[u - K], s1 = Sc[u - K];
                const float sI = std::fma(w, r == 0 ? s0 : s1, (1.0f - w) * s0);  // as lineChains (written out: the -O1 sanitizer build fuses nothing)
                Sc[u] = best[u - ub] > sI ? best[u - ub] : sI;
            }
        }
        // Classification (as rowSegment's; branch-free), in forward order through local arrays:
        // GCC does not vectorise a loop that mixes bytes and floats accessed in reverse
        // (kSx = -1), so the reversed reads and writes are loops of one type each.
        alignas(64) std::uint8_t codes[kLinesBlock];
        alignas(64) float zf[kLinesBlock], af[kLinesBlock], hf[kLinesBlock];
        for (int u = ub; u < ue; ++u) zf[u - ub] = Zc[kSx * u];
        std::size_t vis = 0;
        for (int i = 0; i < ue - ub; ++i) {
            const float sc = Sc[ub + i];
            const float zc = zf[i];
            const float d2 = d2v[i];
            const float curv = fccd * d2;
            const float targetSlope = (zc + fht - curv - fzo) * invDv[i];
            const bool valid = zc == zc;
            const bool inRange = d2 <= fmd2;
            const bool v = targetSlope >= sc;
            const std::uint8_t code = !valid ? std::uint8_t(CellState::NoData)
                                             : (!inRange ? std::uint8_t(CellState::OutOfRange)
                                                         : (v ? std::uint8_t(CellState::Visible)
                                                              : std::uint8_t(CellState::Invisible)));
            codes[i] = code;
            if constexpr (kAlt) af[i] = valid && inRange ? std::max(zc, fzo + sc * Dv[i] + curv) : nan;
            if constexpr (kShadow) hf[i] = valid && inRange ? fzo + sc * Dv[i] + curv : nan;
            vis += std::size_t(valid & inRange & v);
        }
        for (int u = ub; u < ue; ++u) st[kSx * u] = CellState(codes[u - ub]);
        if constexpr (kAlt)
            for (int u = ub; u < ue; ++u) al[kSx * u] = af[u - ub];
        if constexpr (kShadow)
            for (int u = ub; u < ue; ++u) sh[kSx * u] = hf[u - ub];
        tally.visible += vis;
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
    template <int kSx, bool kBracket, bool kAlt, bool kShadow>
    void rowSegment(QuadrantRing& q, int t, int u0, int u1, const float* axisY, Tally& tally) const {
        const int nx = dem.nx;
        const int j = orow + q.sy * t;
        const std::ptrdiff_t rowOff = std::ptrdiff_t(j) * nx + oc;
        const std::ptrdiff_t prevOff = std::ptrdiff_t(j - q.sy) * nx + oc;
        const float* __restrict Zc = dem.z.data() + rowOff;
        const float* __restrict Zp = dem.z.data() + prevOff;
        CellState* __restrict st = state + rowOff;
        float* __restrict al = kAlt ? alt + rowOff : nullptr;
        float* __restrict sh = kShadow ? shadow + rowOff : nullptr;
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
            if constexpr (kShadow) sh[kSx * u] = valid && inRange ? fzo + sc * D + curv : nan;
            visCount += std::size_t(valid & inRange & v);
            if constexpr (kBracket) {
                if (valid && inRange) {
                    const float tol = 1e-5f * (1.0f + std::abs(targetSlope));
                    // Re-checked: the verdict is uncertain (the target's slope inside the
                    // bracket), or, with the altitude wanted, the altitude is (the ground's slope
                    // not clearly above the bracket: the lowest visible altitude may be above
                    // the ground, and only the exact walk gives it; issue 12, exact heights).
                    const float groundSlope = (zc - curv - fzo) * invD;
                    const bool verdictUncertain = targetSlope >= Lc[u] - tol && targetSlope <= Hc[u] + tol;
                    const bool altUncertain =
                        kAlt && exactAltitude && groundSlope <= Hc[u] + 1e-5f * (1.0f + std::abs(groundSlope));
                    if (verdictUncertain || altUncertain) tally.uncertain.push_back(std::size_t(rowOff + kSx * u));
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

// engine/parallel.h's RowChains as it was when this kernel was frozen (before issue 12's sticky
// claims: a thread now stays on a chain while it has work there), so that the frozen kernel's
// times stay those of the kernel it replaced, scheduler included. The thread pool, the progress
// counters and EpochWake are the engine's (unchanged).
// N independent chains of rows, computed in chunks of positions by `threads` threads: row t of a
// chain (t = 1 .. rows) needs row t - 1 of the same chain done up to the end of the chunk it
// computes (and so every earlier row), and may be started only once row t - claimLag is complete
// (its storage is reused: a ring of rows). Positions of a row are 1 .. end - 1.
//
// Scheduling: a thread owns at most one row per chain and works on whichever of its rows is
// ready, claiming the next row of a chain when it owns none there. The chains are independent,
// so a thread that would wait on a row held by a descheduled thread (cores shared with other
// processes) works elsewhere; it sleeps only when nothing it owns or can claim is ready (until
// anything progresses: EpochWake). The first unfinished row of a chain is always ready, so this
// cannot deadlock. The progress counters are kept between runs (no allocation per solve).
template <int N>
class FrozenRowChains {
public:
    struct Chain {
        int rows = 0;      // rows 1 .. rows; a chain with rows < 1 or end <= 1 is empty
        int end = 1;       // one past the last position of a row
        int claimLag = 1;  // row t may be claimed once row t - claimLag is complete
    };

    // kernel(tid, chain, t, u0, u1) computes positions [u0, u1) of row t of `chain`.
    template <class Kernel>
    void run(int threads, const std::array<Chain, N>& chains, int chunk, Kernel&& kernel) {
        int base[N] = {};  // progress_[base[q] + t - 1]: positions done on row t of chain q
        std::size_t nRows = 0;
        for (int q = 0; q < N; ++q) {
            base[q] = int(nRows);
            if (!empty(chains[q])) nRows += std::size_t(chains[q].rows);
        }
        // progress_[nRows + q]: the last row of chain q claimed (0: none yet).
        if (capacity_ < nRows + N) {
            progress_ = std::make_unique<parallel::ProgressCounter[]>(nRows + N);
            capacity_ = nRows + N;
        } else {
            for (std::size_t k = 0; k < nRows + N; ++k) progress_[k].value.store(0, std::memory_order_relaxed);
        }
        parallel::EpochWake wake;
        parallel::runThreads(threads, [&](int tid) {
            int ownRow[N] = {}, ownU0[N] = {};
            bool announced = false;
            while (true) {
                const int epochSeen = wake.epoch.load(std::memory_order_acquire);
                bool worked = false, anyLeft = false;
                for (int k = 0; k < N; ++k) {
                    const int q = (k + tid) % N;
                    const Chain& c = chains[q];
                    if (empty(c)) continue;
                    if (ownRow[q] == 0) {
                        std::atomic<int>& next = progress_[nRows + std::size_t(q)].value;
                        int claimed = next.load(std::memory_order_acquire);
                        const int t = claimed + 1;
                        if (t > c.rows) continue;
                        anyLeft = true;
                        const int need = t - c.claimLag;
                        if (need >= 1 &&
                            progress_[std::size_t(base[q] + need - 1)].value.load(std::memory_order_acquire) < c.end)
                            continue;
                        if (!next.compare_exchange_strong(claimed, t, std::memory_order_acq_rel)) continue;
                        ownRow[q] = t;
                        ownU0[q] = 1;
                    }
                    anyLeft = true;
                    while (ownRow[q] != 0) {
                        const int t = ownRow[q], u0 = ownU0[q];
                        const int u1 = std::min(c.end, u0 + chunk);
                        if (t > 1 &&
                            progress_[std::size_t(base[q] + t - 2)].value.load(std::memory_order_acquire) < u1)
                            break;
                        kernel(tid, q, t, u0, u1);
                        progress_[std::size_t(base[q] + t - 1)].value.store(u1, std::memory_order_release);
                        wake.progressed();
                        worked = true;
                        ownU0[q] = u1;
                        if (u1 == c.end) ownRow[q] = 0;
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
    }

private:
    static bool empty(const Chain& c) { return c.rows < 1 || c.end <= 1; }

    std::unique_ptr<parallel::ProgressCounter[]> progress_;
    std::size_t capacity_ = 0;
};

// engine/terrain.cpp's ViewshedSolver::Impl, frozen (the checks left out): scratch kept between
// solves, as a repeated caller of the engine's ViewshedSolver has it.
struct Solver {
    std::vector<Tally> tallies;
    std::vector<float> invU, fracU, invFracU;
    std::vector<float> axis[4];  // S on the half-lines +x, -x, +y, -y (index: distance)
    QuadrantRing rings[4];
    FrozenRowChains<4> scheduler;
    std::vector<std::size_t> uncertain;

    void solve(const Heightfield& dem, glm::ivec2 obs, const ViewshedOptions& opt, Viewshed& out) {
        using terrain_sweep::recheckR3;
        using parallel::resolveThreads;
        const int nx = dem.nx, ny = dem.ny;
        const std::size_t N = dem.count();
        const bool exact = opt.method == ViewshedMethod::Exact;
        const bool wantAlt = opt.lowestVisible;
        const bool wantShadow = opt.shadowAltitude;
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
        if (wantShadow) out.shadowAltitude.resize(N);
        else out.shadowAltitude = {};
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
                      wantAlt ? out.lowestVisible.data() : nullptr, wantShadow ? out.shadowAltitude.data() : nullptr,
                      out.state.data(),
                      invU.data(), fracU.data(), invFracU.data()};
        sw.exactAltitude = exact && wantAlt && opt.exactHeights;

        // Half-line lengths (cells, the observer included) in the directions +x, -x, +y, -y.
        const int len[4] = {nx - obs.x, obs.x + 1, ny - obs.y, obs.y + 1};
        const int dirX[4] = {1, -1, 0, 0}, dirY[4] = {0, 0, 1, -1};
        auto sweep = [&](auto bracketTag, auto altTag, auto shadowTag) {
            constexpr bool kB = decltype(bracketTag)::value;
            constexpr bool kA = decltype(altTag)::value;
            constexpr bool kS = decltype(shadowTag)::value;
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
            // Quadrants: rows outward (t >= 1); a row depends on the previous row of its quadrant:
            // four independent chains of rows, pipelined on the threads (parallel::RowChains).
            std::array<FrozenRowChains<4>::Chain, 4> chains{};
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
                // Positions u = 1 .. uMax. Row t reuses the ring slot of row t - rows, which rows up
                // to t - rows + lines read: it may start once row t - (rows - lines) is complete.
                // When the ring holds every row (rows = tMax + 1) no slot is reused and rows - lines
                // may be < 1 (a quadrant of fewer than `lines` rows), which would make row t wait on
                // itself: no claim constraint then.
                const int claimLag = r.rows > r.tMax ? r.rows : r.rows - lines;
                chains[std::size_t(q)] = {r.tMax, r.uMax + 1, claimLag};
            }
            constexpr int kChunk = 256;
            scheduler.run(T, chains, kChunk, [&](int tid, int q, int t, int u0, int u1) {
                QuadrantRing& r = rings[q];
                const float* axisY = axis[r.sy > 0 ? 2 : 3].data();
                // (Rows t - 1 .. t - lines are read; row t - 1 done up to u1 implies the earlier
                // ones are: each row waits for the one before it.)
                if (lines > 1) {
                    if (r.sx > 0) sw.rowSegmentLines<1, kA, kS>(r, t, u0, u1, lines, axisY, tallies[tid]);
                    else sw.rowSegmentLines<-1, kA, kS>(r, t, u0, u1, lines, axisY, tallies[tid]);
                } else if (r.sx > 0) {
                    sw.rowSegment<1, kB, kA, kS>(r, t, u0, u1, axisY, tallies[tid]);
                } else {
                    sw.rowSegment<-1, kB, kA, kS>(r, t, u0, u1, axisY, tallies[tid]);
                }
            });
        };
        // One kernel per combination of outputs: an output not wanted costs nothing.
        auto withShadow = [&](auto bracketTag, auto altTag) {
            if (wantShadow) sweep(bracketTag, altTag, std::true_type{});
            else sweep(bracketTag, altTag, std::false_type{});
        };
        if (exact) {
            if (wantAlt) withShadow(std::true_type{}, std::true_type{});
            else withShadow(std::true_type{}, std::false_type{});
        } else {
            if (wantAlt) withShadow(std::false_type{}, std::true_type{});
            else withShadow(std::false_type{}, std::false_type{});
        }

        std::size_t visible = 0;
        uncertain.clear();
        for (auto& t : tallies) {
            visible += t.visible;
            uncertain.insert(uncertain.end(), t.uncertain.begin(), t.uncertain.end());
        }

        // Exact R3 on the uncertain cells: the exact max crossing slope decides visibility and gives
        // the exact lowest visible altitude there.
        if (exact && !uncertain.empty())
            visible = std::size_t((long long)visible + recheckR3(dem, obs, zo, ccOverD, opt.targetHeight, uncertain, T, out));
        out.visibleCount = visible;
    }
};

}  // namespace

// The frozen sweep: out as computeViewshed(dem, obs, opt) gave it before issue 12's kernel.
inline void sweepViewshed(const Heightfield& dem, glm::ivec2 obs, const ViewshedOptions& opt, Viewshed& out) {
    Solver s;
    s.solve(dem, obs, opt, out);
}

}  // namespace vantage::ref
