// Visibility function psi (§2.1-2.2, App. A of Tsai et al. 2004). See visibility.h.
//
// Everything below works in index space: node (i, j, k) sits at integer coordinates and the
// observer at o = (x_o - origin)/h. The map from world to index space is affine, so rays stay
// straight and the anisotropic case needs no special treatment.
//
// Star-shaped ordering (App. A.2). Let the observer lie in the cell [c_a, c_a + 1] on every axis a.
// Along axis a a node is "near" (index c_a or c_a + 1) or "far" on the negative side
// (c_a - 1 down to 0) or on the positive side (c_a + 2 up to n_a - 1); its level l_a counts the
// steps outward from the near pair. A region is a choice of side per axis. The upwind point x' of a
// node (below) lies on nodes whose far levels are the same or one less, on the same side, and whose
// near axes may take either near value. Therefore
//   * regions with the same number of far axes are independent of each other;
//   * a region only needs regions whose far axes are a subset of its own (fewer far axes);
//   * inside a region, looping every far axis outward, with the near axes innermost, is an
//     upwind order (a node may read the other near node of the previous far level).
// So the sweep runs: the observer's cell (0 far axes: the 2^D cell vertices), the strips of
// App. A.2 (2D: the 2-wide strips; 3D: the 2x2 columns, then the 2-thick slabs), and last the
// quadrants / octants, which hold almost all nodes and get the fast kernels.
//
// Upwind point (eq. 2.3, App. A.1). For a node x with d = x - o, let A be the axis with the largest
// |d_A| (ties: the lowest axis). Going back along the ray from x, the first cell face crossed is
// the plane x_A - sign(d_A) (one step toward the observer), reached at fraction s = 1/|d_A| of the
// way; there x' = x - s d. On the other axes b, x' lies between x_b and x_b - sign(d_b) with weight
// w_b = s |d_b| in [0, 1] on the latter: linear interpolation in 2D, bilinear on the face in 3D.
// If |d_A| <= 1 the segment to the observer stays in one cell and psi(x') = phi(x_o)
// (Algorithm 2.1 step 1), phi(x_o) interpolated multilinearly.
//
// Parallelism. Regions with the same number of far axes run as parallel tasks. The quadrants /
// octants are cut into rows (2D) or layers (3D), each of which depends only on the previous one of
// the same region; threads take them round-robin and wait on a per-item progress counter (a
// pipelined wavefront). Every node is computed by the same arithmetic whatever the thread that
// computes it, so results are bit-identical for any thread count.
#include "engine/visibility.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"
#include "engine/star_order.h"

#include <algorithm>
#include <atomic>
#include <barrier>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>
#include <vector>


namespace vantage {

std::string_view methodName(VisibilityMethod m) {
    switch (m) {
        case VisibilityMethod::Sweep: return "sweep";
        case VisibilityMethod::Pde: return "pde";
        case VisibilityMethod::Exact: return "exact";
    }
    return "?";
}

VisibilityMethod parseMethod(std::string_view s) {
    if (s == "sweep") return VisibilityMethod::Sweep;
    if (s == "pde") return VisibilityMethod::Pde;
    if (s == "exact") return VisibilityMethod::Exact;
    throw InputError("method", "method", "expected sweep, pde or exact, got '" + std::string(s) + "'");
}

namespace {

using parallel::resolveThreads;
using parallel::runThreads;
using parallel::spinWaitAtLeast;

template <int D>
glm::dvec3 toDvec3(const typename Grid<D>::Vec& p) {
    glm::dvec3 v(0.0);
    for (int a = 0; a < D; ++a) v[a] = p[a];
    return v;
}

// The observer's checks (finite, inside the grid, phi >= 0), phi evaluated only when needed.
// Coordinates and phi in the messages at the grid's precision (engine/format.h).
template <int D, class Phi>
void checkObserverWith(const Grid<D>& g, const typename Grid<D>::Vec& observer, Phi&& phiAt) {
    for (int a = 0; a < D; ++a)
        if (!std::isfinite(observer[a]))
            throw InputError("observer: coordinate " + std::to_string(a) + " is not a finite number", "observer");
    const int decimals = decimalsForSpacing(g.minSpacing());
    const std::string where = "observer " + formatPoint(toDvec3<D>(observer), D, decimals);
    if (!g.contains(observer))
        throw InputError(where + " is outside the domain " + formatPoint(toDvec3<D>(g.origin), D, decimals) + " .. " +
                             formatPoint(toDvec3<D>(g.maxCorner()), D, decimals),
                         "observer");
    const double p = phiAt(observer);
    if (!(p >= 0.0)) {
        throw InputError(where + " is inside an occluder (phi = " + formatNumber(p, decimals) + " < 0); move it into free space",
                         "observer");
    }
}

using star::AxisSplit;
using star::Region;
using star::allRegions;

// The whole solve, for one call: inputs, the axis splits and the kernels.
template <int D>
struct Sweeper {
    using Vec = typename Grid<D>::Vec;
    const Grid<D>& g;
    const float* phi;
    float* psi;
    double o[D];      // observer, index space
    float phiObs;     // phi(x_o), multilinear
    AxisSplit ax[D];
    std::ptrdiff_t stride[D];
    VisibilityMethod method;

