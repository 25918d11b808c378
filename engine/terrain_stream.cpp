// Streaming viewsheds (terrain_stream.h): the sweep of engine/terrain.cpp, band by band.
//
// Layout. The sweep's steps are bands of B rows in t = |j - orow| (t in [tA, tA + B)), the same
// on both sides. Per side (south: j = orow + t, north: j = orow - t) the window of a step holds
// the DEM rows t in [max(0, tA - K), min(tA + B, tEnd)) over the columns of the selected
// quadrants, in raster order: a Heightfield of its own whose row 0 is the window's first raster
// row, so that the kernels, which only ever use offsets from the observer (oc, orow) and the
// raster's row length, run on it unchanged with oc and orow moved into the window's frame
// (orow falls outside the window: only rows of the window are touched). The outputs of a step
// (state, altitudes) go to buffers laid out like the window. Two windows and two output buffers
// a side: while the worker threads sweep band k, the calling thread hands band k - 1 to the sink
// and reads band k + 1 into the window that band k - 1 has released.
//
// Same computation as ViewshedSolver::Impl::solve, step by step: the observer and the x
// half-lines once (on the observer's row), the y half-lines resumed band by band
// (SlopeSweep::axisLine from k0), the quadrants' rows through parallel::RowChains with the same
// rings, claim lags and chunks, over the rows of the band. The kernels and their inputs are the
// same, so are the results, bit for bit.
#include "engine/terrain_stream.h"

#include "engine/error.h"
#include "engine/parallel.h"
#include "engine/scratch_buffer.h"
#include "engine/terrain_sweep.h"
#include "engine/timing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <future>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace vantage {

void HeightfieldRowSource::readRows(int row0, int rows, int col0, int cols, float* dst, std::size_t stride) {
    for (int r = 0; r < rows; ++r)
        std::copy_n(dem_.z.data() + dem_.index(col0, row0 + r), std::size_t(cols), dst + std::size_t(r) * stride);
}

namespace {

using namespace terrain_sweep;

// One side of the observer's row: sy = +1 south (rows orow + t), -1 north (rows orow - t).
struct Side {
    int sy = 1;
    bool active = false;  // a selected quadrant lies on this side
    int tEnd = 1;         // rows t = 1 .. tEnd - 1 (tEnd: cells on the y half-line, the observer's included)
    int c0 = 0, c1 = 0;   // columns held
    Heightfield win[2];   // the windows (the one swept, the one being read)
    int tw0[2] = {0, 0}, tw1[2] = {0, 0};  // t range each window holds
    SweepVector<CellState> state[2];       // outputs of each window, laid out like it
    SweepVector<float> alt[2], shadow[2];

    int width() const { return c1 - c0; }
    // The window's row of t, and the raster row of the window's row 0.
    int windowRow(int b, int t) const { return sy > 0 ? t - tw0[b] : tw1[b] - 1 - t; }
    int firstRasterRow(int orow, int b) const { return sy > 0 ? orow + tw0[b] : orow - (tw1[b] - 1); }
};

}  // namespace

