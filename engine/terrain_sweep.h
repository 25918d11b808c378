// The slope sweep's kernels (engine/terrain.cpp runs them; the model and the layout of the sweep
// are described there and in engine/terrain.h): per-solve constants, the classification of a
// cell, the axis half-lines, and a row segment of a quadrant with one grid line crossed exactly
// (eq. 2.3 with max; the bracket of the exact method) or K lines; the 1-line sweep of the states
// alone as groups of rows (rowGroup: the same cells, laid out for speed). Also the exact R3 walk
// (engine/terrain_exact.cpp). Internal to the engine.
#pragma once

#include "engine/heightfield.h"
#include "engine/scratch_buffer.h"
#include "engine/terrain.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace vantage::terrain_sweep {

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
    SweepVector<float> dist, invDist;  // the nodes' distances and their inverses (bracketRow)
    std::size_t slot(int t) const { return std::size_t(t % rows) * stride; }
    int index() const { return (sx < 0 ? 1 : 0) + (sy < 0 ? 2 : 0); }  // SlopeSweep::nearLo's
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
    // Exact method, verdict alone: the near-observer lower bounds (nearBounds), per quadrant
    // (index (sx < 0) + 2 (sy < 0)) and octant (0: x dominant, 1: y dominant); null when absent.
    const float* nearLo[4][2] = {};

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
            // As rowSegment's: the verdict uncertain, or (altitude wanted) the altitude. The
            // bracket (an axis line's S, here L = H) widened by its rounding (axisErr); the
            // slopes here in double: a few units of 2^-53 in (|z| + |h_t| + |c| + |z_o|)/D + |slope|,
            // bounded by 1e-14 of it (D >= one cell).
            const double groundSlope = (double(zc) - curv - zo) / D;
            const double mag = (std::abs(double(zc)) + std::abs(ht) + std::abs(curv) + std::abs(zo)) / D;
            const double tolT = 1e-14 * (mag + std::abs(targetSlope));
            const double tolG = 1e-14 * (mag + std::abs(groundSlope));
            const double lo = double(slo) - axisErr(slo), hi = double(shi) + axisErr(shi);
            const bool altUncertain = alt && exactAltitude && groundSlope - tolG <= hi;
            if ((targetSlope + tolT >= lo && targetSlope - tolT <= hi) || altUncertain) tally.uncertain.push_back(c);
            else if (alt && exactAltitude) alt[c] = zc;  // S < the ground's slope: the ground, exactly
        }
    }

    // ---- The exact method's bracket (issue 12): a proof, and its rounding ----
    // Cell (u, t) of a quadrant (u, t >= 0 the offsets from the observer along x and y), x
    // dominant (u > t): its sight line crosses column u - 1 inside the segment
    //     s(u, t) = column u - 1, rows [t - 1, t]
    // (at row t (u - 1)/u). Every ray from the observer through a point of s(u, t) crosses column
    // u - 2 at a row in [(t - 1)(u - 2)/(u - 1), t (u - 2)/(u - 1)], inside [t - 2, t]: inside
    // s(u - 1, t) or s(u - 1, t - 1), the segments of the two cells the sweep interpolates from.
    // Between columns u - 2 and u - 1 such a ray can cross one horizontal grid line, row t - 1,
    // at a height between z(u - 2, t - 1) and z(u - 1, t - 1); its crossing of column u - 1 lies
    // between z(u - 1, t - 1) and z(u - 1, t) (R3: linear along grid lines). So, by induction
    // outward from the axes, with
    //     L(u, t) <= the max crossing slope of every ray through s(u, t), crossings up to s(u, t),
    //     H(u, t) >= the same, for every such ray,
    // the recurrences
    //     L(u, t) = max(lower(min z on s(u, t)), min(L(u - 1, t), L(u - 1, t - 1))),
    //     H(u, t) = max(upper(max z of s(u, t) and node (u - 2, t - 1)), H(u - 1, t), H(u - 1, t - 1))
    // hold, where lower/upper bound the slope of a height over the range of distances the
    // crossings can have (slopeLower, slopeUpper). A lower bound may leave crossings out; the
    // upper one counts every crossing (nodata nodes: none counted, R3's crossings through them
    // never block). The cell's own sight line is one of the rays through s(u, t), and it has no
    // crossing between column u - 1 and the cell: L(u, t) <= S(u, t) <= H(u, t), R3's max
    // crossing slope. The y-dominant cells mirror this (rows for columns); a diagonal cell's
    // segment is the node (t - 1, t - 1); the axis half-lines' S is R3's (axisLine, in double);
    // (u, t) = (2, 1) and (1, 2) have no crossing before their segment (node (0, 0) is the
    // observer's). This replaces a heuristic bracket (the node slopes at the cell's own crossing
    // distance) that needed an empirical slack of 1e-5 (1 + |slope|): wrong on a 30 m grid seen
    // from 1 mm up without it, and the cause of most re-checks on flat ground (the sea seen from
    // 20 m: target slopes within 2e-5 of S).
    //
    // The slope of height z at distance d is f(d) = (z - z_o)/d - c d (c = ccd: the curvature
    // drop c d^2 over d); f'(d) = -a/d^2 - c, f''(d) = 2a/d^3 with a = z - z_o. Over d in
    // [d1, d2]: a <= 0, f is concave: min(f) = min(f(d1), f(d2)), and each end's tangent lies
    // above f: max(f) <= min(f(d1) + max(f'(d1), 0) D, f(d2) + max(-f'(d2), 0) D), D = d2 - d1.
    // a > 0, convex: max(f) = max(f(d1), f(d2)), min(f) >= max(f(d1) + min(f'(d1), 0) D,
    // f(d2) - max(f'(d2), 0) D).
    //
    // The rounding. u = 2^-24 (float's unit roundoff); M = (|z| + |c| + |z_o|)/d, c = ccd d^2.
    // The float computations are kept on the safe side of the real ones: each bound is lowered
    // (raised) by a bound of its own rounding error, so by induction (min and max are exact and
    // monotone) float L <= real L and float H >= real H. A crossing's slope (the sweep's S,
    // ((z - curvP) - fzo) * invDp) or f(d) = (z - fzo) invd - fccd d is computed from
    // d2 = dx dx + dy2 (dx = u' fcx, dy2 = float(t cy)^2: relative error <= 6u,
    // fcx = float(cx) and the float of t cy included), D = sqrt(d2) (4u), 1/D (5u), dp = D fracU
    // (6u: fracU = float((u - 1)/u) is within u of it), invDp = invD invFracU (7u), curvP (15u:
    // fccd within u, dp squared 12u, two products), fzo = float(zo) (within u |zo|). The numerator's
    // error is then at most u (16 |c| + |zo| + |z| + |num|) (the curvature, the observer's
    // rounding, the two subtractions), the product adds 7u |slope| + u |slope|: in all, to first
    // order,
    //     |slope - real slope| <= u ((16 |c| + |z| + |zo|) / dp + 9 |slope|).
    // As |slope| <= M, that is at most 25 u M. slopeErr takes 48 u M (M with the float
    // 1/d): about twice that; the spare covers the second-order terms, the rounding of the
    // bounds -+ err and of the comparisons (a unit of |slope| each), and the float 1/d for the
    // real one. A tangent term f'(d) D adds at most 8 u M (D, a difference of two distances, is
    // within 6u d2 of its real value, |f'| d2 <= M d2/d1); it is added to the error too.
    // Contracted multiply-adds (GCC fuses by default) only drop roundings. The target's and the
    // ground's slopes, ((z + h_t - c) - fzo) invD with c = fccd d2 (8u), are bounded the same
    // way with |z| + |h_t| for |z|: at most u (10 |c| + 2 |z| + 3 |h_t| + |zo|) / D + 7u |slope|
    // <= 17 u M. The tiny absolute term keeps the bound above zero where a slope underflows.
    static constexpr float kSlopeErrU = 48.0f / 16777216.0f;  // 48 u
    static float slopeErr(float absSum, float invD) { return kSlopeErrU * absSum * invD + 1e-30f; }
    // Upper and lower bounds (with their rounding, see above) of the slope of height z over the
    // distances [d1, d2] (i1 = 1/d1, i2 = 1/d2; d1 = d2 for a node). NaN when z is (nodata).
    static float slopeUpper(float z, float fzo, float fccd, float absZo, float d1, float d2, float i1, float i2) {
        const float a = z - fzo;
        const float f1 = a * i1 - fccd * d1, f2 = a * i2 - fccd * d2;
        const float D = d2 - d1;
        const float g1 = -a * i1 * i1 - fccd, g2 = -a * i2 * i2 - fccd;
        const float t1 = (g1 > 0.0f ? g1 : 0.0f) * D, t2 = (g2 < 0.0f ? -g2 : 0.0f) * D;
        const float c1 = f1 + t1, c2 = f2 + t2;
        const float concave = c1 < c2 ? c1 : c2, convex = f1 > f2 ? f1 : f2;
        const float ub = a > 0.0f ? convex : concave;
        const float tang = t1 > t2 ? t1 : t2;
        return ub + kSlopeErrU * ((std::abs(z) + absZo) * i1 + std::abs(fccd) * d2 + tang) + 1e-30f;
    }
    static float slopeLower(float z, float fzo, float fccd, float absZo, float d1, float d2, float i1, float i2) {
        const float a = z - fzo;
        const float f1 = a * i1 - fccd * d1, f2 = a * i2 - fccd * d2;
        const float D = d2 - d1;
        const float g1 = -a * i1 * i1 - fccd, g2 = -a * i2 * i2 - fccd;
        const float t1 = (g1 < 0.0f ? g1 : 0.0f) * D, t2 = (g2 > 0.0f ? g2 : 0.0f) * D;  // t1 <= 0 <= t2
        const float c1 = f1 + t1, c2 = f2 - t2;
        const float convex = c1 > c2 ? c1 : c2, concave = f1 < f2 ? f1 : f2;
        const float lb = a > 0.0f ? convex : concave;
        const float tang = -t1 > t2 ? -t1 : t2;
        return lb - kSlopeErrU * ((std::abs(z) + absZo) * i1 + std::abs(fccd) * d2 + tang) - 1e-30f;
    }
    // The larger of two heights, nodata (NaN) left out (NaN only when both are).
    static float maxValid(float a, float b) { return (b > a || a != a) ? b : a; }
    // The smaller of two heights, NaN when either is (a crossing through nodata never counts).
    static float minBoth(float a, float b) { return (a != a || b != b) ? std::numeric_limits<float>::quiet_NaN() : (b < a ? b : a); }
    // The rounding of an axis line's S (axisLine: the max crossing slope in double, then a float):
    // the float within u |S| of the double; the double, a max of slopes each within a few units of
    // 2^-53 in (|z| + |c| + |z_o|)/d + |slope|, within 1e-14 (|S| + 2 |cc| D + 2 |z_o| / cell) of
    // the real max (a crossing whose double slope is near the max has |z| <= |slope| d + |c| + |z_o|,
    // c = cc d^2, d <= the raster's diagonal D, d >= one cell). 2u |S| for u |S|: the spare covers
    // the double's share.
    double axisErr(float s) const {
        const double S = std::abs(double(s));
        const double diag = std::sqrt(double(dem.nx) * double(dem.nx) * cx * cx + double(dem.ny) * double(dem.ny) * cy * cy);
        return 2.0 / 16777216.0 * S + 1e-14 * (S + 2.0 * std::abs(ccd) * diag + 2.0 * std::abs(zo) / std::min(cx, cy));
    }
    float axisLo(float s) const { return float(double(s) - 2.0 * axisErr(s)); }  // 2x: the float rounding
    float axisHi(float s) const { return float(double(s) + 2.0 * axisErr(s)); }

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
    //
    // Where the time went (perf, N48W125, 4 lines, one thread): 53 % in the crossings (33 % the
    // columns, 20 % the rows), of whose ~26 instructions per 8 cells per crossing about 15 are the
    // geometry (the weight from the integer remainder, d and 1/d from the tables), the rest the
    // heights' part (two loads, the interpolation, the slope, the max); 16 % the classification,
    // 9 % the distances, 10 % S at the K-th line, 4 % the runs' integer divisions. The geometry
    // and the distances depend on (u, t) and the line only, the same in every quadrant: the two
    // quadrants of a side are one chain whose unit holds both quadrants' rows
    // (engine/terrain.cpp), each crossing's loop computing the geometry once for the two
    // (linesBlock with NQ = 2); where a quadrant lacks the row (beyond its tMax), the other goes
    // alone (NQ = 1), so every quadrant keeps its own blocks and runs. (Until issue 12's
    // scheduler work the four quadrants were one chain, the column crossings sharing the
    // geometry across the sides too: 1.65x instead of 1.71x the 1-line sweep on one thread, but
    // two threads on one chain took alternate units and read each other's rows: 1.4x one thread.
    // Per side, each thread keeps its own chain: 1.9x.)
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
        QuadrantRing* rs[1] = {&q};
        const float* axes[1] = {axisY};
        rowSegmentLinesN<kSx, kAlt, kShadow, 1>(rs, t, u0, u1, K, axes, tally);
    }

    // The same, row t of each of the NQ <= 2 quadrants rs[0 .. NQ) of one side (the same sx: the
    // same positions u, direction and uMax; sy differs; axisY[k]: rs[k]'s y half-line). A
    // crossing's geometry (its weight, its distance and 1/distance) is a function of (u, t) and
    // the crossed line alone, not of the heights nor of the quadrant: linesBlock computes it once
    // for the quadrants given (engine/terrain.cpp runs a side's two as one chain), about half the
    // instructions of a crossing.
    template <int kSx, bool kAlt, bool kShadow, int NQ>
    void rowSegmentLinesN(QuadrantRing* const* rs, int t, int u0, int u1, int K, const float* const* axisY,
                          Tally& tally) const {
        for (int k = 0; k < NQ; ++k) {
            QuadrantRing& q = *rs[k];
            if (u0 == 1) q.s[q.slot(t)] = axisY[k][t];
            if (t <= K)
                for (int u = u0; u < std::min(u1, K + 1); ++u) cellLines<kSx>(q, t, u, K, tally);
        }
        for (int u = t <= K ? std::max(u0, std::min(u1, K + 1)) : u0; u < u1; u += kLinesBlock)
            linesBlock<kSx, kAlt, kShadow, NQ>(rs, t, u, std::min(u1, u + kLinesBlock), K, tally);
    }

    // Cells [ub, ue) of row t of the NQ quadrants rs[0 .. NQ), all with max(u, t) > K (so k = K),
    // ue - ub <= kLinesBlock. Per crossed line one loop over u computes the geometry once and the
    // slope of each quadrant (the same expressions as for one: the same roundings).
    template <int kSx, bool kAlt, bool kShadow, int NQ>
    void linesBlock(QuadrantRing* const* rs, int t, int ub, int ue, int K, Tally& tally) const {
        static_assert(NQ == 1 || NQ == 2);
        const int nx = dem.nx;
        const float* __restrict iu = invU;
        const float fcx = float(cx), fccd = float(ccd), fzo = float(zo);
        const float dyf = float(t * cy), dy2 = dyf * dyf;
        const float invT = invU[t], ft = float(t);
        alignas(64) float Dv[kLinesBlock], invDv[kLinesBlock], d2v[kLinesBlock], best[NQ][kLinesBlock];
        // Quadrant k's row t: Zq[k][b down[k] + kSx x] is z at (x, t - b).
        const float* Zq[NQ];
        std::ptrdiff_t rowOffQ[NQ], downQ[NQ];
        for (int k = 0; k < NQ; ++k) {
            rowOffQ[k] = std::ptrdiff_t(orow + rs[k]->sy * t) * nx + oc;
            downQ[k] = -std::ptrdiff_t(rs[k]->sy) * nx;  // row t -> row t - 1 in the raster
            Zq[k] = dem.z.data() + rowOffQ[k];
        }

        for (int u = ub; u < ue; ++u) {
            const float dx = float(u) * fcx;
            const float d2 = dx * dx + dy2;
            const float D = std::sqrt(d2);
            d2v[u - ub] = d2;
            Dv[u - ub] = D;
            invDv[u - ub] = 1.0f / D;
        }
        for (int k = 0; k < NQ; ++k)
            for (int u = ub; u < ue; ++u) best[k][u - ub] = kNoCrossing;
        // Columns u - a, a = 1 .. K: kept when a < u and a m <= K u, i.e. u >= max(a + 1, ceil(a t / K)).
        for (int a = 1; a <= K; ++a) {
            const int lo = std::max({ub, a + 1, (a * t + K - 1) / K});
            columnPieces(a, t, lo, ue, [&](int s, int e, int qq) {
                // z at (u - a, t - qq) and (u - a, t - qq + 1): z0p[kSx u], z1p[kSx u]
                const float* __restrict z0p = Zq[0] + qq * downQ[0] - kSx * a;
                const float* __restrict z1p = Zq[0] + (qq - 1) * downQ[0] - kSx * a;
                const float* __restrict z0q = Zq[NQ - 1] + qq * downQ[NQ - 1] - kSx * a;  // (NQ = 2: the second)
                const float* __restrict z1q = Zq[NQ - 1] + (qq - 1) * downQ[NQ - 1] - kSx * a;
                float* __restrict bp = best[0];
                float* __restrict bq = best[NQ - 1];
                // zx - fccd d d as the one fused multiply-add GCC makes of it for one quadrant:
                // written out, as with two quadrants GCC would share the product fccd d d
                // between them and fuse neither in the scalar remainder loops.
                for (int u = s; u < e; ++u) {
                    const int r = qq * u - a * t;  // y = t (u - a)/u = y0 + r/u exactly
                    const float w = float(r) * iu[u];
                    const float d = Dv[u - ub] * (float(u - a) * iu[u]);
                    const float invd = invDv[u - ub] * (float(u) * iu[u - a]);
                    {
                        const float z0 = z0p[kSx * u], z1 = z1p[kSx * u];
                        const float zx = (1.0f - w) * z0 + w * (r == 0 ? z0 : z1);  // r = 0: the node (z1 may be nodata)
                        const float slope = (std::fma(-(fccd * d), d, zx) - fzo) * invd;
                        bp[u - ub] = slope > bp[u - ub] ? slope : bp[u - ub];  // NaN (nodata) never blocks
                    }
                    if constexpr (NQ == 2) {
                        const float z0 = z0q[kSx * u], z1 = z1q[kSx * u];
                        const float zx = (1.0f - w) * z0 + w * (r == 0 ? z0 : z1);
                        const float slope = (std::fma(-(fccd * d), d, zx) - fzo) * invd;
                        bq[u - ub] = slope > bq[u - ub] ? slope : bq[u - ub];
                    }
                }
            });
        }
        // Rows t - b, b = 1 .. min(K, t - 1): kept when b m <= K t, i.e. u <= K t / b.
        for (int b = 1; b <= std::min(K, t - 1); ++b) {
            const int hi = std::min(ue, K * t / b + 1);
            const float fr = float(t - b) * invT, rInv = ft * invU[t - b];  // (t - b)/t, t/(t - b)
            rowPieces(b, t, ub, hi, [&](int s, int e, int p) {
                const float* __restrict zr = Zq[0] + b * downQ[0];
                const float* __restrict zs = Zq[NQ - 1] + b * downQ[NQ - 1];
                float* __restrict bp = best[0];
                float* __restrict bq = best[NQ - 1];
                for (int u = s; u < e; ++u) {
                    const int r = p * t - u * b;  // x = u (t - b)/t = u - p + r/t exactly
                    const float w = float(r) * invT;
                    const float d = Dv[u - ub] * fr;
                    const float invd = invDv[u - ub] * rInv;
                    {
                        const float z0 = zr[kSx * (u - p)], z1 = zr[kSx * (u - p + 1)];
                        const float zx = (1.0f - w) * z0 + w * (r == 0 ? z0 : z1);  // r = 0: the node (z1 may be nodata)
                        const float slope = (std::fma(-(fccd * d), d, zx) - fzo) * invd;
                        bp[u - ub] = slope > bp[u - ub] ? slope : bp[u - ub];
                    }
                    if constexpr (NQ == 2) {
                        const float z0 = zs[kSx * (u - p)], z1 = zs[kSx * (u - p + 1)];
                        const float zx = (1.0f - w) * z0 + w * (r == 0 ? z0 : z1);
                        const float slope = (std::fma(-(fccd * d), d, zx) - fzo) * invd;
                        bq[u - ub] = slope > bq[u - ub] ? slope : bq[u - ub];
                    }
                }
            });
        }
        // Then each quadrant's own S at the K-th line and its classification.
        for (int k = 0; k < NQ; ++k) linesTail<kSx, kAlt, kShadow>(*rs[k], t, ub, ue, K, best[k], Dv, invDv, d2v, tally);
    }

    // S(u, t) = max(bk, (1 - w) S(u - K, t - 1) + w S(u - K, t)), w = (u - K t)/u, for u from u0
    // (> K t: w > 0) while a whole group of K positions fits before ue; returns where it stopped.
    // The K chains (u mod K) are carried in registers, a group of K positions a step (GCC makes
    // the group's lanes one vector for K = 2, 4, 8). The loop it replaces read S(u - K, t) back
    // from memory, so each step waited on a store-to-load forward: perf (N48W125, 4 lines, one
    // thread) put 45 % of linesTail there. The same operations per cell, in the same order, as
    // the loop after it (the remainder and the other counts): the same bits.
    template <int K>
    static int lineChains(const float* __restrict sp, float* __restrict Sc, const float* __restrict bk,
                          const float* __restrict iu, int t, int ub, int u, int ue) {
        float cur[K];
        for (int j = 0; j < K; ++j) cur[j] = Sc[u - K + j];
        for (; u + K <= ue; u += K) {
            float w[K], a[K], b[K];
            for (int j = 0; j < K; ++j) {
                w[j] = float(u + j - K * t) * iu[u + j];
                a[j] = (1.0f - w[j]) * sp[u + j - K];
                b[j] = bk[u + j - ub];
            }
            for (int j = 0; j < K; ++j) {
                const float sI = std::fma(w[j], cur[j], a[j]);
                cur[j] = b[j] > sI ? b[j] : sI;
                Sc[u + j] = cur[j];
            }
        }
        return u;
    }

    // The rest of linesBlock for quadrant q: S at the K-th line, S, the classification; bk: the max
    // crossing slopes, Dv, invDv, d2v: the distances (index u - ub). Not inlined: one compiled
    // copy serves one quadrant and two, so both run the same instructions (which multiply-adds
    // GCC fuses in the altitudes depends on how it compiles each copy: classifyRow's note).
    template <int kSx, bool kAlt, bool kShadow>
    [[gnu::noinline]] void linesTail(QuadrantRing& q, int t, int ub, int ue, int K, const float* __restrict bk,
                                     const float* __restrict Dv, const float* __restrict invDv,
                                     const float* __restrict d2v, Tally& tally) const {
        {
            const int nx = dem.nx;
            const float* __restrict iu = invU;
            const float fccd = float(ccd), fzo = float(zo), fht = float(ht);
            const float fmd2 = md2 >= 0 ? float(md2) : std::numeric_limits<float>::infinity();
            const float invT = invU[t];
            const float nan = std::numeric_limits<float>::quiet_NaN();
            alignas(64) float si[kLinesBlock];
            const std::ptrdiff_t rowOff = std::ptrdiff_t(orow + q.sy * t) * nx + oc;
            const float* __restrict Zc = dem.z.data() + rowOff;
            CellState* __restrict st = state + rowOff;
            float* __restrict al = kAlt ? alt + rowOff : nullptr;
            float* __restrict sh = kShadow ? shadow + rowOff : nullptr;
            float* __restrict Sc = q.s.data() + q.slot(t);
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
            for (int u = ub; u < seqBegin; ++u) Sc[u] = bk[u - ub] > si[u - ub] ? bk[u - ub] : si[u - ub];
            if (seqBegin < ue) {
                const float* __restrict sp = q.s.data() + q.slot(t - 1);
                int u = seqBegin;
                switch (K) {  // the common counts with the chains in registers (lineChains)
                    case 2: u = lineChains<2>(sp, Sc, bk, iu, t, ub, u, ue); break;
                    case 3: u = lineChains<3>(sp, Sc, bk, iu, t, ub, u, ue); break;
                    case 4: u = lineChains<4>(sp, Sc, bk, iu, t, ub, u, ue); break;
                    case 6: u = lineChains<6>(sp, Sc, bk, iu, t, ub, u, ue); break;
                    case 8: u = lineChains<8>(sp, Sc, bk, iu, t, ub, u, ue); break;
                    default: break;
                }
                for (; u < ue; ++u) {  // S(u, t) from S(u - K, t): K independent chains
                    const int r = u - K * t;
                    const float w = float(r) * iu[u];
                    const float s0 = sp[u - K], s1 = Sc[u - K];
                    const float sI = std::fma(w, r == 0 ? s0 : s1, (1.0f - w) * s0);  // as lineChains (written out: the -O1 sanitizer build fuses nothing)
                    Sc[u] = bk[u - ub] > sI ? bk[u - ub] : sI;
                }
            }
            // Classification (as rowSegment's; branch-free), in forward order through local arrays:
            // GCC does not vectorise a loop that mixes bytes and floats accessed in reverse
            // (kSx = -1), so the reversed reads and writes are loops of one type each.
            alignas(64) std::uint8_t codes[kLinesBlock];
            alignas(64) float zf[kLinesBlock], af[kLinesBlock], hf[kLinesBlock];
            if constexpr (kSx < 0)  // (kSx = 1: read and written in place; a copy would be a memcpy call)
                for (int u = ub; u < ue; ++u) zf[u - ub] = Zc[kSx * u];
            unsigned vis = 0;  // (at most a block: 32-bit lanes when vectorised)
            for (int i = 0; i < ue - ub; ++i) {
                const float sc = Sc[ub + i];
                const float zc = kSx > 0 ? Zc[ub + i] : zf[i];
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
                if constexpr (kSx > 0) st[ub + i] = CellState(code);
                else codes[i] = code;
                if constexpr (kAlt) af[i] = valid && inRange ? std::max(zc, fzo + sc * Dv[i] + curv) : nan;
                if constexpr (kShadow) hf[i] = valid && inRange ? fzo + sc * Dv[i] + curv : nan;
                vis += unsigned(valid & inRange & v);
            }
            if constexpr (kSx < 0)
                for (int u = ub; u < ue; ++u) st[kSx * u] = CellState(codes[u - ub]);
            if constexpr (kAlt)
                for (int u = ub; u < ue; ++u) al[kSx * u] = af[u - ub];
            if constexpr (kShadow)
                for (int u = ub; u < ue; ++u) sh[kSx * u] = hf[u - ub];
            tally.visible += vis;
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
    // Without the bracket and the altitudes (the states alone) the cells are rowGroup's (one
    // row): the same arithmetic, laid out for speed; these loops remain for the others.
    template <int kSx, bool kBracket, bool kAlt, bool kShadow>
    void rowSegment(QuadrantRing& q, int t, int u0, int u1, const float* axisY, Tally& tally) const {
        if constexpr (!kBracket && !kAlt && !kShadow) {  // the states alone: laid out for speed (rowGroup)
            rowGroup<kSx>(q, t, 1, u0, u1, axisY, tally);
            return;
        }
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

        [[maybe_unused]] const float absZo = std::abs(fzo), absHtZo = std::abs(fht) + absZo;  // (bracket)
        // Classification of (u, t) with swept slope sc: see classify(); branch-free.
        [[maybe_unused]] const int quad = q.index();
        auto finish = [&](int u, float d2, float D, float invD, float sc, std::size_t& visCount) {
            const float zc = Zc[kSx * u];
            const float curv = fccd * d2;
            const float targetSlope = (zc + fht - curv - fzo) * invD;
            const bool valid = zc == zc;
            const bool inRange = d2 <= fmd2;
            bool v = targetSlope >= sc;
            // Exact method: the verdict of a cell left out is the bracket's (the target's slope
            // above H or below L), not the float S's: S, interpolated, may stray out of the
            // bracket by its roundings. (Re-checked cells get R3's.)
            if constexpr (kBracket) v = targetSlope > Hc[u];
            const std::uint8_t code = !valid ? std::uint8_t(CellState::NoData)
                                             : (!inRange ? std::uint8_t(CellState::OutOfRange)
                                                         : (v ? std::uint8_t(CellState::Visible)
                                                              : std::uint8_t(CellState::Invisible)));
            st[kSx * u] = CellState(code);
            if constexpr (kAlt && !kBracket) {  // (the exact method's: below)
                const float a = std::max(zc, fzo + sc * D + curv);
                al[kSx * u] = valid && inRange ? a : nan;
            }
            if constexpr (kShadow) sh[kSx * u] = valid && inRange ? fzo + sc * D + curv : nan;
            visCount += std::size_t(valid & inRange & v);
            if constexpr (kBracket) {
                if (valid && inRange) {
                    // Re-checked: the verdict is uncertain (the target's slope, widened by its
                    // rounding bound, meets the bracket, itself on the safe side of its real
                    // value: see slopeErr), or, with the altitude wanted, the altitude is (the
                    // ground's slope not clearly above the bracket: the lowest visible altitude
                    // may be above the ground, and only the exact walk gives it; issue 12, exact
                    // heights). One rounding bound, the target slope's, serves the ground's too.
                    const float err = slopeErr(std::abs(zc) + std::abs(curv) + absHtZo, invD);
                    const float groundSlope = (zc - curv - fzo) * invD;
                    const float tolT = err, tolG = err;
                    // L raised by the near-observer bound, as bracketRow's (the same cells re-checked).
                    const float near = nearLower(quad, u, t);
                    const float lower = Lc[u] > near ? Lc[u] : near;
                    const bool verdictUncertain = targetSlope + tolT >= lower && targetSlope - tolT <= Hc[u];
                    const bool altUncertain = kAlt && exactAltitude && groundSlope - tolG <= Hc[u];
                    if (verdictUncertain || altUncertain) tally.uncertain.push_back(std::size_t(rowOff + kSx * u));
                    // The altitude (the sweep's estimate where not re-checked) in double from
                    // the float inputs: sc D is exact there and nothing is left to contract, so
                    // every kernel (with the shadow or not) gives the same bits; GCC fuses the
                    // float expression above differently from one kernel to another. With exact
                    // heights and the ground's slope above H, the altitude is the ground.
                    if constexpr (kAlt)
                        al[kSx * u] = exactAltitude && !altUncertain
                                          ? zc
                                          : float(std::max(double(zc), double(fzo) + double(sc) * double(D) + double(curv)));
                } else if constexpr (kAlt) {
                    al[kSx * u] = nan;
                }
            }
        };
        // L and H at (u, t) (see slopeUpper): zl0, zl1 the nodes of the segment s(u, t), at
        // distances dl1 <= dl2; zh the node of the other grid line's crossing before it (NaN:
        // none) at dh1 <= dl1; lo, hi the min / max of the two upwind cells' L / H.
        auto bracket = [&](int u, float zl0, float zl1, float zh, float dl1, float dl2, float dh1, float il1, float il2,
                           float ih1, float lo, float hi) {
            if constexpr (kBracket) {
                const float lb = slopeLower(minBoth(zl0, zl1), fzo, fccd, absZo, dl1, dl2, il1, il2);
                const float zmax = maxValid(maxValid(zl0, zl1), zh);
                const float ub = zh == zh ? slopeUpper(zmax, fzo, fccd, absZo, dh1, dl2, ih1, il2)
                                          : slopeUpper(zmax, fzo, fccd, absZo, dl1, dl2, il1, il2);
                Lc[u] = lb > lo ? lb : lo;  // NaN (nodata) never counts
                Hc[u] = ub > hi ? ub : hi;
            }
        };
        // The distance of node (i, r) of the quadrant and its inverse, r = t, t - 1, t - 2: row t's
        // written to the ring here, as bracketRow does (the same floats).
        if constexpr (kBracket) ringDistances(q, t, u0, u1);
        [[maybe_unused]] auto nodeDist = [&](int i, int r) { return q.dist[q.slot(r) + std::size_t(i)]; };
        [[maybe_unused]] auto nodeInv = [&](int i, int r) { return q.invDist[q.slot(r) + std::size_t(i)]; };
        [[maybe_unused]] const float* __restrict Zpp =
            kBracket && t >= 2 ? dem.z.data() + (prevOff - std::ptrdiff_t(q.sy) * nx) : nullptr;

        if (u0 == 1) {  // the cell on the observer's column (the y half-line), read by u = 1
            Sc[0] = axisY[t];
            if constexpr (kBracket) {
                Lc[0] = axisLo(axisY[t]);  // the axis line's float S, widened by its rounding
                Hc[0] = axisHi(axisY[t]);
            }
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
                if constexpr (kBracket) {
                    // s(u, t): row t - 1, columns [u - 1, u]; before it column u - 1 between rows
                    // t - 2 and t - 1 (none for (1, 2): node (0, 0) is the observer's).
                    const bool other = !(u == 1 && t == 2);
                    bracket(u, zB, zA, other ? Zpp[kSx * (u - 1)] : nan, nodeDist(u - 1, t - 1), nodeDist(u, t - 1),
                            other ? nodeDist(u - 1, t - 2) : 1.0f, nodeInv(u - 1, t - 1), nodeInv(u, t - 1),
                            other ? nodeInv(u - 1, t - 2) : 1.0f, std::min(Lp[u], Lp[u - 1]),
                            std::max(Hp[u], Hp[u - 1]));
                }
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
                if constexpr (kBracket) {  // s(t, t): the node (t - 1, t - 1)
                    const float dn = nodeDist(u - 1, u - 1), in = nodeInv(u - 1, u - 1);
                    bracket(u, z, z, nan, dn, dn, dn, in, in, in, Lp[u - 1], Hp[u - 1]);
                }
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
                if constexpr (kBracket) {
                    // s(u, t): column u - 1, rows [t - 1, t]; before it row t - 1 between columns
                    // u - 2 and u - 1 (none for (2, 1): node (0, 0) is the observer's).
                    const bool other = !(u == 2 && t == 1);
                    bracket(u, zB, zA, other ? Zp[kSx * (u - 2)] : nan, nodeDist(u - 1, t - 1), nodeDist(u - 1, t),
                            other ? nodeDist(u - 2, t - 1) : 1.0f, nodeInv(u - 1, t - 1), nodeInv(u - 1, t),
                            other ? nodeInv(u - 2, t - 1) : 1.0f, std::min(Lc[u - 1], Lp[u - 1]),
                            std::max(Hc[u - 1], Hp[u - 1]));
                }
                finish(u, d2, D, invD, sc, vis);
            }
        }
        tally.visible += vis;
    }

    // ---- The exact method's near-observer lower bound (issue 12) ----
    // L is a min over the sweep's tree: a ray's blocker next to the observer counts in L only if
    // every path of the tree passes it, and from a low observer (N48W125 from 2 m: 99 % of the
    // hidden cells blocked within 5 crossings) most re-checks were hidden cells with L below
    // their slope. A second lower bound, along rays from the observer: the x-dominant targets
    // (u, t) of a quadrant with t/u in bin b (ratio r in [b/NB, (b + 1)/NB]) cross column a
    // (1 <= a <= kNearColumns < u) at row a r, inside [a r1, a r2] with r1 = (b - 1)/NB,
    // r2 = (b + 2)/NB (a bin to each side: the float index t (1/u) NB may be one off); the
    // crossing's height is at least the least of the heights interpolated at a r1 and a r2 and of
    // the nodes between (linear along the column), its distance between those two points'. So
    //     near[b] = max over a of slopeLower(that height, those distances)
    // is at most R3's S of every such target (the max over its column crossings 1 .. kNearColumns,
    // a subset of its crossings; a column whose interval meets a nodata node is left out: that
    // crossing may not count). The y-dominant octant mirrors it (rows, u/t). Heights
    // interpolated in float are lowered by 4u |z| first, their rounding.
    static constexpr int kNearBins = 256;
    static constexpr int kNearColumns = 5;

    // near[0 .. kNearBins] of quadrant (sx, sy), octant yDominant, over uMax x tMax nodes.
    void nearBounds(int sx, int sy, bool yDominant, int uMax, int tMax, float* near) const {
        const float fccd = float(ccd), fzo = float(zo), absZo = std::abs(fzo);
        const float fcx = float(cx), fcy = float(cy);
        const float ninf = -std::numeric_limits<float>::infinity();
        const int aMax = std::min(kNearColumns, yDominant ? tMax : uMax), yMax = yDominant ? uMax : tMax;
        // The nodes (a, y), a = 1 .. aMax along the dominant axis, y = 0 .. min(a, yMax), once.
        float zn[kNearColumns + 1][kNearColumns + 1];
        for (int a = 1; a <= aMax; ++a)
            for (int y = 0; y <= std::min(a, yMax); ++y) {
                const int i = oc + sx * (yDominant ? y : a), j = orow + sy * (yDominant ? a : y);
                zn[a][y] = dem.z[dem.index(i, j)];
            }
        const float ca = yDominant ? fcy : fcx, cyy = yDominant ? fcx : fcy;
        for (int b = 0; b <= kNearBins; ++b) {
            const float r1 = std::max(0.0f, float(b - 1) / kNearBins), r2 = std::min(1.0f, float(b + 2) / kNearBins);
            // Distances along the ratios r1, r2 per unit of a: d = a sqrt(ca^2 + (r cyy)^2).
            const float s1 = std::sqrt(ca * ca + (r1 * cyy) * (r1 * cyy)), s2 = std::sqrt(ca * ca + (r2 * cyy) * (r2 * cyy));
            const float is1 = 1.0f / s1, is2 = 1.0f / s2;
            float best = ninf;
            for (int a = 1; a <= aMax; ++a) {
                const float y1 = float(a) * r1, y2 = float(a) * r2;
                const int j1 = int(y1), j2 = std::min(int(std::ceil(y2)), a);
                if (j2 > yMax) break;
                const float* zc = zn[a];
                float top = 0.0f;
                bool nodata = false;
                for (int jj = j1; jj <= j2; ++jj) {
                    nodata |= zc[jj] != zc[jj];
                    top = std::max(top, std::abs(zc[jj]));
                }
                if (nodata) continue;
                auto at = [&](float y) {  // linear along the column between its two nodes
                    const int j = std::min(int(y), j2 - (j2 > j1 ? 1 : 0));
                    const float f = y - float(j);
                    return j + 1 <= j2 ? (1.0f - f) * zc[j] + f * zc[j + 1] : zc[j];
                };
                // The least height on [y1, y2]: an end's, or a node's strictly between.
                float zmin = std::min(at(y1), at(y2));
                for (int jj = j1 + 1; jj < j2; ++jj)
                    if (float(jj) > y1 && float(jj) < y2) zmin = std::min(zmin, zc[jj]);
                zmin -= 4.0f / 16777216.0f * top;
                const float fa = float(a), ia = 1.0f / fa;
                const float bound = slopeLower(zmin, fzo, fccd, absZo, fa * s1, fa * s2, ia * is1, ia * is2);
                best = bound > best ? bound : best;
            }
            near[b] = best;
        }
    }

    // Distances of nodes (u, t), u in [ub, ue), of a quadrant and their inverses (float, as the
    // cells' own in rowSegment), to d[u - ub], inv[u - ub].
    void nodeDistances(int t, int ub, int ue, float* __restrict d, float* __restrict inv) const {
        const float fcx = float(cx);
        const float dyf = float(t * cy), dy2 = dyf * dyf;
        for (int u = ub; u < ue; ++u) {
            const float dx = float(u) * fcx;
            d[u - ub] = std::sqrt(dx * dx + dy2);
            inv[u - ub] = 1.0f / d[u - ub];
        }
    }
    // Row t's node distances (positions [u0, u1), and 0 with u0 = 1) into the ring's slot of row t,
    // where the bracket kernels read rows t - 1 and t - 2 back.
    void ringDistances(QuadrantRing& q, int t, int u0, int u1) const {
        float* d = q.dist.data() + q.slot(t);
        float* inv = q.invDist.data() + q.slot(t);
        if (u0 == 1) nodeDistances(t, 0, 1, d, inv);
        nodeDistances(t, u0, u1, d + u0, inv + u0);
    }

    // The near-observer bound (nearBounds) of cell (u, t) of quadrant quad (QuadrantRing::index):
    // its bin's, for a cell beyond the bound's columns (rows) of its octant; -inf elsewhere or
    // without the tables.
    float nearLower(int quad, int u, int t) const {
        const float* nx0 = nearLo[quad][0];
        const float* ny0 = nearLo[quad][1];
        if (u > t) {
            if (nx0 && u > kNearColumns) return nx0[int(float(t) * invU[u] * float(kNearBins))];
        } else if (ny0 && t > kNearColumns) {
            return ny0[int(float(u) * invU[t] * float(kNearBins))];
        }
        return -std::numeric_limits<float>::infinity();
    }

    // ---- The exact method's bracket laid out for speed (issue 12) ----
    // rowSegment<kSx, true, false, false>'s L, H, states and re-check list (the verdict alone: no
    // altitude, no shadow), the same bounds (slopeLower, slopeUpper) without the swept slope S,
    // which only the altitudes read. Positions in blocks of kBlock: the rows' heights copied
    // forward (the quadrants with sx = -1 read them in reverse, which GCC does not vectorise), the
    // nodes' distances of rows t - 2 .. t in loops of their own, the y-dominant L and H (no
    // dependence along the row), the x-dominant bounds vectorised and only the two chains
    // L = max(lower, min(L(u - 1, t), L(u - 1, t - 1))), H = max(upper, H(u - 1, t - 1), H(u - 1, t))
    // sequential, then the classification.
    template <int kSx>
    void bracketRow(QuadrantRing& q, int t, int u0, int u1, const float* axisY, Tally& tally) const {
        const int nx = dem.nx;
        const int j = orow + q.sy * t;
        const std::ptrdiff_t rowOff = std::ptrdiff_t(j) * nx + oc;
        const std::ptrdiff_t prevOff = rowOff - std::ptrdiff_t(q.sy) * nx;
        const float* __restrict Zc = dem.z.data() + rowOff;
        const float* __restrict Zp = dem.z.data() + prevOff;
        const float* __restrict Zpp = t >= 2 ? Zp - std::ptrdiff_t(q.sy) * nx : nullptr;
        CellState* __restrict st = state + rowOff;
        float* __restrict Lc = q.lo.data() + q.slot(t);
        float* __restrict Hc = q.hi.data() + q.slot(t);
        const float* __restrict Lp = q.lo.data() + q.slot(t - 1);
        const float* __restrict Hp = q.hi.data() + q.slot(t - 1);
        const float fccd = float(ccd), fzo = float(zo), fht = float(ht);
        const float absZo = std::abs(fzo), absHtZo = std::abs(fht) + absZo;
        const float fmd2 = md2 >= 0 ? float(md2) : std::numeric_limits<float>::infinity();
        if (u0 == 1) {  // the cell on the observer's column (the y half-line), read by u = 1
            Lc[0] = axisLo(axisY[t]);
            Hc[0] = axisHi(axisY[t]);
        }
        // The nodes' distances: row t's written to the ring here (positions [u0, u1); 0 with
        // u0 = 1), rows t - 1 and t - 2 read from it (indexed by u).
        ringDistances(q, t, u0, u1);
        const float* __restrict Dt = q.dist.data() + q.slot(t);
        const float* __restrict It = q.invDist.data() + q.slot(t);
        const float* __restrict D1 = q.dist.data() + q.slot(t - 1);
        const float* __restrict I1 = q.invDist.data() + q.slot(t - 1);
        const float* __restrict D2 = t >= 2 ? q.dist.data() + q.slot(t - 2) : D1;
        const float* __restrict I2 = t >= 2 ? q.invDist.data() + q.slot(t - 2) : I1;
        // Heights at index u - ub + 2 (positions ub - 2 .. ue - 1), forward.
        constexpr int W = kBlock + 2;
        alignas(64) float zc[W], zp[W], zpp[W];
        alignas(64) float lb[kBlock], lbHi[kBlock], hb[kBlock], LN[kBlock];
        const int quad = q.index();
        alignas(64) std::uint8_t codes[kBlock], recheck[kBlock + 8];
        std::size_t vis = 0;
        for (int ub = u0; ub < u1; ub += kBlock) {
            const int ue = std::min(u1, ub + kBlock);
            const int lo = std::max(ub - 2, 0);  // (u = -1 is never read)
            for (int u = lo; u < ue; ++u) {
                const int k = u - ub + 2;
                zc[k] = Zc[kSx * u];
                zp[k] = Zp[kSx * u];
            }
            if (Zpp)
                for (int u = lo; u < ue; ++u) zpp[u - ub + 2] = Zpp[kSx * u];
            // y dominant: u in [ub, min(ue, t)). s(u, t) = row t - 1, columns [u - 1, u]; before
            // it column u - 1 between rows t - 2 and t - 1 (none for (1, 2)).
            const int yEnd = std::min(ue, t);
            for (int u = ub; u < yEnd; ++u) {
                const int k = u - ub + 2;
                const float zl0 = zp[k - 1], zl1 = zp[k];
                const float lower = slopeLower(minBoth(zl0, zl1), fzo, fccd, absZo, D1[u - 1], D1[u], I1[u - 1], I1[u]);
                const float zmax = maxValid(maxValid(zl0, zl1), zpp[k - 1]);
                const float upper = slopeUpper(zmax, fzo, fccd, absZo, D2[u - 1], D1[u], I2[u - 1], I1[u]);
                const float lp = Lp[u] < Lp[u - 1] ? Lp[u] : Lp[u - 1];
                const float hp = Hp[u] > Hp[u - 1] ? Hp[u] : Hp[u - 1];
                lb[u - ub] = lower > lp ? lower : lp;  // NaN (nodata) never counts
                hb[u - ub] = upper > hp ? upper : hp;
            }
            for (int u = ub; u < yEnd; ++u) {
                Lc[u] = lb[u - ub];
                Hc[u] = hb[u - ub];
            }
            if (t == 2 && ub == 1 && yEnd > 1) {  // (1, 2): node (0, 0) is the observer's, no crossing there
                const int u = 1;
                const float upper = slopeUpper(maxValid(zp[u - ub + 1], zp[u - ub + 2]), fzo, fccd, absZo, D1[u - 1], D1[u],
                                               I1[u - 1], I1[u]);
                const float hp = Hp[u] > Hp[u - 1] ? Hp[u] : Hp[u - 1];
                Hc[u] = upper > hp ? upper : hp;
            }
            // Diagonal u = t: s(t, t) is the node (t - 1, t - 1); (1, 1) has no crossing.
            bool neighbour = false;
            if (t >= ub && t < ue) {
                const int u = t, k = u - ub + 2;
                if (t == 1) {
                    Lc[u] = Hc[u] = kNoCrossing;
                    neighbour = true;
                } else {
                    const float z = zp[k - 1];
                    const float lower = slopeLower(z, fzo, fccd, absZo, D1[u - 1], D1[u - 1], I1[u - 1], I1[u - 1]);
                    const float upper = slopeUpper(z, fzo, fccd, absZo, D1[u - 1], D1[u - 1], I1[u - 1], I1[u - 1]);
                    Lc[u] = lower > Lp[u - 1] ? lower : Lp[u - 1];
                    Hc[u] = upper > Hp[u - 1] ? upper : Hp[u - 1];
                }
            }
            // x dominant: u in [max(ub, t + 1), ue). s(u, t) = column u - 1, rows [t - 1, t]; before
            // it row t - 1 between columns u - 2 and u - 1 (none for (2, 1)). The bounds first,
            // with H(u - 1, t - 1) folded in; then the chains.
            const int xb = std::max(ub, t + 1);
            if (xb < ue) {
                for (int u = xb; u < ue; ++u) {
                    const int k = u - ub + 2;
                    const float zl0 = zp[k - 1], zl1 = zc[k - 1];
                    const float lower = slopeLower(minBoth(zl0, zl1), fzo, fccd, absZo, D1[u - 1], Dt[u - 1], I1[u - 1], It[u - 1]);
                    // L(u, t) = max(lower, min(L(u - 1, t), p)), p = L(u - 1, t - 1), is the clamp of
                    // L(u - 1, t) to [a, b], a = lower (-inf for nodata), b = max(a, p).
                    const float a = lower == lower ? lower : -std::numeric_limits<float>::infinity();
                    const float pl = Lp[u - 1];
                    lb[u - xb] = a;
                    lbHi[u - xb] = pl > a ? pl : a;
                    const float zmax = maxValid(maxValid(zl0, zl1), zp[k - 2]);
                    const float upper = slopeUpper(zmax, fzo, fccd, absZo, D1[u - 2], Dt[u - 1], I1[u - 2], It[u - 1]);
                    hb[u - xb] = upper > Hp[u - 1] ? upper : Hp[u - 1];
                }
                if (t == 1 && xb == 2) {  // (2, 1): node (0, 0) is the observer's, no crossing there
                    const int u = 2, k = u - ub + 2;
                    const float upper = slopeUpper(maxValid(zp[k - 1], zc[k - 1]), fzo, fccd, absZo, D1[u - 1], Dt[u - 1],
                                                   I1[u - 1], It[u - 1]);
                    hb[0] = upper > Hp[1] ? upper : Hp[1];
                }
                // The chains, four positions a step: a clamp of a clamp is a clamp
                // (clamp(clamp(l, a1, b1), a2, b2) = clamp(l, clamp(a1, a2, b2), clamp(b1, a2, b2)))
                // and a max of maxes a max, so the four are composed off the chain and each
                // position's value is one clamp (one max) of the chain's value before the step:
                // the same values (min and max are exact), a quarter of the latency.
                auto clamp = [](float x, float a, float b) {
                    const float m = x > a ? x : a;
                    return m < b ? m : b;
                };
                float l = Lc[xb - 1], h = Hc[xb - 1];
                const int n = ue - xb;
                int i = 0;
                for (; i + 4 <= n; i += 4) {
                    const float A0 = lb[i], B0 = lbHi[i];
                    const float A1 = clamp(A0, lb[i + 1], lbHi[i + 1]), B1 = clamp(B0, lb[i + 1], lbHi[i + 1]);
                    const float A2 = clamp(A1, lb[i + 2], lbHi[i + 2]), B2 = clamp(B1, lb[i + 2], lbHi[i + 2]);
                    const float A3 = clamp(A2, lb[i + 3], lbHi[i + 3]), B3 = clamp(B2, lb[i + 3], lbHi[i + 3]);
                    const float M0 = hb[i], M1 = hb[i + 1] > M0 ? hb[i + 1] : M0;
                    const float M2 = hb[i + 2] > M1 ? hb[i + 2] : M1, M3 = hb[i + 3] > M2 ? hb[i + 3] : M2;
                    float* __restrict lo4 = Lc + xb + i;
                    float* __restrict hi4 = Hc + xb + i;
                    lo4[0] = clamp(l, A0, B0);
                    lo4[1] = clamp(l, A1, B1);
                    lo4[2] = clamp(l, A2, B2);
                    lo4[3] = clamp(l, A3, B3);
                    hi4[0] = M0 > h ? M0 : h;
                    hi4[1] = M1 > h ? M1 : h;
                    hi4[2] = M2 > h ? M2 : h;
                    hi4[3] = M3 > h ? M3 : h;
                    l = lo4[3];
                    h = hi4[3];
                }
                for (; i < n; ++i) {
                    l = clamp(l, lb[i], lbHi[i]);
                    h = hb[i] > h ? hb[i] : h;
                    Lc[xb + i] = l;
                    Hc[xb + i] = h;
                }
            }
            for (int u = ub; u < ue; ++u) LN[u - ub] = nearLower(quad, u, t);  // the near-observer bound
            // Classification (rowSegment's finish): the bracket's verdict; re-checked where the
            // target's slope, widened by its rounding bound, meets [max(L, near), H].
            unsigned v = 0;
            const int cb = neighbour ? ub + 1 : ub;
            for (int u = cb; u < ue; ++u) {
                const int k = u - ub + 2;
                const float z = zc[k];
                const float D = Dt[u], invD = It[u];
                const float d2 = D * D;
                const float curv = fccd * d2;
                const float targetSlope = (z + fht - curv - fzo) * invD;
                const bool valid = z == z;
                const bool inRange = d2 <= fmd2;
                const bool visible = targetSlope > Hc[u];
                const float err = slopeErr(std::abs(z) + std::abs(curv) + absHtZo, invD);
                const float lower = Lc[u] > LN[u - ub] ? Lc[u] : LN[u - ub];
                const bool uncertain = (targetSlope + err >= lower) & (targetSlope - err <= Hc[u]);
                codes[u - ub] = !valid ? std::uint8_t(CellState::NoData)
                                       : (!inRange ? std::uint8_t(CellState::OutOfRange)
                                                   : (visible ? std::uint8_t(CellState::Visible)
                                                              : std::uint8_t(CellState::Invisible)));
                recheck[u - ub] = std::uint8_t(valid & inRange & uncertain);
                v += unsigned(valid & inRange & visible);
            }
            std::memset(recheck + (ue - ub), 0, 8);
            if constexpr (kSx > 0) std::memcpy(st + cb, codes + (cb - ub), std::size_t(ue - cb));
            else
                for (int u = cb; u < ue; ++u) st[kSx * u] = CellState(codes[u - ub]);
            // The re-checked cells (a few per cent on most rows): eight flags at a time.
            for (int u = cb; u < ue; u += 8) {
                std::uint64_t any = 0;
                std::memcpy(&any, recheck + (u - ub), 8);  // (recheck has kBlock + 8 bytes, zeroed past ue)
                if (!any) continue;
                for (int w = u; w < std::min(ue, u + 8); ++w)
                    if (recheck[w - ub]) tally.uncertain.push_back(std::size_t(rowOff + kSx * w));
            }
            vis += v;
            if (neighbour) {  // (1, 1): classified in double precision, as rowSegment does
                const double dd2 = dist2(oc + kSx, j);
                classify<true>(std::size_t(rowOff + kSx), dd2, std::sqrt(dd2), kNoCrossing, kNoCrossing, kNoCrossing, tally);
            }
        }
        tally.visible += vis;
    }

    // ---- The 1-line sweep laid out for speed (issue 12) ----
    // rowSegment's arithmetic cell for cell (the same expressions, hence the same roundings and
    // the same fused multiply-adds: bit-identical output, tests/engine/test_terrain_reference.cpp),
    // reorganised. Where the time of the plain loop went (perf, N48W125, 1 thread): 60 % in the
    // x-dominant loop, ~45 instructions a cell (a sqrt, a division, three tables, the
    // classification) issued one cell at a time behind S(u - 1, t); 20 % in the y-dominant loop of
    // the quadrants with sx = -1, which GCC does not vectorise (bytes and floats accessed in
    // reverse in one loop); the scheduler ~3 %; not memory (the floor is 4x below). So:
    //   - positions go in blocks of kBlock: the distances (d2, D, 1/D) first, in a loop of their
    //     own; the y-dominant S in a loop of floats only; the classification last, in forward
    //     order through local arrays: all three vectorise, in either direction;
    //   - the x-dominant part keeps in its sequential loop only what depends on the row's own
    //     chain, S = max(slope, w1 S(u - 1, t) + w S(u - 1, t - 1)); the slopes and weights are
    //     computed before, vectorised (xSlopes);
    //   - that loop runs the G <= kGroupRows rows of a row group at once (the scheduler's unit,
    //     engine/terrain.cpp): row t + 1 at u reads only S(u - 1, t) of row t, so within a step
    //     the rows' chains are independent and their latencies (a multiply-add and a max, about
    //     8 cycles) overlap. Before the stretch u >= t0 + G where every row of the group is x
    //     dominant, each row's head (y dominant, diagonal, its first x-dominant cells) is done
    //     row after row (rowHead).
    static constexpr int kBlock = 256;
    static constexpr int kGroupRows = 4;

    // d2, D and 1/D of positions [ub, ue) of row t (index u - ub), as rowSegment's.
    void rowDistances(int t, int ub, int ue, float* __restrict d2v, float* __restrict Dv,
                      float* __restrict invDv) const {
        const float fcx = float(cx);
        const float dyf = float(t * cy), dy2 = dyf * dyf;
        for (int u = ub; u < ue; ++u) {
            const float dx = float(u) * fcx;
            const float d2 = dx * dx + dy2;
            const float D = std::sqrt(d2);
            d2v[u - ub] = d2;
            Dv[u - ub] = D;
            invDv[u - ub] = 1.0f / D;
        }
    }

    // Classification (the states) of positions [ub, ue) of the row at raster offset rowOff
    // (+ kSx u) with swept slopes Sc[u] and distances at index u - ub: rowSegment's finish
    // (branch-free; the same expression, whose one multiply-add GCC fuses alike in any loop: the
    // curvature drop's only use), in forward order through local arrays (as linesBlock's). The
    // altitudes are not written here: in rowSegment's finish GCC fuses their multiply-adds or not
    // depending on how each loop was compiled (vectorised or not, the blocks its selects make), so
    // only the loops themselves give the same bits: with an altitude wanted, rowSegment's code runs.
    template <int kSx>
    std::size_t classifyRow(std::ptrdiff_t rowOff, const float* __restrict Sc, int ub, int ue,
                            const float* __restrict d2v, const float* __restrict invDv) const {
        const float* __restrict Zc = dem.z.data() + rowOff;
        CellState* __restrict st = state + rowOff;
        const float fccd = float(ccd), fzo = float(zo), fht = float(ht);
        const float fmd2 = md2 >= 0 ? float(md2) : std::numeric_limits<float>::infinity();
        alignas(64) std::uint8_t codes[kBlock];
        alignas(64) float zf[kBlock];
        if constexpr (kSx < 0)  // (kSx = 1: read and written in place; a copy would be a memcpy call)
            for (int u = ub; u < ue; ++u) zf[u - ub] = Zc[kSx * u];
        unsigned vis = 0;  // (at most a block: 32-bit lanes when vectorised)
        for (int i = 0; i < ue - ub; ++i) {
            const float sc = Sc[ub + i];
            const float zc = kSx > 0 ? Zc[ub + i] : zf[i];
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
            if constexpr (kSx > 0) st[ub + i] = CellState(code);
            else codes[i] = code;
            vis += unsigned(valid & inRange & v);
        }
        if constexpr (kSx < 0)
            for (int u = ub; u < ue; ++u) st[kSx * u] = CellState(codes[u - ub]);
        return vis;
    }

    // Row t's head, positions [a, b) (one block; every position before a done): y dominant
    // (vectorised), the diagonal, and x-dominant cells one by one (fewer than kGroupRows: the
    // rest is rowsTail's), then the classification.
    template <int kSx>
    void rowHead(QuadrantRing& q, int t, int a, int b, const float* axisY, Tally& tally) const {
        const int nx = dem.nx;
        const int j = orow + q.sy * t;
        const std::ptrdiff_t rowOff = std::ptrdiff_t(j) * nx + oc;
        const float* __restrict Zc = dem.z.data() + rowOff;
        const float* __restrict Zp = dem.z.data() + (rowOff - std::ptrdiff_t(q.sy) * nx);
        float* __restrict Sc = q.s.data() + q.slot(t);
        const float* __restrict Sp = q.s.data() + q.slot(t - 1);
        const float fccd = float(ccd), fzo = float(zo);
        alignas(64) float d2v[kBlock], Dv[kBlock], invDv[kBlock];
        rowDistances(t, a, b, d2v, Dv, invDv);
        if (a == 1) Sc[0] = axisY[t];  // the cell on the observer's column (the y half-line)

        const int yEnd = std::min(b, t);
        if (a < yEnd) {
            const float invT = invU[t], rf = fracU[t], rif = invFracU[t];
            for (int u = a; u < yEnd; ++u) {
                const float w = float(u) * invT, w1 = 1.0f - w;
                const float D = Dv[u - a], invD = invDv[u - a];
                const float dp = D * rf, invDp = invD * rif;
                const float zA = Zp[kSx * u], zB = Zp[kSx * (u - 1)];
                const float zx = w1 * zA + w * zB;  // linear along the crossed grid line (R3)
                const float curvP = fccd * dp * dp;
                const float slope = (zx - curvP - fzo) * invDp;
                const float si = w1 * Sp[u] + w * Sp[u - 1];
                Sc[u] = slope > si ? slope : si;  // NaN slope (nodata crossing) never blocks
            }
        }
        bool neighbour = false;  // (1, 1): no grid line strictly between it and the observer
        if (t >= a && t < b) {
            const int u = t;
            if (t == 1) {
                Sc[u] = kNoCrossing;
                neighbour = true;
            } else {
                const float D = Dv[u - a], invD = invDv[u - a];
                const float dp = D * fracU[u], invDp = invD * invFracU[u];
                const float z = Zp[kSx * (u - 1)];
                const float curvP = fccd * dp * dp;
                const float slope = (z - curvP - fzo) * invDp;
                const float si = Sp[u - 1];
                Sc[u] = slope > si ? slope : si;
            }
        }
        const int xBegin = std::max(a, t + 1);
        if (xBegin < b) {
            const float ft = float(t);
            float sPrev = Sc[xBegin - 1];
            for (int u = xBegin; u < b; ++u) {
                const float w = std::min(1.0f, ft * invU[u]), w1 = 1.0f - w;
                const float D = Dv[u - a], invD = invDv[u - a];
                const float dp = D * fracU[u], invDp = invD * invFracU[u];
                const float zA = Zc[kSx * (u - 1)], zB = Zp[kSx * (u - 1)];
                const float zx = w1 * zA + w * zB;
                const float curvP = fccd * dp * dp;
                const float slope = (zx - curvP - fzo) * invDp;
                const float si = w1 * sPrev + w * Sp[u - 1];
                const float sc = slope > si ? slope : si;
                Sc[u] = sc;
                sPrev = sc;
            }
        }
        std::size_t vis;
        if (neighbour) {  // a = 1: classified in double precision, as rowSegment does
            const double dd2 = dist2(oc + kSx, j);
            classify<false>(std::size_t(rowOff + kSx), dd2, std::sqrt(dd2), kNoCrossing, kNoCrossing, kNoCrossing, tally);
            vis = classifyRow<kSx>(rowOff, Sc, 2, b, d2v + 1, invDv + 1);
        } else {
            vis = classifyRow<kSx>(rowOff, Sc, a, b, d2v, invDv);
        }
        tally.visible += vis;
    }

    // Positions [s, e) (one block, s >= t0 + G: every row x dominant) of the G rows t0 ..
    // t0 + G - 1, the slopes and weights first (vectorised), then the G chains side by side.
    template <int kSx, int G>
    void rowsTail(QuadrantRing& q, int t0, int s, int e, Tally& tally) const {
        const int nx = dem.nx;
        const float fccd = float(ccd), fzo = float(zo);
        alignas(64) float d2v[G][kBlock], Dv[G][kBlock], invDv[G][kBlock];
        alignas(64) float slope[G][kBlock], wv[G][kBlock], w1v[G][kBlock];
        std::ptrdiff_t rowOff[G];
        float* S[G + 1];  // S[0]: row t0 - 1, S[k + 1]: row t0 + k
        S[0] = q.s.data() + q.slot(t0 - 1);
        for (int k = 0; k < G; ++k) {
            const int t = t0 + k;
            S[k + 1] = q.s.data() + q.slot(t);
            rowOff[k] = std::ptrdiff_t(orow + q.sy * t) * nx + oc;
            rowDistances(t, s, e, d2v[k], Dv[k], invDv[k]);
            const float* __restrict Zc = dem.z.data() + rowOff[k];
            const float* __restrict Zp = dem.z.data() + (rowOff[k] - std::ptrdiff_t(q.sy) * nx);
            const float* __restrict Di = Dv[k];
            const float* __restrict iDi = invDv[k];
            float* __restrict sl = slope[k];
            float* __restrict wk = wv[k];
            float* __restrict w1k = w1v[k];
            const float ft = float(t);
            for (int u = s; u < e; ++u) {
                const float w = std::min(1.0f, ft * invU[u]), w1 = 1.0f - w;
                const float D = Di[u - s], invD = iDi[u - s];
                const float dp = D * fracU[u], invDp = invD * invFracU[u];
                const float zA = Zc[kSx * (u - 1)], zB = Zp[kSx * (u - 1)];
                const float zx = w1 * zA + w * zB;
                const float curvP = fccd * dp * dp;
                sl[u - s] = (zx - curvP - fzo) * invDp;
                wk[u - s] = w;
                w1k[u - s] = w1;
            }
        }
        // p[k]: S(u - 1) of row t0 - 1 + k.
        float p[G + 1];
        for (int k = 0; k <= G; ++k) p[k] = S[k][s - 1];
        const float* __restrict below = S[0];
        for (int u = s; u < e; ++u) {
            const int i = u - s;
            float n[G];
            for (int k = 0; k < G; ++k) {
                const float w1 = w1v[k][i], w = wv[k][i];
                const float si = w1 * p[k + 1] + w * p[k];
                n[k] = slope[k][i] > si ? slope[k][i] : si;  // NaN slope (nodata crossing) never blocks
            }
            p[0] = below[u];
            for (int k = 0; k < G; ++k) {
                S[k + 1][u] = n[k];
                p[k + 1] = n[k];
            }
        }
        std::size_t vis = 0;
        for (int k = 0; k < G; ++k)
            vis += classifyRow<kSx>(rowOff[k], S[k + 1], s, e, d2v[k], invDv[k]);
        tally.visible += vis;
    }

    // Positions [u0, u1) (u0 >= 1) of the G rows t0 .. t0 + G - 1 (1 <= G <= kGroupRows) of
    // quadrant q: rows t0 - 1 done up to u1, and every row of the group up to u0.
    template <int kSx>
    void rowGroup(QuadrantRing& q, int t0, int G, int u0, int u1, const float* axisY, Tally& tally) const {
        for (int ub = u0; ub < u1; ub += kBlock) {
            const int ue = std::min(u1, ub + kBlock);
            const int xs = t0 + G;  // every row of the group is x dominant from here
            const int hEnd = std::min(ue, xs);
            if (ub < hEnd)
                for (int k = 0; k < G; ++k) rowHead<kSx>(q, t0 + k, ub, hEnd, axisY, tally);
            const int s = std::max(ub, xs);
            if (s >= ue) continue;
            switch (G) {
                case 1: rowsTail<kSx, 1>(q, t0, s, ue, tally); break;
                case 2: rowsTail<kSx, 2>(q, t0, s, ue, tally); break;
                case 3: rowsTail<kSx, 3>(q, t0, s, ue, tally); break;
                default: rowsTail<kSx, kGroupRows>(q, t0, s, ue, tally); break;
            }
        }
    }
};

// Max slope (z(c) - c(d) - z_o)/d over crossings c of grid lines strictly between observer o and
// target t (R3), in double precision; -inf when there is none. The walk stops early, returning a
// slope > stopAbove, as soon as one exceeds stopAbove. ccOverD: curvature coefficient / earth
// diameter. (engine/terrain_exact.cpp)
double maxCrossingSlopeR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t, double ccOverD,
                          double stopAbove = std::numeric_limits<double>::infinity());

// The exact method's re-check: the cells in `uncertain` get their state (and, when
// out.lowestVisible is not empty, their lowest visible altitude) from the exact R3 walk, on
// `threads` threads. Returns the change in the number of visible cells.
long long recheckR3(const Heightfield& dem, glm::ivec2 obs, double zo, double ccOverD, double targetHeight,
                    const std::vector<std::size_t>& uncertain, int threads, Viewshed& out);

}  // namespace vantage::terrain_sweep
