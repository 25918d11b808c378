// The GIS model of terrain: a raster of heights at cell centres (DEMs, city surface models).
// Read by engine/io/raster_io.h, solved on by engine/terrain.h (viewsheds) and engine/level_set.h
// (HeightfieldOccluder: the terrain as an occluder of a 3D scene).
#pragma once

#include <cstddef>
#include <vector>

namespace vantage {

// Heights at cell centres. Row 0 is the first row of the file (north-up rasters: the north edge);
// cell (col, row) has linear index col + nx * row. Nodata cells hold NaN.
struct Heightfield {
    int nx = 0, ny = 0;
    double cellX = 1.0, cellY = 1.0;  // ground size of a cell in metres (x along columns, y along rows)
    std::vector<float> z;             // nx * ny, NaN = nodata

    std::size_t index(int col, int row) const { return std::size_t(col) + std::size_t(nx) * std::size_t(row); }
    bool valid(int col, int row) const { return z[index(col, row)] == z[index(col, row)]; }
    std::size_t count() const { return std::size_t(nx) * std::size_t(ny); }
};

}  // namespace vantage
