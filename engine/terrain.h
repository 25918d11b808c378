// Viewsheds on heightfields (terrain DEMs, city surface models).
//
// For a heightfield the visibility of a column above a cell is monotone in height, so the zero set
// of psi (§2.1) is the graph of a function: the lowest visible altitude. Along each ray from the
// observer, the quantity swept is the steepest sight-line slope met so far,
//
//     S(x) = max( S(x'), slope(x') ),   slope(p) = (z(p) - z_o) / |p - x_o|,
//
// which is eq. (2.3) with max in place of min (psi = -(slope) up to a positive factor): x' is the
// upwind point where the ray from x back to the observer crosses the previous grid line, S(x') is
// interpolated linearly between the two cells on that line (App. A.1), z(x') is the terrain there.
// A target at x is visible iff its own slope (z(x) + h_t - z_o)/|x - x_o| >= S(x).
//
// Reference model (R3, the one `exact` agrees with): heights at cell centres, linear along the
// grid lines joining centres; a target (cell centre at ground + target height) is hidden iff the
// terrain at some crossing of a grid line strictly between observer and target rises strictly
// above the sight line; nodata cells never block and are never targets. Earth curvature lowers
// every height by cc d^2 / D_earth (d the horizontal distance to the observer, D_earth =
// 12741994 m, as gdal_viewshed).
#pragma once

#include "engine/heightfield.h"
#include "engine/scratch_buffer.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

