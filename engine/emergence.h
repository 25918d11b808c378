// Emergence-time estimates (paper §3.6, Figs. 18-19): when does an occluder that is hidden now
// first become visible, if the observer keeps its velocity?
//
// The observer moves on x_o(t) = x_o + (t - t0) v. An occluder k is visible at time t when some
// point y of its surface {phi_k = 0} facing the observer ((y - x_o(t)) . n_k(y) < 0) sees x_o(t)
// past every other occluder:
//     m_k(y, t) = min over j != k of (min of phi_j on the segment [x_o(t), y])   >= 0
// (Occluders' exact per-primitive segment minimum; a convex primitive never hides its own facing
// side). Let g_k(t) = max over the facing samples y of m_k(y, t): the clearance of the best ray
// to k; k is hidden at t0 when g_k(t0) < 0, and emerges at the first root of g_k after t0.
//
// Two estimates, both reported:
//   firstOrderTime   the paper's kind of estimate: the shadow boundary moves at its current
//                    speed. -g_k / (dg_k/dt) at t0 (one Newton step from t0; dg/dt the right
//                    derivative by a one-sided second-order difference in t, 1e-4 lookAhead: g is
//                    a max over samples and often has a kink at t0, where a central difference
//                    reads 0), the linearisation of Fig. 19's construction (the distance d_E from
//                    the hidden body to the shadow boundary, divided by the boundary's speed);
//                    +inf when the boundary is not approaching (dg/dt <= 0). Its known flaws,
//                    measured in tests/engine/test_emergence.cpp: the best ray at t0 may leave
//                    through the other side of the shadow (+inf for a body that emerges), and a
//                    clearance that creeps up without reaching 0 gives a finite time.
//   time             integrating the shadow boundary's motion: g_k is followed along the path
//                    in steps (lookAhead / steps), then its first root bracketed and refined by
//                    bisection to timeTolerance; +inf when k stays hidden up to t0 + lookAhead.
// Samples of a surface: a ball, a Fibonacci sphere (3D) / equally spaced circle (2D) of
// samplesPerOccluder points; a box, a regular grid of points on each face (edges and corners
// included) with about samplesPerOccluder in all. The root is then refined to the exact first
// visible direction only up to the sample spacing (the reported error on analytic cases says how
// much that costs).
// Heightfields are not discrete objects: they are skipped (and never emerge), but they do occlude.
#pragma once

#include "engine/grid.h"
#include "engine/level_set.h"

#include <limits>
#include <vector>

namespace vantage {

struct EmergenceOptions {
    double lookAhead = 0.0;       // > 0: how far ahead in time to look (required)
    int steps = 200;              // march of g_k over [t0, t0 + lookAhead] before bisection
    double timeTolerance = 1e-6;  // bisection stops when the bracket is this short (relative to lookAhead)
    int samplesPerOccluder = 512;
    int threads = 0;
};

// InputError (field "lookAhead" / "steps" / "timeTolerance" / "samplesPerOccluder" / "threads").
void checkOptions(const EmergenceOptions& options);

template <int D>
struct Emergence {
    int occluder = -1;  // index into Occluders::primitives
    double clearance = 0.0;  // g_k(t0) (< 0: hidden now)
    double time = std::numeric_limits<double>::infinity();            // absolute time
    double firstOrderTime = std::numeric_limits<double>::infinity();  // absolute time
    typename Grid<D>::Vec point{0.0};  // the sample that emerges first (at `time`), or the best one at t0
};

// One entry per primitive hidden at t0 (g_k(t0) < 0), in primitive order. InputError ("observer")
// for an observer inside an occluder or not finite, ("velocity") / ("t0") when those are not
// finite, bad options (checkOptions). An observer whose path enters an occluder later is no
// error: from inside, every ray is blocked (nothing emerges while it is there).
template <int D>
std::vector<Emergence<D>> estimateEmergence(const Occluders<D>& occluders, const typename Grid<D>::Vec& observer,
                                            const typename Grid<D>::Vec& velocity, double t0,
                                            const EmergenceOptions& options);

// g_k(t) itself for the observer at `observer` (public for tests): the clearance of the best ray
// from the observer to primitive k (see above); +inf when nothing else occludes (a lone body),
// -inf when no sample faces the observer. InputError ("k") for a bad index, ("samplesPerOccluder")
// below 4, ("observer") not finite.
template <int D>
double emergenceClearance(const Occluders<D>& occluders, int k, const typename Grid<D>::Vec& observer,
                          int samplesPerOccluder = 512);

}  // namespace vantage
