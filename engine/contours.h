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
#include "engine/visibility.h"

#include <memory>
#include <string>
#include <type_traits>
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

// ---------------------------------------------------------------------------------------------
// Horizons and terminators, all and visible, in 2D (points) and 3D (curves on {phi = 0}).
//
//   psi    the visibility of phi (the existing sweep, Alg. 2.1 / 2.4)
//   psi~   the visibility of phi~ = max(phi, -hbar) (same sweep); optionally evolved in the
//          pseudo-time of §3.1.2, psi~_tau + sgn(phi) grad psi~ . grad phi / |grad phi| = 0,
//          for tau in [0, tau_1], so that {psi~ = 0} meets {phi = 0} orthogonally
//   horizons      {phi = 0} n {hbar = 0}; visible where psi >= -tol  (§3.1.1)
//   terminators   {phi = 0} n {psi~ = 0}, without the horizons themselves (where psi~ crosses
//                 zero at a horizon: {psi~ = 0} leaves every body there); visible where psi >= -tol
//                 (the visible part of the surface)  (§3.1.2). The rule that tells them apart (see
//                 kTerminatorHorizonCells): a terminator lies where hbar < 0 and farther than
//                 kTerminatorHorizonCells h from every horizon.
// 3D curves are the intersections of two level sets on the meshed {phi = 0} (marching cubes of
// phi): the second field (hbar or psi~) is interpolated at the mesh's vertices, cut along the
// mesh's edges (sub-cell), and the cuts chained through the triangles into ordered polylines,
// closed where the curve is closed; each curve is then split into visible and hidden runs.
// ---------------------------------------------------------------------------------------------

// The rule that separates terminators from horizons among the crossings of psi~ on {phi = 0}.
// psi~ changes sign on the surface at every horizon (the carved front face has phi~ = -hbar > 0
// and psi~ > 0 up to the horizon; behind it the ray has crossed {phi < 0, hbar > 0}, so psi~ < 0
// on the whole face turned away from the observer), and a ray from x_o can only enter a body
// through a face turned toward it, hbar <= 0. So a crossing is a terminator only where hbar < 0
// (sampled at the crossing) and farther than kTerminatorHorizonCells h from every horizon (its
// points in 2D, its curves' segments in 3D): within that gap the discrete psi~ crossing at a
// horizon is found (the sweep smears {psi~ = 0} over about a cell), and a true terminator closer
// than that to a horizon is dropped (a shadow edge that grazes a body loses 2 h at its ends).
inline constexpr double kTerminatorHorizonCells = 2.0;

// The shadow surface {psi~ = 0} is meshed where it lies at least this many cells from {phi~ <= 0}
// (a first-order distance: see shadowSurfaceTilde; cells with a corner that far, then the mesh
// clipped there, clipMesh), so that the lit surface, where psi~ = phi~ = 0, is left out; the same
// rule and value as kShadowPhiMinCells for {psi = 0} in engine/pipeline.h.
inline constexpr double kShadowTildeMinCells = 1.0;

struct ContourOptions {
    SweepOptions sweep;            // the two visibility solves (method Sweep or Pde) and the
                                   // threads of the whole solve (the sweeps split them: see
                                   // ContourTimings)
    bool terminators = true;       // false: skip psi~ (one sweep): horizons only
    double orthogonalizeCells = 0; // pseudo-time tau_1 of §3.1.2 in cells (0: off); e.g. 3
    double visibleToleranceCells = 0.5;  // visible: psi >= -tol h (h the smallest spacing)
};

// InputError (field "orthogonalizeCells" / "visibleToleranceCells" / "threads") when an option
// is negative or not finite, and ("method") for the exact method (the contours need a grid solve).
void checkOptions(const ContourOptions& options);

struct ContourPoint2 {
    glm::dvec2 point{0.0};
    double psi = 0.0;     // visibility of phi there (bilinear)
    bool visible = false; // psi >= -tol h
};

struct ContourCurve3 {
    std::vector<glm::dvec3> points;  // ordered; closed curves repeat the first point at the end
    bool closed = false;
    bool visible = false;            // every point of the run has psi >= -tol h (runs are split)
};

struct Contours2 {
    std::vector<ContourPoint2> horizons, terminators;  // all of them; visible ones flagged
};
struct Contours3 {
    std::vector<ContourCurve3> horizons, terminators;  // visible and hidden runs, flagged
};
template <int D>
using ContoursOf = std::conditional_t<D == 2, Contours2, Contours3>;

// Per stage, wall clock. With two threads or more the sweeps of phi and phi~ run side by side,
// so solveMs and solveTildeMs overlap; totalMs() is the whole solve's wall-clock time.
struct ContourTimings {
    double hbarMs = 0, solveMs = 0, solveTildeMs = 0, orthogonalizeMs = 0, extractMs = 0;
    double wallMs = 0;  // the whole solve (checks included)
    double totalMs() const { return wallMs; }
};

