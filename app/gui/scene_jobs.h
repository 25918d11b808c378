// The scene mode's engine work, as job functions for its LatestWinsWorker (latest_wins_worker.h).
// GL-free, so tests run them without a window.
//
//   lane kSceneLoad   build the SceneModel of a scene (phi on the grid, occluder meshes) and solve
//                     its first frame at the scene's observer; the worker then serves frames for
//                     that model (a failed build keeps the previous one)
//   lane kSceneFrame  FramePipeline::run for an observer on the model the UI shows; dropped when
//                     a newer model has been built since
#pragma once

#include "app/gui/latest_wins_worker.h"
#include "engine/pipeline.h"

#include <glm/glm.hpp>

#include <functional>
#include <memory>

namespace vantage::gui {

inline constexpr int kSceneLoad = 0, kSceneFrame = 1;

struct SceneJob {
    std::shared_ptr<const Scene> scene;       // kSceneLoad
    std::shared_ptr<const SceneModel> model;  // kSceneFrame: the model shown
    glm::dvec3 observer{0.0};                 // kSceneFrame (a load uses the scene's)
    FrameRequest request;
};

struct SceneJobResult {
    std::shared_ptr<const SceneModel> model;  // the model `frame` was solved on
    FrameResult frame;
};

using SceneWorker = LatestWinsWorker<SceneJob, SceneJobResult>;

// The worker with the scene job functions (a FramePipeline reused between frames, frame results
// recycled). onDone: see LatestWinsWorker.
std::unique_ptr<SceneWorker> makeSceneWorker(std::function<void()> onDone = {});

}  // namespace vantage::gui
