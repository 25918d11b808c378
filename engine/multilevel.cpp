// The multi-resolution visibility algorithm (§2.3-2.4 of Tsai et al. 2004). See multilevel.h.
//
// Index spaces. Level m (0 = coarsest) has stride S = 2^(K-1-m) fine cells: its node c sits at
// the fine index c * S, world origin + c * S * h. Its node count per axis is ceil((n - 1) / S) + 1,
// so a coarse grid may reach past the domain by less than one coarse cell (phi is evaluated from
// the primitives there too; the extra nodes are never upwind of a node of the domain, since every
// upwind point lies between a node and the observer). The observer is at o / S in level units.
//
// Tiles. Level m stores psi in tiles of 4^D nodes: node x is in tile (x + off_a) >> 2 along axis
// a, with off_a chosen so that the observer's near pair (c_a, c_a + 1) of App. A.2 lies in one
// tile. Unsolved tiles have slot -1; the slot table is sparse (blocks of 4^D tiles, allocated
// where a tile is solved) and the tiles to solve are a bit per tile.
#include "engine/multilevel.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/io/atomic_file.h"
#include "engine/minmax_pyramid.h"
#include "engine/parallel.h"
#include "engine/star_order.h"
#include "engine/visibility.h"

#include <algorithm>
#include <atomic>
#include <barrier>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <variant>

namespace vantage {

namespace {

constexpr int kTileShift = 2;
constexpr int kTile = 1 << kTileShift;  // nodes per tile edge
// Extra nodes of the finer level refined around an inconclusive cell (beyond its own 3^D).
constexpr int kMarkMargin = 0;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

template <int D>
constexpr int tileNodes() {
    return D == 2 ? kTile * kTile : kTile * kTile * kTile;
}
// The slot table of a level is sparse: blocks of 4^D tiles, a block's table of slots allocated
// only where one of its tiles is solved (a dense table would be one int per tile of the fine
// grid: 8.6 MB at 512^3, 8% of the hierarchy's memory, for a band that fills few of them).
constexpr int kBlockShift = 2;
constexpr int kBlock = 1 << kBlockShift;  // tiles per block edge
template <int D>
constexpr int blockTiles() {
    return D == 2 ? kBlock * kBlock : kBlock * kBlock * kBlock;
}

template <int D>
struct Level {
    int stride = 1;  // fine cells per cell
    int n[D] = {};
    double o[D] = {};  // observer, level index space
    star::AxisSplit ax[D];
    int off[D] = {};
    int tn[D] = {};
    int bn[D] = {};                        // blocks of tiles per axis
    std::vector<std::int32_t> block;       // per block: its first entry in `slots`, or -1
    std::vector<std::int32_t> slots;       // per allocated block, per tile: index into psi / tileNodes, or -1
    std::vector<float> psi;
    std::vector<std::uint64_t> mark;  // bit per tile: to solve (level 0: all; else set by the coarser)
    std::vector<int> order;           // solved tiles, by wave
    std::vector<int> waveStart;
    double hWorld[D] = {};            // spacing, world units

    std::size_t tileCount() const {
        std::size_t c = 1;
        for (int a = 0; a < D; ++a) c *= std::size_t(tn[a]);
        return c;
    }
    int tileOf(int a, int x) const { return (x + off[a]) >> kTileShift; }
    std::size_t tileIndex(const int* t) const {
        std::size_t i = std::size_t(t[D - 1]);
        for (int a = D - 2; a >= 0; --a) i = i * std::size_t(tn[a]) + std::size_t(t[a]);
        return i;
    }
    // Slot of tile t (tile coordinates), -1 when it is not solved.
    std::int32_t slotOf(const int* t) const {
        std::size_t b = 0;
        int local = 0;
        for (int a = D - 1; a >= 0; --a) {
            b = b * std::size_t(bn[a]) + std::size_t(t[a] >> kBlockShift);
            local = local * kBlock + (t[a] & (kBlock - 1));
        }
        const std::int32_t first = block[b];
        return first < 0 ? -1 : slots[std::size_t(first) + std::size_t(local)];
    }
    void tileCoords(std::size_t tile, int* t) const {
        for (int a = 0; a < D; ++a) {
            t[a] = int(tile % std::size_t(tn[a]));
            tile /= std::size_t(tn[a]);
        }
    }
    bool marked(std::size_t tile) const { return (mark[tile >> 6] >> (tile & 63)) & 1; }
    // Slot and local index of node c; slot -1 when its tile is not solved.
    std::int32_t locate(const int* c, int& local) const {
        int t[D];
        local = 0;
        int mul = 1;
        for (int a = 0; a < D; ++a) {
            const int x = c[a] + off[a];
            t[a] = x >> kTileShift;
            local += (x & (kTile - 1)) * mul;
            mul *= kTile;
        }
        return slotOf(t);
    }
    // Node range [lo, hi] of tile t along axis a, clipped to the level's grid.
    void tileRange(int a, int t, int& lo, int& hi) const {
        lo = std::max(0, t * kTile - off[a]);
        hi = std::min(n[a] - 1, t * kTile - off[a] + kTile - 1);
    }
};

template <int D>
double primitiveDistance(const Primitive<D>& p, const typename Grid<D>::Vec& x) {
    return signedDistance<D>(p, x);
}

}  // namespace

template <int D>
int maxLevels(const Grid<D>& grid) {
    int cells = grid.n[0] - 1;
    for (int a = 1; a < D; ++a) cells = std::min(cells, grid.n[a] - 1);
    int k = 1;
    while ((cells >> k) >= 1) ++k;
    return k;
}

template <int D>
int defaultLevels(const Grid<D>& grid) {
    int cells = grid.n[0] - 1;
    for (int a = 1; a < D; ++a) cells = std::min(cells, grid.n[a] - 1);
    int k = 1;
    while (k < 8 && (cells >> k) >= 16) ++k;
    return k;
}

template <int D>
void checkOptions(const MultilevelOptions& o, const Grid<D>& grid) {
    const int kmax = maxLevels(grid);
    if (o.levels < 0 || o.levels > kmax)
        throw InputError("levels", "levels",
                         "expected 0 (chosen from the grid) or 1 .. " + std::to_string(kmax) +
                             " for this grid, got " + std::to_string(o.levels));
    if (!(std::isfinite(o.errorFactor) && o.errorFactor >= 0.0))
        throw InputError("errorFactor", "error factor", "expected a finite number >= 0");
    if (o.threads < 0)
        throw InputError("threads", "threads",
                         "expected 0 (all hardware threads) or more, got " + std::to_string(o.threads));
}

template <int D>
struct MultilevelSolver<D>::Impl {
    using Vec = typename Grid<D>::Vec;
    using IVec = typename Grid<D>::IVec;
    Grid<D> grid;
    const Occluders<D>* occ = nullptr;
    std::vector<MinMaxPyramid> pyramids;  // one per heightfield occluder (3D)
    std::vector<Level<D>> levels;
    MultilevelStats stats;
    float phiObs = 0.0f;
    double errorFactor = 0.5;
    bool solved = false;

