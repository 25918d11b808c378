// The visibility function psi of §2.1-2.2 of Tsai et al. (2004):
//
//     psi(x) = min_{xi in L(x_o, x)} phi(xi)                                         (2.2)
//
// psi < 0 where x is occluded as seen from the vantage point x_o. Three methods:
//   Sweep  Algorithm 2.1: psi(x) = min(psi(x'), phi(x))                              (2.3)
//          with x' the point where the ray from x back to x_o leaves x's cell, psi(x') by linear
//          (2D) or bilinear (3D, on the upwind face) interpolation (App. A.1), in a star-shaped
//          order (App. A.2): the observer's cell, the strips around it, then the quadrants/octants.
//   Pde    Algorithm 2.4: the upwind discretisation of grad psi . r = 0 (2.4), i.e. eq. (2.5)
//          and its 3D extension, then psi = min(phi, psi). In the strips around the observer's
//          cell, where the upwind stencil would reach across the observer, the interpolation
//          update of (2.7)/App. A is used, as the paper suggests.
//   Exact  Brute force: psi(x) = min of the continuous phi along the segment (a reference for tests).
//
// The vantage point can be anywhere in the domain, on a node or not.
#pragma once

#include "engine/grid.h"
#include "engine/level_set.h"

#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace vantage {

enum class VisibilityMethod { Sweep, Pde, Exact };

std::string_view methodName(VisibilityMethod m);
// Parses "sweep" | "pde" | "exact"; throws InputError otherwise.
VisibilityMethod parseMethod(std::string_view s);

// Largest SweepOptions::sweepCells accepted.
inline constexpr int kMaxSweepCells = 64;
// The default SweepOptions::sweepCells (see docs/visibility.md for the measurements behind it:
// K = 8 meets issue 12's bar, max |psi - psi_exact| <= 2h at 1025^2 and 256^3 within 3x the time
// of K = 1, but other modules' tests still assume the paper's K = 1).
inline constexpr int kDefaultSweepCells = 1;

struct SweepOptions {
    VisibilityMethod method = VisibilityMethod::Sweep;  // Sweep or Pde for grid solves
    int threads = 0;  // 0: std::thread::hardware_concurrency(); results are identical for any count
    // Method Sweep: cells K the ray from each node back toward the observer is followed exactly
    // before psi is interpolated (1 .. kMaxSweepCells). K = 1 is Algorithm 2.1 as in the paper
    // (eq. 2.3: psi interpolated on the face the ray leaves the node's cell by). K >= 2, where
    // that interpolation can be wrong (psi has a kink on the upwind face, or the interpolated
    // psi is within h of zero and decides psi(x); everywhere within K cells of the observer):
    //     psi(x) = min(phi(x), phi at every grid-plane crossing of the ray's first K cells
    //                  (interpolated on the plane), psi interpolated on the K-th plane)
    // (the whole segment and phi(x_o) when the observer is nearer than K cells), so the linear
    // interpolation of psi, which smears shadow edges, is met there once every K cells; the
    // one-cell update elsewhere (engine/visibility.cpp, "K >= 2"). Pde ignores it.
    int sweepCells = kDefaultSweepCells;
};

// The observer's checks every solve makes first, public so that a caller can refuse an observer
// before any work and say where it came from (the option, the file). InputError with field
// "observer" when a coordinate is not finite, the observer is outside the grid, or inside an
// occluder (phi(x_o) < 0: phi interpolated multilinearly at x_o from the sampled field, or the
// occluders' continuous phi for the exact method). Coordinates and phi are written at the grid's
// precision (engine/format.h: a hundredth of the smallest spacing), e.g.
//   "observer (1.5, 0.5) is outside the domain (0, 0) .. (1, 1)"
//   "observer (0.6087, 0.3629, 0.0137) is inside an occluder (phi = -0.0082 < 0); move it into free space"
// The occluders' form (the exact method) also refuses occluders grouped by scale (InputError
// "group_scale": the grouping is of the sampled phi, engine/grouping.h).
// (A raster observer cell: checkObserverCell in engine/terrain.h.)
template <int D>
void checkObserver(const Field<D>& phi, const typename Grid<D>::Vec& observer);
template <int D>
void checkObserver(const Grid<D>& grid, const Occluders<D>& occluders, const typename Grid<D>::Vec& observer);

// InputError with field "threads" when options.threads < 0 (what(): "threads: expected 0 (all
// hardware threads) or more, got -1"), field "sweepCells" when sweepCells is outside
// 1 .. kMaxSweepCells ("sweepCells: expected 1 to 64 cells, got 0").
void checkOptions(const SweepOptions& options);

// Repeated solves on the same grid reuse all buffers (the app calls solve() every frame).
template <int D>
class VisibilitySolver {
public:
    using Vec = typename Grid<D>::Vec;
    explicit VisibilitySolver(SweepOptions options = {});
    ~VisibilitySolver();
    VisibilitySolver(VisibilitySolver&&) noexcept;
    VisibilitySolver& operator=(VisibilitySolver&&) noexcept;

    // Computes psi on phi's grid (method Sweep or Pde; Exact needs the continuous phi, see
    // exactVisibility). Returns a reference to the solver's buffer, valid until the next solve.
    const Field<D>& solve(const Field<D>& phi, const Vec& observer);
    const Field<D>& psi() const { return psi_; }

    const SweepOptions& options() const { return options_; }
    void setOptions(const SweepOptions& o) { options_ = o; }
    int threadCount() const;  // threads actually used

private:
    struct Impl;
    SweepOptions options_;
    Field<D> psi_;
    std::unique_ptr<Impl> impl_;
};

// One-off solve.
template <int D>
Field<D> computeVisibility(const Field<D>& phi, const typename Grid<D>::Vec& observer,
                           SweepOptions options = {});

// Exact psi at the nodes of `grid`, given minOnSegment(a, b) = min of the continuous phi on [a, b].
template <int D>
using SegmentMin =
    std::function<double(const typename Grid<D>::Vec&, const typename Grid<D>::Vec&)>;
template <int D>
Field<D> exactVisibility(const Grid<D>& grid, const SegmentMin<D>& minOnSegment,
                         const typename Grid<D>::Vec& observer, int threads = 0);
// Exact psi of analytic occluders (exact per-primitive segment minimum).
template <int D>
Field<D> exactVisibility(const Grid<D>& grid, const Occluders<D>& occ,
                         const typename Grid<D>::Vec& observer, int threads = 0);

// Fraction of nodes with psi < 0.
template <int D>
double hiddenFraction(const Field<D>& psi);

}  // namespace vantage
