// Level-set advection on a narrow band (paper §3.4):
//
//     u_t + v(x, t) . grad u = 0
//
// the equation the horizons (u = hbar, v the horizon law eq. 3.3 / 3.4) and the terminators
// (u = psi~, v~ the terminator law eq. 3.6) are moved by as the observer moves (engine/tracking.h).
//
// Space: upwind WENO5 (Jiang & Shu 1996; Osher & Fedkiw, "Level Set Methods", §3.4): per axis the
// one-sided derivatives u_x^- and u_x^+ from the five divided differences on each side, the
// derivative taken from the side the velocity comes from (v_a > 0: u^-; v_a < 0: u^+). Fifth order
// where u is smooth, third order near kinks, non-oscillatory. The stencil reaches 3 nodes each
// side; at the grid's faces the missing nodes repeat the face node (constant extension).
// Time: TVD Runge-Kutta 3 (Shu & Osher 1988):
//     u1 = u0 + dt L(u0, t0)
//     u2 = 3/4 u0 + 1/4 (u1 + dt L(u1, t0 + dt))
//     u3 = 1/3 u0 + 2/3 (u2 + dt L(u2, t0 + dt/2))
// with the velocity evaluated at each stage's own time (the observer moves during the step: the
// caller's BandVelocity gets the stage time), so a velocity that changes in time is integrated to
// third order.
// Sub-steps: a step of length dt is split into n equal sub-steps, n the smallest with
// dt/n * max_b sum_a |v_a| / h_a <= cfl (from the velocity at the start of the step). More than
// maxSubsteps: the step is refused (ok = false, u unchanged), so that the caller re-seeds instead
// of crawling through a jump.
// Narrow band: only the band's nodes are updated; every other node keeps its value and serves as
// boundary data for the stencils. Results do not depend on the thread count (each node's update
// reads only the previous stage).
#pragma once

#include "engine/grid.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace vantage {

// The nodes of a narrow band, linear indices (Grid::index) in increasing order.
template <int D>
struct NarrowBand {
    Grid<D> grid;
    std::vector<std::uint32_t> nodes;
    std::size_t size() const { return nodes.size(); }
};

// The band around {u = 0} inside the tube {|phi| <= bandCells h} (h the smallest spacing): the
// nodes with |phi| <= bandCells h and |u| <= bandCells h |grad u| (grad u by central differences,
// one-sided at the faces; |grad u| = 0: only where u = 0), i.e. within about bandCells cells of
// {u = 0} to first order. phi null: the u test only. Reuses band.nodes' capacity. InputError
// ("phi") when the grids differ, ("bandCells") for bandCells <= 0 or not finite.
template <int D>
void buildNarrowBand(const Field<D>& u, const Field<D>* phi, double bandCells, NarrowBand<D>& band,
                     int threads = 0);

// Fills v (resized by the caller to band.size()) with the velocity at each band node at time
// t0 + s dt, s in [0, 1] the fraction of the advect() step.
template <int D>
using BandVelocity =
    std::function<void(double s, const NarrowBand<D>& band, std::vector<typename Grid<D>::Vec>& v)>;

struct AdvectionOptions {
    double cfl = 0.5;      // sub-step: dt_sub * max_b sum_a |v_a| / h_a <= cfl  (0 < cfl <= 1)
    int maxSubsteps = 64;  // more needed: the step is refused (AdvectionStats::ok = false)
    int threads = 0;       // 0: all hardware threads; results identical for any count
};

// InputError (field "cfl" / "maxSubsteps" / "threads") for cfl not in (0, 1], maxSubsteps < 1,
// threads < 0.
void checkOptions(const AdvectionOptions& options);

