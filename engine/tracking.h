// Horizons and terminators advected as the observer moves (paper §3.2-3.6).
//
// ContourTracker keeps the two level set functions of §3.4 and moves them by their motion laws
// instead of recomputing them:
//     hbar_t + v  . grad hbar = 0     v  the horizon law (eq. 3.3 / 3.4, engine/dynamics.h)
//     psi~_t + v~ . grad psi~ = 0     v~ the terminator law (eq. 3.6, App. A.5)
// on narrow bands (tubes of bandCells cells around the current contours, inside
// {|phi| <= bandCells h}; engine/advection.h: WENO5, TVD RK3, the velocity at each stage from the
// observer's position at that stage's time, CFL sub-steps). The contours are then cut from the
// advected fields exactly as the static ones are (ContourSolver::extract: {phi = 0} n {hbar = 0}
// and {phi = 0} n {psi~ = 0}), and flagged visible by psi, the one sweep of phi each frame still
// runs (the viewer draws the shadows from it anyway).
//
// Velocities off the contours (§3.4, "extended to the other level sets"): v at a band node x is
// eq. 3.4 at x itself, with grad phi and D^2 phi there: the velocity of the horizon of the level
// set {phi = phi(x)} through x. v~ at x is eq. 3.6 at x, with the generator x* of x from the P field
// below and the generator's own velocity v(x*).
//
// The generator field P (§3.5): grad P . r = 0 (P constant along the rays from the observer),
// P(z) = z on the horizon tube dH_a = {|phi| <= a, 0 <= hbar <= a |grad hbar|} (a = tubeCells h) and
// P(x_o) = x_o, solved by the sweep: nodes in order of distance from the observer (the star-shaped
// order of App. A.2), each taking P from the point where its ray back toward the observer leaves
// its cell (linear / bilinear interpolation on the upwind face, as Alg. 2.1 does for psi). Only
// the box around the terminator band and the horizons is swept (a ray from a band node to its
// generator lies in it), and in it only the nodes near the shadow boundaries (|psi| <= (bandCells
// + tubeCells + 2) h, psi at the step's start): a terminator's ray runs from its horizon tube to it
// along {psi = 0}. P is stored as the paper's rho (§3.5's omega = |x - x_o| - rho): P(x) = x_o +
// rho(x) r(x), rho the distance from the observer to the seed of the last horizon tube the ray
// passed, one float per node. A band node's generator is x_o + rho r; at the contour points it is
// refined to the minimum of phi along the ray within a + 2 cells of it (golden section on the
// interpolated phi) before the velocities are reported.
//
// Singularities (flagged, counted, zero velocity; nothing is infinite or NaN):
//   horizon     |II r| <= kappaMin, kappaMin = max(1 / (flatRadiusCells h), 1 / (maxSpeedRatio |x - x_o|)):
//               the surface is flat along the ray (an inflection, a face of a box), where eq. 3.3's
//               speed |x_o' . n| / (kappa |x - x_o|) would exceed maxSpeedRatio times the observer's:
//               the horizon point jumps (on a box it stays on an edge, then jumps to the next);
//   terminator  |r . n| <= rDotNMin: the terminator meets its horizon (eq. 3.6's 1 / (r . n)).
//               A terminator band node whose |v~| dt exceeds (bandCells - 1) h (the generator
//               close to the observer, or a shadow cast far behind its edge: |s| / |s*| large) is
//               held for the step, and a visible terminator point that fast re-seeds (Speed below);
//               the velocities reported are the law's.
// A point moving many times faster than the observer is a jump, not a motion: on a city of boxes
// the horizons sit on the edges (eq. 3.3 gives them almost no speed there) and jump from edge to
// edge when the observer crosses the plane of a face; the jump shows as drift and is re-seeded.
// Visible only (the default): the contours users see, `vantage track`'s visible_* keys and the
// viewer's layers are the visible ones, and on a city most contours are hidden (the default city:
// about 13,500 horizon points, most behind buildings), so the bands are cut to the visible side of
// the shadow boundaries plus 8 cells into the shadows (so that a contour coming out of a shadow
// between two checks was moved all along), and hidden contours are left out of contours() (the
// static ones have them).
// What the advection cannot do, re-seeding does (the static solve from the current observer):
//   Drift       the advected contours are farther than driftToleranceCells h from the static ones
//               (the static solve every driftCheckEvery frames: its cost is that of not advecting);
//   Speed       a frame would need more than maxSubsteps CFL sub-steps (a jump: the observer
//               crossing the plane of a face), or a visible terminator point moves more than
//               bandCells - 1 cells in a frame by its law (its band cannot carry it: on the default
//               city the shadows cast far behind the roof edges move several times as fast as the
//               observer); the next frame re-seeds;
//   Emergence   requested by the caller (requestReseed) when a hidden occluder emerges (§3.6:
//               the advection cannot create the contours of a body that had none);
//   Request     any other caller's request.
// Each re-seed is recorded with its frame, time, cause and the drift that caused it.
#pragma once

