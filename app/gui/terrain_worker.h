// Terrain mode's engine thread (the twin of EngineWorker for heightfields): the UI never waits
// for a DEM read or a viewshed. Two single-slot job kinds, the latest request wins:
//   load   read / generate the DEM, build its display mesh (engine/terrain_mesh.h, decimated to
//          kTerrainMeshCells cells) and compute the first viewshed; on failure the current
//          terrain stays and the error is reported;
//   frame  computeViewshed (engine/terrain.h) on the full raster for an observer cell and
//          options; made for one loaded terrain, dropped if another one has been loaded since.
#pragma once

#include "engine/io/raster_io.h"
#include "engine/terrain.h"
#include "engine/terrain_mesh.h"

#include <glm/glm.hpp>

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace vantage::gui {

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
};

struct TerrainLoadOutcome {
    std::uint64_t id = 0;
    std::shared_ptr<const TerrainModel> model;  // null on failure
    std::shared_ptr<const TerrainFrame> first;
    std::string error;
};

struct TerrainFrameOutcome {
    std::uint64_t id = 0, modelId = 0;
    std::shared_ptr<const TerrainFrame> frame;  // null on failure
    std::string error;
};

// The valid cell nearest to the raster's centre (the default observer); throws InputError when
// the raster has no valid cell.
glm::ivec2 centralValidCell(const Heightfield& f);

class TerrainWorker {
public:
    explicit TerrainWorker(std::function<void()> onDone = {});
    ~TerrainWorker();
    TerrainWorker(const TerrainWorker&) = delete;
    TerrainWorker& operator=(const TerrainWorker&) = delete;

    // `load` runs on the worker (may throw InputError); observer: nullopt = centralValidCell.
    std::uint64_t requestLoad(std::function<Dem()> load, std::string source, std::optional<glm::ivec2> observer,
                              const ViewshedOptions& options);
    std::uint64_t requestFrame(std::uint64_t modelId, glm::ivec2 cell, const ViewshedOptions& options);

    std::optional<TerrainLoadOutcome> takeLoad();
    std::optional<TerrainFrameOutcome> takeFrame();
    std::optional<TerrainLoadOutcome> waitLoad(std::uint64_t id, std::chrono::milliseconds timeout);
    std::optional<TerrainFrameOutcome> waitFrame(std::uint64_t id, std::chrono::milliseconds timeout);
    bool busy(double* elapsedMs = nullptr) const;
    std::uint64_t latestFrameDone() const;

private:
    struct LoadJob {
        std::uint64_t id;
        std::function<Dem()> load;
        std::string source;
        std::optional<glm::ivec2> observer;
        ViewshedOptions options;
    };
    struct FrameJob {
        std::uint64_t id, modelId;
        glm::ivec2 cell;
        ViewshedOptions options;
    };
    void loop();
    std::shared_ptr<TerrainFrame> solve(const TerrainModel& m, glm::ivec2 cell, const ViewshedOptions& o);

    mutable std::mutex mutex_;
    std::condition_variable work_, done_;
    std::optional<LoadJob> pendingLoad_;
    std::optional<FrameJob> pendingFrame_;
    std::optional<TerrainLoadOutcome> loadDone_;
    std::optional<TerrainFrameOutcome> frameDone_;
    std::uint64_t nextId_ = 1, latestFrameDone_ = 0;
    bool stop_ = false, busy_ = false;
    std::chrono::steady_clock::time_point jobStart_{};
    std::function<void()> onDone_;
    std::shared_ptr<const TerrainModel> model_;  // worker thread only
    std::uint64_t modelId_ = 0;
    ViewshedSolver solver_;                                // worker thread only
    std::array<std::shared_ptr<TerrainFrame>, 3> recent_;  // worker thread only: frames to recycle
    std::size_t recentNext_ = 0;
    std::thread thread_;
};

}  // namespace vantage::gui
