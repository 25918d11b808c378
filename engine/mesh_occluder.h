// Occluders from triangle meshes (3D): the solid a triangle mesh bounds, e.g. a city model.
//
// The inside is decided by the generalised winding number (Jacobson, Kavan & Sorkine-Hornung,
// "Robust inside-outside segmentation using generalized winding numbers", SIGGRAPH 2013):
//
//     w(q) = (1 / 4 pi) sum_t Omega_t(q),   inside  <=>  w(q) >= 1/2,
//
// with Omega_t the signed solid angle of triangle t seen from q (Van Oosterom & Strackee 1983).
// For a closed, outward-oriented mesh w is 1 inside and 0 outside; for meshes with holes, gaps or
// duplicated faces (most scanned and downloaded city models) it degrades gracefully: the w = 1/2
// surface closes the holes. It is summed through a bounding volume hierarchy: far clusters by
// their first-order (dipole) expansion (Barill et al., "Fast winding numbers for soups and
// clouds", SIGGRAPH 2018); a cluster whose box does not hold the query point by its boundary
// (Jacobson et al. 2013, §3.3: 0 for closed pieces, a fan of solid angles over its open edges
// otherwise, up to 24 edges); the rest triangle by triangle. A mesh with negative signed volume (triangles facing
// inward) is flipped on construction, so both orientations give the same solid.
//
// phi is the signed distance to the triangles: |phi| = exact Euclidean distance to the nearest
// triangle, negative inside. On a grid (meshLevelSet) the distance is exact in a narrow band of
// kMeshExactBand cells around the surface and extended beyond by fast sweeping of closest points
// (the orderings of Zhao 2005, with the band held fixed); the sign comes from winding numbers evaluated
// exactly on a coarse lattice of anchor nodes and carried to every node along grid lines, adding
// the jump of +-1 at every triangle crossed (exact for closed meshes; open meshes are closed by
// fans over their boundary loops, whose own smooth winding number is subtracted; see meshLevelSet).
#pragma once

#include "engine/grid.h"

#include <glm/glm.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vantage {

struct MeshData;  // triangles and their bounding volume hierarchy (mesh_occluder.cpp)

struct MeshOccluder {
    // Where it came from and how it was placed, for sceneToJson (engine/io/scene.h): scene point =
    // translate + R(rotate) * (scale * file point), with R = Rz * Ry * Rx (degrees about the
    // scene axes, x first). `file` empty: built in code.
    struct Source {
        std::string file;  // absolute path (OBJ, PLY, STL or OFF)
        double scale = 1.0;
        glm::dvec3 translate{0.0};
        glm::dvec3 rotate{0.0};  // degrees
    } source;
    std::shared_ptr<const MeshData> data;

    // Builds the occluder from vertices and triangles (indices into `vertices`), already placed in
    // scene units. Zero-area triangles are dropped. Throws InputError (named by `name`) when no
    // triangle is left, an index is out of range or a coordinate is not finite.
    static MeshOccluder fromTriangles(const std::vector<glm::dvec3>& vertices,
                                      const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                      const std::string& name = "mesh");

    std::size_t triangleCount() const;
    // Whether the triangles form closed surfaces (corners welded by position, every directed edge
    // matched by its reverse): then w is an integer off the surface.
    bool closed() const;
    glm::dvec3 boundsMin() const;  // bounding box of the triangles
    glm::dvec3 boundsMax() const;
    // The three corners of triangle t (after the orientation fix).
    std::array<glm::dvec3, 3> triangle(std::size_t t) const;

    // Exact distance from p to the nearest triangle.
    double unsignedDistance(const glm::dvec3& p) const;
    // Generalised winding number at p (hierarchical, see the top of this file: exact except for
    // the far clusters' dipole terms; error below 1e-2 in the tests).
    double windingNumber(const glm::dvec3& p) const;
    // Signed distance: -unsignedDistance inside (windingNumber >= 1/2), +unsignedDistance outside.
    double phi(const glm::dvec3& p) const;
    // Min of phi over the segment [a, b] with an exact sign (< 0 iff some point of the segment has
    // w >= 1/2, up to the sampling of the pieces between crossings, below): no triangle crossed
    // and a outside: the exact distance from the segment to the triangles (> 0). Otherwise the
    // segment is cut at its crossings with the triangles and phi is taken at both ends and at the
    // middle of every piece: the min of those when negative (an upper bound of the true min), else
    // 0 when the segment crosses a triangle (it touches the surface).
    double minOnSegment(const glm::dvec3& a, const glm::dvec3& b) const;
};