    // ---- values ------------------------------------------------------------------------------

    // psi at node c of level m: stored, or else the boundary data psi_int^{2h} of eq. (2.11): the
    // multilinear interpolant of the finest coarser level whose cell around the point has all its
    // corners stored (that cell is conclusive: an inconclusive one would have been refined, and
    // its refinement covers the point). Level 0 is solved whole, so the search ends there; at
    // most K levels of 2^D look-ups, no recursion.
    float nodeValue(int m, const int* c) const {
        const Level<D>& L = levels[std::size_t(m)];
        int local;
        const std::int32_t s = L.locate(c, local);
        if (s >= 0) return L.psi[std::size_t(s) * tileNodes<D>() + std::size_t(local)];
        for (int mm = m - 1; mm >= 0; --mm) {
            const Level<D>& C = levels[std::size_t(mm)];
            const int f = 1 << (m - mm);
            int base[D];
            double t[D];
            for (int a = 0; a < D; ++a) {
                base[a] = std::min(c[a] / f, C.n[a] - 2);
                t[a] = double(c[a] - base[a] * f) / f;
            }
            double acc = 0.0;
            bool complete = true;
            for (int corner = 0; corner < (1 << D) && complete; ++corner) {
                int q[D];
                double w = 1.0;
                for (int a = 0; a < D; ++a) {
                    const int bit = (corner >> a) & 1;
                    q[a] = base[a] + bit;
                    w *= bit ? t[a] : 1.0 - t[a];
                }
                if (w == 0.0) continue;
                int lq;
                const std::int32_t sq = C.locate(q, lq);
                if (sq < 0) complete = false;
                else acc += w * double(C.psi[std::size_t(sq) * tileNodes<D>() + std::size_t(lq)]);
            }
            if (complete) return float(acc);
        }
        return kNaN;  // not reached: level 0 is whole
    }
    // Multilinear interpolation of level m at q (level index units), corners through nodeValue.
    double sampleAt(int m, const double* q) const {
        const Level<D>& L = levels[std::size_t(m)];
        int base[D];
        double t[D];
        for (int a = 0; a < D; ++a) {
            const double qa = std::clamp(q[a], 0.0, double(L.n[a] - 1));
            base[a] = std::min(int(std::floor(qa)), L.n[a] - 2);
            t[a] = qa - base[a];
        }
        double acc = 0.0;
        for (int corner = 0; corner < (1 << D); ++corner) {
            int c[D];
            double w = 1.0;
            for (int a = 0; a < D; ++a) {
                const int bit = (corner >> a) & 1;
                c[a] = base[a] + bit;
                w *= bit ? t[a] : 1.0 - t[a];
            }
            if (w != 0.0) acc += w * double(nodeValue(m, c));
        }
        return acc;
    }

    // ---- phi on demand -----------------------------------------------------------------------

    Vec worldOf(const Level<D>& L, const int* c) const {
        Vec p;
        for (int a = 0; a < D; ++a) p[a] = grid.origin[a] + grid.spacing[a] * double(c[a] * L.stride);
        return p;
    }

