// The terrain mode's engine work, as job functions for its LatestWinsWorker
// (latest_wins_worker.h). GL-free, so tests run them without a window.
//
//   lane kTerrainLoad   read / generate the DEM, build its display mesh (engine/terrain_mesh.h,
//                       decimated to kTerrainMeshCells cells) and compute the first viewshed
//   lane kTerrainFrame  the viewshed (engine/terrain.h) on the full raster for an observer cell
//                       and options, on the model the UI shows; dropped when a newer terrain has
//                       been loaded since. With `contours`, the horizon and terminator lines too
//                       (engine/terrain_contours.h, from the same viewshed, which
//                       TerrainContourSolver computes). One ViewshedSolver is reused (its scratch), and so are
//                       the frames the UI has let go of (their per-cell buffers): no fresh
//                       memory, no page faults, while the observer is dragged over a big raster.
#pragma once

#include "app/gui/latest_wins_worker.h"
#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "engine/terrain_contours.h"
#include "engine/terrain_mesh.h"

#include <glm/glm.hpp>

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

struct TerrainModel {
    Dem dem;
    std::string source;       // file path or "the default terrain" / "the default city"
    TerrainMesh mesh;         // metres (exaggeration 1: the shader scales z)
    glm::dvec2 range{0.0};    // valid heights
    double suggestedExaggeration = 1.0;
    std::size_t validCells = 0;
    double buildMs = 0.0;     // read + mesh
};

struct TerrainFrame {
    Viewshed viewshed;
    glm::ivec2 cell{0};
    ViewshedOptions options;
    double solveMs = 0.0;
    bool haveLines = false;          // the job asked for contours
    std::vector<TerrainLine> lines;  // horizons and terminators (raster coordinates)
    double linesMs = 0.0;            // their extraction (solveMs: the viewshed)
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