#include "engine/advection.h"
#include "engine/contours.h"
#include "engine/grid.h"
#include "engine/meshing.h"

#include <memory>
#include <string_view>
#include <type_traits>
#include <vector>

namespace vantage {

enum class ReseedCause { Start, Drift, Speed, Emergence, Request };
std::string_view reseedCauseName(ReseedCause c);  // "start", "drift", "speed", "emergence", "request"

struct TrackOptions {
    ContourOptions contours;          // the static solves (seeds, drift checks) and the visibility tolerance
    AdvectionOptions advection{0.9, 64, 0};  // cfl (RK3 + WENO5 is stable to 1 with the summed rates of
                                              // advect()), maxSubsteps (more: re-seed, cause Speed), threads
    double bandCells = 3.0;           // narrow band half-width (>= 2) around {hbar = 0} / {psi~ = 0} on {|phi| <= bandCells h}
    double tubeCells = 1.5;           // a of §3.5: the horizon tube where P = z
    double flatRadiusCells = 400.0;   // horizon singular where the radius of curvature along the ray exceeds this (cells)
    double maxSpeedRatio = 2.5;       // a horizon point is singular where it would move faster than this times
                                      // the observer: |II r| |x - x_o| <= 1 / maxSpeedRatio, since eq. 3.3's speed
                                      // is |x_o' . n| / (kappa |x - x_o|) (terminators: see outrunTerminators)
    bool visibleOnly = true;          // advect only near the visible contours (psi >= -(bandCells + 8) h at
                                      // the step's start): the hidden ones are not tracked and not returned
    double rDotNMin = 0.05;           // terminator singular where |r . n| <= this
    double driftToleranceCells = 1.5; // re-seed when the drift exceeds this (cells); <= 0: never for drift
    int driftCheckEvery = 8;          // the static answer every N frames, to measure the drift (0: never)
    bool advectTerminators = true;    // false: horizons only (no psi~, no P)
    bool autoStatic = false;          // when the advected frames since the last seed or decision cost more on
                                      // average than the latest static solve (measured after two frames and
                                      // at each check), recompute the static answer for the next 120 frames,
                                      // then advect again from it (TrackStats::staticMode; the viewer); a
                                      // start() on the same phi keeps the decision. Also when visible
                                      // terminators outrun their bands (TrackStats::outrunTerminators),
                                      // instead of re-seeding every frame
};

// InputError naming the field for a bad option (and the checks of ContourOptions, AdvectionOptions).
void checkOptions(const TrackOptions& options);

// One velocity vector per contour point, in the same shapes as the contours.
struct ContourVelocities2 {
    std::vector<glm::dvec2> horizons, terminators;  // one per ContourPoint2
};
struct ContourVelocities3 {
    std::vector<std::vector<glm::dvec3>> horizons, terminators;  // one per point of each ContourCurve3
};
template <int D>
using ContourVelocitiesOf = std::conditional_t<D == 2, ContourVelocities2, ContourVelocities3>;

struct Reseed {
    int frame = 0;
    double t = 0.0;
    ReseedCause cause = ReseedCause::Start;
    double driftCells = 0.0;  // the drift that caused it (Drift), else the last measured
};

// Per advance(), wall clock in ms, drift in cells (-1: not measured this frame).
struct TrackStats {
    int frame = 0;                 // 0 = the start
    double t = 0.0;
    bool reseeded = false;         // this frame's contours are the static ones
    ReseedCause cause = ReseedCause::Start;
    double driftHorizonCells = -1, driftTerminatorCells = -1;
    int substeps = 0;              // CFL sub-steps of this frame (max of the two fields)
    std::size_t bandNodes = 0, tildeBandNodes = 0;
    std::size_t singularHorizon = 0, singularTerminator = 0;  // band nodes flagged (last stage)
    // Visible terminator points whose law moves them more than bandCells - 1
    // cells over this frame's dt: the band cannot carry them, and the next frame re-seeds (Speed).
    std::size_t outrunTerminators = 0;
    double advectMs = 0, generatorMs = 0, psiMs = 0, extractMs = 0, checkMs = 0, staticMs = 0;
    double totalMs = 0;
    // autoStatic: this frame recomputed (not a re-seed), and the comparison that decided it: the
    // mean cost of the advected frames before the last check and that check's static solve (-1:
    // none yet).
    bool staticMode = false;
    bool staticOutrun = false;     // staticMode because terminators outran their bands (else: cost)
    double advectedFrameMs = -1, staticFrameMs = -1;
};

// The distance between two sets of contours, in length units: the largest distance from a point
// of either to the nearest point (2D) / polyline (3D) of the other (Hausdorff), over the curves
// given (all of them, visible and hidden). 0 when both are empty, +inf when only one is.
double contourDistance(const std::vector<ContourPoint2>& a, const std::vector<ContourPoint2>& b);
double contourDistance(const std::vector<ContourCurve3>& a, const std::vector<ContourCurve3>& b);

// Drops the hidden contours (points, curves) in place: TrackOptions::visibleOnly's filter, for
// callers comparing other contours with the tracker's.
void keepVisible(Contours2& c);
void keepVisible(Contours3& c);

template <int D>
class ContourTracker {
public:
    using Vec = typename Grid<D>::Vec;
    explicit ContourTracker(TrackOptions options = {});
    ~ContourTracker();
    ContourTracker(ContourTracker&&) noexcept;
    ContourTracker& operator=(ContourTracker&&) noexcept;