    Sweeper(const Field<D>& phiField, float* psiOut, const Vec& observer, VisibilityMethod m)
        : g(phiField.grid), phi(phiField.values.data()), psi(psiOut), method(m) {
        Vec q = g.toIndex(observer);
        for (int a = 0; a < D; ++a) {
            o[a] = std::clamp(q[a], 0.0, double(g.n[a] - 1));
            ax[a].n = g.n[a];
            ax[a].c = std::min(int(std::floor(o[a])), g.n[a] - 2);
            stride[a] = g.stride(a);
        }
        phiObs = float(phiField.sample(observer));
    }

    // Generic update of one node by eq. (2.3) with the upwind point of App. A.1 (see top).
    // Used for the observer's cell, the strips and the slabs (O(N^{d-1}) nodes).
    inline void updateGeneric(const int* c) {
        double d[D], ad[D];
        std::size_t idx = 0;
        for (int a = 0; a < D; ++a) {
            d[a] = c[a] - o[a];
            ad[a] = std::abs(d[a]);
            idx += std::size_t(c[a]) * std::size_t(stride[a]);
        }
        int A = 0;
        for (int a = 1; a < D; ++a)
            if (ad[a] > ad[A]) A = a;
        float val;
        if (ad[A] <= 1.0) {
            val = phiObs;  // x' is the observer (Algorithm 2.1, step 1)
        } else {
            // Face nodes: axis A stepped toward the observer; each other axis b at c_b (weight
            // 1 - w_b) and c_b - sign(d_b) (weight w_b = |d_b| / |d_A|). Zero weights read nothing.
            const double s = 1.0 / ad[A];
            const std::ptrdiff_t base = std::ptrdiff_t(idx) - (d[A] > 0 ? stride[A] : -stride[A]);
            const int b = A == 0 ? 1 : 0;
            const double wb = std::min(1.0, s * ad[b]);
            const std::ptrdiff_t sb = d[b] > 0 ? -stride[b] : stride[b];
            if constexpr (D == 2) {
                double acc = (1.0 - wb) * psi[base];
                if (wb != 0.0) acc += wb * psi[base + sb];
                val = float(acc);
            } else {
                const int e = 3 - A - b;
                const double we = std::min(1.0, s * ad[e]);
                const std::ptrdiff_t se = d[e] > 0 ? -stride[e] : stride[e];
                double acc = (1.0 - wb) * (1.0 - we) * psi[base];
                if (wb != 0.0) acc += wb * (1.0 - we) * psi[base + sb];
                if (we != 0.0) {
                    acc += (1.0 - wb) * we * psi[base + se];
                    if (wb != 0.0) acc += wb * we * psi[base + sb + se];
                }
                val = float(acc);
            }
        }
        psi[idx] = std::min(phi[idx], val);
    }

    // Sweep one region with the generic update: far axes outward, near axes over {c, c+1}.
    void sweepRegionGeneric(const Region<D>& r) {
        star::forEachInRegion<D>(ax, r, [&](const int* c) { updateGeneric(c); });
    }

