// Scene files: a domain, a grid resolution, analytic occluders and a vantage point, in JSON.
//
//   {
//     "dimension": 3,                                   required: 2 or 3
//     "domain": {"min": [0, 0, 0], "max": [1, 1, 1]},   optional, default the unit square/cube
//     "resolution": 129,                                optional, default 129; nodes per axis,
//                                                       or [nx, ny] / [nx, ny, nz]
//     "occluders": [                                    optional, default none
//       {"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.2},      3D only
//       {"type": "circle", "center": [0.5, 0.5], "radius": 0.2},           2D only
//       {"type": "box", "min": [0.1, 0.1, 0.0], "max": [0.3, 0.2, 0.4]},   2D and 3D
//       {"type": "heightfield", "file": "dem.tif"}                         3D only, see below
//       {"type": "mesh", "file": "city.obj"}                               3D only, see below
//     ],
//     "observer": [0.1, 0.5, 0.5],                      required
//     "rays": {"type": "arc", "curvature": 2,           optional, default straight rays; or
//              "toward": [0, 0, -1]},                   {"type": "index", "gradient": [...], "n0": 1}
//                                                       (engine/io/scene_rays.h, engine/bending_rays.h)
//     "description": "free text"                        optional, ignored
//   }
//
// Heightfield occluders (terrain): the region below the surface of an elevation raster
// (HeightfieldOccluder in engine/level_set.h: heights at cell centres, bilinear between them).
//
//   {"type": "heightfield",
//    "file": "dem.tif",          required: any raster readDemOrHeightmap reads (GeoTIFF, .hgt, .asc,
//                                ..., or a PNG heightmap), relative to the scene file's directory
//                                (for parseScene: to the directory part of sourceName)
//    "vertical_scale": 1,        optional, > 0: heights are multiplied by it (PNG: pixel value * it)
//    "cell_size": 30,            optional, > 0: the ground size of a cell in scene units; default
//                                the raster's own (metres, from its georeferencing; PNG: 1)
//    "origin": [0, 0, 0],        optional: scene position of the centre of the south-west cell
//                                (column 0, last row of the crop); origin.z is added to the heights
//    "crop": [c0, r0, nc, nr],   optional: only columns c0..c0+nc-1, rows r0..r0+nr-1 of the file
//    "stride": 1}                optional, >= 1: every stride-th cell of the crop (subsampled, not
//                                averaged); the cell size is multiplied by the stride
//
// Scene coordinates of cell (col, row) of the (cropped, strided) raster: x = origin.x + col *
// cell_x (east), y = origin.y + (ny - 1 - row) * cell_y (north: row 0 is the north edge, so the
// scene is not mirrored), z = origin.z + height. Nodata cells never block (no terrain there).
// Default grid of a scene with heightfields:
//   - no "domain": the bounding box of the occluders (the rectangle of the heightfields' cell
//     centres, and the primitives), in z from the lowest point minus 1/16 of the height range R
//     (so the surface lies inside the grid) to the highest point plus R/2 (the volume above the
//     terrain that shadows fill); an observer higher than that needs an explicit domain;
//   - no "resolution": nodes on the cell centres in x and y (extent / cell + 1 nodes per axis,
//     the finest heightfield's cells), and dz = min(cell, z extent / 48): cubic cells, except
//     that low-relief terrain (cells much wider than the relief) still gets >= 49 nodes in z.
//     Without a domain the top is moved up to make dz exact. Over Grid::kMaxNodes nodes is an
//     error asking for a "resolution" or a "stride".
// sceneToJson writes the resolved absolute file path and the explicit domain and resolution.
//
// Mesh occluders (MeshOccluder in engine/mesh_occluder.h, docs/meshes.md): the solid a triangle
// mesh bounds, inside by the generalised winding number (meshes with holes work; one that
// encloses nothing on the grid is an error when phi is sampled).
//
//   {"type": "mesh",
//    "file": "city.obj",         required: OBJ, PLY, STL or OFF (OpenMesh's IO), relative to the
//                                scene file's directory
//    "scale": 1,                 optional, > 0: file coordinates are multiplied by it
//    "rotate": [rx, ry, rz],     optional, degrees about the scene axes, x first (R = Rz Ry Rx)
//    "translate": [x, y, z]}     optional, added last: scene point = translate + R (scale p)
//
// The file is read by the parser; missing, empty, unreadable or faceless files are errors at
// occluders[i].file naming the mesh file. Without "domain" (and without heightfields) the domain
// fits the mesh occluders as meshScene does (engine/io/mesh_source.h): their bounding box grown
// by 15 % of its largest extent, "resolution" N (default 129) nodes along its longest axis and
// cubic cells (a "resolution" array is kept as given); other occluders are not included.
//
// The parser is strict: unknown or duplicate keys, wrong types, vectors whose length is not the
// dimension, non-finite numbers, radius <= 0, box or domain with max <= min on an axis, fewer
// than 2 nodes on an axis and grids of more than Grid::kMaxNodes nodes are errors. Every error is
// an InputError whose message names the file, the JSON path and what was expected, e.g.
//
//   scene.json: occluders[1].radius: expected a positive number, got -0.1
//   scene.json:4:17: JSON syntax error: ...                    (line:column for syntax errors)
//
// The observer is not checked against the domain or the occluders here: the command line may
// override it, and checkObserver() (engine/visibility.h) does that check on the final one.
//
// Files: scene.cpp (parseScene, loadScene), scene_writer.cpp (sceneToJson), scene_json.h (the
// strict JSON reading and its located messages), scene_occluders.h (the occluder types, parsed
// through a table with one entry per "type", so new kinds slot in without touching the rest of
// the parser; and the default grid of heightfields). The parser records where a heightfield comes
// from (HeightfieldOccluder::Source); engine/io/heightfield_source.h reads and resamples it.
#pragma once

#include "engine/scene.h"

#include <string>
#include <string_view>

namespace vantage {

// Parses a scene from JSON text; `sourceName` prefixes every error message and is stored in
// Scene::source. Throws InputError.
Scene parseScene(std::string_view jsonText, const std::string& sourceName);

// Reads and parses a scene file. Missing, unreadable or empty files are InputErrors naming `path`.
// A mesh file (.obj, .ply, .stl, .off; isMeshFile) gives the scene around that mesh (meshScene,
// engine/io/mesh_source.h), so every command that takes a scene file takes a bare mesh.
Scene loadScene(const std::string& path);

// The scene as JSON text in the schema above (parseScene(sceneToJson(s)) reproduces s; doubles
// are written with round-trip precision). Ends with a newline.
std::string sceneToJson(const Scene& scene);

}  // namespace vantage