    // Seeds from the static solve at (observer, t). phi and surface (3D: the meshed {phi = 0}, or
    // null to mesh it here) must outlive the tracker's use of them (until the next start()).
    // Throws InputError for a bad observer / options (checkObserver).
    const ContoursOf<D>& start(const Field<D>& phi, const Vec& observer, double t,
                               const MeshBuffers* surface = nullptr);
    // Moves the observer to `observer` at time t > time(), along the straight segment from the
    // previous position at constant speed; returns the advected contours (or the static ones when
    // this frame re-seeded). InputError ("t") when t <= time() or no start(); ("observer") for a
    // bad observer (the tracker is then unchanged).
    const ContoursOf<D>& advance(const Vec& observer, double t);
    // The next advance() re-seeds (its stats name the cause) instead of advecting.
    void requestReseed(ReseedCause cause = ReseedCause::Request);

    const ContoursOf<D>& contours() const;
    const ContourVelocitiesOf<D>& velocities() const;  // at the end of the last step (the horizon / terminator laws at each point)
    const ContoursOf<D>& staticContours() const;       // the last static solve (the seed or a check)
    const TrackStats& stats() const;
    const std::vector<Reseed>& reseeds() const;        // every re-seed since start(), the start first
    const Field<D>& hbar() const;                      // advected
    const Field<D>& psiTilde() const;                  // advected (empty when !advectTerminators)
    const Field<D>& psi() const;                       // the sweep of phi at the current observer
    // The generator field P of §3.5 as the paper's rho: P(x) = x_o + rho(x) (x - x_o) / |x - x_o|, rho
    // the distance from the observer to the generator along the ray; NaN where no horizon seeded
    // the ray or away from the shadow boundaries (see above). Computed at the start of each step,
    // from the observer then (observer() before the step).
    const Field<D>& generatorDistance() const;
    // The narrow bands of the last advected step: around the visible horizons (hbar's) and around
    // the terminators and horizons (psi~'s); those of an earlier step after a static frame, empty
    // before the first advected one (benchmarks time the advection kernel alone on them).
    const NarrowBand<D>& horizonBand() const;
    const NarrowBand<D>& terminatorBand() const;
    Vec observer() const;
    Vec observerVelocity() const;  // of the last step
    double time() const;
    int frame() const;
    const TrackOptions& options() const;
    void setOptions(const TrackOptions& options);  // takes effect at the next advance()

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace vantage