    // ---- Fast kernels for the quadrants / octants (all axes far). --------------------------
    //
    // One row along x at fixed far (j[, k]): nodes i walk outward with step sx. With
    // u = |i - o_x|, v = |j - o_y|, w = |k - o_z| (w = 0 in 2D) and m = max(v, w):
    //   range A (u < m): the dominant axis is y or z, x' lies on the previous row (j - sy) or
    //     layer (k - sz); no dependence inside the row, so the loop vectorises.
    //   range B (u >= m): x dominates, x' lies on the face i - sx: a serial recurrence.
    // Rows R1 (the face row that varies with i) and R2 (the diagonal row) for range A:
    //   y-dominant (v >= w): R1 = row (j - sy, k), R2 = row (j - sy, k - sz), c2 = w / v;
    //   z-dominant:          R1 = row (j, k - sz), R2 = row (j - sy, k - sz), c2 = v / w;
    // and psi(x') = (1 - c2) lerp(R1[i], R1[i - sx], u/m) + c2 lerp(R2[i], R2[i - sx], u/m).
    // In range B, with wy = v/u, wz = w/u, on the face i - sx:
    //   psi(x') = (1-wy)(1-wz) P0[i-sx] + wy(1-wz) Py[i-sx] + (1-wy) wz Pz[i-sx] + wy wz Pyz[i-sx].
    //
    // The pde method (Algorithm 2.4, eq. 2.5 and its 3D extension) in index units:
    //   psi = min(phi, (u psi[i - sx] + v psi[j - sy] + w psi[k - sz]) / (u + v + w)).