    // The primitives that can be the minimum of phi in the box [lo, hi] (world): phi is the min of
    // 1-Lipschitz distances, so with the box centre x_c and half diagonal r a primitive whose
    // distance at x_c exceeds min_p (d_p(x_c)) + 2r is never the minimum in the box.
    // Returns min_p d_p(x_c) + r, an upper bound of the primitives' phi in the box.
    double candidates(const Vec& lo, const Vec& hi, std::vector<int>& out) const {
        out.clear();
        const Vec c = 0.5 * (lo + hi);
        const double r = 0.5 * glm::length(hi - lo);
        double best = std::numeric_limits<double>::infinity();
        const auto& prims = occ->primitives;
        thread_local std::vector<double> d;
        d.resize(prims.size());
        for (std::size_t i = 0; i < prims.size(); ++i) {
            d[i] = primitiveDistance<D>(prims[i], c);
            best = std::min(best, d[i] + r);
        }
        for (std::size_t i = 0; i < prims.size(); ++i)
            if (d[i] - r <= best) out.push_back(int(i));
        return best;
    }

    // The heightfields that can be the minimum of phi in the box [lo, hi] of level m (bit k:
    // heightfield k), from the min/max pyramid alone: a heightfield whose phi in the box is
    // surely >= `primUpper` (the primitives' upper bound there) never is. Above the surface
    // (z_lo > max H over the footprint) phi_hf = (z - H) / sqrt(1 + |grad H|^2) >=
    // (z_lo - max H) / sqrt(1 + max |grad H|^2); on coarse levels phi_hf is also clamped by the
    // distance bound (terrainPhi), which is 1-Lipschitz: >= its value at x_c minus r.
    std::uint64_t terrainCandidates(int m, const Vec& lo, const Vec& hi, double primUpper) const {
        std::uint64_t mask = 0;
        if constexpr (D == 3) {
            const bool finest = m + 1 == int(levels.size());
            const Vec c = 0.5 * (lo + hi);
            const double r = 0.5 * glm::length(hi - lo);
            for (std::size_t k = 0; k < pyramids.size(); ++k) {
                const MinMaxPyramid::Bounds b = pyramids[k].bounds(lo.x, hi.x, lo.y, hi.y);
                bool needed = true;
                if (lo.z > b.hi && std::isfinite(primUpper)) {
                    double lower = (lo.z - b.hi) / std::sqrt(1.0 + b.slope2);
                    if (!finest) lower = std::min(lower, pyramids[k].distanceLowerBound(c, primUpper + r) - r);
                    needed = !(lower >= primUpper);
                }
                if (needed) mask |= std::uint64_t(1) << k;
            }
        }
        return mask;
    }
    // Heightfield k's part of phi at p on level m. The finest level takes the value the single
    // level samples before redistancing, HeightfieldOccluder::phi (exact sign). That value is not
    // 1-Lipschitz (a vertical gap: a node next to a narrow peak may see the low ground below
    // it), and the Lipschitz bounds of Cases 1-2 assume phi is; so coarser levels clamp its
    // magnitude by the pyramid's lower bound of the distance to the surface (a 1-Lipschitz
    // function, <= the true distance), which keeps every feature narrower than a coarse cell
    // within the classification margin. A negative value stays negative.
    double terrainPhi(std::size_t k, bool coarse, const Vec& p) const {
        if constexpr (D == 3) {
            const double g = occ->heightfields[k].phi(p);
            if (!coarse || g == 0.0) return g;
            const double b = pyramids[k].distanceLowerBound(p, std::abs(g));
            return g < 0.0 ? -std::max(b, 1e-30) : b;
        } else {
            (void)k, (void)coarse, (void)p;
            return std::numeric_limits<double>::infinity();
        }
    }
    // phi at a world point over the candidate primitives: the value sampleLevelSet gives a node
    // (min of the exact distances in double, rounded to float; no occluder: 1e30).
    // Heightfields (mask bit k) through terrainPhi (coarse: a level above the finest).
    float phiAt(const Vec& p, const std::vector<int>& cand, bool coarse = false, std::uint64_t terrain = 0) const {
        double v = std::numeric_limits<double>::infinity();
        for (int i : cand) v = std::min(v, primitiveDistance<D>(occ->primitives[std::size_t(i)], p));
        for (std::size_t k = 0; k < pyramids.size(); ++k)
            if ((terrain >> k) & 1) v = std::min(v, terrainPhi(k, coarse, p));
        return std::isfinite(v) ? float(v) : 1e30f;
    }

    // ---- the sweep of one level --------------------------------------------------------------

