// The multi-resolution visibility algorithm of §2.3-2.4 of Tsai et al. (2004).
//
// psi(x) = min_{L(x_o, x)} phi (2.2) is solved on a hierarchy of K grids, the coarsest with
// spacing 2^(K-1) h, the finest with the scene's spacing h. The coarsest grid is swept whole
// (Algorithm 2.1, the update of eq. 2.3 with the upwind point of App. A.1). Every cell V of a
// level with spacing H is then classified by the error-bound Cases 1-2 of §2.3, with the Lipschitz
// constant L = 1 of a signed distance function (Lemma 2.2: psi is no steeper than phi) and an
// L-infinity error bound E(V; psi^H) = errorFactor * H:
//
//   Case 1  psi^H(x_i) + E + L |x_c - x_i| < 0 at every vertex x_i   V surely hidden   (cf. 2.9)
//   Case 2  psi^H(x_i) - E - L |x_c - x_i| > 0 at every vertex x_i   V surely visible  (cf. 2.10)
//   else    inconclusive: refined, 2H -> H, at the next level.
//
// The next level is solved only over the inconclusive cells (plus a margin of one node), with the
// boundary data of (2.11): where the upwind point of a node falls outside the refined region, psi
// there is the multilinear interpolant psi_int^{2H} of the finest coarser level that solved the
// cell around it (a conclusive cell, so its sign is certain). Why (2.11) and not the source-voxel map M of (2.12): (2.11)
// runs the very update of the single-level sweep inside the refined band, so wherever the band
// holds a node's whole domain of dependence the result is the single-level one, and elsewhere
// it differs only through inflow values whose sign is known; the map M carries only a
// visibility flag and a constant continuation of phi, and needs the "immediate neighbours" test
// of its source voxels, which does not give psi itself (query and --out need psi).
//
// Cost. phi is never sampled on the whole fine grid: it is evaluated on demand, node by node, from
// the primitives (each tile keeps only the primitives that can be its minimum: |grad phi| <= 1)
// and from the heightfields (HeightfieldOccluder::phi, the value the single level samples before
// redistancing; on coarse levels clamped by the distance bound of a min/max pyramid of the
// heights, engine/minmax_pyramid.h, so that phi there is no larger than the distance to the
// surface: the Lipschitz bounds of Cases 1-2 then hold for features narrower than a coarse cell;
// a tile surely above a terrain by more than the primitives' bound drops it), and every level is
// stored sparsely, as tiles of 4^D nodes that hold psi. The
// refined band of a level is the neighbourhood of the zero set of psi (visible occluder surfaces
// and shadow boundaries, codimension one), so a level of spacing H holds O(H^{1-d}) nodes and the
// whole hierarchy O(N^{d-1} log N) nodes (§2.4). Balls, boxes and heightfields: mesh occluders
// and scenes grouped by scale are refused (InputError; see docs/multilevel.md).
//
// A limit of Case 2: psi <= phi(x_o) everywhere (x_o is on every segment), so no cell is surely
// visible on a level where E + the half diagonal exceeds phi(x_o); with the observer close to an
// occluder the coarse levels decide only hidden cells.
//
// Tiles of one level are swept in order of their tile distance to the observer's tile (the sum
// over axes of |t_a - t_o,a|): the upwind point of a node never moves away from the observer on
// any axis, and the tile grid is shifted so that the observer's pair of near nodes (App. A.2)
// lies in one tile, so a tile reads only tiles with a smaller distance or itself. Inside a tile
// the star-shaped order of engine/star_order.h (forEachInRegionBox) is used. Tiles with the same
// distance are independent and run in parallel; the result does not depend on the thread count.
#pragma once

#include "engine/grid.h"
#include "engine/level_set.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vantage {

struct MultilevelOptions {
    int levels = 0;             // K >= 1 grids (K = 1: the single-level sweep); 0: defaultLevels()
    // E(V; psi^H) = errorFactor * H, the error bound of Cases 1-2. The paper leaves E to an a
    // priori / a posteriori estimate; 0.5 is an empirical choice: the tests find no disagreement
    // with the single-level sweep (|psi| > 2h) even at 0, the Lipschitz term alone.
    double errorFactor = 0.5;
    int threads = 0;            // 0: all hardware threads; results are identical for any count
};

