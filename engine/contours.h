// Horizons and terminators, implicitly (paper §3.1), first part: the horizon function, the
// carved level set whose visibility cuts the occluders at the terminators, and the 2D horizon
// points. (The terminators, the 3D curves and the terrain lines of issue #9 build on these.)
//
//   hbar(x) = (x - x_o) . grad phi(x)                                   (eq. 3.1)
//   zeros of hbar on {phi = 0}: the horizon (the rays from x_o graze the surface there);
//   {hbar <= 0} on {phi = 0}: the side facing the observer (visible for a lone convex body)
//   visible horizon = {phi = 0} n {hbar = 0} n {psi >= 0}                 (§3.1.1)
//   phi~ = max(phi, -hbar): the occluders with the side facing the observer carved off; its
//   occlusion is that of phi, so {psi~ = 0}, psi~ the visibility of phi~, extends the shadow
//   boundaries from the horizons through the occluders and cuts them at the terminators (§3.1.2).
//
// grad phi by central differences at interior nodes and second-order one-sided differences
// (-3 f0 + 4 f1 - f2) / 2h at the grid's faces: second order everywhere phi is smooth, exact for
// quadratic phi. phi is only sampled (a signed distance on the nodes), so at a kink of phi (the
// medial axis, the corners of a box) hbar is the difference quotient across the kink.
#pragma once

#include "engine/grid.h"
#include "engine/meshing.h"

#include <vector>

namespace vantage {

// hbar on phi's grid (eq. 3.1). Needs at least 3 nodes per axis (InputError otherwise).
template <int D>
Field<D> horizonFunction(const Field<D>& phi, const typename Grid<D>::Vec& observer);

// phi~ = max(phi, -hbar) node by node (§3.1.2); the fields must share a grid (InputError).
template <int D>
Field<D> carvedLevelSet(const Field<D>& phi, const Field<D>& hbar);

// A point of {phi = 0} n {hbar = 0} in 2D, with psi there (bilinear). visible(): psi >= -tol.
struct HorizonPoint2 {
    glm::dvec2 point{0.0};
    double psi = 0.0;
    bool visible(double tolerance) const { return psi >= -tolerance; }
};

// The 2D horizon points: the zero crossings of hbar (bilinear) along the polylines of
// {phi = 0} (marching squares), each located by linear interpolation on its polyline segment.
// psi: the visibility of phi from the same observer (same grid), sampled at each point.
std::vector<HorizonPoint2> horizonPoints(const Field2& phi, const Field2& hbar, const Field2& psi);

}  // namespace vantage