    // Eq. (2.3) at node c of level m, with the upwind point of App. A.1 (the same arithmetic as
    // the single-level sweep's generic update, engine/visibility.cpp).
    // `tile` / `org`: the psi of the tile being swept and the node at its local index 0 (reads
    // inside it skip the slot table).
    float update(int m, const int* c, float phi, const float* tile, const int* org) const {
        const Level<D>& L = levels[std::size_t(m)];
        double d[D], ad[D];
        for (int a = 0; a < D; ++a) {
            d[a] = c[a] - L.o[a];
            ad[a] = std::abs(d[a]);
        }
        int A = 0;
        for (int a = 1; a < D; ++a)
            if (ad[a] > ad[A]) A = a;
        float val;
        if (ad[A] <= 1.0) {
            val = phiObs;  // x' is the observer (Algorithm 2.1, step 1)
        } else {
            const double s = 1.0 / ad[A];
            int base[D];
            for (int a = 0; a < D; ++a) base[a] = c[a];
            base[A] += d[A] > 0 ? -1 : 1;
            const int b = A == 0 ? 1 : 0;
            const double wb = std::min(1.0, s * ad[b]);
            const int sb = d[b] > 0 ? -1 : 1;
            auto at = [&](int db, int de, int e) {
                int q[D];
                for (int a = 0; a < D; ++a) q[a] = base[a];
                q[b] += db;
                if (e >= 0) q[e] += de;
                int local = 0, mul = 1;
                bool inside = true;
                for (int a = 0; a < D; ++a) {
                    const unsigned r = unsigned(q[a] - org[a]);
                    inside &= r < unsigned(kTile);
                    local += int(r) * mul;
                    mul *= kTile;
                }
                return inside ? double(tile[local]) : double(nodeValue(m, q));
            };
            if constexpr (D == 2) {
                double acc = (1.0 - wb) * at(0, 0, -1);
                if (wb != 0.0) acc += wb * at(sb, 0, -1);
                val = float(acc);
            } else {
                const int e = 3 - A - b;
                const double we = std::min(1.0, s * ad[e]);
                const int se = d[e] > 0 ? -1 : 1;
                double acc = (1.0 - wb) * (1.0 - we) * at(0, 0, e);
                if (wb != 0.0) acc += wb * (1.0 - we) * at(sb, 0, e);
                if (we != 0.0) {
                    acc += (1.0 - wb) * we * at(0, se, e);
                    if (wb != 0.0) acc += wb * we * at(sb, se, e);
                }
                val = float(acc);
            }
        }
        return std::min(phi, val);
    }

    void tileBox(const Level<D>& L, std::size_t tile, int* lo, int* hi) const {
        std::size_t rest = tile;
        for (int a = 0; a < D; ++a) {
            const int t = int(rest % std::size_t(L.tn[a]));
            rest /= std::size_t(L.tn[a]);
            L.tileRange(a, t, lo[a], hi[a]);
        }
    }

    void sweepTile(int m, std::size_t tile, std::vector<int>& cand) {
        Level<D>& L = levels[std::size_t(m)];
        int lo[D], hi[D];
        tileBox(L, tile, lo, hi);
        for (int a = 0; a < D; ++a)
            if (lo[a] > hi[a]) return;
        int loC[D] = {}, hiC[D] = {};
        for (int a = 0; a < D; ++a) loC[a] = lo[a], hiC[a] = hi[a];
        const Vec wlo = worldOf(L, loC), whi = worldOf(L, hiC);
        const double primUpper = candidates(wlo, whi, cand);
        const std::uint64_t terrain = terrainCandidates(m, wlo, whi, primUpper);
        const bool coarse = m + 1 < int(levels.size());
        int tc[D];
        L.tileCoords(tile, tc);
        float* psi = L.psi.data() + std::size_t(L.slotOf(tc)) * tileNodes<D>();
        int org[D];
        {
            std::size_t rest = tile;
            for (int a = 0; a < D; ++a) {
                org[a] = int(rest % std::size_t(L.tn[a])) * kTile - L.off[a];
                rest /= std::size_t(L.tn[a]);
            }
        }
        // Regions of the star-shaped order by their number of far axes (App. A.2): inside the
        // tile this is an upwind order; reads outside it hit earlier tiles or coarser levels.
        static const std::vector<star::Region<D>> regions = [] {
            auto r = star::allRegions<D>();
            std::stable_sort(r.begin(), r.end(), [](const auto& x, const auto& y) { return x.farAxes() < y.farAxes(); });
            return r;
        }();
        for (const auto& r : regions) {
            star::forEachInRegionBox<D>(L.ax, r, lo, hi, [&](const int* c) {
                int local = 0, mul = 1;
                for (int a = 0; a < D; ++a) {
                    local += ((c[a] + L.off[a]) & (kTile - 1)) * mul;
                    mul *= kTile;
                }
                psi[local] = update(m, c, phiAt(worldOf(L, c), cand, coarse, terrain), psi, org);
            });
        }
    }

