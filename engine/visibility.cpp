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
// Parallelism. Regions with the same number of far axes run as parallel tasks (in 3D with K = 1
// the ones with x near run on a compact copy of the x-near slab: Sweeper::compactX). The
// quadrants / octants are cut into rows (2D) or layers (3D), each of which depends only on the
// previous one of the same region. 2D: threads take the rows round-robin and wait on a per-item
// progress counter (a pipelined wavefront). 3D: the four octant groups are independent chains of
// layers run by parallel::RowChains (a thread owns one layer per group and works on whichever can
// go on, so a thread whose core is taken by another process does not stall the others). Every
// node is computed by the same arithmetic whatever the thread that computes it, so results are
// bit-identical for any thread count.
#include "engine/visibility.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"
#include "engine/star_order.h"

#include <algorithm>
#include <array>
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
    int K = 1;        // SweepOptions::sweepCells (method Sweep)
    // 1 / u per x index, u = sx (i - o_x) on the far side sx of the node (range B of rowSegment
    // and rowSegmentKink; tabulated per solve by tabulateInvX: a division a node less).
    const float* invX = nullptr;

    Sweeper(const Field<D>& phiField, float* psiOut, const Vec& observer, VisibilityMethod m, int cells = 1)
        : g(phiField.grid), phi(phiField.values.data()), psi(psiOut), method(m),
          K(m == VisibilityMethod::Sweep ? cells : 1) {
        Vec q = g.toIndex(observer);
        for (int a = 0; a < D; ++a) {
            o[a] = std::clamp(q[a], 0.0, double(g.n[a] - 1));
            ax[a].n = g.n[a];
            ax[a].c = std::min(int(std::floor(o[a])), g.n[a] - 2);
            stride[a] = g.stride(a);
        }
        phiObs = float(phiField.sample(observer));
    }

    // f (phi or psi) interpolated (linearly in 2D, bilinearly in 3D) on the grid plane x_P = pc
    // at the other coordinates of x (index space). Each coordinate is first clamped to
    // [lo_b, hi_b], the span between the node and the observer on that axis: the nodes read then
    // lie between the two, upwind of the node in the star-shaped order (whatever the rounding),
    // and a zero weight reads nothing.
    inline float planeInterp(const float* f, int P, int pc, const double* x, const double* lo,
                             const double* hi) const {
        std::ptrdiff_t base = std::ptrdiff_t(pc) * stride[P];
        double wt[D];
        std::ptrdiff_t st[D];
        int nb = 0;
        for (int b = 0; b < D; ++b) {
            if (b == P) continue;
            const double xb = std::clamp(x[b], lo[b], hi[b]);
            // x0 = n_b - 1 only at xb = n_b - 1 (weight 0 on the node past it: not read).
            const int x0 = std::min(int(std::floor(xb)), g.n[b] - 1);
            base += std::ptrdiff_t(x0) * stride[b];
            wt[nb] = xb - x0;
            st[nb++] = stride[b];
        }
        const double w0 = wt[0];
        if constexpr (D == 2) {
            double acc = (1.0 - w0) * f[base];
            if (w0 != 0.0) acc += w0 * f[base + st[0]];
            return float(acc);
        } else {
            const double w1 = wt[1];
            double acc = (1.0 - w0) * (1.0 - w1) * f[base];
            if (w0 != 0.0) acc += w0 * (1.0 - w1) * f[base + st[0]];
            if (w1 != 0.0) {
                acc += (1.0 - w0) * w1 * f[base + st[1]];
                if (w0 != 0.0) acc += w0 * w1 * f[base + st[0] + st[1]];
            }
            return float(acc);
        }
    }

    // A node c against the observer: d = c - o, |d| per axis, the node's index and the dominant
    // axis A (the largest |d_a|, the first on ties), the start of every node update below.
    struct NodeOffset {
        double d[D], ad[D];
        std::size_t idx;
        int A;
    };
    NodeOffset offsetOf(const int* c) const {
        NodeOffset n{};
        for (int a = 0; a < D; ++a) {
            n.d[a] = c[a] - o[a];
            n.ad[a] = std::abs(n.d[a]);
            n.idx += std::size_t(c[a]) * std::size_t(stride[a]);
        }
        for (int a = 1; a < D; ++a)
            if (n.ad[a] > n.ad[n.A]) n.A = a;
        return n;
    }

    // Update of one node with the ray followed back K >= 2 cells exactly (SweepOptions::
    // sweepCells): with d = x - x_o, A the dominant axis and m = |d_A| (as in updateGeneric), the
    // stretch of the segment from x toward x_o up to the K-th plane of axis A (parameter
    // s = K/m; the whole segment when m <= K) is intersected with the planes of A it crosses
    // (plane q at s = q/m), and
    //     psi(x) = min( phi(x), min over those crossings of phi interpolated there,
    //                   psi interpolated on the K-th plane of A  [or phi(x_o) when m <= K] ),
    // i.e. eq. (2.3) applied K cells at a time: the interpolation of psi, the sweep's smearing
    // step, is met once every K cells instead of every cell; phi is only sampled, one sample a
    // cell as the one-cell update samples psi. (Sampling phi also where the stretch crosses the
    // planes of the other axes changed the largest error by less than 0.01h and the mean by
    // 0.3 % on the analytic scenes, and cost a quarter more: docs/visibility.md.) m <= 1 as in
    // updateGeneric (x' is the observer).
    inline void updateStretch(const int* c) {
        const auto [d, ad, idx, A] = offsetOf(c);
        double lo[D], hi[D];  // the box of the segment from the node to the observer
        for (int a = 0; a < D; ++a) {
            lo[a] = std::min(double(c[a]), o[a]);
            hi[a] = std::max(double(c[a]), o[a]);
        }
        const double m = ad[A];
        float best = phi[idx];
        if (m <= 1.0) {
            psi[idx] = std::min(best, phiObs);
            return;
        }
        const bool far = m > double(K);
        // Crossings strictly inside the stretch: s = q/m < sEnd, sEnd = K/m or 1.
        double x[D];
        {
            const int P = A;
            const int sp = d[P] > 0 ? 1 : -1;
            for (int q = 1;; ++q) {
                if (far ? double(q) * m >= double(K) * ad[P] : double(q) >= ad[P]) break;
                const double s = double(q) / ad[P];
                for (int b = 0; b < D; ++b) x[b] = c[b] - s * d[b];
                best = std::min(best, planeInterp(phi, P, c[P] - sp * q, x, lo, hi));
            }
        }
        float tail = phiObs;
        if (far) {
            const double s = double(K) / m;
            for (int b = 0; b < D; ++b) x[b] = c[b] - s * d[b];
            tail = planeInterp(psi, A, c[A] - (d[A] > 0 ? K : -K), x, lo, hi);
        }
        psi[idx] = std::min(best, tail);
    }

    // Generic update of one node by eq. (2.3) with the upwind point of App. A.1 (see top).
    // Used for the observer's cell, the strips and the slabs (O(N^{d-1}) nodes).
    inline void updateGeneric(const int* c) {
        const NodeOffset n = offsetOf(c);
        updateAt(n, n.ad[n.A] <= 1.0 ? 0.0 : 1.0 / n.ad[n.A]);
    }
    // updateGeneric's update of the node n, given s = 1 / |d_A| (unused when |d_A| <= 1).
    inline void updateAt(const NodeOffset& n, double s) {
        switch (n.A) {
            case 0: updateAtAxis<0>(n, s); break;
            case 1: updateAtAxis<1>(n, s); break;
            default: if constexpr (D == 3) updateAtAxis<D - 1>(n, s);
        }
    }
    // The same with the dominant axis A = n.A known at compile time (every index below then is).
    template <int A>
    inline void updateAtAxis(const NodeOffset& n, double s) {
        const auto& [d, ad, idx, nA] = n;
        float val;
        if (ad[A] <= 1.0) {
            val = phiObs;  // x' is the observer (Algorithm 2.1, step 1)
        } else {
            // Face nodes: axis A stepped toward the observer; each other axis b at c_b (weight
            // 1 - w_b) and c_b - sign(d_b) (weight w_b = |d_b| / |d_A| = s |d_b|). Zero weights
            // read nothing.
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

    // The same sweep on the x-near slab (3D: the nodes with x = c or c + 1) stored compactly:
    // phiC / psiC hold node (c + e, j, k) at e + 2 (j + n_y k). The regions with x near (the
    // observer's cell, the x-near columns and slabs) read only nodes with x near (see top), so
    // they can run there: in the grid's layout each node pair of the slab is a row (a cache line
    // and, every few rows, a page) apart, and the chain of dependent updates left the misses no
    // room to overlap (60 ns a node at 256^3); in the compact copy the walk is contiguous. The
    // arithmetic is the same: the index-space coordinates are shifted by c along x, and
    // d_x = e - (o_x - c) equals (c + e) - o_x exactly (both differences are exact: o_x lies in
    // [c, c + 1]), every other input is unchanged.
    Sweeper compactX(const float* phiC, float* psiC) const {
        Sweeper s = *this;
        s.phi = phiC;
        s.psi = psiC;
        s.o[0] = o[0] - double(ax[0].c);
        s.ax[0].c = 0;
        s.ax[0].n = 2;
        s.stride[0] = 1;
        s.stride[1] = 2;
        for (int a = 2; a < D; ++a) s.stride[a] = s.stride[a - 1] * ax[a - 1].n;
        return s;
    }
    // Copies f (phi or psi, grid layout) of the nodes (c + e, j, k) with k in [k0, k1) to the
    // compact layout of compactX, or back (toGrid).
    void copyCompactX(const float* from, float* to, int k0, int k1, bool toGrid) const {
        const int c0 = ax[0].c, ny = ax[1].n;
        for (int k = k0; k < k1; ++k)
            for (int j = 0; j < ny; ++j) {
                const std::size_t gi = std::size_t(c0) + std::size_t(j) * std::size_t(stride[1]) +
                                       (D == 3 ? std::size_t(k) * std::size_t(stride[D - 1]) : 0);
                const std::size_t ci = 2 * (std::size_t(j) + std::size_t(ny) * std::size_t(k));
                if (toGrid) {
                    to[gi] = from[ci];
                    to[gi + 1] = from[ci + 1];
                } else {
                    to[ci] = from[gi];
                    to[ci + 1] = from[gi + 1];
                }
            }
    }
    // psi of region r (x near) from the compact copy c (compactX) back to the grid's psi.
    void scatterRegionX(const Sweeper& c, const Region<D>& r) {
        star::forEachInRegion<D>(c.ax, r, [&](const int* n) {
            std::size_t ci = 0, gi = std::size_t(ax[0].c + n[0]);
            for (int a = 0; a < D; ++a) ci += std::size_t(n[a]) * std::size_t(c.stride[a]);
            for (int a = 1; a < D; ++a) gi += std::size_t(n[a]) * std::size_t(stride[a]);
            psi[gi] = c.psi[ci];
        });
    }

    // invX (size n_x): 1 / u for every far x index, as rowSegment computed it per node.
    void tabulateInvX(float* out) {
        const float ox = float(o[0]);
        for (int i = 0; i < ax[0].n; ++i) {
            const int sx = i >= ax[0].c + 2 ? 1 : (i <= ax[0].c - 1 ? -1 : 0);
            const float u = float(sx) * (float(i) - ox);
            out[i] = sx == 0 ? 0.0f : 1.0f / u;
        }
        invX = out;
    }

    // psi of the x-near pair of row (j, k) from the compact copy c (compactX) back to the grid.
    void copyRowX(const Sweeper& c, int j, int k) {
        const std::size_t ci = 2 * (std::size_t(j) + std::size_t(ax[1].n) * std::size_t(k));
        const std::size_t gi = std::size_t(ax[0].c) + std::size_t(j) * std::size_t(stride[1]) +
                               std::size_t(k) * std::size_t(stride[D - 1]);
        psi[gi] = c.psi[ci];
        psi[gi + 1] = c.psi[ci + 1];
    }

    // Sweep one region with the generic update: far axes outward, near axes over {c, c+1}.
    void sweepRegionGeneric(const Region<D>& r) {
        if (K > 1) star::forEachInRegion<D>(ax, r, [&](const int* c) { updateKink(c); });
        else if (D == 3 && r.farAxes() == 2) sweepSlab(r);
        else star::forEachInRegion<D>(ax, r, [&](const int* c) { updateGeneric(c); });
    }

    // 3D, K = 1: a slab (one near axis N, two far axes), node for node updateGeneric in
    // forEachInRegion's order (the outer far axis F2 outward, the inner F1 outward, N over
    // {c, c+1} innermost), with what updateGeneric recomputes per node hoisted: d, |d| and
    // 1 / |d| per index of each axis, and the dominant axis from the two far |d| alone (a near
    // |d| is <= 1 <= a far one, and where the largest is 1, x' is the observer whichever axis
    // is taken). The same operations on the same values: psi is bit-identical to updateGeneric's.
    // The slabs are about 2 % of the nodes of a 256^3 grid; per node, the generic walk cost
    // about ten times the octants' row kernel.
    void sweepSlab(const Region<D>& r) {
        if constexpr (D == 3) {
            if (r.side[0] == 0) sweepSlabAxes<0, 1, 2>(r);
            else if (r.side[1] == 0) sweepSlabAxes<1, 0, 2>(r);
            else sweepSlabAxes<2, 0, 1>(r);
        }
    }
    // sweepSlab with the near axis N and the far axes F1 < F2.
    template <int N, int F1, int F2>
    void sweepSlabAxes(const Region<D>& r) {
        const int s1 = r.side[F1], s2 = r.side[F2];
        const int n1 = ax[F1].farCount(s1), n2 = ax[F2].farCount(s2);
        if (n1 == 0 || n2 == 0) return;
        std::vector<double> inv1(std::size_t(n1), 0.0);
        for (int t1 = 0; t1 < n1; ++t1) {
            const double a1 = std::abs(double(ax[F1].farFirst(s1) + s1 * t1) - o[F1]);
            inv1[std::size_t(t1)] = a1 <= 1.0 ? 0.0 : 1.0 / a1;
        }
        NodeOffset n{};
        const int cN = ax[N].c;
        const double dN[2] = {double(cN) - o[N], double(cN + 1) - o[N]};
        for (int t2 = 0; t2 < n2; ++t2) {
            const int c2 = ax[F2].farFirst(s2) + s2 * t2;
            n.d[F2] = double(c2) - o[F2];
            n.ad[F2] = std::abs(n.d[F2]);
            const double inv2 = n.ad[F2] <= 1.0 ? 0.0 : 1.0 / n.ad[F2];
            for (int t1 = 0; t1 < n1; ++t1) {
                const int c1 = ax[F1].farFirst(s1) + s1 * t1;
                n.d[F1] = double(c1) - o[F1];
                n.ad[F1] = std::abs(n.d[F1]);
                const bool outer = n.ad[F2] > n.ad[F1];  // offsetOf's tie rule: the lower axis
                n.A = outer ? F2 : F1;
                const std::size_t rowIdx = std::size_t(c1) * std::size_t(stride[F1]) +
                                           std::size_t(c2) * std::size_t(stride[F2]);
                for (int e = 0; e < 2; ++e) {
                    n.d[N] = dN[e];
                    n.ad[N] = std::abs(dN[e]);
                    n.idx = rowIdx + std::size_t(cN + e) * std::size_t(stride[N]);
                    if (outer) updateAtAxis<F2>(n, inv2);
                    else updateAtAxis<F1>(n, inv1[std::size_t(t1)]);
                }
            }
        }
    }

    // ---- K >= 2: the ray followed back K cells where the one-cell update can be wrong. ------
    //
    // Following the ray K cells (updateStretch) is what keeps a shadow edge sharp, but it costs
    // about 2K interpolations of phi a node. The one-cell update (eq. 2.3: updateGeneric,
    // rowSegment) gives the same answer to O(h^2) wherever psi is smooth on the upwind face; it
    // goes wrong where psi has a kink between the face's nodes (a shadow edge, or a crease of
    // phi carried along a ray: linear interpolation of a kink is the smearing), and it matters
    // most where psi is near zero (the sign, visible or not, is decided there). So for K >= 2 a
    // node x (d = x - x_o, A the dominant axis, m = |d_A| > K) gets the one-cell update unless
    //   (kink) on some in-plane axis b of its upwind face (App. A.1) with |d_b| >= 2, the second
    //     difference of psi along b at the face's first node x_f (axis A stepped toward x_o)
    //         D_b = psi(x_f) - 2 psi(x_f - sign(d_b) e_b) + psi(x_f - 2 sign(d_b) e_b)
    //     exceeds kKinkSlope h (h the smallest spacing): smooth psi has |D_b| ~ h^2 |psi''|, a
    //     kink |D_b| ~ h |jump of the slope|; the nodes are between x and the observer, computed
    //     before x. An axis with |d_b| < 2 is not tested: its weight on the face is <= 2 / m.
    //     (Rows of the quadrants / octants: not when phi(x) is at or below every face node,
    //     where psi(x) = phi(x) whatever the interpolation.)
    //   (sign) the interpolated psi(x') is within kSignBand h of zero and below phi(x), i.e. it
    //     decides psi(x) and its sign;
    // and then it gets updateStretch, as every node within K cells of the observer does.
    // Measured on the analytic scenes (docs/visibility.md, 2D 1025^2 and 3D 256^3, K = 8): the
    // largest error is the full K-walk's to a few hundredths of h, the misclassified fraction
    // within 10 % of it, with 2-4 % of the nodes walked. kKinkSlope = 0.04: 0.02 walks about
    // twice as many nodes for the same largest error, 0.07 lets smeared edges through (2D
    // 1025^2: 2.07h instead of 1.7h). Without the sign band the misclassified fraction stays
    // near K = 1's.
    static constexpr double kKinkSlope = 0.04;
    static constexpr double kSignBand = 1.0;
    float kinkTau() const { return float(kKinkSlope * g.minSpacing()); }
    float signBand() const { return float(kSignBand * g.minSpacing()); }

    // One node with K >= 2 (observer's cell, strips, slabs): as above.
    inline void updateKink(const int* c) {
        const auto [d, ad, idx, A] = offsetOf(c);
        if (ad[A] <= double(K)) {
            updateStretch(c);
            return;
        }
        const std::ptrdiff_t base = std::ptrdiff_t(idx) - (d[A] > 0 ? stride[A] : -stride[A]);
        const float tau = kinkTau();
        for (int b = 0; b < D; ++b) {
            if (b == A || ad[b] < 2.0) continue;
            const std::ptrdiff_t sb = d[b] > 0 ? -stride[b] : stride[b];
            if (!(std::abs(psi[base] - 2.0f * psi[base + sb] + psi[base + 2 * sb]) <= tau)) {
                updateStretch(c);
                return;
            }
        }
        updateGeneric(c);
        // psi below phi: the interpolation decided it; near zero: walk (the sign band).
        if (psi[idx] < phi[idx] && std::abs(psi[idx]) < signBand()) updateStretch(c);
    }

    // updateStretch for a node of a quadrant / octant row (every axis far, m > K), in float:
    // the same crossings and the same far end, for the flagged nodes of rowSegmentKink. Offsets
    // count toward the observer; on each axis b the integer offset is clamped to ceil(|d_b|) - 1
    // (the node past the observer is never read) and f interpolated between it and the next.
    struct FarRow {
        float ad[3];               // |d_y|, |d_z| filled per row; |d_x| per node
        int lmax[3];               // ceil(|d_b|) - 1 (x per node)
        std::ptrdiff_t step[3];    // memory step toward the observer
    };
    FarRow farRow(int sx, int j, int k) const {
        FarRow r{};
        r.step[0] = -sx;
        r.ad[1] = float(std::abs(j - o[1]));
        r.lmax[1] = int(std::ceil(std::abs(j - o[1]))) - 1;
        r.step[1] = j > o[1] ? -stride[1] : stride[1];
        if constexpr (D == 3) {
            r.ad[2] = float(std::abs(k - o[2]));
            r.lmax[2] = int(std::ceil(std::abs(k - o[2]))) - 1;
            r.step[2] = k > o[2] ? -stride[2] : stride[2];
        }
        return r;
    }
    // f on the planes of axis P at integer offsets q = q0 .. q1 - 1 from node f0 (node idx of
    // the field), the point at s = q / |d_P| back: min over them (q1 = q0 + 1: the value).
    template <int P>
    static float familyMin(const float* f0, const FarRow& r, int q0, int q1, float best) {
        constexpr int b0 = P == 0 ? 1 : 0, b1 = D == 3 ? 3 - P - b0 : b0;
        const float inv = 1.0f / r.ad[P];
        const float r0 = r.ad[b0] * inv, r1 = r.ad[b1] * inv;
        const std::ptrdiff_t s0 = r.step[b0], s1 = r.step[b1], sP = r.step[P];
        for (int q = q0; q < q1; ++q) {
            const float fq = float(q);
            const float f0b = std::min(fq * r0, r.ad[b0]);
            const int l0 = std::min(int(f0b), r.lmax[b0]);
            const float w0 = f0b - float(l0);
            std::ptrdiff_t base = q * sP + l0 * s0;
            float val;
            if constexpr (D == 2) {
                const float* p = f0 + base;
                val = p[0] + w0 * (p[s0] - p[0]);
            } else {
                const float f1b = std::min(fq * r1, r.ad[b1]);
                const int l1 = std::min(int(f1b), r.lmax[b1]);
                const float w1 = f1b - float(l1);
                base += l1 * s1;
                const float* p = f0 + base;
                const float e0 = p[0] + w0 * (p[s0] - p[0]);
                const float e1 = p[s1] + w0 * (p[s0 + s1] - p[s1]);
                val = e0 + w1 * (e1 - e0);
            }
            best = std::min(best, val);
        }
        return best;
    }
    template <int A>
    void walkFarA(const FarRow& r, std::size_t idx) {
        float best = familyMin<A>(phi + idx, r, 1, K, phi[idx]);
        psi[idx] = std::min(best, familyMin<A>(psi + idx, r, K, K + 1, std::numeric_limits<float>::max()));
    }
    // Out of line: rare (flagged nodes), and it would crowd the rows' loops.
    [[gnu::noinline]] void walkFar(FarRow r, int i, std::size_t idx) {
        r.ad[0] = std::abs(float(i) - float(o[0]));
        r.lmax[0] = int(std::ceil(r.ad[0])) - 1;
        int A = 0;
        for (int a = 1; a < D; ++a)
            if (r.ad[a] > r.ad[A]) A = a;
        if (A == 0) walkFarA<0>(r, idx);
        else if (A == 1) walkFarA<1>(r, idx);
        else if constexpr (D == 3) walkFarA<2>(r, idx);
    }

    // Outward positions [t0, t1) of the row (j[, k]) of a quadrant / octant on side sx with
    // K >= 2: the nodes within K cells of the observer (m <= K: the first outward positions of
    // the rows with max(v, w) <= K) by updateStretch; the others as rowSegment (K = 1: range A
    // vectorised, range B the recurrence along the row), with the kink and sign tests above and
    // walkFar (updateStretch in float) where one fires. Range A: the one-cell update and the
    // tests vectorised over the row (the face lies on earlier rows / layers), then walkFar on
    // the flagged nodes (a y- or z-dominant node reads nothing of its own row). Range B: the
    // coefficients and the tests' terms off this row vectorised, then the recurrence four nodes
    // per dependent step, each block's tests finished with the psi now known before each node;
    // a block where one fires is redone node by node. scratch: 5 rows.
    template <bool k3>
    void rowSegmentKink(int sx, int j, int k, int t0, int t1, float* scratch) {
        // sx as a constant: the loops over the row then vectorise for either direction.
        if (sx > 0) rowSegmentKinkSx<k3, 1>(j, k, t0, t1, scratch);
        else rowSegmentKinkSx<k3, -1>(j, k, t0, t1, scratch);
    }
    template <bool k3, int sx>
    void rowSegmentKinkSx(int j, int k, int t0, int t1, float* scratch) {
        const AxisSplit& X = ax[0];
        const int iFirst = X.farFirst(sx);
        const double v = std::abs(j - o[1]), w = k3 ? std::abs(k - o[2]) : 0.0;
        int c[3] = {0, j, k};
        if (std::max(v, w) <= double(K)) {
            while (t0 < t1 && std::abs(iFirst + sx * t0 - o[0]) <= double(K)) {
                c[0] = iFirst + sx * t0++;
                updateStretch(c);
            }
        }
        if (t0 >= t1) return;
        const std::size_t rowBase = std::size_t(j) * std::size_t(stride[1]) +
                                    (k3 ? std::size_t(k) * std::size_t(stride[D - 1]) : 0);
        float* P0 = psi + rowBase;
        const float* F = phi + rowBase;
        const std::ptrdiff_t dy = j > o[1] ? -stride[1] : stride[1];
        const std::ptrdiff_t dz = k3 ? (k > o[D - 1] ? -stride[D - 1] : stride[D - 1]) : 0;
        // Rows two steps toward the observer exist (and are upwind) only where |d| >= 2.
        const bool y2 = v >= 2.0, z2 = !k3 || w >= 2.0;
        const float* Py = P0 + dy;
        const float* Pz = k3 ? P0 + dz : nullptr;
        const float* Pyz = k3 ? P0 + dy + dz : nullptr;
        const float* Pyy = y2 ? P0 + 2 * dy : Py;          // row j - 2 sy
        const float* Pzz = k3 && z2 ? P0 + 2 * dz : Pz;    // row k - 2 sz
        const float ox = float(o[0]);
        const float tau = kinkTau();
        const float band = signBand();
        const FarRow fr = farRow(sx, j, k);
        const double m = k3 ? std::max(v, w) : v;
        const double iB = sx > 0 ? std::ceil(o[0] + m) : std::floor(o[0] - m);
        const int tB = int(std::clamp(sx * (iB - iFirst), 0.0, double(X.farCount(sx))));
        const int a0 = t0, a1 = std::min(t1, tB);
        if (a0 < a1) {
            // Range A: the face on row j - sy (y dominant) or layer k - sz (z dominant).
            const float* R1;
            const float* R2 = nullptr;
            const float* R3;  // two steps along the face's other in-plane axis (3D)
            float c2 = 0.0f;
            bool other2;
            if (!k3 || v >= w) {
                R1 = Py;
                R2 = Pyz;
                c2 = k3 ? float(w / v) : 0.0f;
                R3 = k3 && z2 ? P0 + dy + 2 * dz : Py;
                other2 = z2;
            } else {
                R1 = Pz;
                R2 = Pyz;
                c2 = float(v / w);
                R3 = y2 ? P0 + 2 * dy + dz : Pz;
                other2 = y2;
            }
            const float invM = float(1.0 / m);
            const int ilo = std::min(iFirst + sx * a0, iFirst + sx * (a1 - 1));
            const int ihi = std::max(iFirst + sx * a0, iFirst + sx * (a1 - 1));
            const float fsx = float(sx);
            const float oneMinusC2 = 1.0f - c2;
            float* __restrict flag = scratch;  // by i - ilo
            const float tauOther = other2 ? tau : 1e30f;  // |d| < 2 on that axis: no test (see updateKink)
            // Reads psi of earlier rows / layers, writes this row and the flags: independent.
#ifndef __clang__  // (clang: an unknown pragma; its vectoriser needs no hint here)
#pragma GCC ivdep
#endif
            for (int i = ilo; i <= ihi; ++i) {
                const float u = fsx * (float(i) - ox);
                const float wx = std::min(1.0f, u * invM);
                const float r1 = R1[i] + wx * (R1[i - sx] - R1[i]);
                float val = r1;
                if constexpr (k3) {
                    const float r2 = R2[i] + wx * (R2[i - sx] - R2[i]);
                    val = oneMinusC2 * r1 + c2 * r2;
                }
                P0[i] = std::min(F[i], val);
                // The test along x on the face (u >= 2: node i - 2 sx lies on this side), and
                // along its other in-plane axis (3D).
                const float dx = R1[i] - 2.0f * R1[i - sx] + R1[i - 2 * sx];
                bool bad = (u >= 2.0f) & !(std::abs(dx) <= tau);  // u < 2: no test (see updateKink)
                if constexpr (k3) bad = bad | !(std::abs(R1[i] - 2.0f * R2[i] + R3[i]) <= tauOther);
                // phi(x) at or below every face node: psi(x) = phi(x) whatever the interpolation.
                float faceMin = std::min(R1[i], R1[i - sx]);
                if constexpr (k3) faceMin = std::min(faceMin, std::min(R2[i], R2[i - sx]));
                bad = bad & (F[i] > faceMin);
                // psi(x') near zero, and it decides psi(x): the sign is at stake.
                bad = bad | ((std::abs(val) < band) & (F[i] > val));
                flag[i - ilo] = bad ? 1.0f : 0.0f;
            }
            for (int i = ilo; i <= ihi; ++i)
                if (flag[i - ilo] != 0.0f) walkFar(fr, i, rowBase + std::size_t(i));
        }
        // Range B: the face on column i - sx. Coefficients as rowSegment's, and the terms of the
        // test off this row: D_y = psi_{i-sx} - (2 Py[i-sx] - Pyy[i-sx]), likewise D_z.
        const int b0 = std::max(t0, tB);
        const int nB = t1 - b0;
        if (nB <= 0) return;
        const float fv = float(v), fw = float(w);
        const int ib = iFirst + sx * b0;
        float* __restrict ca = scratch;
        float* __restrict cb = ca + X.n;
        float* __restrict ey = cb + X.n;
        float* __restrict ez = ey + X.n;
        float* __restrict gm = ez + X.n;  // phi(x) - the smallest face node off this row
        // Reads psi of earlier rows / layers, writes the scratch rows: independent.
#ifndef __clang__  // (clang: an unknown pragma; its vectoriser needs no hint here)
#pragma GCC ivdep
#endif
        for (int q = 0; q < nB; ++q) {
            const int i = ib + sx * q;
            const float inv = invX[i];  // 1 / u, u = sx (i - o_x): tabulateInvX
            const float wy = std::min(1.0f, fv * inv);
            if constexpr (k3) {
                const float wz = std::min(1.0f, fw * inv);
                ca[q] = (1.0f - wy) * (1.0f - wz);
                cb[q] = (1.0f - wz) * (wy * Py[i - sx]) + wz * ((1.0f - wy) * Pz[i - sx] + wy * Pyz[i - sx]);
                ez[q] = 2.0f * Pz[i - sx] - Pzz[i - sx];
            } else {
                (void)fw;
                ca[q] = 1.0f - wy;
                cb[q] = wy * Py[i - sx];
            }
            ey[q] = 2.0f * Py[i - sx] - Pyy[i - sx];
            if constexpr (k3) gm[q] = F[i] - std::min(Py[i - sx], std::min(Pz[i - sx], Pyz[i - sx]));
            else gm[q] = F[i] - Py[i - sx];
        }
        const float tauY = y2 ? tau : 1e30f, tauZ = z2 ? tau : 1e30f;
        // The recurrence four nodes per dependent step, as rowSegment's (the maps
        // p -> min(C, A p + B) compose), then the four tests with the psi now known before each
        // node; a block where one fails is redone node by node.
        auto passes = [&](float prev, int q) {
            bool ok = std::abs(prev - ey[q]) <= tauY;
            if constexpr (k3) ok = ok && std::abs(prev - ez[q]) <= tauZ;
            // phi(x) at or below every face node (prev the one on this row): no kink matters.
            ok = ok || (gm[q] <= 0.0f && F[ib + sx * q] <= prev);
            const float val = ca[q] * prev + cb[q];
            return ok && !(std::abs(val) < band && F[ib + sx * q] > val);
        };
        float p = P0[ib - sx];
        int q = 0;
        for (; q + 4 <= nB; q += 4) {
            float A[4], B[4], C[4];
            float Ap = 1.0f, Bp = 0.0f, Cp = std::numeric_limits<float>::max();
            for (int t = 0; t < 4; ++t) {
                const float f = F[ib + sx * (q + t)];
                const float a = ca[q + t], b = cb[q + t];
                Cp = std::min(f, a * Cp + b);
                Bp = a * Bp + b;
                Ap = a * Ap;
                A[t] = Ap;
                B[t] = Bp;
                C[t] = Cp;
            }
            float out[4];
            for (int t = 0; t < 4; ++t) out[t] = std::min(C[t], A[t] * p + B[t]);
            bool ok = passes(p, q);
            for (int t = 1; t < 4; ++t) ok = ok && passes(out[t - 1], q + t);
            if (ok) {
                for (int t = 0; t < 4; ++t) P0[ib + sx * (q + t)] = out[t];
                p = out[3];
                continue;
            }
            for (int t = 0; t < 4; ++t) p = kinkStep(fr, rowBase, ib + sx * (q + t), p, passes(p, q + t), ca[q + t], cb[q + t]);
        }
        for (; q < nB; ++q) p = kinkStep(fr, rowBase, ib + sx * q, p, passes(p, q), ca[q], cb[q]);
    }
    // One node of rowSegmentKink's range B, psi of the node before it p: the one-cell update
    // if the kink test passed, else updateStretch (walkFar). Returns psi of the node.
    float kinkStep(const FarRow& fr, std::size_t rowBase, int i, float p, bool ok, float a, float b) {
        if (ok) return psi[rowBase + std::size_t(i)] = std::min(phi[rowBase + std::size_t(i)], a * p + b);
        walkFar(fr, i, rowBase + std::size_t(i));
        return psi[rowBase + std::size_t(i)];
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
            float inv = invX[i];  // 1 / u, u = sx (i - o_x): tabulateInvX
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

// Work item of the 2D pipelined phase: one row of a quadrant.
struct PipeItem {
    int region;  // index into the list of groups (full regions, both x sides)
    int level;   // outward position along y
    int prev;    // global index of the item this one depends on, or -1
};

}  // namespace

template <int D>
struct VisibilitySolver<D>::Impl {
    std::vector<PipeItem> items;
    std::unique_ptr<parallel::ProgressCounter[]> progress;
    std::size_t progressSize = 0;
    std::vector<float> scratch;  // per thread: two rows of coefficients (range B of the kernels)
    parallel::RowChains<4> chains;  // 3D: the octant groups' layers (see solve)
    std::vector<float> slabPhi, slabPsi;  // 3D: the x-near slab, compact (Sweeper::compactX)
    std::vector<float> invX;              // Sweeper::invX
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
    if (options.sweepCells < 1 || options.sweepCells > kMaxSweepCells)
        throw InputError("sweepCells", "sweepCells",
                         "expected 1 to " + std::to_string(kMaxSweepCells) + " cells, got " +
                             std::to_string(options.sweepCells));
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

    Sweeper<D> sw(phi, psi_.values.data(), observer, options_.method, options_.sweepCells);
    impl_->invX.resize(std::size_t(g.n[0]));
    sw.tabulateInvX(impl_->invX.data());
    const int threads = resolveThreads(options_.threads);

    // Regions by number of far axes; the full ones (all axes far) go to the pipeline.
    std::vector<Region<D>> byLevel[D + 1];
    for (const auto& r : allRegions<D>()) byLevel[r.farAxes()].push_back(r);

    // Groups: a full region without its x side, both x halves of a row swept together, so each
    // row of phi and psi streams through memory in one go. 2D: each group's rows are the
    // pipelined items (3D: the groups are parallel::RowChains' chains, below).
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
        if constexpr (D == 2) {
            const int levels = sw.ax[kOuter].farCount(r.side[kOuter]);
            for (int l = 0; l < levels; ++l)
                items.push_back(PipeItem{gi, l, l == 0 ? -1 : int(items.size()) - 1});
        }
    }
    if (impl_->progressSize < items.size()) {
        impl_->progress = std::make_unique<parallel::ProgressCounter[]>(items.size());
        impl_->progressSize = items.size();
    }
    parallel::ProgressCounter* progress = impl_->progress.get();
    for (std::size_t i = 0; i < items.size(); ++i) progress[i].value.store(0, std::memory_order_relaxed);

    const std::size_t rowLen = std::size_t(g.n[0]);
    // Per thread: 2 rows (K = 1: range B's coefficients) or 5 (K >= 2: rowSegmentKink).
    const std::size_t scratchRows = sw.K > 1 ? 5 : 2;
    if (impl_->scratch.size() < scratchRows * rowLen * threads)
        impl_->scratch.assign(scratchRows * rowLen * threads, 0.0f);

    // 3D, K = 1: the regions with x near run on a compact copy of the x-near slab (compactX).
    const bool compact = D == 3;
    if (compact && impl_->slabPhi.size() < 2 * g.count() / std::size_t(g.n[0])) {
        impl_->slabPhi.assign(2 * g.count() / std::size_t(g.n[0]), 0.0f);
        impl_->slabPsi.assign(impl_->slabPhi.size(), 0.0f);
    }
    Sweeper<D> swc = sw.compactX(impl_->slabPhi.data(), impl_->slabPsi.data());
    std::barrier sync(threads);
    runThreads(threads, [&](int tid) {
        if (compact) {
            const int nz = g.n[D - 1];
            sw.copyCompactX(phi.values.data(), impl_->slabPhi.data(), nz * tid / threads, nz * (tid + 1) / threads,
                            false);
            sync.arrive_and_wait();
        }
        // Regions with fewer far axes, level by level (the cell, the strips, the slabs).
        for (int level = 0; level < D; ++level) {
            const auto& regs = byLevel[level];
            for (std::size_t r = tid; r < regs.size(); r += threads) {
                if (compact && regs[r].side[0] == 0) {
                    swc.sweepRegionGeneric(regs[r]);
                    // The x-near slab (y and z far) is read by the octants alone: each octant
                    // row copies its own pair back (copyRowX) as it starts, into the cache
                    // line it is about to write. Scattered here, a pair a row, every pair cost
                    // a cache line and a page of its own (a tenth of a 256^3 solve).
                    if (level < D - 1) sw.scatterRegionX(swc, regs[r]);
                } else {
                    sw.sweepRegionGeneric(regs[r]);
                }
            }
            sync.arrive_and_wait();
        }
        if constexpr (D == 3) return;  // the octants: below, by parallel::RowChains
        // Quadrants (2D), pipelined.
        constexpr int kChunk = 128;  // 2D: columns per progress step
        float* scratchA = impl_->scratch.data() + scratchRows * rowLen * tid;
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
                        if (sw.K > 1) sw.template rowSegmentKink<false>(sx, j, 0, t0, t1, scratchA);
                        else sw.template rowSegment<false>(sx, rowBase, dy, 0, v, 0.0, t0, t1, scratchA,
                                                           scratchB);
                        parallel::publish(progress[it], chunk + 1);
                    }
                }
            }
        }
    });
    if constexpr (D == 3) {
        // Octants: each group (a full region's y and z sides, both x halves of every row) is a
        // chain of layers outward along z; a layer's rows run outward along y, and row j of layer
        // k needs rows j and j - sy of layer k - sz. parallel::RowChains runs the four chains:
        // a thread owns at most one layer per group and works on whichever of its layers can
        // go on, so that a thread whose core is taken by another process (a shared machine)
        // stalls no one for long: the other threads work on other groups meanwhile. Every node
        // gets the same arithmetic whichever thread computes it.
        std::array<parallel::RowChains<4>::Chain, 4> chains{};
        for (std::size_t q = 0; q < groups.size() && q < 4; ++q) {
            const Region<D>& r = groups[q];
            chains[q].rows = sw.ax[2].farCount(r.side[2]);
            chains[q].end = sw.ax[1].farCount(r.side[1]) + 1;  // positions 1 .. nyFar: rows
            chains[q].claimLag = chains[q].rows + 1;           // no ring: layers stay
        }
        constexpr int kRowsPerChunk = 4;
        impl_->chains.run(threads, chains, kRowsPerChunk, [&](int tid, int q, int t, int u0, int u1) {
            float* scratchA = impl_->scratch.data() + scratchRows * rowLen * tid;
            float* scratchB = scratchA + rowLen;
            const Region<D>& r = groups[q];
            const int sy = r.side[1], sz = r.side[2];
            const AxisSplit &X = sw.ax[0], &Y = sw.ax[1], &Z = sw.ax[2];
            const int k = Z.farFirst(sz) + sz * (t - 1);
            const double w = std::abs(k - sw.o[2]);
            const std::ptrdiff_t dy = -sy * sw.stride[1], dz = -sz * sw.stride[2];
            for (int tj = u0 - 1; tj < u1 - 1; ++tj) {
                const int j = Y.farFirst(sy) + sy * tj;
                const double v = std::abs(j - sw.o[1]);
                sw.copyRowX(swc, j, k);
                for (int sx = -1; sx <= 1; sx += 2) {
                    if (sw.K > 1) sw.template rowSegmentKink<true>(sx, j, k, 0, X.farCount(sx), scratchA);
                    else sw.template rowSegment<true>(sx, g.index(0, j, k), dy, dz, v, w, 0, X.farCount(sx),
                                                      scratchA, scratchB);
                }
            }
        });
    }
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
