// Small rasters for the engine tests: a heightfield from a function of the scene coordinates, and
// files written by hand (an ESRI ASCII grid, any text), so that tests do not depend on GDAL's
// writers. Shared by tests/engine/test_heightfield_occluder.cpp, test_scene_heightfield_io.cpp and
// test_terrain_contours.cpp.
#pragma once

#include "engine/heightfield.h"

#include <fstream>
#include <functional>
#include <string>

namespace vantage::testing {

// A raster of nx x ny cells of size `cell`, z = f(col, row) per cell.
inline Heightfield makeRasterCells(int nx, int ny, double cell, const std::function<double(int, int)>& f) {
    Heightfield h;
    h.nx = nx;
    h.ny = ny;
    h.cellX = h.cellY = cell;
    h.z.resize(h.count());
    for (int r = 0; r < ny; ++r)
        for (int c = 0; c < nx; ++c) h.z[h.index(c, r)] = float(f(c, r));
    return h;
}

// The same with z = f(x, y) at the cell centres in scene coordinates (x = col * cell,
// y = (ny - 1 - row) * cell: origin 0, row 0 north).
inline Heightfield makeRaster(int nx, int ny, double cell, const std::function<double(double, double)>& f) {
    return makeRasterCells(nx, ny, cell, [&](int c, int r) { return f(c * cell, (ny - 1 - r) * cell); });
}

inline void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

// An ESRI ASCII grid (north-up, square cells) written by hand: row 0 first (north).
inline void writeAsc(const std::string& path, const Heightfield& h, double nodata = -9999) {
    std::ofstream out(path);
    out << "ncols " << h.nx << "\nnrows " << h.ny << "\nxllcorner 0\nyllcorner 0\ncellsize " << h.cellX
        << "\nNODATA_value " << nodata << "\n";
    out.precision(9);
    for (int r = 0; r < h.ny; ++r) {
        for (int c = 0; c < h.nx; ++c) out << (h.valid(c, r) ? double(h.z[h.index(c, r)]) : nodata) << " ";
        out << "\n";
    }
}

}  // namespace vantage::testing