// Narrow band of meshLevelSet, in cells (the largest grid spacing): nodes nearer the triangles than
// this get their exact distance.
inline constexpr double kMeshExactBand = 2.0;

struct MeshLevelSetStats {
    std::size_t bandNodes = 0;     // nodes with an exact distance
    std::size_t insideNodes = 0;   // nodes with phi < 0
    std::size_t anchorNodes = 0;   // anchors: w of the mesh (and its closure) evaluated, every anchorStride nodes
    int anchorStride = 0;          // kMeshAnchorStride
    std::size_t closureTriangles = 0;  // fan triangles closing an open mesh (0 when closed)
    std::size_t fanLatticeNodes = 0;   // open: w_F evaluated on the lattice every kMeshFanStride nodes
    std::size_t exactNodes = 0;        // open: nodes whose w_F was evaluated one by one
    int sweepIterations = 0;       // sweeping iterations (each 8 sweeps)
    double bandMs = 0.0, sweepMs = 0.0, signMs = 0.0;  // time of the three steps
};

// phi of one mesh at the nodes of `grid` (see the top of this file).
//
//   1. Band: every triangle visits the nodes of its bounding box grown by kMeshExactBand cells
//      and lowers their distance to the exact point-triangle distance (threads split the z range).
//   2. Beyond: the nodes of the band are held fixed; every node carries the surface point its
//      distance is measured to, and Gauss-Seidel sweeps in the 8 orderings of Zhao (2005) give each
//      other node the nearest of its neighbours' points (a vector distance transform): distances
//      to true surface points, exact for a box, off by a small fraction of h elsewhere (never
//      below the exact distance). More accurate than a Godunov sweep of |grad d| = 1, whose
//      first-order error grows to over 1 h at some 20 cells from a corner.
//   3. Sign: the winding number of closed surfaces is an integer off them and jumps by exactly
//      -+1 through a triangle (its solid angle jumps by 4 pi). It is evaluated
//      (MeshOccluder::windingNumber, rounded) at anchor nodes every kMeshAnchorStride-th node on
//      each axis; every other node takes the w of its nearest anchor plus the signed count of
//      triangles crossed on the axis-parallel path from the anchor (first along x, then y, then z:
//      the triangles crossing every grid line are found by rasterising each triangle along the
//      three axes). Exact for closed meshes. An open mesh M (holes, open floors) is first closed
//      by fans F over its boundary (one fan per connected piece of the boundary, from the mean of
//      its corners): w_M = W - w_F, where W is the integer winding number of M + F, carried as
//      above through the crossings of both, and w_F the fans' own winding number. w_F is smooth
//      away from F: it is interpolated trilinearly from a lattice every kMeshFanStride nodes, and
//      evaluated node by node (a BVH over the fans, a few small triangles near each node) in the
//      lattice cells within one cell of a fan triangle and at the nodes where the interpolated w_M
//      is within kMeshFanDoubt of 1/2. So the cost of an open mesh grows with the area of its
//      holes, not with the mesh near them. Points are nudged by a fixed generic offset of 1e-6
//      cells so that nodes and grid lines on the surface (a box aligned with the grid) are never
//      exactly on a triangle.
//
// Throws InputError naming source.file (or "mesh") when the mesh encloses nothing on the grid (no
// node with w >= 1/2, checked against the exact winding number at the deepest nodes): an open
// surface, a single sheet, a mesh outside the domain or thinner than a cell. `threads` 0: all
// hardware threads.
inline constexpr int kMeshAnchorStride = 32;  // anchors of the carried (integer) winding number
inline constexpr int kMeshFanStride = 4;      // open meshes: lattice of the fans' winding number
inline constexpr double kMeshFanDoubt = 0.125;  // open meshes: |interpolated w - 1/2| below it: by node
Field<3> meshLevelSet(const Grid<3>& grid, const MeshOccluder& mesh, int threads = 0,
                      MeshLevelSetStats* stats = nullptr);

}  // namespace vantage
