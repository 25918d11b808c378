#include "app/gui/scene_jobs.h"

namespace vantage::gui {

namespace {

// Worker-thread state: the pipeline (its solver buffers persist between frames) and the model
// of the last successful load.
struct SceneJobs {
    FramePipeline pipeline;
    std::shared_ptr<const SceneModel> current;

    bool run(int lane, SceneJob& job, SceneJobResult& out) {
        if (lane == kSceneLoad) {
            auto model = std::make_shared<const SceneModel>(buildSceneModel(*job.scene));
            pipeline.run(*model, model->scene.observer, job.request, out.frame);
            out.model = model;
            current = model;
            return true;
        }
        if (!job.model || job.model != current) return false;  // made for a model since replaced
        pipeline.run(*job.model, job.observer, job.request, out.frame);
        out.model = job.model;
        return true;
    }
};

}  // namespace

std::unique_ptr<SceneWorker> makeSceneWorker(std::function<void()> onDone) {
    auto state = std::make_shared<SceneJobs>();
    return std::make_unique<SceneWorker>(
        2, std::vector<int>{kSceneFrame},
        [state](int lane, SceneJob& job, SceneJobResult& out) { return state->run(lane, job, out); },
        std::move(onDone));
}

}  // namespace vantage::gui