    // Cases 1-2 of §2.3 on the cells (min corner in the tile) of a solved tile of level m; the
    // inconclusive ones mark the tiles of level m + 1 that cover them (kMarkMargin more nodes).
    void classifyTile(int m, std::size_t tile, MultilevelLevelStats& st) {
        const Level<D>& L = levels[std::size_t(m)];
        Level<D>* next = m + 1 < int(levels.size()) ? &levels[std::size_t(m) + 1] : nullptr;
        int lo[D], hi[D];
        tileBox(L, tile, lo, hi);
        for (int a = 0; a < D; ++a) {
            hi[a] = std::min(hi[a], L.n[a] - 2);
            if (lo[a] > hi[a]) return;
        }
        double hd2 = 0.0, hmax = 0.0;
        for (int a = 0; a < D; ++a) {
            hd2 += L.hWorld[a] * L.hWorld[a];
            hmax = std::max(hmax, L.hWorld[a]);
        }
        // E(V; psi^H) + L |x_c - x_i| with L = 1 (all vertices are at the half diagonal).
        const double margin = errorFactor * hmax + 0.5 * std::sqrt(hd2);
        int c[D];
        for (int a = 0; a < D; ++a) c[a] = lo[a];
        while (true) {
            double vmin = std::numeric_limits<double>::infinity(), vmax = -vmin;
            for (int corner = 0; corner < (1 << D); ++corner) {
                int q[D];
                for (int a = 0; a < D; ++a) q[a] = c[a] + ((corner >> a) & 1);
                const double v = nodeValue(m, q);
                vmin = std::min(vmin, v);
                vmax = std::max(vmax, v);
            }
            if (vmin - margin > 0.0) {
                ++st.cellsVisible;  // Case 2
            } else if (vmax + margin < 0.0) {
                ++st.cellsHidden;  // Case 1
            } else {
                ++st.cellsInconclusive;
                if (next) {
                    int tlo[D], thi[D];
                    for (int a = 0; a < D; ++a) {
                        tlo[a] = next->tileOf(a, std::max(0, 2 * c[a] - kMarkMargin));
                        thi[a] = next->tileOf(a, std::min(next->n[a] - 1, 2 * c[a] + 2 + kMarkMargin));
                    }
                    int t[D];
                    for (int a = 0; a < D; ++a) t[a] = tlo[a];
                    while (true) {
                        const std::size_t ti = next->tileIndex(t);
                        std::atomic_ref<std::uint64_t>(next->mark[ti >> 6])
                            .fetch_or(std::uint64_t(1) << (ti & 63), std::memory_order_relaxed);
                        int a = 0;
                        while (a < D && ++t[a] > thi[a]) {
                            t[a] = tlo[a];
                            ++a;
                        }
                        if (a == D) break;
                    }
                }
            }
            int a = 0;
            while (a < D && ++c[a] > hi[a]) {
                c[a] = lo[a];
                ++a;
            }
            if (a == D) break;
        }
    }

