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
// Exact method. The sweep also carries a bracket [L, H] of R3's S per cell, proven
// (engine/terrain_sweep.h, "The exact method's bracket": L and H bound every ray through the
// cell's crossed segment, with min / max where S is interpolated, and L is raised by a bound along
// rays from the observer, nearBounds); cells whose own slope, widened by its float rounding bound,
// meets the bracket are re-checked by the exact R3 line of sight. tests/engine/test_terrain.cpp and
// test_terrain_exact.cpp check exact == brute-force R3 on every cell of real DEMs and synthetic
// worst cases.
#include "engine/terrain.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"
#include "engine/scratch_buffer.h"
#include "engine/terrain_sweep.h"
#include "engine/timing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

namespace vantage {

namespace {

using namespace terrain_sweep;
using parallel::resolveThreads;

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

void checkObserverCell(int nx, int ny, glm::ivec2 oc, float ground) {
    const std::string cell = "observer cell (" + std::to_string(oc.x) + ", " + std::to_string(oc.y) + ")";
    if (oc.x < 0 || oc.y < 0 || oc.x >= nx || oc.y >= ny)
        throw InputError(cell + " is outside the raster (" + std::to_string(nx) + " x " + std::to_string(ny) +
                             " cells: columns 0 .. " + std::to_string(nx - 1) + ", rows 0 .. " +
                             std::to_string(ny - 1) + ")",
                         "observer");
    if (ground != ground) throw InputError(cell + " is nodata; the observer must stand on a valid cell", "observer");
}

void checkObserverCell(const Heightfield& dem, glm::ivec2 oc) {
    const bool inside = oc.x >= 0 && oc.y >= 0 && oc.x < dem.nx && oc.y < dem.ny;
    checkObserverCell(dem.nx, dem.ny, oc, inside ? dem.z[dem.index(oc.x, oc.y)] : 0.0f);
}

std::string_view viewshedMethodName(ViewshedMethod m) {
    return m == ViewshedMethod::Exact ? "exact" : "sweep";
}

ViewshedMethod parseViewshedMethod(std::string_view s) {
    if (s == "sweep") return ViewshedMethod::Sweep;
    if (s == "exact") return ViewshedMethod::Exact;
    throw InputError("method", "method", "expected sweep or exact, got '" + std::string(s) + "'");
}

struct ViewshedSolver::Impl {
    std::vector<Tally> tallies;
    std::vector<float> invU, fracU, invFracU;
    std::vector<float> axis[4];  // S on the half-lines +x, -x, +y, -y (index: distance)
    QuadrantRing rings[4];
    std::vector<float> nearBins[4][2];  // SlopeSweep::nearBounds (exact method)
    parallel::RowChains<4> scheduler;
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
    const bool wantShadow = opt.shadowAltitude;
    // Grid lines walked exactly per step (sweep only; the exact method's bracket is for 1).
    const int lines = exact ? 1 : opt.sweepLines;
    // Rows back that a row reads: `lines`; the exact method's bracket reads two (rows t - 1 and
    // t - 2: the heights and distances of the other grid line's crossing, SlopeSweep::bracketRow).
    const int readBack = exact ? 2 : lines;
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
        // four independent chains of rows, pipelined on the threads (parallel::RowChains). The
        // scheduler's unit is P = kGroupRows rows (the exact method's with an altitude: one row), a chunk of
        // positions of each in turn: a quarter of the scheduling. The 1-line sweep of the states
        // alone (no altitude wanted: see SlopeSweep::classifyRow) does a unit at once
        // (SlopeSweep::rowGroup: the rows' sequential chains interleaved).
        constexpr int rowsPerUnit = !kB || (!kA && !kS) ? SlopeSweep::kGroupRows : 1;
        constexpr bool kGrouped = !kB && !kA && !kS;
        std::array<parallel::RowChains<4>::Chain, 4> chains{};
        for (int q = 0; q < 4; ++q) {
            QuadrantRing& r = rings[q];
            r.sx = (q & 1) ? -1 : 1;
            r.sy = (q & 2) ? -1 : 1;
            r.uMax = len[r.sx > 0 ? 0 : 1] - 1;
            r.tMax = len[r.sy > 0 ? 2 : 3] - 1;
            if (r.uMax < 1 || r.tMax < 1) continue;
            r.rows = std::min(rowsPerUnit * (T + 1) + readBack, r.tMax + 1);
            r.stride = (std::size_t(r.uMax) + 1 + 15) & ~std::size_t(15);
            r.s.resize(std::size_t(r.rows) * r.stride);
            if constexpr (kB) {
                r.lo.resize(r.s.size());
                r.hi.resize(r.s.size());
                // The nodes' distances (bracketRow, rowSegment's bracket), row 0's here.
                r.dist.resize(r.s.size());
                r.invDist.resize(r.s.size());
                sw.ringDistances(r, 0, 1, r.uMax + 1);
                for (int oct = 0; oct < 2; ++oct) {  // the near-observer lower bounds of the two octants
                    std::vector<float>& nb = nearBins[q][oct];
                    nb.resize(SlopeSweep::kNearBins + 1);
                    sw.nearBounds(r.sx, r.sy, oct == 1, r.uMax, r.tMax, nb.data());
                    sw.nearLo[q][oct] = nb.data();
                }
            }
            // Row 0: the x half-line.
            const std::vector<float>& xl = axis[r.sx > 0 ? 0 : 1];
            std::copy(xl.begin(), xl.end(), r.s.begin() + std::ptrdiff_t(r.slot(0)));
            if constexpr (kB) {
                // The bracket's row 0: the axis line's float S widened by its rounding.
                std::transform(xl.begin(), xl.end(), r.lo.begin() + std::ptrdiff_t(r.slot(0)),
                               [&](float s) { return sw.axisLo(s); });
                std::transform(xl.begin(), xl.end(), r.hi.begin() + std::ptrdiff_t(r.slot(0)),
                               [&](float s) { return sw.axisHi(s); });
            }
            // Positions u = 1 .. uMax. Row t reuses the ring slot of row t - rows, which rows up
            // to t - rows + lines read: it may start once row t - (rows - lines) is complete. In
            // units of P rows (unit g: rows P (g - 1) + 1 .. P g; units complete in order) unit g
            // may start once unit g - (rows - lines) / P is complete: with rows = P (T + 1) +
            // lines that is g - (T + 1), T units in flight. When the ring holds every row
            // (rows = tMax + 1) no slot is reused and rows - lines may be < 1 (a quadrant of
            // fewer than `lines` rows), which would make a unit wait on itself: no claim
            // constraint then.
            const int units = (r.tMax + rowsPerUnit - 1) / rowsPerUnit;
            const int claimLag = r.rows > r.tMax ? r.rows : (r.rows - readBack) / rowsPerUnit;
            chains[std::size_t(q)] = {units, r.uMax + 1, claimLag};
        }
        // K >= 2 lines: the two quadrants of a side are one chain (chain 0: quadrants 0 and 2,
        // sx = 1; chain 1: quadrants 1 and 3, sx = -1), unit t holding their rows t0 ..
        // together (SlopeSweep::rowSegmentLinesN: the crossings' geometry computed once for the
        // quadrants of the side that have the row and the positions); a unit may be claimed when
        // both rings allow. (Chunks start at the same positions 1, 1 + kChunk, ..., so a
        // quadrant's blocks are those of its own chain.) Two chains rather than one of all four
        // (which shared the column crossings' geometry across the sides too): on one chain two
        // threads took alternate units, each reading the rows the other core had just written
        // (issue 12: 4 lines 1.4x faster on 2 threads than on 1; 1.9x now).
        if (lines > 1 && !kB)
            for (int q = 2; q < 4; ++q) {
                auto& a = chains[std::size_t(q - 2)];
                auto& b = chains[std::size_t(q)];
                if (b.rows >= 1 && b.end > 1) {
                    if (a.rows >= 1 && a.end > 1)
                        a = {std::max(a.rows, b.rows), std::max(a.end, b.end), std::min(a.claimLag, b.claimLag)};
                    else a = b;
                }
                b = {};
            }
        constexpr int kChunk = 256;
        scheduler.run(T, chains, kChunk, [&](int tid, int q, int t, int u0, int u1) {
            QuadrantRing& r = rings[q];
            const float* axisY = axis[r.sy > 0 ? 2 : 3].data();
            // Unit t: rows t0 .. t0 + n - 1. (Rows t0 - 1 .. t0 - lines are read; the previous
            // unit done up to u1 implies the earlier ones are: each unit waits for the one before
            // it; the unit's own rows are done in order.)
            const int t0 = rowsPerUnit * (t - 1) + 1, n = std::min(rowsPerUnit, r.tMax - t0 + 1);
            Tally& tally = tallies[std::size_t(tid)];
            if (lines > 1) {
                // Chain q (0 or 1): side q's quadrants q and q + 2, the rows and positions of the
                // unit each has.
                for (int k = 0; k < rowsPerUnit; ++k) {
                    QuadrantRing* side[2];
                    const float* axes[2];
                    int m = 0, end = u0;
                    for (int h : {q, q + 2})
                        if (t0 + k <= rings[h].tMax && rings[h].uMax >= u0) {
                            side[m] = &rings[h];
                            axes[m++] = axis[rings[h].sy > 0 ? 2 : 3].data();
                            end = std::min(u1, rings[h].uMax + 1);
                        }
                    if (m == 2) {
                        if (q == 0) sw.rowSegmentLinesN<1, kA, kS, 2>(side, t0 + k, u0, end, lines, axes, tally);
                        else sw.rowSegmentLinesN<-1, kA, kS, 2>(side, t0 + k, u0, end, lines, axes, tally);
                    } else if (m == 1) {
                        if (q == 0) sw.rowSegmentLinesN<1, kA, kS, 1>(side, t0 + k, u0, end, lines, axes, tally);
                        else sw.rowSegmentLinesN<-1, kA, kS, 1>(side, t0 + k, u0, end, lines, axes, tally);
                    }
                }
            } else if constexpr (kB && !kA && !kS) {  // the exact method's verdict alone
                for (int k = 0; k < n; ++k) {
                    if (r.sx > 0) sw.bracketRow<1>(r, t0 + k, u0, u1, axisY, tally);
                    else sw.bracketRow<-1>(r, t0 + k, u0, u1, axisY, tally);
                }
            } else if constexpr (kGrouped) {
                if (r.sx > 0) sw.rowGroup<1>(r, t0, n, u0, u1, axisY, tally);
                else sw.rowGroup<-1>(r, t0, n, u0, u1, axisY, tally);
            } else {
                for (int k = 0; k < n; ++k) {
                    if (r.sx > 0) sw.rowSegment<1, kB, kA, kS>(r, t0 + k, u0, u1, axisY, tally);
                    else sw.rowSegment<-1, kB, kA, kS>(r, t0 + k, u0, u1, axisY, tally);
                }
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
    const SteadyClock::time_point recheckStart = SteadyClock::now();
    if (exact && !uncertain.empty())
        visible = std::size_t((long long)visible + recheckR3(dem, obs, zo, ccOverD, opt.targetHeight, uncertain, T, out));
    out.recheckMs = exact ? msSince(recheckStart) : 0.0;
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
        o.shadowAltitude = false;
        solver.solve(dem, ob.cell, o, v);
        for (std::size_t c = 0; c < counts.size(); ++c) counts[c] += v.state[c] == CellState::Visible;
    }
    return counts;
}

}  // namespace vantage
