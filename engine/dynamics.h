// The dynamics of the horizon (paper §3.2, App. A.4), first part: the velocity of a horizon point
// as the observer moves. (Issue #10 builds the advection, the terminator law eq. 3.6, emergence
// and trajectories on this.)
//
// A horizon point x satisfies phi(x) = 0 and (x - x_o) . grad phi(x) = 0 (eq. 3.2). Differentiating
// in t (App. A.4):
//     grad phi . x'                  = 0                                   (A.1)
//     (x - x_o) . D^2 phi x'         = x_o' . grad phi                     (A.2)
// whose solution, in 2D and 3D alike, is
//     x' = w (x_o' . grad phi) / |w|^2,   w = P D^2 phi P (x - x_o),  P = I - n n^T, n = grad phi/|grad phi|
// i.e. eq. 3.4, x' = II (x - x_o) / |II (x - x_o)|^2 (x_o' . n) with II = P D^2 phi P / |grad phi|
// the second fundamental form; in 2D it is eq. 3.3, x' = (1/kappa) (x_o' . n) / |x - x_o| r. It
// holds for any level set function of the occluders (no signed distance needed): both constraints
// are invariant under phi -> g(phi) with g' > 0 up to the factors that cancel.
//
// The velocity is the horizon's normal motion on the surface (x' is along II (x - x_o), in the
// tangent plane); the slide along a 3D horizon curve is not determined by the constraints (any
// parametrisation of the moving curve is valid).
//
// Singularity: where the surface does not curve in the viewing direction, |II r| = 0 with
// r = (x - x_o)/|x - x_o| (an inflection, a flat face; in 2D |II r| is the curvature kappa), the
// horizon point moves at unbounded speed (it jumps). Rule: when |II r| = |w| / (|grad phi| |x - x_o|)
// is at most kappaMin, the point is flagged singular and its velocity set to zero (never infinite or
// NaN); so is a point where grad phi = 0 or x = x_o.
//
// Derivatives of the sampled phi at a point: central differences at the nodes (second order;
// D^2 phi with the 4-point mixed stencil), then interpolated multilinearly to x; at the grid's
// faces the stencil of the next interior node is used (first order there).
#pragma once

#include "engine/grid.h"

#include <glm/glm.hpp>

namespace vantage {

template <int D>
struct HorizonVelocity {
    typename Grid<D>::Vec velocity{0.0};
    double normalCurvature = 0.0;  // r . II r: the surface's normal curvature along the ray (> 0 convex)
    bool singular = false;         // |II r| <= kappaMin (see above): velocity set to 0
};

// grad phi and D^2 phi at any point of the grid (see above). Needs >= 3 nodes per axis.
template <int D>
typename Grid<D>::Vec gradientAt(const Field<D>& phi, const typename Grid<D>::Vec& x);
template <int D>
glm::mat<D, D, double> hessianAt(const Field<D>& phi, const typename Grid<D>::Vec& x);

// The same at a node (no interpolation): what the tracker's bands use (engine/tracking.h).
template <int D>
typename Grid<D>::Vec gradientAtNode(const Field<D>& phi, const typename Grid<D>::IVec& c);
template <int D>
glm::mat<D, D, double> hessianAtNode(const Field<D>& phi, const typename Grid<D>::IVec& c);

// P D^2 phi P, P = I - n n^T (n = grad / |grad|): |grad phi| times the second fundamental form II.
template <int D>
glm::mat<D, D, double> projectedHessian(const typename Grid<D>::Vec& grad, const glm::mat<D, D, double>& hessian);

// The horizon law (eq. 3.4) from the derivatives at a point: grad phi, projHessian = P D^2 phi P,
// s = x - x_o; what horizonVelocity evaluates after sampling the derivatives at x.
template <int D>
HorizonVelocity<D> horizonLaw(const typename Grid<D>::Vec& grad, const glm::mat<D, D, double>& projHessian,
                              const typename Grid<D>::Vec& s, const typename Grid<D>::Vec& xoDot, double kappaMin);

// The velocity of the horizon point x (eq. 3.3 / 3.4) for an observer at xo moving at xoDot.
// kappaMin: the singularity threshold (1 / length units); 0 flags only an exactly zero w.
template <int D>
HorizonVelocity<D> horizonVelocity(const Field<D>& phi, const typename Grid<D>::Vec& x,
                                   const typename Grid<D>::Vec& xo, const typename Grid<D>::Vec& xoDot,
                                   double kappaMin = 0.0);

// The dynamics of the terminator (paper §3.3, eq. 3.6, App. A.5). A terminator point x lies on
// {phi = 0} on the ray from x_o through its generator x* (the horizon point the ray grazes):
// phi(x) = 0 and r(x) = r(x*), r the unit ray direction. With s = x - x_o, s* = x* - x_o,
// differentiating gives (A.5)
//     grad phi . x' = 0,    P_r x' = q := P_r ( x_o' + |s| / |s*| (x*' - x_o') ),   P_r = I - r r^T
// whose solution in the tangent plane is
//     x' = q - (n . q) / (n . r) r
// (in 2D this is eq. 3.6: x' = (q . r_perp) / (r . n) n_perp, since q is along r_perp). x*' is the
// generator's own velocity (horizonVelocity at x*). Singular where the terminator meets its horizon,
// r . n -> 0: when |r . n| <= rDotNMin the point is flagged and its velocity set to 0; so is a point
// with grad phi = 0, x = x_o or x* = x_o.
template <int D>
struct TerminatorVelocity {
    typename Grid<D>::Vec velocity{0.0};
    double rDotN = 0.0;  // r . n at x (< 0 on a face toward the observer)
    bool singular = false;
};
// The terminator law (eq. 3.6 / A.5) from grad phi at x, s = x - x_o, sGen = x* - x_o, x*' and x_o'.
template <int D>
TerminatorVelocity<D> terminatorLaw(const typename Grid<D>::Vec& grad, const typename Grid<D>::Vec& s,
                                    const typename Grid<D>::Vec& sGen, const typename Grid<D>::Vec& generatorVelocity,
                                    const typename Grid<D>::Vec& xoDot, double rDotNMin);
template <int D>
TerminatorVelocity<D> terminatorVelocity(const Field<D>& phi, const typename Grid<D>::Vec& x,
                                         const typename Grid<D>::Vec& generator,
                                         const typename Grid<D>::Vec& generatorVelocity,
                                         const typename Grid<D>::Vec& xo, const typename Grid<D>::Vec& xoDot,
                                         double rDotNMin = 0.0);

}  // namespace vantage
