// A min/max pyramid of a heightfield occluder's surface (engine/level_set.h, HeightfieldOccluder),
// for the multi-resolution solver (engine/multilevel.h, §2.3-2.4): bounds of the surface over a
// region, and a lower bound of the distance to it, without sampling phi on any grid.
//
// Level 0 has one block per cell of centres (the bilinear patch between four cell centres): the
// bilinear surface takes its extremes at the corners, so the block's [lo, hi] is the range of its
// valid corner heights. A patch with a nodata corner has no terrain inside (H = -infinity) but
// keeps its edges joining valid centres, so its surface (the boundary of the solid z < H, walls
// down to -infinity included) spans [-infinity, max of its valid corners]; a patch without valid
// corners is empty (lo = +inf, hi = -inf). Block (I, J) of level l covers the patches
// [I 2^l, (I + 1) 2^l) x [J 2^l, (J + 1) 2^l) and holds the min / max of its (up to) four
// children; the top level is a single block. Blocks on the raster border reach to infinity on
// their outer side: outside the rectangle of cell centres the surface continues with the height
// of the nearest border point (the clamped extension of HeightfieldOccluder::height).
//
// Every block also holds a bound of |grad H|^2 over its patches (from the corner differences: the
// bilinear gradient's x part is linear along y and the y part linear along x, so each is largest
// in magnitude on an edge), so that a box above the surface gets a lower bound of
// HeightfieldOccluder::phi = (z - H) / sqrt(1 + |grad H|^2).
#pragma once

#include "engine/level_set.h"

#include <glm/glm.hpp>

#include <vector>

namespace vantage {

class MinMaxPyramid {
public:
    MinMaxPyramid() = default;
    explicit MinMaxPyramid(const HeightfieldOccluder& hf);

    struct Bounds {
        double lo, hi;     // range of H (scene z) over the region; lo = -inf with nodata, empty: lo > hi
        double slope2;     // >= |grad H|^2 over the region (0 where H is clamped)
    };
    // Bounds of the surface over the xy rectangle [x0, x1] x [y0, y1] (scene units; any rectangle,
    // inside or outside the raster). Conservative: the blocks of the level whose block size is at
    // least the rectangle's extent, so at most 2 x 2 blocks are read.
    Bounds bounds(double x0, double x1, double y0, double y1) const;

    // min(cap, a lower bound of the Euclidean distance from p to the surface): the distance to the
    // union of the level-0 boxes (patch footprint x [lo, hi]), found by a depth-first descent that
    // skips every block whose box is at least the best distance so far away. A cap near the true
    // distance (e.g. |HeightfieldOccluder::phi(p)|) keeps the descent short.
    double distanceLowerBound(const glm::dvec3& p, double cap) const;

    int levels() const { return int(levels_.size()); }
    // Blocks per axis of level l, and block (i, j)'s bounds (for tests and statistics).
    int blocksX(int l) const { return levels_[std::size_t(l)].nx; }
    int blocksY(int l) const { return levels_[std::size_t(l)].ny; }
    Bounds block(int l, int i, int j) const;
    // The xy footprint of block (i, j) of level l (border blocks reach to +-infinity).
    void footprint(int l, int i, int j, double& x0, double& x1, double& y0, double& y1) const;
    std::size_t bytes() const;

private:
    struct Level {
        int nx = 0, ny = 0;  // blocks; j counts from the south (j = 0: the southernmost patches)
        std::vector<float> lo, hi, slope2;
    };
    double boxDistance2(int l, int i, int j, const glm::dvec3& p) const;

    std::vector<Level> levels_;
    double ox_ = 0.0, oy_ = 0.0, oz_ = 0.0, cx_ = 1.0, cy_ = 1.0;  // heights are stored without oz_ (exact floats)
    int px_ = 0, py_ = 0;  // patches per axis (nx - 1, ny - 1)
};

}  // namespace vantage
