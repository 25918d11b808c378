// The per-frame pipeline of the viewer, GL-free: what the interactive app computes for a scene
// once, and then for every observer position while the user drags.
//
//   buildSceneModel (once per scene)   phi on the grid (§2: phi < 0 inside the occluders), the
//                                      occluder surface {phi = 0} meshed (3D) / outlined (2D),
//                                      and in 3D a lighter copy of that mesh on the display subgrid
//   FramePipeline::run (every frame)   1. solve    psi = min of phi on [x_o, x] (eq. 2.2) by
//                                                  Alg. 2.1 (sweep) or Alg. 2.4 (PDE)
//                                      2. extract  2D: the visibility contours {psi = 0};
//                                                  3D: the shadow boundary {psi = 0} where phi > 0,
//                                                  meshed on the display subgrid (every s-th node)
//                                      3. contours (FrameRequest::contours, §3.1): the horizons
//                                                  {phi = 0} n {hbar = 0} and the terminators
//                                                  {phi = 0} n {psi~ = 0}, visible and hidden, by
//                                                  ContourSolver (engine/contours.h), whose first
//                                                  sweep is step 1's psi (no second solve of phi);
//                                                  and the shadow surface {psi~ = 0} (3D, meshed
//                                                  like step 2) / its lines (2D)
//                                      3'. advect  (FrameRequest::advect, with contours, §3.2-3.6):
//                                                  instead of 1 and 3, ContourTracker
//                                                  (engine/tracking.h) moves hbar and psi~ by the
//                                                  horizon and terminator laws from the previous
//                                                  frame's observer to this one and cuts the
//                                                  contours from them; its one sweep of phi per
//                                                  frame is the frame's psi. It is started (the
//                                                  static solve) on the first frame, after the
//                                                  scene, the options or the dimension change,
//                                                  when the frame's time does not increase, and
//                                                  after a frame without advection; a jump of the
//                                                  observer (more than jumpCells) re-seeds
//                                      4. observers (FrameRequest::otherObservers): the count per
//                                                  node of the observers seeing it, this frame's
//                                                  psi counted and one sweep per other observer
//                                                  (engine/multi_observer.h)
//
// The display subgrid. The shadow boundary is translucent, so every frame all of its triangles
// are drawn; with a software rasteriser its triangle count, not the solve, bounds the frame
// rate. On fine grids it is therefore meshed on the subgrid of every s-th node, s chosen so that
// subgrid has at most kDisplayMeshMaxNodes nodes (s = 1, the full grid, below that): s^2 times
// fewer triangles and s^3 times less meshing work, the surface within about s cells of the
// full-resolution one. psi itself (the tint, the slice, the numbers) is always the full grid's.
#pragma once

#include "engine/contours.h"
#include "engine/grid.h"
#include "engine/io/scene.h"
#include "engine/meshing.h"
#include "engine/multi_observer.h"
#include "engine/tracking.h"
#include "engine/visibility.h"

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