    // Slots for the marked tiles, in waves of equal tile distance to the observer's tile.
    void prepareLevel(int m) {
        Level<D>& L = levels[std::size_t(m)];
        const std::size_t nt = L.tileCount();
        int ot[D];
        for (int a = 0; a < D; ++a) ot[a] = L.tileOf(a, L.ax[a].c);
        int maxKey = 0;
        for (int a = 0; a < D; ++a) maxKey += std::max(ot[a], L.tn[a] - 1 - ot[a]);
        std::vector<std::size_t> count(std::size_t(maxKey) + 2, 0);
        auto keyOf = [&](std::size_t tile) {
            int k = 0;
            std::size_t rest = tile;
            for (int a = 0; a < D; ++a) {
                k += std::abs(int(rest % std::size_t(L.tn[a])) - ot[a]);
                rest /= std::size_t(L.tn[a]);
            }
            return k;
        };
        std::size_t active = 0;
        for (std::size_t t = 0; t < nt; ++t)
            if (L.marked(t)) {
                ++count[std::size_t(keyOf(t)) + 1];
                ++active;
            }
        L.waveStart.assign(std::size_t(maxKey) + 2, 0);
        for (std::size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
        for (std::size_t k = 0; k < count.size(); ++k) L.waveStart[k] = int(count[k]);
        L.order.assign(active, 0);
        std::vector<std::size_t> fill(count.begin(), count.end() - 1);
        // The sparse slot table: a block of slots for every block with a marked tile.
        std::size_t nb = 1;
        for (int a = 0; a < D; ++a) nb *= std::size_t(L.bn[a]);
        L.block.assign(nb, -1);
        auto blockOf = [&](const int* t) {
            std::size_t b = 0;
            for (int a = D - 1; a >= 0; --a) b = b * std::size_t(L.bn[a]) + std::size_t(t[a] >> kBlockShift);
            return b;
        };
        std::size_t blocks = 0;
        for (std::size_t t = 0; t < nt; ++t)
            if (L.marked(t)) {
                int tc[D];
                L.tileCoords(t, tc);
                std::int32_t& b = L.block[blockOf(tc)];
                if (b < 0) b = std::int32_t(blocks++ * blockTiles<D>());
            }
        L.slots.assign(blocks * blockTiles<D>(), -1);
        for (std::size_t t = 0; t < nt; ++t)
            if (L.marked(t)) {
                std::size_t pos = fill[std::size_t(keyOf(t))]++;
                L.order[pos] = int(t);
                int tc[D];
                L.tileCoords(t, tc);
                int local = 0;
                for (int a = D - 1; a >= 0; --a) local = local * kBlock + (tc[a] & (kBlock - 1));
                L.slots[std::size_t(L.block[blockOf(tc)]) + std::size_t(local)] = std::int32_t(pos);
            }
        std::vector<std::uint64_t>().swap(L.mark);  // read only here
        L.psi.assign(active * tileNodes<D>(), kNaN);
    }

    void buildLevels(int K, const Vec& observer) {
        levels.resize(std::size_t(K));
        const Vec q = grid.toIndex(observer);
        for (int m = 0; m < K; ++m) {
            Level<D>& L = levels[std::size_t(m)];
            L.stride = 1 << (K - 1 - m);
            for (int a = 0; a < D; ++a) {
                const int cells = (grid.n[a] - 1 + L.stride - 1) / L.stride;
                L.n[a] = cells + 1;
                L.o[a] = std::clamp(q[a], 0.0, double(grid.n[a] - 1)) / L.stride;
                L.ax[a].n = L.n[a];
                L.ax[a].c = std::min(int(std::floor(L.o[a])), L.n[a] - 2);
                // (c + off) mod kTile == kTile / 2 - 1: the near pair c, c + 1 in one tile.
                L.off[a] = ((kTile / 2 - 1 - L.ax[a].c) % kTile + kTile) % kTile;
                L.tn[a] = ((L.n[a] - 1 + L.off[a]) >> kTileShift) + 1;
                L.hWorld[a] = grid.spacing[a] * L.stride;
                L.bn[a] = (L.tn[a] + kBlock - 1) >> kBlockShift;
            }
            const std::size_t nt = L.tileCount();
            L.mark.assign((nt + 63) / 64, 0);
            if (m == 0)
                for (std::size_t t = 0; t < nt; ++t) L.mark[t >> 6] |= std::uint64_t(1) << (t & 63);
        }
    }
};

template <int D>
MultilevelSolver<D>::MultilevelSolver(MultilevelOptions options)
    : options_(options), impl_(std::make_unique<Impl>()) {}
template <int D>
MultilevelSolver<D>::~MultilevelSolver() = default;
template <int D>
MultilevelSolver<D>::MultilevelSolver(MultilevelSolver&&) noexcept = default;
template <int D>
MultilevelSolver<D>& MultilevelSolver<D>::operator=(MultilevelSolver&&) noexcept = default;

template <int D>
const MultilevelStats& MultilevelSolver<D>::solve(const Grid<D>& grid, const Occluders<D>& occ,
                                                  const Vec& observer) {
    // Balls, boxes and heightfields: meshes have no cheap on-demand phi (docs/multilevel.md).
    if (!occ.meshes.empty())
        throw InputError("method multilevel: mesh occluders are not supported (their phi is a winding number and a "
                         "nearest-triangle search per node; use sweep)",
                         "method");
    if (D == 2 && !occ.heightfields.empty())
        throw InputError("method multilevel: heightfield occluders exist in 3D only", "method");
    if (occ.heightfields.size() > 64)
        throw InputError("method multilevel: at most 64 heightfield occluders", "method");
    // phi on demand is the occluders' own: the grouping by scale is of a sampled field.
    if (occ.grouping.enabled())
        throw InputError("group_scale", "method multilevel",
                         "evaluates phi on demand from the primitives, without the grouping by scale (group_scale); "
                         "use sweep or pde");
    checkOptions<D>(options_, grid);
    checkObserver<D>(grid, occ, observer);  // finite, inside, continuous phi >= 0
    Impl& I = *impl_;
    I.solved = false;
    I.grid = grid;
    I.occ = &occ;
    I.pyramids.clear();
    if constexpr (D == 3)
        for (const auto& hf : occ.heightfields) I.pyramids.emplace_back(hf);
    I.errorFactor = options_.errorFactor;
    const int K = options_.levels == 0 ? defaultLevels(grid) : options_.levels;

    // phi(x_o) as the single-level sweep has it: multilinear in the node values of the finest
    // grid (evaluated at the observer's 2^D cell corners).
    {
        const Vec q = grid.toIndex(observer);
        int base[D];
        double t[D];
        for (int a = 0; a < D; ++a) {
            const double qa = std::clamp(q[a], 0.0, double(grid.n[a] - 1));
            base[a] = std::min(int(std::floor(qa)), grid.n[a] - 2);
            t[a] = qa - base[a];
        }
        std::vector<int> all(occ.primitives.size());
        const std::uint64_t allTerrain =
            I.pyramids.empty() ? 0 : ~std::uint64_t(0) >> (64 - I.pyramids.size());
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = int(i);
        double acc = 0.0;
        for (int corner = 0; corner < (1 << D); ++corner) {
            typename Grid<D>::IVec c;
            double w = 1.0;
            for (int a = 0; a < D; ++a) {
                const int bit = (corner >> a) & 1;
                c[a] = base[a] + bit;
                w *= bit ? t[a] : 1.0 - t[a];
            }
            if (w != 0.0) acc += w * double(I.phiAt(grid.node(c), all, false, allTerrain));
        }
        if (!(acc >= 0.0))
            throw InputError("observer " + formatPoint(glm::dvec3(observer[0], observer[1], D == 3 ? observer[D - 1] : 0.0), D,
                                                       decimalsForSpacing(grid.minSpacing())) +
                                 " is inside an occluder (phi = " + formatNumber(acc, decimalsForSpacing(grid.minSpacing())) +
                                 " < 0); move it into free space",
                             "observer");
        I.phiObs = float(acc);
    }

    I.buildLevels(K, observer);
    I.stats = MultilevelStats{};
    I.stats.levels = K;
    const int threads = parallel::resolveThreads(options_.threads);
    std::vector<std::vector<int>> cand(static_cast<std::size_t>(threads));
    std::vector<MultilevelLevelStats> partial(static_cast<std::size_t>(threads));

    for (int m = 0; m < K; ++m) {
        I.prepareLevel(m);
        Level<D>& L = I.levels[std::size_t(m)];
        MultilevelLevelStats st;
        st.level = m;
        st.stride = L.stride;
        for (int a = 0; a < D; ++a) st.nodesPerAxis.push_back(L.n[a]);
        st.tiles = L.order.size();
        for (int tile : L.order) {
            int lo[D], hi[D];
            I.tileBox(L, std::size_t(tile), lo, hi);
            std::size_t c = 1;
            for (int a = 0; a < D; ++a) c *= std::size_t(std::max(0, hi[a] - lo[a] + 1));
            st.nodesTouched += c;
        }
        const int nWaves = int(L.waveStart.size()) - 1;
        const int T = int(std::min<std::size_t>(std::size_t(threads), std::max<std::size_t>(1, L.order.size() / 4)));
        for (auto& p : partial) p = MultilevelLevelStats{};
        std::barrier sync(T);
        parallel::runThreads(T, [&](int tid) {
            // Waves of equal tile distance: independent tiles (see multilevel.h).
            for (int w = 0; w < nWaves; ++w) {
                for (int i = L.waveStart[std::size_t(w)] + tid; i < L.waveStart[std::size_t(w) + 1]; i += T)
                    I.sweepTile(m, std::size_t(L.order[std::size_t(i)]), cand[std::size_t(tid)]);
                sync.arrive_and_wait();
            }
            if (m + 1 < K)
                for (std::size_t i = std::size_t(tid); i < L.order.size(); i += std::size_t(T))
                    I.classifyTile(m, std::size_t(L.order[i]), partial[std::size_t(tid)]);
        });
        for (const auto& p : partial) {
            st.cellsVisible += p.cellsVisible;
            st.cellsHidden += p.cellsHidden;
            st.cellsInconclusive += p.cellsInconclusive;
        }
        I.stats.nodesTouched += st.nodesTouched;
        I.stats.storedValues += L.psi.size();
        I.stats.perLevel.push_back(std::move(st));
    }
    // psi's range over the finest level's nodes inside the grid (tiles may reach past it: NaN).
    {
        const Level<D>& L = I.levels.back();
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (float v : L.psi)
            if (v == v) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
        if (lo <= hi) I.stats.psiMin = lo, I.stats.psiMax = hi;
    }
    I.solved = true;
    return I.stats;
}

template <int D>
double MultilevelSolver<D>::psiAt(const Vec& p) const {
    const Impl& I = *impl_;
    if (!I.solved) throw std::logic_error("MultilevelSolver::psiAt before solve");
    const Vec q = I.grid.toIndex(p);
    double qq[D];
    for (int a = 0; a < D; ++a) qq[a] = q[a];
    return I.sampleAt(int(I.levels.size()) - 1, qq);
}

template <int D>
int MultilevelSolver<D>::levelOfNode(const typename Grid<D>::IVec& c) const {
    const Impl& I = *impl_;
    if (!I.solved) return -1;
    for (int m = int(I.levels.size()) - 1; m > 0; --m) {
        const Level<D>& L = I.levels[std::size_t(m)];
        int q[D], local;
        for (int a = 0; a < D; ++a) q[a] = c[a] / L.stride;
        if (L.locate(q, local) >= 0) return m;
    }
    return 0;
}

template <int D>
float MultilevelSolver<D>::finestPsi(const typename Grid<D>::IVec& c) const {
    const Impl& I = *impl_;
    if (!I.solved) return kNaN;
    const Level<D>& L = I.levels.back();
    int q[D], local;
    for (int a = 0; a < D; ++a) q[a] = c[a];
    const std::int32_t s = L.locate(q, local);
    return s >= 0 ? L.psi[std::size_t(s) * tileNodes<D>() + std::size_t(local)] : kNaN;
}

template <int D>
const MultilevelStats& MultilevelSolver<D>::stats() const {
    return impl_->stats;
}

template <int D>
const Grid<D>& MultilevelSolver<D>::grid() const {
    return impl_->grid;
}

namespace {

// The classification grid: every stride-th node of the solver's grid.
template <int D>
Grid<D> classificationGrid(const Grid<D>& g, int& stride) {
    if (stride <= 0) {
        stride = 1;
        for (int a = 0; a < D; ++a)
            while ((g.n[a] - 1) / stride + 1 > 256) stride *= 2;
    }
    Grid<D> out = g;
    for (int a = 0; a < D; ++a) {
        out.n[a] = std::max(2, (g.n[a] - 1) / stride + 1);
        out.spacing[a] = g.spacing[a] * stride;
    }
    return out;
}

}  // namespace

template <int D>
MultilevelCounts countClasses(const MultilevelSolver<D>& solver, int stride) {
    const Grid<D>& g = solver.grid();
    const Grid<D> out = classificationGrid(g, stride);
    const std::size_t N = out.count();
    const int T = int(std::min<std::size_t>(std::size_t(parallel::resolveThreads(0)), std::max<std::size_t>(1, N / 4096)));
    std::vector<std::size_t> hidden(static_cast<std::size_t>(T), 0);
    parallel::runThreads(T, [&](int t) {
        for (std::size_t idx = N * t / T; idx < N * (t + 1) / T; ++idx) {
            typename Grid<D>::IVec c = out.coord(idx);
            for (int a = 0; a < D; ++a) c[a] = std::min(c[a] * stride, g.n[a] - 1);
            hidden[std::size_t(t)] += !(solver.psiAt(g.node(c)) >= 0.0);
        }
    });
    MultilevelCounts r;
    r.nodes = N;
    r.stride = stride;
    for (std::size_t h : hidden) r.hidden += h;
    return r;
}

template <int D>
MultilevelClassification<D> classify(const MultilevelSolver<D>& solver, int stride) {
    const Grid<D>& g = solver.grid();
    const Grid<D> out = classificationGrid(g, stride);
    MultilevelClassification<D> r;
    r.stride = stride;
    r.classification = Field<D>(out);
    r.psi = Field<D>(out);
    r.level = Field<D>(out);
    const std::size_t N = out.count();
    const int T = int(std::min<std::size_t>(std::size_t(parallel::resolveThreads(0)), std::max<std::size_t>(1, N / 4096)));
    parallel::runThreads(T, [&](int t) {
        for (std::size_t idx = N * t / T; idx < N * (t + 1) / T; ++idx) {
            typename Grid<D>::IVec c = out.coord(idx);
            for (int a = 0; a < D; ++a) c[a] = std::min(c[a] * stride, g.n[a] - 1);
            const double v = solver.psiAt(g.node(c));
            r.classification[idx] = v >= 0.0 ? 1.0f : -1.0f;
            r.psi[idx] = solver.finestPsi(c);
            r.level[idx] = float(solver.levelOfNode(c));
        }
    });
    return r;
}

template <int D>
void writeClassificationVtk(const std::string& path, const MultilevelClassification<D>& c) {
    const Grid<D>& g = c.classification.grid;
    auto num = [](double v) {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.17g", v);
        return std::string(buf);
    };
    std::string header = "# vtk DataFile Version 3.0\nvantage multilevel classification (" + std::to_string(D) +
                         "D, every " + std::to_string(c.stride) + "th node)\nBINARY\nDATASET STRUCTURED_POINTS\n";
    header += "DIMENSIONS " + std::to_string(g.n[0]) + " " + std::to_string(g.n[1]) + " " +
              std::to_string(D == 3 ? g.n[D - 1] : 1) + "\n";
    header += "ORIGIN " + num(g.origin[0]) + " " + num(g.origin[1]) + " " + num(D == 3 ? g.origin[D - 1] : 0.0) + "\n";
    header += "SPACING " + num(g.spacing[0]) + " " + num(g.spacing[1]) + " " + num(D == 3 ? g.spacing[D - 1] : 1.0) + "\n";
    header += "POINT_DATA " + std::to_string(g.count()) + "\n";
    AtomicFile out(path);
    out.write(header);
    std::vector<std::uint32_t> buf;
    for (const auto& [name, f] : {std::pair{"class", &c.classification}, {"psi", &c.psi}, {"level", &c.level}}) {
        out.write(std::string("SCALARS ") + name + " float 1\nLOOKUP_TABLE default\n");
        buf.resize(f->values.size());
        for (std::size_t i = 0; i < buf.size(); ++i) {
            std::uint32_t u;
            std::memcpy(&u, &f->values[i], 4);
            if constexpr (std::endian::native == std::endian::little) u = __builtin_bswap32(u);
            buf[i] = u;
        }
        out.write(buf.data(), buf.size() * 4);
        out.write("\n");
    }
    out.commit();
}

#define VANTAGE_MULTILEVEL(D)                                                                   \
    template int maxLevels<D>(const Grid<D>&);                                                  \
    template int defaultLevels<D>(const Grid<D>&);                                              \
    template void checkOptions<D>(const MultilevelOptions&, const Grid<D>&);                    \
    template class MultilevelSolver<D>;                                                         \
    template MultilevelClassification<D> classify<D>(const MultilevelSolver<D>&, int);          \
    template MultilevelCounts countClasses<D>(const MultilevelSolver<D>&, int);                 \
    template void writeClassificationVtk<D>(const std::string&, const MultilevelClassification<D>&);
VANTAGE_MULTILEVEL(2)
VANTAGE_MULTILEVEL(3)
#undef VANTAGE_MULTILEVEL

}  // namespace vantage
