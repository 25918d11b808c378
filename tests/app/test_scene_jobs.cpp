// Tests of app/gui/scene_jobs.h, GL-free: the scene mode's worker builds a scene and its first
// frame (psi equal to computeVisibility bit for bit), solves frames for the model shown, drops
// frames made for a model since replaced, keeps the old model when a build fails, and recycles
// frame results.
#include "app/gui/scene_jobs.h"

#include "engine/io/scene.h"

#include <doctest/doctest.h>

using namespace vantage;
using namespace vantage::gui;
using namespace std::chrono_literals;

namespace {

const char* kSphere = R"({"dimension": 3, "resolution": 33,
  "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.2}],
  "observer": [0.1, 0.5, 0.5]})";

SceneWorker::Outcome load(SceneWorker& w, const Scene& s) {
    SceneJob job;
    job.scene = std::make_shared<const Scene>(s);
    auto o = w.wait(kSceneLoad, w.post(kSceneLoad, std::move(job)), 60s);
    REQUIRE(o);
    return *o;
}

std::optional<SceneWorker::Outcome> frame(SceneWorker& w, std::shared_ptr<const SceneModel> m, glm::dvec3 obs) {
    SceneJob job;
    job.model = std::move(m);
    job.observer = obs;
    return w.wait(kSceneFrame, w.post(kSceneFrame, std::move(job)), 60s);
}

}  // namespace

TEST_CASE("scene worker: load, frames, stale frames dropped, failed load keeps the model") {
    auto worker = makeSceneWorker();
    const Scene s = parseScene(kSphere, "sphere.json");
    const SceneWorker::Outcome first = load(*worker, s);
    REQUIRE(first.result);
    const std::shared_ptr<const SceneModel> model = first.result->model;
    REQUIRE(model);
    CHECK(first.result->frame.observer == s.observer);
    CHECK(first.result->frame.psi3.values == computeVisibility(model->phi3, s.observer).values);
    CHECK(first.result->frame.shadowBoundary.triangleCount() > 0);

    const glm::dvec3 obs(0.9, 0.2, 0.6);
    auto f = frame(*worker, model, obs);
    REQUIRE(f);
    REQUIRE(f->result);
    CHECK(f->result->model == model);
    CHECK(f->result->frame.psi3.values == computeVisibility(model->phi3, obs).values);

    // An observer inside the sphere: the frame fails with the engine's message.
    auto bad = frame(*worker, model, glm::dvec3(0.5));
    REQUIRE(bad);
    CHECK_FALSE(bad->result);
    CHECK(bad->error.find("inside an occluder") != std::string::npos);

    // A scene that cannot be built (observer inside the occluder is fine here; a grid too
    // small is not): the error names the scene and the worker keeps serving the old model.
    Scene broken = s;
    broken.resolution = glm::ivec3(1);
    const SceneWorker::Outcome failed = load(*worker, broken);
    CHECK_FALSE(failed.result);
    CHECK_FALSE(failed.error.empty());
    auto still = frame(*worker, model, obs);
    REQUIRE(still);
    CHECK(still->result);

    // A new model: frames for the old one are dropped (no outcome), the new one's are served.
    Scene other = s;
    other.resolution = glm::ivec3(17);
    const SceneWorker::Outcome second = load(*worker, other);
    REQUIRE(second.result);
    CHECK_FALSE(frame(*worker, model, obs));
    auto f2 = frame(*worker, second.result->model, obs);
    REQUIRE(f2);
    CHECK(f2->result->frame.psi3.grid.n == glm::ivec3(17));
}

TEST_CASE("scene worker: frame results are recycled once the UI lets go") {
    auto worker = makeSceneWorker();
    const SceneWorker::Outcome first = load(*worker, parseScene(kSphere, "sphere.json"));
    REQUIRE(first.result);
    const auto model = first.result->model;
    auto a = frame(*worker, model, glm::dvec3(0.1, 0.4, 0.5));
    REQUIRE(a);
    const SceneJobResult* pa = a->result.get();
    const float* psiA = a->result->frame.psi3.values.data();
    a.reset();
    auto b = frame(*worker, model, glm::dvec3(0.1, 0.6, 0.5));
    REQUIRE(b);
    CHECK(b->result.get() == pa);                             // the same result object
    CHECK(b->result->frame.psi3.values.data() == psiA);       // and psi's buffer: no fresh memory
    CHECK(b->result->frame.observer == glm::dvec3(0.1, 0.6, 0.5));
}
