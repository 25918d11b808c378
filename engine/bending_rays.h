// Visibility along bending rays (§2.2 of Tsai et al. 2004, the end of the section and Fig. 5).
//
// With a ray field r(x) whose integral curves all trace back to the observer, eq. (2.2) becomes
//
//     psi(x) = min_{y in L~(x_o, x)} phi(y),     L~(x_o, x) = the flow line from x_o to x,
//
// i.e. the solution of grad psi . r = min(H(psi - phi) grad phi . r, 0), psi = phi on O (eq. 2.8).
// Straight rays r = (x - x_o)/|x - x_o| are the paper's main case (engine/visibility.h). Here:
//
//   Arc    circular arcs of curvature K >= 0 bending toward a direction u (`toward`): the curve
//          from x_o to x is the minor arc of the circle of radius 1/K through both points whose
//          plane contains x - x_o and u, with its centre on the side of u (a ray that curves toward
//          u bulges away from it: with u = down it rises above the chord, like refracted light in
//          the atmosphere). Closed form: with L = |x - x_o|, c = (x - x_o)/L, n the unit component
//          of u normal to c and g = asin(K L / 2) the half angle, the arc at angle q in [-g, g] is
//              x_o + (L/2 + sin(q)/K) c - (2/K) sin((g + q)/2) sin((g - q)/2) n,
//          and the tangent at x (direction of travel) is cos(g) c + sin(g) n. K = 0: straight.
//          Needs K L <= 2 at every node (else no minor arc joins x_o and x).
//   Index  a refractive index n(x) = n0 + g . x (world coordinates), rays from the ray equation
//              d/ds (n dx/ds) = grad n = g.
//          With p = n dx/ds and dtau = ds / n it reads dx/dtau = p, dp/dtau = n g: the part of p
//          normal to g is constant and n(tau) = n_o cosh(G tau) + p_a sinh(G tau) (G = |g|, p_a
//          the launch momentum along g/G, n_o = n(x_o)), so a ray is a catenary in the plane of
//          g and its launch direction:
//              x(tau) = x_o + a(tau) g/G + p_b tau e,
//              a(tau) = (n_o (cosh(G tau) - 1) + p_a sinh(G tau)) / G,
//          with e the unit vector of x - x_o normal to g, p_b = n_o sin(theta), p_a = n_o cos(theta).
//          The ray to x is found by a 1D root search on the launch angle theta (the first root
//          from theta = 0: the direct ray; rays launched against the gradient turn back and may
//          reach x a second time, which is not the line of sight). n must stay > 0 on the grid.
//          tests/engine/test_bending_rays.cpp checks these curves against an RK4 integration of
//          the ray equation.
//
// The solver (a fast-sweeping variant of Algorithm 2.1, as the paper suggests): per node the
// curve to x is evaluated once (closed form), and the point x' where it, traced back from x,
// leaves x's cell is taken along its chord (the straight line from x to the curve's point one
// cell back), psi(x') interpolated linearly (2D) or bilinearly (3D) on that upwind face (App.
// A.1). Then psi(x) = min(phi(x), psi(x')) (eq. 2.3) is iterated in the 2^D alternating axis
// orders of fast sweeping (each node is updated in the sweep whose order matches the signs of its
// upwind stencil) until a whole round of sweeps changes nothing; the count is reported
// (BendingStats). Nodes within one cell of the observer (index space) take psi(x') = phi(x_o), as
// Algorithm 2.1 step 1. Where a curve leaves the grid (nothing is known outside it): if x' falls
// off the grid across one of the face's own axes, it is clamped onto the grid's side (the curve's
// excursion is replaced by the grid's boundary: a curve that bulges out of the top of a terrain
// volume runs along the top instead); if the curve enters x's cell through the upwind face from
// outside the grid, psi(x) = phi(x) (BendingStats::outside counts those nodes).
//
// With a straight field the iteration converges to the same values as the star-ordered sweep
// (same upwind points and weights; tests check it).
#pragma once