// Per level: what was solved and how its cells were classified.
struct MultilevelLevelStats {
    int level = 0;                 // 0 = coarsest
    int stride = 1;                // spacing in fine cells (2^(K-1-level))
    std::vector<int> nodesPerAxis; // nodes of the level's (virtual) grid per axis
    std::size_t tiles = 0;         // tiles solved
    std::size_t nodesTouched = 0;  // nodes whose phi and psi were computed at this level
    std::size_t cellsVisible = 0;  // cells of the solved tiles surely visible (Case 2)
    std::size_t cellsHidden = 0;   // surely hidden (Case 1)
    std::size_t cellsInconclusive = 0;  // refined at the next level (0 counted at the finest)
};

struct MultilevelStats {
    int levels = 0;
    std::vector<MultilevelLevelStats> perLevel;
    std::size_t nodesTouched = 0;  // all levels
    std::size_t storedValues = 0;  // psi values held (all levels)
    double psiMin = 0.0, psiMax = 0.0;  // over the nodes of the grid the finest level solved
};

// Default level count for a grid: the most levels whose coarsest grid still has at least 16
// cells along the shortest axis (at least 1, at most 8).
template <int D>
int defaultLevels(const Grid<D>& grid);
// The most levels a grid allows (the coarsest grid needs one cell along every axis).
template <int D>
int maxLevels(const Grid<D>& grid);

// InputError with field "levels" when options.levels is negative or above maxLevels(grid),
// field "errorFactor" when it is not a finite number >= 0, "threads" when negative.
template <int D>
void checkOptions(const MultilevelOptions& options, const Grid<D>& grid);

// Repeated solves reuse the buffers.
template <int D>
class MultilevelSolver {
public:
    using Vec = typename Grid<D>::Vec;
    explicit MultilevelSolver(MultilevelOptions options = {});
    ~MultilevelSolver();
    MultilevelSolver(MultilevelSolver&&) noexcept;
    MultilevelSolver& operator=(MultilevelSolver&&) noexcept;

    // Solves the hierarchy on `grid` (the finest level). Throws InputError for a mesh occluder, a
    // scene grouped by scale, bad options, or an observer outside the grid or inside an occluder (phi at the
    // observer interpolated from the node values, as the single-level sweep does).
    const MultilevelStats& solve(const Grid<D>& grid, const Occluders<D>& occ, const Vec& observer);

    // After solve(): psi at a world point from the finest level whose solved tiles hold the
    // point's cell (multilinear there; where a corner lies outside that level's tiles, its value
    // is the boundary data of (2.11): the interpolant of the finest coarser level whose cell
    // around it is solved; the coarsest level is whole).
    double psiAt(const Vec& p) const;
    // The finest level that solved the node `c` of the finest grid (K-1 when it lies in a finest
    // tile), i.e. where psiAt(node) comes from; -1 before a solve.
    int levelOfNode(const typename Grid<D>::IVec& c) const;
    // psi at node c of the finest grid, or NaN when the finest level did not solve it.
    float finestPsi(const typename Grid<D>::IVec& c) const;

    const MultilevelStats& stats() const;
    const Grid<D>& grid() const;
    const MultilevelOptions& options() const { return options_; }
    void setOptions(const MultilevelOptions& o) { options_ = o; }

private:
    struct Impl;
    MultilevelOptions options_;
    std::unique_ptr<Impl> impl_;
};

// The classification on a coarse grid, for output: the finest grid's nodes at every `stride`-th
// index (the last node kept) with class = 1 (visible, psiAt >= 0) or -1 (hidden), psi = the
// finest level's psi (NaN where it did not solve the node) and level = levelOfNode.
template <int D>
struct MultilevelClassification {
    Field<D> classification;
    Field<D> psi;
    Field<D> level;
    int stride = 1;
};
// stride 0: the smallest power of two giving at most 256 nodes per axis.
template <int D>
MultilevelClassification<D> classify(const MultilevelSolver<D>& solver, int stride = 0);
// The same grid's node count and hidden nodes (class -1), without storing the fields.
struct MultilevelCounts {
    std::size_t nodes = 0, hidden = 0;
    int stride = 1;
};
template <int D>
MultilevelCounts countClasses(const MultilevelSolver<D>& solver, int stride = 0);

// Writes a classification as a VTK legacy STRUCTURED_POINTS file (ParaView/VisIt) with three
// point fields, "class", "psi" and "level" (big-endian float32), atomically. InputError naming
// the file on failure.
template <int D>
void writeClassificationVtk(const std::string& path, const MultilevelClassification<D>& c);

}  // namespace vantage
