// Display geometry of heightfields (terrain DEMs, city surface models), GL-free: the viewer's
// terrain mode uploads it as-is (app/render/terrain_layer.h).
//
// World frame (metres): x east along the columns, y north, z up. Row 0 of the raster is its north
// edge, so cell (col, row) covers x in [col cx, (col+1) cx], y in [(ny-row-1) cy, (ny-row) cy]
// (cx, cy = Heightfield::cellX/cellY): the picture is north up and not mirrored.
//
// The mesh is built on the cells, not on their centres: every valid cell is a quad (two
// triangles) whose corners sit on the cell's corners. A corner's height, for a given cell, is the
// mean of the cells around that corner whose height is within `wallThreshold` of that cell's, so
//   - on smooth terrain every corner is shared by its four cells (one vertex, the mean of four
//     heights: a continuous surface, per-vertex normals = area-weighted normals of the quads
//     that use the vertex, i.e. smooth shading), and a plane is reproduced exactly;
//   - where neighbouring cells differ by more than the threshold (building walls, cliffs), the
//     cells get separate vertices (flat roofs stay flat up to their edge, normals are never
//     averaged across the jump), and a vertical wall quad with a horizontal normal (pointing to
//     the lower side) joins them along the shared cell edge.
// Wall quads also close the small cracks left where corner heights differ for other reasons.
// Nodata cells (NaN) get no quad and no walls: holes. Nothing is drawn below the raster's edge.
//
// Big rasters are decimated for display (stride s: blocks of s x s cells, their mean over the
// valid cells, NaN when none); the last block of a row/column is clipped to the raster's edge, so
// the world extent is the same as the full raster's. The viewshed is always computed on the full
// raster: the viewer samples it per full-resolution cell in the shader.
#pragma once

#include "engine/meshing.h"
#include "engine/ray.h"
#include "engine/terrain.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <optional>

namespace vantage {

struct TerrainMeshOptions {
    int stride = 1;              // cells per mesh cell along each axis (>= 1)
    double exaggeration = 1.0;   // vertical exaggeration: z = height * exaggeration (> 0)
    double wallThreshold = -1.0; // metres; < 0: automatic, defaultWallThreshold(field, stride)
};

struct TerrainMesh {
    MeshBuffers mesh;  // world coordinates (see above); normals unit
    std::size_t topTriangles = 0, wallTriangles = 0;
    int stride = 1;
    double wallThreshold = 0.0;
};

// Throws InputError for an empty field, stride < 1 or a non-positive / non-finite exaggeration.
TerrainMesh buildTerrainMesh(const Heightfield& field, const TerrainMeshOptions& options = {});

// max(2 m, 2.5 x the mesh cell's smaller side): a jump between neighbours steeper than about 68
// degrees is a wall (buildings on a 1 m DSM: 2.5 m; a 30 m DEM: only cliffs of 75 m and more).
double defaultWallThreshold(const Heightfield& field, int stride);

// The smallest stride whose mesh has at most maxCells cells.
int terrainStrideFor(const Heightfield& field, std::size_t maxCells);

// Block means of stride x stride cells (NaN where a block has no valid cell); cell sizes times the
// stride; the last block of a row/column averages only the cells the raster has.
Heightfield decimateHeightfield(const Heightfield& field, int stride);

// Min / max of the valid heights ({NaN, NaN} when there are none).
glm::dvec2 heightRange(const Heightfield& field);

// A vertical exaggeration that makes a flat raster's relief readable: 1 when the relief (max - min)
// is at least 3 % of the larger horizontal extent, otherwise the round value (1, 2, 3, 5, 10, 20,
// ...) nearest to what would make it about 6 %, at most 50.
double suggestedExaggeration(const Heightfield& field);

// World coordinates of the centre of a cell at ground level (z = height * exaggeration; NaN on nodata).
glm::dvec3 cellCentreWorld(const Heightfield& field, glm::ivec2 cell, double exaggeration = 1.0);
// The cell containing the world point (x, y); nullopt outside the raster.
std::optional<glm::ivec2> cellAtWorld(const Heightfield& field, glm::dvec2 xy);

struct HeightfieldHit {
    glm::dvec3 point{0.0};  // world coordinates
    glm::ivec2 cell{0};
    double t = 0.0;         // ray parameter
};
// First intersection of the ray with the heightfield seen as columns: each valid cell a box from
// -infinity up to height * exaggeration over its footprint (flat top, vertical sides; the same
// walls the mesh has on a city model), walked cell by cell along the ray (2D DDA). Nodata cells
// are holes. nullopt when the ray misses (or only meets the raster from below its top outside).
// heightRange: heightRange(field) when the caller has it (it is otherwise computed: a scan of every
// cell, 100 ms on a 76 M-cell raster, which a drag would pay on every mouse move).
std::optional<HeightfieldHit> intersectHeightfield(const Heightfield& field, const Ray& ray, double exaggeration = 1.0,
                                                   const glm::dvec2* heightRange = nullptr);

}  // namespace vantage