    // Process outward positions [t0, t1) of a row. rowBase: index of (0, j, k).
    template <bool k3>
    void rowSegment(int sx, std::size_t rowBase, std::ptrdiff_t dy, std::ptrdiff_t dz, double v,
                    double w, int t0, int t1, float* scratchA, float* scratchB) {
        const AxisSplit& X = ax[0];
        const int iFirst = X.farFirst(sx);
        float* P0 = psi + rowBase;
        const float* F = phi + rowBase;
        const float* Py = P0 + dy;                   // row j - sy
        const float* Pz = k3 ? P0 + dz : nullptr;    // row k - sz
        const float* Pyz = k3 ? P0 + dy + dz : nullptr;
        const float ox = float(o[0]);
        if (method == VisibilityMethod::Pde) {
            const float fv = float(v), fw = float(w);
            for (int t = t0; t < t1; ++t) {
                int i = iFirst + sx * t;
                float u = float(sx) * (float(i) - ox);
                float num = u * P0[i - sx] + fv * Py[i];
                if constexpr (k3) num += fw * Pz[i];
                float val = num / (u + fv + fw);
                P0[i] = std::min(F[i], val);
            }
            return;
        }
        const double m = k3 ? std::max(v, w) : v;
        // First outward position where u >= m (x dominant): u = sx (i - o_x).
        const double iB = sx > 0 ? std::ceil(o[0] + m) : std::floor(o[0] - m);
        int tB = int(std::clamp(sx * (iB - iFirst), 0.0, double(X.farCount(sx))));
        // Range A: [t0, min(t1, tB)), any order; walk increasing memory.
        int a0 = t0, a1 = std::min(t1, tB);
        if (a0 < a1) {
            const float* R1;
            const float* R2 = nullptr;
            float c2 = 0.0f;
            if (!k3 || v >= w) {
                R1 = Py;
                if constexpr (k3) { R2 = Pyz; c2 = float(w / v); }
            } else {
                R1 = Pz;
                R2 = Pyz;
                c2 = float(v / w);
            }
            const float invM = float(1.0 / m);
            int ilo = std::min(iFirst + sx * a0, iFirst + sx * (a1 - 1));
            int ihi = std::max(iFirst + sx * a0, iFirst + sx * (a1 - 1));
            const float fsx = float(sx);
            const float oneMinusC2 = 1.0f - c2;
            for (int i = ilo; i <= ihi; ++i) {
                float wx = std::min(1.0f, fsx * (float(i) - ox) * invM);
                float r1 = R1[i] + wx * (R1[i - sx] - R1[i]);
                float val;
                if constexpr (k3) {
                    float r2 = R2[i] + wx * (R2[i - sx] - R2[i]);
                    val = oneMinusC2 * r1 + c2 * r2;
                } else {
                    val = r1;
                }
                P0[i] = std::min(F[i], val);
            }
        }
        // Range B: psi_i = min(F_i, a_i psi_{i-1} + b_i), a serial recurrence outward. Pass 1
        // (vectorised) computes a_i = (1-wy)(1-wz) and b_i (the three face nodes off this row);
        // pass 2 runs the recurrence four nodes per step: the maps p -> min(C, A p + B) are closed
        // under composition (a_i >= 0), so nodes q..q+3 come from psi_{q-1} in one dependent step.
        const int b0 = std::max(t0, tB);
        const int nB = t1 - b0;
        if (nB <= 0) return;
        const float fv = float(v), fw = float(w);
        const int ib = iFirst + sx * b0;
        float* __restrict ca = scratchA;
        float* __restrict cb = scratchB;
        for (int q = 0; q < nB; ++q) {
            int i = ib + sx * q;
            float u = float(sx) * (float(i) - ox);
            float inv = 1.0f / u;
            // Clamped: with u == v (a tie in exact arithmetic) rounding may give wy > 1, and a
            // negative a_i would break the composition below.
            float wy = std::min(1.0f, fv * inv);
            if constexpr (k3) {
                float wz = std::min(1.0f, fw * inv);
                ca[q] = (1.0f - wy) * (1.0f - wz);
                cb[q] = (1.0f - wz) * (wy * Py[i - sx]) +
                        wz * ((1.0f - wy) * Pz[i - sx] + wy * Pyz[i - sx]);
            } else {
                ca[q] = 1.0f - wy;
                cb[q] = wy * Py[i - sx];
            }
        }
        float p = P0[ib - sx];
        int q = 0;
        for (; q + 4 <= nB; q += 4) {
            float A[4], B[4], C[4];
            float Ap = 1.0f, Bp = 0.0f, Cp = std::numeric_limits<float>::max();
            for (int t = 0; t < 4; ++t) {
                float f = F[ib + sx * (q + t)];
                float a = ca[q + t], b = cb[q + t];
                Cp = std::min(f, a * Cp + b);  // a * FLT_MAX + b stays <= +inf: min is exact
                Bp = a * Bp + b;
                Ap = a * Ap;
                A[t] = Ap; B[t] = Bp; C[t] = Cp;
            }
            float out[4];
            for (int t = 0; t < 4; ++t) out[t] = std::min(C[t], A[t] * p + B[t]);
            for (int t = 0; t < 4; ++t) P0[ib + sx * (q + t)] = out[t];
            p = out[3];
        }
        for (; q < nB; ++q) {
            int i = ib + sx * q;
            p = std::min(F[i], ca[q] * p + cb[q]);
            P0[i] = p;
        }
    }
};

// Work item of the pipelined phase: one row (2D) or one layer (3D) of a quadrant / octant.
struct PipeItem {
    int region;  // index into the list of groups (full regions, both x sides)
    int level;   // outward position along the outer axis (y in 2D, z in 3D)
    int prev;    // global index of the item this one depends on, or -1
};

}  // namespace

template <int D>
struct VisibilitySolver<D>::Impl {
    std::vector<PipeItem> items;
    std::unique_ptr<parallel::ProgressCounter[]> progress;
    std::size_t progressSize = 0;
    std::vector<float> scratch;  // per thread: two rows of coefficients (range B of the kernels)
};

template <int D>
VisibilitySolver<D>::VisibilitySolver(SweepOptions options)
    : options_(options), impl_(std::make_unique<Impl>()) {}
template <int D>
VisibilitySolver<D>::~VisibilitySolver() = default;
template <int D>
VisibilitySolver<D>::VisibilitySolver(VisibilitySolver&&) noexcept = default;
template <int D>
VisibilitySolver<D>& VisibilitySolver<D>::operator=(VisibilitySolver&&) noexcept = default;

template <int D>
int VisibilitySolver<D>::threadCount() const {
    return resolveThreads(options_.threads);
}

template <int D>
void checkObserver(const Field<D>& phi, const typename Grid<D>::Vec& observer) {
    checkObserverWith<D>(phi.grid, observer, [&phi](const typename Grid<D>::Vec& x) { return phi.sample(x); });
}

template <int D>
void checkObserver(const Grid<D>& grid, const Occluders<D>& occluders, const typename Grid<D>::Vec& observer) {
    // The continuous phi is the ungrouped one (engine/grouping.h): refuse rather than answer for
    // other occluders than the sampled solves see.
    if (occluders.grouping.enabled())
        throw InputError("group_scale", "group_scale",
                         "grouping by scale applies to the sampled phi; the exact method uses the occluders' "
                         "continuous phi (use the sweep or pde method)");
    checkObserverWith<D>(grid, observer, [&occluders](const typename Grid<D>::Vec& x) { return occluders.phi(x); });
}

void checkOptions(const SweepOptions& options) {
    if (options.threads < 0)
        throw InputError("threads", "threads",
                         "expected 0 (all hardware threads) or more, got " + std::to_string(options.threads));
}

template <int D>
const Field<D>& VisibilitySolver<D>::solve(const Field<D>& phi, const Vec& observer) {
    if (options_.method == VisibilityMethod::Exact)
        throw InputError("method exact needs the continuous level set: use exactVisibility", "method");
    if (phi.values.size() != phi.grid.count())
        throw InputError("phi: field size does not match its grid", "phi");
    checkOptions(options_);
    checkObserver(phi, observer);

    const Grid<D>& g = phi.grid;
    if (psi_.grid.n != g.n || psi_.values.size() != g.count()) psi_.values.assign(g.count(), 0.0f);
    psi_.grid = g;

    Sweeper<D> sw(phi, psi_.values.data(), observer, options_.method);
    const int threads = resolveThreads(options_.threads);

    // Regions by number of far axes; the full ones (all axes far) go to the pipeline.
    std::vector<Region<D>> byLevel[D + 1];
    for (const auto& r : allRegions<D>()) byLevel[r.farAxes()].push_back(r);

    // Pipelined items. A group is a full region without its x side: both x halves of a row are
    // swept together, so each row of phi and psi streams through memory in one go.
    constexpr int kOuter = D - 1;
    auto& items = impl_->items;
    items.clear();
    std::vector<Region<D>> groups;
    for (const auto& r : byLevel[D]) {
        if (r.side[0] != 1) continue;  // one representative per group
        bool empty = false;
        for (int a = 1; a < D; ++a) empty |= sw.ax[a].farCount(r.side[a]) == 0;
        if (empty) continue;
        int gi = int(groups.size());
        groups.push_back(r);
        int levels = sw.ax[kOuter].farCount(r.side[kOuter]);
        for (int l = 0; l < levels; ++l)
            items.push_back(PipeItem{gi, l, l == 0 ? -1 : int(items.size()) - 1});
    }
    if (impl_->progressSize < items.size()) {
        impl_->progress = std::make_unique<parallel::ProgressCounter[]>(items.size());
        impl_->progressSize = items.size();
    }
    parallel::ProgressCounter* progress = impl_->progress.get();
    for (std::size_t i = 0; i < items.size(); ++i) progress[i].value.store(0, std::memory_order_relaxed);

    const std::size_t rowLen = std::size_t(g.n[0]);
    if (impl_->scratch.size() < 2 * rowLen * threads) impl_->scratch.assign(2 * rowLen * threads, 0.0f);

    std::barrier sync(threads);
    runThreads(threads, [&](int tid) {
        // Regions with fewer far axes, level by level (the cell, the strips, the slabs).
        for (int level = 0; level < D; ++level) {
            const auto& regs = byLevel[level];
            for (std::size_t r = tid; r < regs.size(); r += threads) sw.sweepRegionGeneric(regs[r]);
            sync.arrive_and_wait();
        }
        // Quadrants / octants, pipelined.
        constexpr int kChunk = 128;  // 2D: columns per progress step
        float* scratchA = impl_->scratch.data() + 2 * rowLen * tid;
        float* scratchB = scratchA + rowLen;
        for (std::size_t it = tid; it < items.size(); it += threads) {
            const PipeItem& item = items[it];
            const Region<D>& r = groups[item.region];
            const int sy = r.side[1];
            const AxisSplit &X = sw.ax[0], &Y = sw.ax[1];
            if constexpr (D == 2) {
                int j = Y.farFirst(sy) + sy * item.level;
                double v = std::abs(j - sw.o[1]);
                std::size_t rowBase = g.index(0, j);
                std::ptrdiff_t dy = -sy * sw.stride[1];
                int chunk = 0;  // progress counts chunks: the -x half's, then the +x half's
                for (int sx = -1; sx <= 1; sx += 2) {
                    const int nxFar = X.farCount(sx);
                    for (int t0 = 0; t0 < nxFar; t0 += kChunk, ++chunk) {
                        int t1 = std::min(nxFar, t0 + kChunk);
                        if (item.prev >= 0) spinWaitAtLeast(progress[item.prev].value, chunk + 1);
                        sw.template rowSegment<false>(sx, rowBase, dy, 0, v, 0.0, t0, t1, scratchA,
                                                      scratchB);
                        parallel::publish(progress[it], chunk + 1);
                    }
                }
            } else {
                const int sz = r.side[2];
                const AxisSplit& Z = sw.ax[2];
                int k = Z.farFirst(sz) + sz * item.level;
                double w = std::abs(k - sw.o[2]);
                std::ptrdiff_t dy = -sy * sw.stride[1], dz = -sz * sw.stride[2];
                int nyFar = Y.farCount(sy);
                for (int tj = 0; tj < nyFar; ++tj) {
                    if (item.prev >= 0) spinWaitAtLeast(progress[item.prev].value, tj + 1);
                    int j = Y.farFirst(sy) + sy * tj;
                    double v = std::abs(j - sw.o[1]);
                    for (int sx = -1; sx <= 1; sx += 2)
                        sw.template rowSegment<true>(sx, g.index(0, j, k), dy, dz, v, w, 0,
                                                     X.farCount(sx), scratchA, scratchB);
                    parallel::publish(progress[it], tj + 1);
                }
            }
        }
    });
    return psi_;
}

template <int D>
Field<D> computeVisibility(const Field<D>& phi, const typename Grid<D>::Vec& observer,
                           SweepOptions options) {
    VisibilitySolver<D> solver(options);
    solver.solve(phi, observer);
    return solver.psi();
}

template <int D>
Field<D> exactVisibility(const Grid<D>& grid, const SegmentMin<D>& minOnSegment,
                         const typename Grid<D>::Vec& observer, int threads) {
    // Finite and inside the grid (no phi here: minOnSegment is all there is).
    checkObserverWith<D>(grid, observer, [](const typename Grid<D>::Vec&) { return 0.0; });
    Field<D> psi(grid);
    const int T = resolveThreads(threads);
    const std::size_t N = grid.count();
    runThreads(T, [&](int tid) {
        std::size_t lo = N * tid / T, hi = N * (tid + 1) / T;
        for (std::size_t idx = lo; idx < hi; ++idx)
            psi[idx] = float(minOnSegment(observer, grid.node(grid.coord(idx))));
    });
    return psi;
}

template <int D>
Field<D> exactVisibility(const Grid<D>& grid, const Occluders<D>& occ,
                         const typename Grid<D>::Vec& observer, int threads) {
    checkObserver<D>(grid, occ, observer);
    SegmentMin<D> f = [&occ](const typename Grid<D>::Vec& a, const typename Grid<D>::Vec& b) {
        double m = occ.minOnSegment(a, b);
        return std::isfinite(m) ? m : 1e30;
    };
    return exactVisibility<D>(grid, f, observer, threads);
}

template <int D>
double hiddenFraction(const Field<D>& psi) {
    if (psi.values.empty()) return 0.0;
    std::size_t hidden = 0;
    for (float v : psi.values) hidden += v < 0.0f;
    return double(hidden) / double(psi.values.size());
}

template class VisibilitySolver<2>;
template class VisibilitySolver<3>;
template void checkObserver<2>(const Field<2>&, const Grid<2>::Vec&);
template void checkObserver<3>(const Field<3>&, const Grid<3>::Vec&);
template void checkObserver<2>(const Grid<2>&, const Occluders<2>&, const Grid<2>::Vec&);
template void checkObserver<3>(const Grid<3>&, const Occluders<3>&, const Grid<3>::Vec&);
template Field<2> computeVisibility<2>(const Field<2>&, const Grid<2>::Vec&, SweepOptions);
template Field<3> computeVisibility<3>(const Field<3>&, const Grid<3>::Vec&, SweepOptions);
template Field<2> exactVisibility<2>(const Grid<2>&, const SegmentMin<2>&, const Grid<2>::Vec&, int);
template Field<3> exactVisibility<3>(const Grid<3>&, const SegmentMin<3>&, const Grid<3>::Vec&, int);
template Field<2> exactVisibility<2>(const Grid<2>&, const Occluders<2>&, const Grid<2>::Vec&, int);
template Field<3> exactVisibility<3>(const Grid<3>&, const Occluders<3>&, const Grid<3>::Vec&, int);
template double hiddenFraction<2>(const Field<2>&);
template double hiddenFraction<3>(const Field<3>&);

}  // namespace vantage