StreamedViewshed streamViewshed(DemRowSource& src, glm::ivec2 obs, const ViewshedOptions& opt,
                                const ViewshedRowSink& sink, const StreamOptions& so) {
    const int nx = src.width(), ny = src.height();
    const double cellX = src.cellX(), cellY = src.cellY();
    if (nx <= 0 || ny <= 0) throw InputError("DEM: empty raster or size mismatch", "dem");
    if (!(cellX > 0 && cellY > 0 && std::isfinite(cellX) && std::isfinite(cellY)))
        throw InputError("DEM: cell size must be positive", "dem");
    checkOptions(opt);
    if (opt.method != ViewshedMethod::Sweep)
        throw InputError("method", "method", "streamViewshed computes the sweep only (the exact method's re-check reads all rows)");
    const unsigned quads = so.quadrants & kAllQuadrants;
    if (quads == 0) throw InputError("quadrants", "quadrants", "expected at least one quadrant");
    checkObserverCell(nx, ny, obs, 0.0f);  // the bounds (the ground is checked once read)

    StreamedViewshed res;
    res.observerCell = obs;
    const bool wantAlt = opt.lowestVisible, wantShadow = opt.shadowAltitude;
    const int lines = opt.sweepLines;
    const int H = lines;  // rows before t that row t reads (DEM and slopes)
    // Sweep threads: as asked; 0 (all hardware threads): one fewer with prefetch, since the
    // calling thread reads and writes meanwhile (on 2 cores, 2 sweep threads and the I/O thread
    // took 15 % more CPU time and 10 % more wall time than 1 and 1 under load).
    const int T = opt.threads == 0 && so.prefetch ? std::max(1, parallel::resolveThreads(0) - 1)
                                                  : parallel::resolveThreads(opt.threads);
    int B = so.bandRows;
    if (B <= 0) B = src.blockRows() > 0 ? std::clamp(src.blockRows(), 64, 512) : 256;
    const double ccOverD = opt.curvatureCoefficient / kEarthDiameter;
    const double md2 = opt.maxDistance > 0 ? opt.maxDistance * opt.maxDistance : -1.0;

    // Quadrant q as in terrain.cpp: sx = (q & 1) ? -1 : 1, sy = (q & 2) ? -1 : 1; its bit in
    // StreamOptions::quadrants: SE 1 (q 0), SW 2 (q 1), NE 4 (q 2), NW 8 (q 3).
    auto selected = [&](int q) { return (quads >> q) & 1u; };
    const bool east = selected(0) || selected(2), west = selected(1) || selected(3);
    const int C0 = west ? 0 : obs.x, C1 = east ? nx : obs.x + 1;  // columns of the observer's row

    // Half-line lengths (cells, the observer included) in the directions +x, -x, +y, -y.
    const int len[4] = {nx - obs.x, obs.x + 1, ny - obs.y, obs.y + 1};

    // Tables as the solver's (1/u, (u-1)/u, u/(u-1) for u up to max(nx, ny)).
    const int L = std::max(nx, ny) + 1;
    std::vector<float> invU(std::size_t(L), 0.0f), fracU(std::size_t(L), 0.0f), invFracU(std::size_t(L), 0.0f);
    for (int u = 1; u < L; ++u) {
        invU[std::size_t(u)] = float(1.0 / u);
        fracU[std::size_t(u)] = float(double(u - 1) / u);
        if (u > 1) invFracU[std::size_t(u)] = float(double(u) / (u - 1));
    }
    std::vector<Tally> tallies;
    tallies.resize(std::size_t(T));
    std::vector<float> axis[4];  // S on the half-lines +x, -x, +y, -y (index: distance)

    auto timedRead = [&src](double& ms, int row0, int rows, int col0, int cols, float* dst, std::size_t stride) {
        const auto t0 = SteadyClock::now();
        src.readRows(row0, rows, col0, cols, dst, stride);
        ms += msSince(t0);
    };

    // ---- the observer's row: the observer and the x half-lines ----
    double zo = 0.0;
    {
        Heightfield row;
        row.nx = C1 - C0;
        row.ny = 1;
        row.cellX = cellX;
        row.cellY = cellY;
        row.z.resize(std::size_t(row.nx));
        timedRead(res.readMs, obs.y, 1, C0, row.nx, row.z.data(), std::size_t(row.nx));
        const int oc = obs.x - C0;
        checkObserverCell(nx, ny, obs, row.z[std::size_t(oc)]);
        zo = double(row.z[std::size_t(oc)]) + opt.observerHeight;
        res.observerAltitude = zo;
        SweepVector<CellState> st(std::size_t(row.nx));
        SweepVector<float> al(wantAlt ? std::size_t(row.nx) : 0), sh(wantShadow ? std::size_t(row.nx) : 0);
        const auto t0 = SteadyClock::now();
        SlopeSweep sw{row, oc, 0, zo, cellX, cellY, ccOverD, opt.targetHeight, md2,
                      wantAlt ? al.data() : nullptr, wantShadow ? sh.data() : nullptr, st.data(),
                      invU.data(), fracU.data(), invFracU.data()};
        sw.classify<false>(row.index(oc, 0), 0.0, 0.0, kNoCrossing, kNoCrossing, kNoCrossing, tallies[0]);
        for (int a = 0; a < 2; ++a) {
            axis[a].resize(std::size_t(len[a]));
            if (a == 0 ? east : west) sw.axisLine<false>(a == 0 ? 1 : -1, 0, len[a], axis[a].data(), tallies[0]);
        }
        res.computeMs += msSince(t0);
        const auto t1 = SteadyClock::now();
        sink(ViewshedRow{obs.y, C0, row.nx, row.z.data(), st.data(), wantAlt ? al.data() : nullptr,
                         wantShadow ? sh.data() : nullptr});
        res.sinkMs += msSince(t1);
    }

    // ---- the sides, the rings ----
    Side sides[2];
    for (int s = 0; s < 2; ++s) {
        Side& sd = sides[s];
        sd.sy = s == 0 ? 1 : -1;
        const int qe = s == 0 ? 0 : 2, qw = qe + 1;  // east and west quadrants of this side
        sd.tEnd = len[s == 0 ? 2 : 3];
        sd.active = (selected(qe) || selected(qw)) && sd.tEnd > 1;
        if (!sd.active) continue;
        sd.c0 = selected(qw) ? 0 : obs.x;
        sd.c1 = selected(qe) ? nx : obs.x + 1;
        const std::size_t cap = std::size_t(std::min(H + B, sd.tEnd)) * std::size_t(sd.width());
        for (Heightfield& w : sd.win) {
            w.nx = sd.width();
            w.cellX = cellX;
            w.cellY = cellY;
            w.z.resize(cap);
        }
        for (int b = 0; b < 2; ++b) {
            sd.state[b].resize(cap);
            if (wantAlt) sd.alt[b].resize(cap);
            if (wantShadow) sd.shadow[b].resize(cap);
        }
        axis[s == 0 ? 2 : 3].resize(std::size_t(sd.tEnd));
        res.peakBandBytes += 2 * cap * (sizeof(float) + 1 + (wantAlt ? 4 : 0) + (wantShadow ? 4 : 0));
    }
    QuadrantRing rings[4];
    bool ringOn[4] = {false, false, false, false};
    for (int q = 0; q < 4; ++q) {
        QuadrantRing& r = rings[q];
        r.sx = (q & 1) ? -1 : 1;
        r.sy = (q & 2) ? -1 : 1;
        r.uMax = len[r.sx > 0 ? 0 : 1] - 1;
        r.tMax = len[r.sy > 0 ? 2 : 3] - 1;
        if (!selected(q) || r.uMax < 1 || r.tMax < 1) continue;
        ringOn[q] = true;
        r.rows = std::min(T + lines + 1, r.tMax + 1);
        r.stride = (std::size_t(r.uMax) + 1 + 15) & ~std::size_t(15);
        r.s.resize(std::size_t(r.rows) * r.stride);
        // Row 0: the x half-line.
        const std::vector<float>& xl = axis[r.sx > 0 ? 0 : 1];
        std::copy(xl.begin(), xl.end(), r.s.begin() + std::ptrdiff_t(r.slot(0)));
        res.peakBandBytes += r.s.size() * sizeof(float);
    }

    // ---- steps ----
    const int tEndMax = std::max(sides[0].active ? sides[0].tEnd : 1, sides[1].active ? sides[1].tEnd : 1);
    const int steps = (tEndMax - 1 + B - 1) / B;
    auto stepRange = [&](const Side& sd, int k, int& tw0, int& tw1) {  // false: the side is done
        const int tA = 1 + k * B;
        if (!sd.active || tA >= sd.tEnd) return false;
        tw0 = std::max(0, tA - H);
        tw1 = std::min(tA + B, sd.tEnd);
        return true;
    };
    double readMsPrefetch = 0.0;  // (the calling thread reads)
    auto readStep = [&](int k) {
        const int b = k & 1;
        for (Side& sd : sides) {
            int tw0 = 0, tw1 = 0;
            if (!stepRange(sd, k, tw0, tw1)) continue;
            sd.tw0[b] = tw0;
            sd.tw1[b] = tw1;
            sd.win[b].ny = tw1 - tw0;
            timedRead(readMsPrefetch, sd.firstRasterRow(obs.y, b), tw1 - tw0, sd.c0, sd.width(), sd.win[b].z.data(),
                      std::size_t(sd.width()));
        }
    };

    parallel::RowChains<4> scheduler;
    auto sweepStep = [&](int k, auto altTag, auto shadowTag) {
        constexpr bool kA = decltype(altTag)::value;
        constexpr bool kS = decltype(shadowTag)::value;
        const int b = k & 1;
        const int tA = 1 + k * B;
        std::optional<SlopeSweep> sw[2];
        for (int s = 0; s < 2; ++s) {
            Side& sd = sides[s];
            int tw0 = 0, tw1 = 0;
            if (!stepRange(sd, k, tw0, tw1)) continue;
            const int orowView = obs.y - sd.firstRasterRow(obs.y, b);
            sw[s].emplace(SlopeSweep{sd.win[b], obs.x - sd.c0, orowView, zo, cellX, cellY, ccOverD, opt.targetHeight, md2,
                                     kA ? sd.alt[b].data() : nullptr, kS ? sd.shadow[b].data() : nullptr, sd.state[b].data(),
                                     invU.data(), fracU.data(), invFracU.data()});
            // The y half-line of this side, rows tA .. tw1 - 1 (resumed: it reads row tA - 1).
            sw[s]->axisLine<false>(0, sd.sy, tw1, axis[s == 0 ? 2 : 3].data(), tallies[0], tA);
        }
        std::array<parallel::RowChains<4>::Chain, 4> chains{};
        for (int q = 0; q < 4; ++q) {
            const Side& sd = sides[(q & 2) ? 1 : 0];
            int tw0 = 0, tw1 = 0;
            if (!ringOn[q] || !stepRange(sd, k, tw0, tw1)) continue;
            const QuadrantRing& r = rings[q];
            // As the solver's: row t reuses the slot of row t - rows, read by rows up to
            // t - rows + lines (no constraint when the ring holds every row).
            const int claimLag = r.rows > r.tMax ? r.rows : r.rows - lines;
            chains[std::size_t(q)] = {tw1 - tA, r.uMax + 1, claimLag};
        }
        constexpr int kChunk = 256;
        scheduler.run(T, chains, kChunk, [&](int tid, int q, int tl, int u0, int u1) {
            QuadrantRing& r = rings[q];
            const SlopeSweep& s = *sw[(q & 2) ? 1 : 0];
            const int t = tA - 1 + tl;
            const float* axisY = axis[r.sy > 0 ? 2 : 3].data();
            if (lines > 1) {
                if (r.sx > 0) s.rowSegmentLines<1, kA, kS>(r, t, u0, u1, lines, axisY, tallies[std::size_t(tid)]);
                else s.rowSegmentLines<-1, kA, kS>(r, t, u0, u1, lines, axisY, tallies[std::size_t(tid)]);
            } else if (r.sx > 0) {
                s.rowSegment<1, false, kA, kS>(r, t, u0, u1, axisY, tallies[std::size_t(tid)]);
            } else {
                s.rowSegment<-1, false, kA, kS>(r, t, u0, u1, axisY, tallies[std::size_t(tid)]);
            }
        });
    };

    // The finished rows of step k: each side's rows of its band, outward.
    auto emitStep = [&](int k) {
        const auto t1 = SteadyClock::now();
        const int b = k & 1;
        for (Side& sd : sides) {
            int tw0 = 0, tw1 = 0;
            if (!stepRange(sd, k, tw0, tw1)) continue;
            const std::size_t w = std::size_t(sd.width());
            for (int t = 1 + k * B; t < tw1; ++t) {
                const std::size_t off = std::size_t(sd.windowRow(b, t)) * w;
                sink(ViewshedRow{obs.y + sd.sy * t, sd.c0, sd.width(), sd.win[b].z.data() + off, sd.state[b].data() + off,
                                 wantAlt ? sd.alt[b].data() + off : nullptr,
                                 wantShadow ? sd.shadow[b].data() + off : nullptr});
            }
        }
        res.sinkMs += msSince(t1);
    };
    double sweepMs = 0.0;  // written by the sweep's thread, read after it is joined
    auto sweepAt = [&](int k) {
        const auto t0 = SteadyClock::now();
        if (wantAlt) {
            if (wantShadow) sweepStep(k, std::true_type{}, std::true_type{});
            else sweepStep(k, std::true_type{}, std::false_type{});
        } else {
            if (wantShadow) sweepStep(k, std::false_type{}, std::true_type{});
            else sweepStep(k, std::false_type{}, std::false_type{});
        }
        sweepMs += msSince(t0);
    };

    // Pipeline: while the sweep's threads do band k (window and outputs k & 1), the calling
    // thread hands band k - 1 to the sink and then reads band k + 1 into the window band k - 1
    // has just released. Without prefetch: read, sweep, emit in turn on the calling thread.
    if (steps > 0) readStep(0);
    for (int k = 0; k < steps; ++k) {
        if (!so.prefetch) {
            sweepAt(k);
            emitStep(k);
            if (k + 1 < steps) readStep(k + 1);
            continue;
        }
        std::future<void> job = std::async(std::launch::async, sweepAt, k);
        if (k > 0) emitStep(k - 1);
        if (k + 1 < steps) readStep(k + 1);
        const auto t2 = SteadyClock::now();
        job.get();  // rethrows what the sweep threw
        res.waitMs += msSince(t2);
    }
    if (so.prefetch && steps > 0) emitStep(steps - 1);
    res.computeMs += sweepMs;
    res.readMs += readMsPrefetch;
    for (const Tally& t : tallies) res.visibleCount += t.visible;
    return res;
}

}  // namespace vantage
