// Small rasters for the engine tests: a heightfield from a function of the scene coordinates, and
// files written by hand (an ESRI ASCII grid, any text), so that tests do not depend on GDAL's
// writers; a window of a DEM and the nearest valid cell. Shared by tests/engine/
// test_heightfield_occluder.cpp, test_scene_heightfield_io.cpp, test_terrain_contours.cpp and
// test_terrain_heights.cpp.
#pragma once

#include "engine/heightfield.h"

#include <glm/glm.hpp>

#include <algorithm>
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

// A window of a DEM, w x h cells from (c0, r0), clipped to the raster (the tests stay fast under
// the sanitizers).
inline Heightfield crop(const Heightfield& f, int c0, int r0, int w, int h) {
    Heightfield out;
    out.nx = std::min(w, f.nx - c0);
    out.ny = std::min(h, f.ny - r0);
    out.cellX = f.cellX;
    out.cellY = f.cellY;
    out.z.resize(out.count());
    for (int r = 0; r < out.ny; ++r)
        for (int c = 0; c < out.nx; ++c) out.z[out.index(c, r)] = f.z[f.index(c0 + c, r0 + r)];
    return out;
}

// A window of at most size x size cells centred on the fractional position (fx, fy) of the
// raster, shifted to stay inside it.
inline Heightfield cropAround(const Heightfield& f, double fx, double fy, int size) {
    const int w = std::min(size, f.nx), h = std::min(size, f.ny);
    const int c0 = std::clamp(int(fx * f.nx) - w / 2, 0, f.nx - w);
    const int r0 = std::clamp(int(fy * f.ny) - h / 2, 0, f.ny - h);
    return crop(f, c0, r0, w, h);
}

// The valid cell nearest to p in the max norm (p itself when nothing is valid).
inline glm::ivec2 nearestValid(const Heightfield& f, glm::ivec2 p) {
    for (int rad = 0; rad < std::max(f.nx, f.ny); ++rad)
        for (int dr = -rad; dr <= rad; ++dr)
            for (int dc = -rad; dc <= rad; ++dc) {
                const int c = p.x + dc, r = p.y + dr;
                if (c >= 0 && r >= 0 && c < f.nx && r < f.ny && f.valid(c, r)) return {c, r};
            }
    return p;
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