#include "engine/grid.h"
#include "engine/level_set.h"

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace vantage {

// The description of a ray field (a scene's "rays", engine/io/scene.h).
struct RayField {
    enum class Type { Straight, Arc, Index };
    Type type = Type::Straight;
    // Arc: curvature K >= 0 (1 / scene length unit) and the direction the rays bend toward (any
    // length > 0; z unused in 2D). Default: down (-y in 2D, -z in 3D).
    double curvature = 0.0;
    glm::dvec3 toward{0.0, 0.0, -1.0};
    // Index: n(x) = n0 + gradient . x (z unused in 2D).
    glm::dvec3 gradient{0.0};
    double n0 = 1.0;

    bool straight() const { return type == Type::Straight; }
    bool operator==(const RayField&) const = default;
};

std::string_view rayFieldTypeName(RayField::Type t);  // "straight" | "arc" | "index"

// InputError (field "rays") for a field that cannot be used in a D-dimensional scene: non-finite
// numbers, curvature < 0, `toward` or `gradient` of zero length where needed, n0 <= 0.
void checkRayField(const RayField& f, int dimension);

// The ray from the observer to one point x: evaluated in closed form.
template <int D>
struct RayCurve {
    using Vec = typename Grid<D>::Vec;
    RayField::Type type = RayField::Type::Straight;
    Vec from{0.0}, to{0.0};
    // Arc: chord direction c, bending normal nrm, curvature K, chord length L, half angle g.
    Vec c{0.0}, nrm{0.0};
    double K = 0.0, L = 0.0, g = 0.0;
    // Index: unit gradient gu, unit normal e (in the plane), G = |grad n|, n_o = n(x_o), launch
    // momenta pa (along gu) and pb (along e), parameter tauEnd at x.
    Vec gu{0.0}, e{0.0};
    double G = 0.0, no = 1.0, pa = 0.0, pb = 0.0, tauEnd = 0.0;

    // t in [0, 1]: 0 the observer, 1 the point x. Arc and straight: uniform in arc length; index:
    // uniform in tau (dtau = ds / n).
    Vec point(double t) const;
    // Unit tangent (direction of travel, away from the observer) at parameter t.
    Vec tangent(double t) const;
    double length() const;  // arc length from x_o to x
    // The point about arc length sigma before x along the curve (the observer if sigma >= length).
    Vec pointBack(double sigma) const;
};

// The curves of a field from one observer.
template <int D>
class RayFieldGeometry {
public:
    using Vec = typename Grid<D>::Vec;
    // Throws InputError (field "rays") as checkRayField.
    RayFieldGeometry(const RayField& field, const Vec& observer);
    // The curve to x. Throws InputError (field "rays") when the field has no ray to x (an arc with
    // K |x - x_o| > 2; an index field whose rays do not reach x, or n(x) <= 0).
    RayCurve<D> curveTo(const Vec& x) const;
    const RayField& field() const { return field_; }
    const Vec& observer() const { return observer_; }

private:
    RayField field_;
    Vec observer_;
    Vec toward_{0.0}, gu_{0.0};
    double G_ = 0.0, no_ = 1.0;
};

// How a solve went.
struct BendingStats {
    int sweeps = 0;          // sweeps run (2^D per round), the last round changing nothing
    int rounds = 0;          // rounds of 2^D sweeps, the last one changing nothing
    bool converged = false;  // false: stopped at maxRounds with values still changing
    std::size_t outside = 0;  // nodes whose curve enters their cell from outside the grid
    std::size_t seams = 0;    // seam nodes (updated in every sweep, one thread)
    double fieldMs = 0.0, sweepMs = 0.0;  // the per-node curves, the sweeps
};

struct BendingOptions {
    int maxRounds = 200;  // a round is 2^D sweeps
    int threads = 0;      // the per-node curves and the sweeps (0: all hardware threads); the answer
                          // is the same for any count
};

// Repeated solves reuse the buffers; the per-node curves (the chord directions) are kept while
// the grid, the observer and the field stay the same, so only the sweeps are redone.
template <int D>
class BendingRaySolver {
public:
    using Vec = typename Grid<D>::Vec;
    explicit BendingRaySolver(RayField field = {}, BendingOptions options = {});
    ~BendingRaySolver();
    BendingRaySolver(BendingRaySolver&&) noexcept;
    BendingRaySolver& operator=(BendingRaySolver&&) noexcept;

    // psi on phi's grid (checks the observer as checkObserver in engine/visibility.h and the
    // field as RayFieldGeometry). Returns the solver's buffer, valid until the next solve.
    const Field<D>& solve(const Field<D>& phi, const Vec& observer);
    const Field<D>& psi() const { return psi_; }
    const BendingStats& stats() const { return stats_; }
    const RayField& field() const { return field_; }
    void setField(const RayField& f);
    void setOptions(const BendingOptions& o) { options_ = o; }

private:
    struct Impl;
    RayField field_;
    BendingOptions options_;
    Field<D> psi_;
    BendingStats stats_;
    std::unique_ptr<Impl> impl_;
};

// One-off solve.
template <int D>
Field<D> computeBendingVisibility(const Field<D>& phi, const typename Grid<D>::Vec& observer,
                                  const RayField& field, BendingStats* stats = nullptr);

// min of the occluders' continuous phi along a curve: samples every `step` of arc length, then a
// golden-section refinement around the smallest sample. (Sign: exact up to the sampling.) With
// `clip`, only the curve's last stretch inside that grid counts (from where it last enters it up
// to x), as in the solver. No occluders: 1e30.
template <int D>
double minAlongCurve(const Occluders<D>& occ, const RayCurve<D>& curve, double step, const Grid<D>* clip = nullptr);

// Reference psi at the nodes: minAlongCurve along each node's whole curve (the occluders' phi
// exists outside the grid too) with step = h / 8 (h the smallest spacing). Checks the observer
// as checkObserver (continuous phi).
template <int D>
Field<D> exactBendingVisibility(const Grid<D>& grid, const Occluders<D>& occ, const typename Grid<D>::Vec& observer,
                                const RayField& field, int threads = 0);

}  // namespace vantage