namespace vantage {

enum class ViewshedMethod { Sweep, Exact };
std::string_view viewshedMethodName(ViewshedMethod m);
ViewshedMethod parseViewshedMethod(std::string_view s);  // "sweep" | "exact"; InputError otherwise

// The default line count (ViewshedOptions::sweepLines) for a sweep that computes the lowest
// visible altitude (altitude) or the states alone:
//  - states alone: 2, the most lines within issue 12's bar of 1.5 x the one-line sweep's compute
//    (bench_viewshed N48W125, 2 threads: 2 lines 1.32-1.41x, 3 lines 1.45-1.71x, 4 lines
//    1.59-1.76x on the quieter runs, up to 1.56x for 2 lines on a loaded machine; one thread:
//    1.35-1.37x, 1.45-1.46x, 1.65-1.66x; docs/viewshed.md, "Line count");
//  - with the altitude: 4, the fewest lines whose altitude has a lower mean error than
//    gdal_viewshed's DEM mode on all 15 bench cases (with 2 lines it is worse on N42E001 oz 2,
//    191.8 m against 141.1, and N48W125 oz 2, 64.0 against 60.6: bench_viewshed --heights).
constexpr int defaultSweepLines(bool altitude) { return altitude ? 4 : 2; }

struct ViewshedOptions {
    double observerHeight = 2.0;            // above the ground at the observer's cell (gdal -oz)
    double targetHeight = 0.0;              // above the ground at each target (gdal -tz)
    double maxDistance = 0.0;               // metres; 0 = unlimited (gdal -md)
    double curvatureCoefficient = 0.85714;  // gdal -cc; 0 disables curvature
    ViewshedMethod method = ViewshedMethod::Sweep;
    int threads = 0;                        // 0: hardware concurrency; results identical for any count
    // Sweep: grid lines crossed exactly (R3) before the swept slope is interpolated (eq. 2.3 taken
    // that many lines at a time; 1 = the classic one-line sweep). More lines, fewer wrong cells
    // (over the 15 cases of bench_viewshed: 16393 wrong with 1, 10574 with 2, 7706 with 4, 6136
    // with 6) at a cost that grows with it. 1 .. 64; ignored by the exact method. The default
    // follows what is computed (defaultSweepLines): 4 here, where the lowest visible altitude is
    // (lowestVisible's default), 2 for the states alone (`viewshed --mode visibility`).
    int sweepLines = defaultSweepLines(true);
    bool lowestVisible = true;              // also compute Viewshed::lowestVisible (visibility alone
                                            // touches 1 byte a cell of fresh memory instead of 5)
    bool shadowAltitude = false;            // also compute Viewshed::shadowAltitude (4 more bytes a
                                            // cell; engine/terrain_contours.h needs it)
    // Exact method with lowestVisible: the altitude equal to R3's on every valid cell (every cell
    // whose ground is not clearly above the swept slope bracket is walked in R3: nearly every
    // hidden cell; long rays by a branch and bound over a pyramid of crossing-slope bounds,
    // engine/terrain_exact_pyramid.h: 212x the sweep's time summed over bench_viewshed's 15
    // cases, docs/viewshed.md "Heights"). Off: the altitude is
    // R3's on the re-checked cells (those whose verdict the bracket leaves open) and the sweep's
    // elsewhere, at the exact verdicts' cost. `viewshed --mode height|ground|psi --method exact`
    // turns it on; the viewer and the terrain contours leave it off.
    bool exactHeights = false;
};

// Per cell.
enum class CellState : std::uint8_t { Invisible = 0, Visible = 1, OutOfRange = 2, NoData = 3 };

struct Viewshed {
    int nx = 0, ny = 0;
    SweepVector<CellState> state;  // (vectors that skip the zero fill: the sweep writes every cell)
    // Lowest visible altitude above each cell (the shadow surface: gdal's DEM mode), in the same
    // vertical frame as the input heights (curvature added back). NaN for nodata/out of range.
    // Empty when ViewshedOptions::lowestVisible is false. Sweep: from the swept slope. Exact:
    // R3's on every valid cell (to float32 rounding): every cell not clearly visible at the
    // ground by the sweep's bracket is re-walked through all its crossings (costly: most hidden
    // cells are walked; docs/viewshed.md, "Heights"), the others are the ground itself.
    SweepVector<float> lowestVisible;
    // The sight line's altitude above each cell, un-clamped: z_o + S d + c(d) (S the steepest slope
    // met before the cell, the swept quantity; c the curvature drop, added back: the input's
    // vertical frame), so that z + h_t - shadowAltitude is the signed visibility margin (>= 0
    // visible; its sign is the state's up to rounding, the state decides). -inf where no grid line
    // lies between the cell and the observer, NaN for nodata/out of range. Empty unless
    // ViewshedOptions::shadowAltitude. Exact: from R3 on the re-checked cells when lowestVisible is
    // computed too (that walk is made anyway), else the sweep's (its sign may then disagree with
    // the re-checked state; engine/terrain_contours.h walks the cells next to its lines itself).
    SweepVector<float> shadowAltitude;
    std::size_t visibleCount = 0;
    std::size_t exactChecks = 0;  // Exact method: cells re-checked against R3 by line of sight
    double recheckMs = 0.0;       // Exact method: wall-clock ms of the re-check (the rest of the solve is the sweep)
    glm::ivec2 observerCell{0};
    double observerAltitude = 0.0;  // ground + observer height
};

// The checks every solve makes first, public so that a caller (the command line, the viewer) can
// refuse input before any work, and name it in its own terms from InputError::field:
//   checkOptions: heights, distance and curvature finite (negative heights are allowed: a target
//     below ground), maxDistance >= 0, sweepLines 1 .. 64, threads >= 0. InputError::field is the
//     member's name ("observerHeight", "targetHeight", "maxDistance", "curvatureCoefficient",
//     "sweepLines", "threads"); reason e.g. "expected a finite number, got nan"; what() is
//     "<member in words>: <reason>" ("observer height: expected a finite number, got nan").
//   checkObserverCell: InputError with field "observer" when the cell is outside the raster
//     ("observer cell (10, 2) is outside the raster (10 x 5 cells: columns 0 .. 9, rows 0 .. 4)")
//     or on nodata ("observer cell (3, 3) is nodata; the observer must stand on a valid cell").
void checkOptions(const ViewshedOptions& opt);
void checkObserverCell(const Heightfield& dem, glm::ivec2 observerCell);
// The same checks given the raster's size and the ground at the cell (NaN: nodata; not read when
// the cell is outside), for callers without the whole raster (engine/terrain_stream.h).
void checkObserverCell(int nx, int ny, glm::ivec2 observerCell, float ground);

// Throws InputError when the observer cell or the options fail the checks above, or the DEM is
// empty or has no positive cell size (field "dem").
// The one-off call; ViewshedSolver below is the same for repeated solves.
Viewshed computeViewshed(const Heightfield& dem, glm::ivec2 observerCell, const ViewshedOptions& opt);

// Repeated solves (the viewer while the observer is dragged, cumulative viewsheds): keeps its
// scratch (per-quadrant row rings, tables, progress counters) and writes into a caller's
// Viewshed, whose buffers are reused when the raster size is unchanged. Same results as
// computeViewshed. Not thread-safe: one solve at a time per solver.
class ViewshedSolver {
public:
    ViewshedSolver();
    ~ViewshedSolver();
    ViewshedSolver(ViewshedSolver&&) noexcept;
    ViewshedSolver& operator=(ViewshedSolver&&) noexcept;
    // Throws like computeViewshed; `out` is then unspecified but valid.
    void solve(const Heightfield& dem, glm::ivec2 observerCell, const ViewshedOptions& opt, Viewshed& out);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Brute-force R3 line of sight for one target cell: true if visible. Cost O(distance in cells).
// Ties (a crossing exactly on the sight line) are decided exactly: only terrain strictly above
// the sight line blocks (engine/terrain_exact.cpp).
bool lineOfSightR3(const Heightfield& dem, glm::ivec2 observerCell, double observerAltitude,
                   glm::ivec2 target, double targetHeight, double curvatureCoefficient);

// Cumulative viewshed: per cell, how many observers see it (cells out of every range or nodata: 0).
struct ObserverSpec {
    glm::ivec2 cell;
    double height;
};
std::vector<std::uint32_t> cumulativeViewshed(const Heightfield& dem,
                                              const std::vector<ObserverSpec>& observers,
                                              const ViewshedOptions& opt);

}  // namespace vantage