namespace vantage {

// Largest subgrid the display meshes are built on.
inline constexpr std::size_t kDisplayMeshMaxNodes = 150000;

// The node stride for a grid: the smallest s >= 1 whose subgrid has <= kDisplayMeshMaxNodes nodes.
int displayStrideFor(const Grid3& g);

// dst = every s-th node of src along each axis (origin kept, spacing s h, (n - 1) / s + 1 nodes).
void subsampleField(const Field3& src, int s, Field3& dst);

// Built once per scene: phi sampled on the grid, occluder surface meshed (3D) / outlined (2D).
struct SceneModel {
    Scene scene;
    int dimension = 3;
    Field2 phi2;  // dimension 2
    Field3 phi3;  // dimension 3
    MeshBuffers occluderMesh;        // 3D: {phi = 0}, normals toward free space
    int displayStride = 1;           // 3D: displayStrideFor(the grid)
    MeshBuffers coarseOccluderMesh;  // 3D: {phi = 0} on the display subgrid; empty when the stride is 1
    Polylines occluderOutline;       // 2D: {phi = 0}
    double buildMs = 0;
};
SceneModel buildSceneModel(const Scene& scene);  // throws InputError

struct FrameRequest {
    VisibilityMethod method = VisibilityMethod::Sweep;  // Sweep or Pde (Exact: InputError)
    bool shadowBoundary = true;  // 3D: mesh {psi = 0} in free space
    int shadowStride = 0;        // 3D: its node stride; 0: the model's displayStride, 1: the full grid
    int threads = 0;             // solver threads (0: hardware concurrency)
    bool contours = false;       // horizons and terminators (§3.1; one more sweep, of phi~)
    bool shadowTilde = false;    // with contours: {psi~ = 0} meshed (3D) / traced (2D)
    double orthogonalizeCells = 0;  // with contours: the pseudo-time of §3.1.2 (cells; 0 off)
    // With contours: advect them from the previous frame (ContourTracker, §3.2-3.6) instead of
    // recomputing them. Off by default here; the viewer's scene mode turns it on.
    bool advect = false;
    double time = 0.0;            // advect: the frame's time (the observer moved at constant speed
                                  // since the previous frame's); not later than that: start again
    bool staticOverlay = false;   // advect: also the static contours (ContourSolver), to compare
    double jumpCells = 8.0;       // advect: an observer moved farther than this many cells since
                                  // the previous frame re-seeds (cause "jump"); <= 0: never
    bool reseedEmergence = false; // advect: re-seed this frame, cause "emergence" (§3.6: a hidden
                                  // occluder is predicted to emerge; advection cannot create its contours)
    TrackOptions track;           // advect: the tracker's options; its contours.sweep, contours.
                                  // orthogonalizeCells and advection.threads are the request's
    // Several observers (engine/multi_observer.h): the observers besides the frame's own. When
    // there are any, FrameResult::seenCount is how many of all 1 + size() observers see each
    // node: the frame's psi counted as it is, one more sweep per other observer (K observers,
    // K sweeps). Each is checked like the frame's observer (InputError "observer K of N: ...").
    std::vector<glm::dvec3> otherObservers;
};

struct FrameTimings {
    double solveMs = 0, contoursMs = 0, meshingMs = 0;
    double horizonsMs = 0;  // FrameRequest::contours: hbar, the sweep of phi~, extraction, {psi~ = 0}
                            // (advect: the tracker's time beyond the sweep of phi and the advection:
                            // extraction, drift checks, re-seeds; and {psi~ = 0})
    double advectMs = 0;    // advect: the advection of hbar and psi~ and the generator field P
    double staticMs = 0;    // advect with staticOverlay: the static contours (ContourSolver::solve)
    double observersMs = 0; // otherObservers: their sweeps and the count
    double engineMs() const {
        return solveMs + contoursMs + meshingMs + horizonsMs + advectMs + staticMs + observersMs;
    }
};

struct FrameResult {
    glm::dvec3 observer{0.0};
    int dimension = 3;
    Field2 psi2;  // the solution (copied out of the solver: the app renders it while the next frame solves)
    Field3 psi3;
    MeshBuffers shadowBoundary;  // 3D: {psi = 0} where phi > 0 (free space), on the requested stride
    Polylines visibleContours;   // 2D: {psi = 0}
    double hiddenFraction = 0;   // fraction of nodes with psi < 0
    // FrameRequest::otherObservers (empty fields without): per node, how many of the `observers`
    // (the frame's first, then the others in order) see it, and the fractions seen by all / any.
    int observers = 1;
    Field2 seenCount2;
    Field3 seenCount3;
    MultiObserverStats multi;
    bool haveContours = false;   // FrameRequest::contours was set (and the scene's rays are straight: §3 is for them)
    Contours2 contours2;         // 2D horizons and terminators (points)
    Contours3 contours3;         // 3D horizons and terminators (curves on {phi = 0})
    MeshBuffers shadowTilde;     // 3D, FrameRequest::shadowTilde: {psi~ = 0} (shadowSurfaceTilde), display stride
    Polylines shadowTildeLines;  // 2D, FrameRequest::shadowTilde: {psi~ = 0} where phi~ > 0
    FrameTimings timings;

    // FrameRequest::advect (with contours): the contours above came from the tracker.
    bool advected = false;
    ContourVelocities2 velocities2;  // one per point of contours2 (the horizon / terminator laws)
    ContourVelocities3 velocities3;  // one per point of each curve of contours3
    TrackStats track;                // this frame's (drift in cells, re-seeded and why, sub-steps, times)
    std::string reseedCause;         // this frame's re-seed: reseedCauseName, or "jump"; empty when advected
    int reseedCount = 0;             // re-seeds since the tracker last started (the start not counted)
    bool haveLastReseed = false;     // ... and the last of them
    Reseed lastReseed;
    std::string lastReseedCause;     // its cause as reseedCause names it
    bool haveStatic = false;         // FrameRequest::staticOverlay: the static contours (all), and
    Contours2 staticContours2;       // the distance of the visible advected ones from the visible
    Contours3 staticContours3;       // static ones (contourDistance, horizons and terminators
    double staticDriftCells = -1.0;  // together, in cells; -1 without): the tracker may leave the
                                     // hidden ones out (TrackOptions::visibleOnly)
};

// Free-space threshold for the shadow boundary, in cells (of the grid it is meshed on): {psi = 0}
// is meshed in the cells with phi >= 1 h at some corner, then clipped to phi >= 1 h (clipMesh:
// phi sampled at the vertices, the cut linear along the edges). {psi = 0} is the lit occluder
// surface (psi = phi there) plus the shadow boundary: the lit surface's vertices have phi = 0 (up
// to interpolation), so they are all clipped away, while the shadow boundary ends on the smooth
// curve phi = 1 h, one cell short of the occluder (the occluder mesh covers that), instead of the
// staircase of whole cells kept or dropped.
inline constexpr float kShadowPhiMinCells = 1.0f;

// {psi = 0} where phi >= kShadowPhiMinCells h (masked marching cubes, then clipMesh): the shadow
// boundary as the viewer draws it on the full grid and `vantage contours --mesh-out` writes it.
MeshBuffers shadowBoundaryMesh(const Field3& psi, const Field3& phi);

class FramePipeline {  // stateful: keeps a VisibilitySolver and meshing buffers between frames
public:
    FramePipeline();
    ~FramePipeline();
    FramePipeline(FramePipeline&&) noexcept;
    FramePipeline& operator=(FramePipeline&&) noexcept;

    // Throws InputError for a bad observer (outside the domain or inside an occluder) or a bad
    // request (method Exact, a negative stride, a negative or non-finite orthogonalizeCells).
    FrameResult run(const SceneModel&, const glm::dvec3& observer, const FrameRequest&);
    // Same, writing into `out` and reusing its buffers' capacity (the app recycles results).
    // On an exception `out` is left unchanged.
    void run(const SceneModel&, const glm::dvec3& observer, const FrameRequest&, FrameResult& out);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace vantage
