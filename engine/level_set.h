// The level set phi of the occluders: phi < 0 inside an occluder, > 0 outside, |grad phi| = 1
// (a signed distance function). Primitives have exact signed distances; a union of occluders is
// the min of their distances (exact outside the union, a lower bound of depth inside).
// Heightfields (terrain, 3D only) are the region below a surface z = H(x, y); their phi is a
// signed distance to first order (see HeightfieldOccluder and sampleLevelSet).
#pragma once

#include "engine/grid.h"
#include "engine/grouping.h"
#include "engine/heightfield.h"
#include "engine/mesh_occluder.h"

#include <array>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace vantage {

// Circle (2D) or sphere (3D).
template <int D>
struct Ball {
    typename Grid<D>::Vec center{0.0};
    double radius = 0.0;
};

// Axis-aligned box (rectangle in 2D).
template <int D>
struct Box {
    typename Grid<D>::Vec min{0.0};
    typename Grid<D>::Vec max{0.0};
};

template <int D>
using Primitive = std::variant<Ball<D>, Box<D>>;

// Exact signed distance of one primitive.
template <int D>
double signedDistance(const Ball<D>& b, const typename Grid<D>::Vec& p) {
    return glm::length(p - b.center) - b.radius;
}
template <int D>
double signedDistance(const Box<D>& b, const typename Grid<D>::Vec& p) {
    // Inigo Quilez's box distance: outside part + inside part.
    using Vec = typename Grid<D>::Vec;
    Vec c = 0.5 * (b.min + b.max), e = 0.5 * (b.max - b.min);
    Vec q = glm::abs(p - c) - e;
    double inside = q[0];
    for (int a = 1; a < D; ++a) inside = std::max(inside, q[a]);
    return glm::length(glm::max(q, Vec(0.0))) + std::min(inside, 0.0);
}
template <int D>
double signedDistance(const Primitive<D>& prim, const typename Grid<D>::Vec& p) {
    return std::visit([&](const auto& s) { return signedDistance<D>(s, p); }, prim);
}

// Exact minimum of one primitive's signed distance over the segment [a, b]: closed form for a
// ball, golden-section search on a box's (convex along a line) distance. The per-primitive part of
// Occluders::minOnSegment (engine/emergence.cpp takes the min over all primitives but one).
template <int D>
double primitiveMinOnSegment(const Primitive<D>& prim, const typename Grid<D>::Vec& a,
                             const typename Grid<D>::Vec& b);

// A terrain occluder (3D): everything below the surface z = H(x, y) of a heightfield.
//
// Surface model: the one of engine/terrain.h (heights at cell centres, linear along the grid
// lines joining centres), extended inside each cell of centres by bilinear interpolation. Cell
// (col, row) has its centre at
//
//     x = origin.x + col * cellX,   y = origin.y + (ny - 1 - row) * cellY,   z = origin.z + z(col, row)
//
// (row 0 is the north edge of the raster, so y grows northward and the scene is not mirrored;
// `origin` is the centre of the south-west cell). Outside the rectangle of cell centres the
// surface continues with the height of the nearest edge point (clamped), so it has no cliff at
// the raster border. Nodata (NaN) cells never block: a cell of centres with a nodata corner has
// no terrain (H = -infinity) except on its edges joining two valid centres (where the R3 model
// has terrain too).
struct HeightfieldOccluder {
    std::shared_ptr<const Heightfield> field;  // at least 2 x 2 cells; cellX/cellY in scene units
    glm::dvec3 origin{0.0};

    // Where it came from, for sceneToJson (engine/io/scene.h); `file` empty: built in code.
    struct Source {
        std::string file;                   // absolute path of the raster
        double verticalScale = 1.0;         // heights multiplied by this
        double cellSize = 0.0;              // > 0: cell size override; 0: the raster's own
        std::array<int, 4> crop{0, 0, 0, 0};  // col0, row0, ncols, nrows in file cells; ncols 0: none
        int stride = 1;                     // every stride-th cell of the crop
    } source;

    int nx() const { return field->nx; }
    int ny() const { return field->ny; }
    // Scene position of the centre of cell (col, row) (z = that cell's height, NaN on nodata).
    glm::dvec3 cellCentre(int col, int row) const;
    // The rectangle of cell centres (xy) and the range of valid heights (z), in scene units.
    glm::dvec3 boundsMin() const;
    glm::dvec3 boundsMax() const;

    // H(x, y): bilinear between cell centres, clamped outside; -infinity where there is no terrain.
    double height(double x, double y) const;
    // phi(p) = (z - H) / sqrt(1 + |grad H|^2): the vertical gap normalised by the local slope,
    // the signed distance to first order near the surface (exact for a plane), exact in sign.
    // +infinity where there is no terrain.
    double phi(const glm::dvec3& p) const;
    // Exact minimum over the segment [a, b] of the vertical gap z - H(x, y) of the bilinear surface
    // (between consecutive crossings of the lines of cell centres the gap is a quadratic in the
    // segment parameter: its minimum is taken at the crossings, the end points or its vertex).
    // Its sign is exact (< 0 iff the segment dips below the surface); its magnitude is the
    // smallest vertical clearance, not a distance (|vertical gap| >= distance to the surface).
    double minGapOnSegment(const glm::dvec3& a, const glm::dvec3& b) const;
};

// A set of occluders: phi = min over primitives, heightfields and meshes (union). An empty set has
// phi = +infinity. Heightfields and meshes exist in 3D only (sampleLevelSet<2> rejects them).
// Occluder j of count() is primitives[j], then the heightfields, then the meshes.
template <int D>
struct Occluders {
    std::vector<Primitive<D>> primitives;
    std::vector<HeightfieldOccluder> heightfields = {};  // 3D only
    std::vector<MeshOccluder> meshes = {};               // 3D only (engine/mesh_occluder.h)
    GroupingOptions grouping = {};  // §2.5: applied to the sampled phi only (sampleLevelSet, engine/grouping.h)

    std::size_t count() const { return primitives.size() + heightfields.size() + meshes.size(); }

    // Primitives: exact signed distance; heightfields: HeightfieldOccluder::phi; meshes:
    // MeshOccluder::phi (exact distance, sign by the winding number).
    double phi(const typename Grid<D>::Vec& p) const;
    // Min over the segment [a, b]. Primitives: exact min of phi (each primitive's distance is
    // convex along a line, so the min of each is found to ~1e-12 by golden-section search; closed
    // form for balls). Heightfields: HeightfieldOccluder::minGapOnSegment, the min vertical gap,
    // whose sign (not magnitude) agrees with the min of phi. Meshes: MeshOccluder::minOnSegment
    // (exact when positive). The sign of the result is exact.
    double minOnSegment(const typename Grid<D>::Vec& a, const typename Grid<D>::Vec& b) const;
};

// phi sampled at the nodes of a grid. Primitives are sampled exactly. Each heightfield is
// initialised with HeightfieldOccluder::phi (the slope-normalised vertical gap) and then
// redistanced by fast sweeping (engine/redistance.h), so that the heightfield part is the signed
// distance to the grid's (trilinear) picture of the surface to first order, |grad phi| = 1;
// meshes by meshLevelSet (engine/mesh_occluder.h: exact distance in a band, fast sweeping beyond,
// winding-number sign; InputError for a mesh that encloses nothing; 3D only, like heightfields);
// the union is the min of the parts; then grouped by scale when occ.grouping is on
// (groupByScale). Throws std::invalid_argument for a heightfield in 2D.
template <int D>
Field<D> sampleLevelSet(const Grid<D>& grid, const Occluders<D>& occ);

}  // namespace vantage
