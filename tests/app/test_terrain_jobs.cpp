// Tests of app/gui/terrain_jobs.h, GL-free: the terrain mode's worker loads a DEM with its
// display mesh and first viewshed (equal to computeViewshed), solves frames for the terrain
// shown, drops frames made for a terrain since replaced, reports load errors (all nodata), and
// reuses the viewshed buffers of frames nobody holds.
#include "app/gui/terrain_jobs.h"

#include "engine/error.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

using namespace vantage;
using namespace vantage::gui;
using namespace std::chrono_literals;

namespace {

// A ridge across the middle of a 40 x 30 raster of 10 m cells.
Dem ridgeDem() {
    Dem d;
    Heightfield& f = d.field;
    f.nx = 40;
    f.ny = 30;
    f.cellX = f.cellY = 10.0;
    f.z.resize(f.count());
    for (int r = 0; r < f.ny; ++r)
        for (int c = 0; c < f.nx; ++c) f.z[f.index(c, r)] = c == 20 ? 50.0f : float(0.1 * r);
    return d;
}

TerrainWorker::Outcome load(TerrainWorker& w, std::function<Dem()> fn, std::optional<glm::ivec2> cell = {}) {
    TerrainJob job;
    job.load = std::move(fn);
    job.source = "ridge";
    job.observerCell = cell;
    auto o = w.wait(kTerrainLoad, w.post(kTerrainLoad, std::move(job)), 60s);
    REQUIRE(o);
    return *o;
}

std::optional<TerrainWorker::Outcome> frame(TerrainWorker& w, std::shared_ptr<const TerrainModel> m, glm::ivec2 cell) {
    TerrainJob job;
    job.model = std::move(m);
    job.cell = cell;
    return w.wait(kTerrainFrame, w.post(kTerrainFrame, std::move(job)), 60s);
}

}  // namespace

TEST_CASE("centralValidCell: the valid cell nearest the centre, InputError when there is none") {
    Dem d = ridgeDem();
    CHECK(centralValidCell(d.field) == glm::ivec2(19, 14));  // ties: the first in row-major order
    d.field.z[d.field.index(19, 14)] = std::numeric_limits<float>::quiet_NaN();
    const glm::ivec2 c = centralValidCell(d.field);
    CHECK(c != glm::ivec2(19, 14));
    CHECK(std::abs(c.x - 19.5) + std::abs(c.y - 14.5) <= 2.0);
    for (float& z : d.field.z) z = std::numeric_limits<float>::quiet_NaN();
    CHECK_THROWS_AS(centralValidCell(d.field), InputError);
}

TEST_CASE("terrain worker: load, frames, stale frames dropped, load errors, recycled buffers") {
    auto worker = makeTerrainWorker();
    const TerrainWorker::Outcome first = load(*worker, ridgeDem, glm::ivec2(5, 15));
    REQUIRE(first.result);
    const auto model = first.result->model;
    REQUIRE(model);
    CHECK(model->validCells == 1200);
    CHECK(model->range.y == doctest::Approx(50.0));
    CHECK(model->mesh.mesh.triangleCount() > 0);
    const Viewshed ref = computeViewshed(model->dem.field, {5, 15}, ViewshedOptions{});
    CHECK(first.result->frame.cell == glm::ivec2(5, 15));
    CHECK(first.result->frame.viewshed.state == ref.state);
    CHECK(first.result->frame.viewshed.visibleCount < 1200);  // the ridge hides the far side

    // Frames for the terrain shown, equal to the one-off call.
    auto f = frame(*worker, model, {35, 3});
    REQUIRE(f);
    REQUIRE(f->result);
    CHECK(f->result->frame.viewshed.state == computeViewshed(model->dem.field, {35, 3}, ViewshedOptions{}).state);
    const std::uint8_t* stateBuffer = reinterpret_cast<const std::uint8_t*>(f->result->frame.viewshed.state.data());
    f.reset();
    auto g = frame(*worker, model, {30, 20});
    REQUIRE(g);
    CHECK(reinterpret_cast<const std::uint8_t*>(g->result->frame.viewshed.state.data()) == stateBuffer);  // reused

    // An observer cell outside the raster: the frame fails, naming the observer.
    auto out = frame(*worker, model, {40, 0});
    REQUIRE(out);
    CHECK_FALSE(out->result);
    CHECK(out->error.find("outside the raster") != std::string::npos);

    // A load that fails (all nodata) keeps the terrain; a new terrain makes old frames stale.
    const TerrainWorker::Outcome failed = load(*worker, [] {
        Dem d = ridgeDem();
        for (float& z : d.field.z) z = std::numeric_limits<float>::quiet_NaN();
        return d;
    });
    CHECK_FALSE(failed.result);
    CHECK(failed.error.find("no valid cell") != std::string::npos);
    REQUIRE(frame(*worker, model, {5, 5}));
    const TerrainWorker::Outcome second = load(*worker, ridgeDem);
    REQUIRE(second.result);
    CHECK(second.result->frame.cell == glm::ivec2(19, 14));  // the central cell by default
    CHECK_FALSE(frame(*worker, model, {5, 5}));               // made for the old terrain: dropped
    CHECK(frame(*worker, second.result->model, {5, 5}));
}
