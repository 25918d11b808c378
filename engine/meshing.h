// Iso-surface extraction for display: marching cubes (3D) and marching squares (2D) on node
// grids, in world coordinates. Pure CPU code, no GL: the app uploads MeshBuffers as-is.
//
// Marching cubes here is the consistent marching-tetrahedra variant: every cell is split into six
// tetrahedra around its main diagonal (corner 0 -> corner 7), the same split in every cell, so the
// faces shared by neighbouring cells are cut along the same diagonal and the surface of a closed
// level set is a closed 2-manifold (no ambiguous cases, no holes). One vertex per cut grid edge
// (the 7 edges of a cell that the split uses: 3 axes, 3 face diagonals, 1 body diagonal), shared
// between all cells and tetrahedra touching it; vertices are placed by linear interpolation of f
// along the edge. Node values exactly equal to iso are treated as above iso (f >= iso is
// "outside"), so no vertex ever sits on a node and no triangle is degenerate by topology;
// triangles that still have (numerically) zero area are dropped.
#pragma once

#include "engine/grid.h"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vantage {

struct MeshTraits : OpenMesh::DefaultTraits {
    using Point = OpenMesh::Vec3f;
    using Normal = OpenMesh::Vec3f;
    VertexAttributes(OpenMesh::Attributes::Normal);
    FaceAttributes(OpenMesh::Attributes::Normal);
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

// Flat, GPU-ready triangle mesh: xyz per vertex, unit normals per vertex, 3 indices per triangle.
// Triangles are wound counter-clockwise seen from the side f > iso (the normal's side).
struct MeshBuffers {
    std::vector<float> positions, normals;
    std::vector<std::uint32_t> indices;
    std::size_t vertexCount() const { return positions.size() / 3; }
    std::size_t triangleCount() const { return indices.size() / 3; }
    void clear() {
        positions.clear();
        normals.clear();
        indices.clear();
    }
};

// Marching cubes of {f = iso} on the node grid (world coordinates), vertices shared between
// neighbouring cells (one vertex per cut grid edge), normals from the interpolated gradient of f
// pointing toward f > iso.
MeshBuffers marchingCubes(const Field3& f, float iso = 0.0f);
// Same, but only cells where `keep` (a second field on the same grid) is >= keepMin at some
// corner are meshed (used to draw the shadow boundary psi = 0 only in free space, phi > eps).
// Throws std::invalid_argument when the grids differ.
MeshBuffers marchingCubesMasked(const Field3& f, const Field3& keep, float keepMin, float iso = 0.0f);

// Cuts a mesh back to where keep >= keepMin (keep sampled trilinearly at the vertices, linear along
// each edge): triangles wholly below are dropped, triangles across are clipped along the line
// keep = keepMin (new vertices on the cut edges, shared between the two triangles of an edge,
// normals interpolated), so the mesh ends on a smooth curve instead of along the cells that the
// masked marching cubes keeps or drops whole. Winding is kept; unused vertices are removed.
// Throws std::invalid_argument when keep is empty.
void clipMesh(MeshBuffers& mesh, const Field3& keep, float keepMin);

// Reusable extractor for per-frame meshing: keeps its scratch buffers (edge -> vertex maps) and
// writes into a caller-owned MeshBuffers whose capacity is reused, so steady-state frames do not
// allocate. The free functions above are one-off wrappers around it.
class MarchingCubes {
public:
    // keep == nullptr: mesh every cell.
    void run(const Field3& f, float iso, MeshBuffers& out, const Field3* keep = nullptr,
             float keepMin = 0.0f);

private:
    // Two z-layers of edge -> vertex index maps (the layer at k and at k + 1), 7 slots per node.
    std::vector<std::uint32_t> layerA_, layerB_;
    std::vector<std::uint8_t> inside_;    // per node of the two active layers: f < iso
    std::vector<std::uint8_t> rowState_;  // per row of the two active layers: all in / all out / mixed
};

// Builds an OpenMesh triangle mesh (vertices, faces, vertex normals copied; face normals
// computed). Faces OpenMesh rejects as non-manifold are skipped (none for marchingCubes output).
TriMesh toOpenMesh(const MeshBuffers&);

// 2D: marching squares of {f = iso} as polylines (world coordinates), closed loops closed (the
// last point repeats the first). Ambiguous saddle cells are resolved by the cell-centre value
// (asymptotic-decider style average), consistently; node values equal to iso count as above.
struct Polylines {
    std::vector<std::vector<glm::dvec2>> lines;
};
Polylines marchingSquares(const Field2& f, float iso = 0.0f);

// True when a polyline is closed (first point == last point, at least 4 points).
bool isClosed(const std::vector<glm::dvec2>& line);

}  // namespace vantage
