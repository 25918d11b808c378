// Coarser copies of a heightfield (levels of detail), for previews: the viewer solves the
// viewshed on one while the observer is dragged over a raster too big to solve at the frame rate
// (app/gui/terrain_jobs.h), and on the full raster once the drag pauses.
//
// decimateByFactor(field, k) is the level-k raster. Its cell (C, R) stands for the block of fine
// cells [kC, kC + k) x [kR, kR + k), clipped to the raster, and holds the mean of the block's
// valid cells; NaN (nodata) when the block has none. So:
//   - a constant raster stays the same constant; a planar one stays planar on full blocks (the
//     mean of a plane over a block is the plane at the block's centre, which is the coarse cell's
//     centre); a clipped block (the last row / column when k does not divide the size) holds the
//     plane at the centroid of the cells it has;
//   - a coarse cell is nodata iff its whole block is: every valid fine cell (the observer's in
//     particular) lies in a valid coarse cell;
//   - georeferencing: the same north-west corner, cells k times as large (Heightfield::cellX /
//     cellY, the geotransform's pixel terms), ceil(n / k) cells per axis: the coarse raster covers
//     the fine one and at most k - 1 fine cells more to the east and south. Fine cell (c, r) is in
//     coarse cell (c / k, r / k); coarse raster coordinates x map to fine ones k x + (k - 1) / 2
//     (cell centres at integers, as engine/terrain_contours.h's lines).
// Why the mean and not the block maximum (or one sample per block): it is exact on planes, and it
// lowers ridges and raises valleys alike, where the maximum would raise every target with every
// occluder (valleys fill up to their rims); a sample ignores k^2 - 1 of the cells.
//
// Pure functions; decimateByFactor reads the raster once, row by row, on all cores.
#pragma once

#include "engine/heightfield.h"
#include "engine/io/raster_io.h"
#include "engine/terrain.h"

#include <glm/glm.hpp>

#include <cstddef>

namespace vantage {

// The level-`factor` raster (see above). factor 1 returns a copy. threads: 0 = hardware
// concurrency; the result is the same for any count. Throws InputError when factor < 1 or the
// field's z does not have nx * ny values.
Heightfield decimateByFactor(const Heightfield& field, int factor, int threads = 0);

// The geotransform of the level-`factor` raster (GDAL convention, RasterInfo::geoTransform): the
// same origin (corner (0, 0)), the four pixel terms times factor, so that its corner (C, R) is the
// fine raster's corner (kC, kR).
void decimateGeoTransform(const double fine[6], int factor, double coarse[6]);

// The raster and its RasterInfo (geotransform as above; CRS, nodata value, driver, path kept).
Dem decimateDem(const Dem& dem, int factor);

// The smallest power of two k whose level-k raster of an nx x ny raster has at most maxCells
// cells (1 when the raster already fits; maxCells 0 is taken as 1).
int lodFactorFor(int nx, int ny, std::size_t maxCells);

// A viewshed request on the full raster, restated for its level-k raster: the observer's coarse
// cell (fine / k), and options whose observer height puts the eye at the same altitude (fine
// ground + observer height) unless that is less than the observer height above the coarse ground
// (the block's mean can stand above the observer's own cell: on a slope the eye would be buried
// in its own block), then at that. Everything else (target height, distance, curvature, method)
// is in metres and kept.
struct LodRequest {
    glm::ivec2 cell{0};
    ViewshedOptions options;
};
LodRequest lodRequest(const Heightfield& fine, const Heightfield& coarse, int factor, glm::ivec2 fineCell,
                      const ViewshedOptions& options);

// Coarse raster coordinates (cell centres at integers) in the fine raster's.
inline glm::dvec2 fineRasterCoordinates(glm::dvec2 coarse, int factor) {
    return coarse * double(factor) + 0.5 * double(factor - 1);
}

}  // namespace vantage