struct AdvectionStats {
    bool ok = true;              // false: more than maxSubsteps were needed; u unchanged
    int substeps = 0;            // n (0 for an empty band or a zero velocity)
    int velocityCalls = 0;       // 3 per sub-step (the first shared with the CFL estimate)
    double maxRate = 0;          // max_b sum_a |v_a| / h_a at the start (cells per unit time)
    std::size_t nonFinite = 0;   // velocity components that were NaN/inf (treated as 0)
    std::size_t bandNodes = 0;
    double ms = 0;               // wall clock of the whole step
};

// Advances u over a step of length dt >= 0 on the band's nodes (see above). InputError ("u") when
// band.grid differs from u's grid, ("dt") for dt < 0 or not finite, or bad options.
template <int D>
AdvectionStats advect(Field<D>& u, const NarrowBand<D>& band, const BandVelocity<D>& velocity, double dt,
                      const AdvectionOptions& options = {});

// The WENO5 one-sided derivatives of u along axis a at node c (the building block, public for
// tests): minus = u_a^-, plus = u_a^+ (Osher & Fedkiw eq. 3.25-3.33, epsilon 1e-6 max v_k^2 + 1e-99).
template <int D>
void weno5Derivatives(const Field<D>& u, const typename Grid<D>::IVec& c, int a, double& minus, double& plus);

// Notes on the contract above:
// - A refused step (ok = false) reports in substeps the count it would have needed (clamped to
//   INT_MAX); velocityCalls is 1 (the CFL estimate). dt = 0 calls the velocity once (maxRate is
//   reported) and does nothing else. nonFinite counts over all velocity calls of the step.
// - buildNarrowBand also throws InputError ("u") when u does not fit its grid; advect() ("u")
//   when the band's nodes do not fit u.
// - The velocity callback must leave v's size alone: InputError ("velocity") otherwise (after the
//   first call u is then partly advanced).
// - Nodes outside the band keep their values, so a node that enters a rebuilt band brings the
//   value it had when it last was in one (or its initial value): ahead of a moving front that is
//   too large by about the distance the front has moved since. The error then travels with the
//   front, bandCells cells ahead of it, and leaks into it through the stencils. Measured (a plane
//   and a circle of radius 0.4 translated on a 129^2 grid over [-1, 1]^2, bandCells 5, the band
//   rebuilt every half cell of motion): the zero set within 0.007 h / 0.03 h of the exact after
//   5 cells of motion, 0.07 h / 0.2 h after 10, 0.3 h / 0.6 h after 20. So u must be re-seeded
//   or redistanced every few cells of motion (tracking.h re-seeds on drift), or the band taken
//   wider than the motion between re-seeds.

// advect() with its scratch (stage arrays, velocities) kept between calls: the viewer advects
// every frame, and after the first call on a band of a given size this allocates nothing (but
// the threads of parallel::runThreads, started once per call, when more than one runs: each gets
// a block of at least 4096 nodes, so bands of fewer than 8192 run on one). The velocity callback
// runs on the calling thread, with u complete (all writes of the previous stage done); an
// exception from it ends the step (u then partly advanced) and reaches the caller. Same results
// as the free advect(), which builds one of these per call.
template <int D>
class Advector {
public:
    explicit Advector(const AdvectionOptions& options = {});  // checkOptions
    const AdvectionOptions& options() const { return options_; }
    void setOptions(const AdvectionOptions& options);  // checkOptions
    AdvectionStats advect(Field<D>& u, const NarrowBand<D>& band, const BandVelocity<D>& velocity, double dt);

private:
    // Per thread partial results (max rate, non-finite count), one cache line each.
    struct alignas(64) Partial {
        double rate = 0;
        std::size_t nonFinite = 0;
    };
    AdvectionOptions options_;
    std::vector<typename Grid<D>::Vec> velocity_;
    std::vector<float> u0_, next_;        // band values at the sub-step's start; the stage's result
    std::vector<std::uint8_t> interior_;  // 1: the stencil (3 nodes each side) is inside the grid on every axis
    std::vector<Partial> partial_;
};

}  // namespace vantage
