// Heightfield occluders from rasters: the scene parser (engine/io/scene.h) records where a
// heightfield comes from (HeightfieldOccluder::Source: the file, a crop, a stride, a vertical
// scale, a cell size); this reads the raster and resamples it accordingly.
#pragma once

#include "engine/heightfield.h"
#include "engine/level_set.h"

#include <memory>

namespace vantage {

// The crop of `in` (source.crop; ncols 0: the whole raster), every source.stride-th cell of it
// (subsampled, not averaged: the cell size is multiplied by the stride), heights multiplied by
// source.verticalScale (nodata stays NaN); the cell size is source.cellSize when > 0, else in's.
// Throws InputError with field "crop" when the crop does not fit in `in`, or the result has fewer
// than 2 x 2 cells (field "file" when there is no crop), and field "file" when every cell is
// nodata. Messages do not name the file (the caller does).
Heightfield resampleHeightfield(const Heightfield& in, const HeightfieldOccluder::Source& source);

// Reads source.file (any raster readDemOrHeightmap reads; a PNG heightmap gets the cell size
// source.cellSize, or 1) and resamples it as above. A file that cannot be read is an InputError
// with field "file" and the reader's message.
std::shared_ptr<const Heightfield> loadHeightfield(const HeightfieldOccluder::Source& source);

}  // namespace vantage
