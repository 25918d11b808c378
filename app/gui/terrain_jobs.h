// The terrain mode's engine work, as job functions for its LatestWinsWorker
// (latest_wins_worker.h). GL-free, so tests run them without a window.
//
//   lane kTerrainLoad   read / generate the DEM, build its display mesh (engine/terrain_mesh.h,
//                       decimated to kTerrainMeshCells cells) and compute the first viewshed
//   lane kTerrainFrame  the viewshed (engine/terrain.h) on the full raster for an observer cell
//                       and options, on the model the UI shows; dropped when a newer terrain has
//                       been loaded since; with `coarse`, on the model's drag level instead
//                       (below). With `contours`, the horizon and terminator lines too
//                       (engine/terrain_contours.h, from the same viewshed, which
//                       TerrainContourSolver computes). One ViewshedSolver is reused (its scratch), and so are
//                       the frames the UI has let go of (their per-cell buffers): no fresh
//                       memory, no page faults, while the observer is dragged over a big raster.
//
// Drag level (issue 13): a raster of more than the load's dragCellBudget cells also gets, at load,
// its level-k copy (engine/heightfield_lod.h: block means, k the smallest power of two that fits
// the budget). The mode asks for coarse frames while the marker is dragged, and the solve then
// takes k^2 times fewer cells (a 76 M-cell raster at k = 8: 1.2 M cells, a few ms instead of
// 200); the frame says which level it was computed at (TerrainFrame::factor) and its viewshed has
// that level's size, which the renderer draws over the full-resolution mesh (terrain_layer.h). A
// frame's lines are always in the full raster's coordinates.
//
// A load reports its stage (TerrainLoadProgress) for the panel's progress bar.
#pragma once

#include "app/gui/latest_wins_worker.h"
#include "engine/heightfield_lod.h"
#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "engine/terrain_contours.h"
#include "engine/terrain_mesh.h"

#include <glm/glm.hpp>

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace vantage::gui {

inline constexpr int kTerrainLoad = 0, kTerrainFrame = 1;

// Display mesh budget: about 320 k triangles (plus walls): a 512 x 512 mesh (524 k triangles)
// took 170 ms a frame under llvmpipe; the tint is per full-resolution cell (textures) anyway,
// and the viewshed itself is never decimated.
inline constexpr std::size_t kTerrainMeshCells = 160000;

// Drag level budget: a drag solves on at most this many cells (the sweep takes about 3 ns a cell
// on 2 cores: 2 M cells fit a 30 ms frame with room for the rest).
inline constexpr std::size_t kDragCellBudget = std::size_t(2) << 20;

struct TerrainModel {
    Dem dem;
    std::string source;       // file path or "the default terrain" / "the default city"
    TerrainMesh mesh;         // metres (exaggeration 1: the shader scales z)
    glm::dvec2 range{0.0};    // valid heights
    double suggestedExaggeration = 1.0;
    std::size_t validCells = 0;
    // The drag level: dem.field decimated by dragFactor (heightfield_lod.h); dragFactor 1 (and
    // dragField empty) when the raster fits the budget (drags then solve the full raster).
    int dragFactor = 1;
    Heightfield dragField;
    std::size_t dragValidCells = 0;
    double buildMs = 0.0;     // read + mesh + drag level
    double readMs = 0.0, meshMs = 0.0, levelMs = 0.0;  // its parts
};

// Where a load is: written by the worker, read by the UI (the panel's progress bar).
struct TerrainLoadProgress {
    enum Stage : int { Reading = 0, BuildingMesh, BuildingLevels, FirstViewshed, Done };
    std::atomic<int> stage{Reading};
};
const char* terrainLoadStageName(int stage);  // "reading the raster", "building the mesh", ...
// The part of a load done when `stage` starts (0 .. 1; by measured shares of a big raster's
// load: reading dominates).
double terrainLoadStageStart(int stage);

struct TerrainFrame {
    Viewshed viewshed;
    glm::ivec2 cell{0};
    ViewshedOptions options;
    double solveMs = 0.0;
    bool haveLines = false;          // the job asked for contours
    std::vector<TerrainLine> lines;  // horizons and terminators (raster coordinates)
    double linesMs = 0.0;            // their extraction (solveMs: the viewshed)
    // The level the viewshed was computed at: 1 the full raster, k its level-k copy (then the
    // viewshed is ceil(nx / k) x ceil(ny / k) and `cell` is still the full raster's observer cell).
    int factor = 1;
};

struct TerrainJob {
    std::function<Dem()> load;                // kTerrainLoad (may throw InputError)
    std::string source;                       // kTerrainLoad
    std::optional<glm::ivec2> observerCell;   // kTerrainLoad: nullopt = centralValidCell
    std::shared_ptr<const TerrainModel> model;  // kTerrainFrame: the terrain shown
    glm::ivec2 cell{0};                       // kTerrainFrame
    ViewshedOptions options;
    bool contours = false;                    // also the horizon and terminator lines
    bool hiddenHorizons = false;              // ... with the hidden horizons
    double minLineCells = 0.0;                // ... without lines shorter than this (cells)
    bool coarse = false;                      // kTerrainFrame: on the model's drag level
    std::size_t dragCellBudget = kDragCellBudget;          // kTerrainLoad
    std::shared_ptr<TerrainLoadProgress> progress;         // kTerrainLoad (optional)
};

struct TerrainJobResult {
    std::shared_ptr<const TerrainModel> model;  // the terrain `frame` was computed on
    TerrainFrame frame;
};

using TerrainWorker = LatestWinsWorker<TerrainJob, TerrainJobResult>;

std::unique_ptr<TerrainWorker> makeTerrainWorker(std::function<void()> onDone = {});

// The valid cell nearest to the raster's centre (the default observer); throws InputError when
// the raster has no valid cell.
glm::ivec2 centralValidCell(const Heightfield& f);

}  // namespace vantage::gui