// Repeated solves (the viewer, every frame while the observer is dragged): keeps two
// VisibilitySolvers, hbar, phi~ and the extraction scratch. In 3D the surface {phi = 0} is given
// by the caller (the scene's occluder mesh: it does not change with the observer) or meshed here
// once and cached for the same phi (by address and grid) when `surface` is null. The per-vertex
// interpolation stencils are cached for one surface, a caller's known by its vertex array's
// address and size: a caller that edits a mesh in place must pass a fresh one.
// Throws InputError for a bad observer (checkObserver) or bad options.
template <int D>
class ContourSolver {
public:
    using Vec = typename Grid<D>::Vec;
    explicit ContourSolver(ContourOptions options = {});
    ~ContourSolver();
    ContourSolver(ContourSolver&&) noexcept;
    ContourSolver& operator=(ContourSolver&&) noexcept;

    const ContoursOf<D>& solve(const Field<D>& phi, const Vec& observer,
                               const MeshBuffers* surface = nullptr);
    // The contours of given fields, cut and classified exactly as solve() does (horizons from
    // hbar, terminators from psiTilde unless it is null or options.terminators is false, visible
    // by psi): the tracker's (engine/tracking.h) advected hbar and psi~. The fields must share
    // phi's grid (InputError "phi"). Leaves hbar(), psi(), psiTilde() alone; timings().extractMs
    // is set.
    const ContoursOf<D>& extract(const Field<D>& phi, const Field<D>& hbar, const Field<D>* psiTilde,
                                 const Field<D>& psi, const MeshBuffers* surface = nullptr);

    const ContoursOf<D>& contours() const;
    const Field<D>& hbar() const;      // eq. 3.1
    const Field<D>& phiTilde() const;  // max(phi, -hbar)
    const Field<D>& psi() const;       // visibility of phi
    const Field<D>& psiTilde() const;  // visibility of phi~ (after the pseudo-time evolution, if any)
    // (phiTilde and psiTilde are empty fields when options.terminators is false.)
    // 3D: the mesh of {phi = 0} made and cached here by the solves without `surface` (empty
    // until one ran; a solve with `surface` uses the caller's mesh and leaves this one alone).
    const MeshBuffers& surface() const requires(D == 3);
    const ContourTimings& timings() const;
    const ContourOptions& options() const;
    void setOptions(const ContourOptions&);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The one-off call.
template <int D>
ContoursOf<D> computeContours(const Field<D>& phi, const typename Grid<D>::Vec& observer,
                              const ContourOptions& options = {});

// The pseudo-time evolution of §3.1.2 on its own (upwind, first order, CFL 0.5, tau_1 in cells):
//   f_tau + sgn(phi) grad f . grad phi / |grad phi| = 0
// carries f's values outward along the normals of {phi = 0} on both sides, so that after it
// {f = 0} is orthogonal to {phi = 0} within a tube of radius tau_1 around their intersection.
// sgn(phi) is smoothed, phi / sqrt(phi^2 + h^2) (Sussman et al. 1994), grad phi by central
// differences; it runs on the whole grid (threads: 0 all hardware threads; the result does not
// depend on it). InputError for tauCells < 0 or
// not finite (field "orthogonalizeCells") or fields on different grids ("phi").
template <int D>
void orthogonalize(Field<D>& f, const Field<D>& phi, double tauCells, int threads = 0);

// The shadow surface {psi~ = 0} in the free space of phi~ (phi~ > 0: free space and the carved-off
// parts of the occluders), without the lit surface where psi~ = phi~ = 0: it extends today's
// shadow boundary {psi = 0} from the horizons into the bodies and cuts them at the terminators.
// The lit surface is masked out by a first-order distance to {phi~ <= 0}: phi in free space and
// where phi~ = phi, phi~ / max(1, |grad phi~|) in the carved parts of the bodies, where phi~ =
// -hbar is no distance (see kShadowTildeMinCells). All hardware threads for the mask. InputError
// ("phi") when the grids differ.
MeshBuffers shadowSurfaceTilde(const Field3& psiTilde, const Field3& phiTilde, const Field3& phi);

// Polylines through a triangle mesh: {g = 0} on the surface, g given per mesh vertex.
// The building block of the 3D curves, public for tests and for the terrain lines.
// A vertex with g >= 0 counts as positive (as marching cubes treats f = iso), so g exactly 0 at a
// vertex is no special case; every mesh edge whose ends differ in sign holds one crossing (keyed
// by its vertex pair, linear interpolation, kept 1e-3 of the edge away from its ends as in
// engine/meshing.h), and each triangle with a sign change joins its two crossings. The crossings
// are chained into polylines through the triangles: open where the curve reaches the mesh's
// border, closed (first point repeated at the end, closed = true) otherwise. The mesh must share
// its vertices between triangles (as marchingCubes makes it); at a non-manifold edge (more than
// two triangles) only the first two links are kept. visible is left false. InputError ("g") when
// g has not one value per vertex.
std::vector<ContourCurve3> meshLevelCurves(const MeshBuffers& surface, const std::vector<float>& g);

// OBJ or PLY (by extension, case-insensitive) through OpenMesh's IO, atomically (temp file, then
// rename). InputError naming the file for another extension or a failed write; no file is left
// behind then. Vertex normals are written when the mesh has them; ASCII, 9 significant digits.
void writeMesh(const MeshBuffers& mesh, const std::string& path);

}  // namespace vantage
