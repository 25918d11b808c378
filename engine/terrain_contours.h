// Horizon and terminator lines of a heightfield (paper §3.1, Figs. 11-12: "silhouettes and
// terminators obtained from the elevation data"), in the terrain model of engine/terrain.h (R3).
//
// Along each ray from the observer the terrain's elevation angle, slope(p) = (z(p) - z_o) / |p - x_o|,
// is compared with the steepest slope S met before p (the swept quantity of the viewshed). The
// signed visibility margin
//
//     m(p) = z(p) + h_t - (z_o + S(p) |p - x_o|)        (>= 0: visible, < 0: hidden)
//
// is the terrain's analogue of psi on {phi = 0}. Its zero lines split into
//   horizons     where m goes from >= 0 to < 0 outward along the ray: the line of sight grazes
//                the terrain at a ridge and the hidden region begins behind it (the terrain
//                analogue of {hbar = 0} n {psi >= 0});
//   terminators  where m goes from < 0 to >= 0 outward: the grazing ray lands on the terrain again.
// Both are polylines in raster coordinates, sub-cell (linear along the ray / grid edge), with the
// terrain height as z. "Hidden horizons" are the local maxima of the elevation angle along the
// ray that lie in the hidden region (ridges that would cast a shadow but are themselves hidden);
// they are reported with visible = false. Terminators are on the boundary of the visible region,
// hence all visible.
//
// How (engine/terrain_contours.cpp): marching squares on the cell centres, the sign from the
// viewshed's state, the position on each grid edge from m (Viewshed::shadowAltitude, which the
// solve asks the sweep for); oriented segments (visible side on the right) chained into directed
// polylines, then cut into runs by the side the visible region lies on, seen along the ray
// (averaged over a few segments). The shadow's lateral edges, which run along the rays from the
// ends of a horizon, count as terminators (there the shadow surface cuts the terrain, as at a
// terminator); a point is never called a horizon unless a visible cell and a hidden 8-neighbour
// farther out along the ray lie within one cell of it. Squares with a nodata or out-of-range
// corner are not meshed: lines stop at such cells and at the raster's edge (closed = false).
// With ViewshedMethod::Exact, m on every corner of a square a line crosses is R3's (the max
// crossing slope walked exactly), so the lines are the exact viewshed's.
//
// Ties (exact R3 predicate): a crossing blocks only when the terrain there is strictly above the
// sight line; with float heights and integer cell offsets that comparison is made exactly.
#pragma once

#include "engine/heightfield.h"
#include "engine/terrain.h"

#include <glm/glm.hpp>

#include <memory>
#include <vector>

namespace vantage {

enum class TerrainLineKind { Horizon, Terminator };

struct TerrainLine {
    // Raster coordinates: x = column, y = row, continuous, cell (c, r)'s centre at (c, r);
    // z = terrain height there (the input's vertical frame, curvature not applied).
    std::vector<glm::dvec3> points;
    TerrainLineKind kind = TerrainLineKind::Horizon;
    bool visible = true;
    bool closed = false;  // first point repeated at the end
};

struct TerrainContourOptions {
    ViewshedOptions viewshed;     // as for computeViewshed (method, heights, distance, curvature)
    bool hiddenHorizons = false;  // also report the hidden horizons (visible = false)
    double minLengthCells = 0.0;  // drop lines shorter than this (in cells); 0 keeps all
};

struct TerrainContours {
    Viewshed viewshed;              // the viewshed the lines were taken from (shadowAltitude filled;
                                    // exact method: R3's on the corners of the squares the lines cross)
    std::vector<TerrainLine> lines;
    double viewshedMs = 0, extractMs = 0;
};

// Same checks and errors as computeViewshed; InputError with field "minLengthCells" when negative
// or not finite.
void checkOptions(const TerrainContourOptions& options);

// The one-off call; the solver below reuses the viewshed's and the extraction's buffers.
TerrainContours computeTerrainContours(const Heightfield& dem, glm::ivec2 observerCell,
                                       const TerrainContourOptions& options);

class TerrainContourSolver {
public:
    TerrainContourSolver();
    ~TerrainContourSolver();
    TerrainContourSolver(TerrainContourSolver&&) noexcept;
    TerrainContourSolver& operator=(TerrainContourSolver&&) noexcept;
    void solve(const Heightfield& dem, glm::ivec2 observerCell, const TerrainContourOptions& options,
               TerrainContours& out);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace vantage
