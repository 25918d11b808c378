// The terrain worker's drag level (app/gui/terrain_jobs.h, issue 13), GL-free: a raster over the
// load's cell budget gets its level-k copy (k the smallest power of two that fits), a coarse frame
// is the viewshed of that copy for the observer restated on it (engine/heightfield_lod.h), its
// lines are in the full raster's coordinates, a full frame after it is the full raster's viewshed,
// a raster within the budget has no level, and a load reports its stages.
#include "app/gui/terrain_jobs.h"

#include "engine/error.h"

#include <doctest/doctest.h>

#include <cmath>
#include <future>
#include <random>
#include <thread>

using namespace vantage;
using namespace vantage::gui;
using namespace std::chrono_literals;

namespace {

// Hills and a ridge on 96 x 64 cells of 10 m, a few nodata cells.
Dem hillsDem() {
    Dem d;
    Heightfield& f = d.field;
    f.nx = 96;
    f.ny = 64;
    f.cellX = f.cellY = 10.0;
    f.z.resize(f.count());
    for (int r = 0; r < f.ny; ++r)
        for (int c = 0; c < f.nx; ++c)
            f.z[f.index(c, r)] = float(40.0 * std::sin(c * 0.13) * std::cos(r * 0.17) + (c == 50 ? 60.0 : 0.0));
    for (int c = 70; c < 74; ++c) f.z[f.index(c, 10)] = std::numeric_limits<float>::quiet_NaN();
    return d;
}

TerrainWorker::Outcome load(TerrainWorker& w, std::size_t budget, glm::ivec2 cell,
                            std::shared_ptr<TerrainLoadProgress> progress = {}) {
    TerrainJob job;
    job.load = hillsDem;
    job.source = "hills";
    job.observerCell = cell;
    job.dragCellBudget = budget;
    job.progress = std::move(progress);
    auto o = w.wait(kTerrainLoad, w.post(kTerrainLoad, std::move(job)), 60s);
    REQUIRE(o);
    REQUIRE(o->result);
    return *o;
}

TerrainWorker::Outcome frame(TerrainWorker& w, std::shared_ptr<const TerrainModel> m, glm::ivec2 cell, bool coarse,
                             bool contours = false) {
    TerrainJob job;
    job.model = std::move(m);
    job.cell = cell;
    job.coarse = coarse;
    job.contours = contours;
    auto o = w.wait(kTerrainFrame, w.post(kTerrainFrame, std::move(job)), 60s);
    REQUIRE(o);
    return *o;
}

}  // namespace

TEST_CASE("terrain worker: coarse frames on the drag level, full frames on the raster") {
    auto worker = makeTerrainWorker();
    // 96 x 64 = 6144 cells; a budget of 500: k = 4 (24 x 16 = 384 cells; k = 2 would be 1536).
    const auto first = load(*worker, 500, {20, 30});
    const auto model = first.result->model;
    REQUIRE(model->dragFactor == 4);
    CHECK(model->dragField.nx == 24);
    CHECK(model->dragField.ny == 16);
    CHECK(model->dragField.cellX == 40.0);
    CHECK(model->dragValidCells == 384);  // no block is all nodata
    CHECK(first.result->frame.factor == 1);  // the first viewshed is the full one

    for (glm::ivec2 cell : {glm::ivec2(20, 30), glm::ivec2(90, 3), glm::ivec2(51, 40)}) {
        const auto c = frame(*worker, model, cell, true);
        REQUIRE(c.result);
        const TerrainFrame& f = c.result->frame;
        CHECK(f.factor == 4);
        CHECK(f.cell == cell);  // the full raster's observer cell, as the UI asked
        CHECK(f.viewshed.nx == 24);
        CHECK(f.viewshed.ny == 16);
        const LodRequest q = lodRequest(model->dem.field, model->dragField, 4, cell, ViewshedOptions{});
        const Viewshed ref = computeViewshed(model->dragField, q.cell, q.options);
        CHECK(f.viewshed.state == ref.state);
        CHECK(f.viewshed.visibleCount == ref.visibleCount);

        const auto full = frame(*worker, model, cell, false);
        REQUIRE(full.result);
        CHECK(full.result->frame.factor == 1);
        CHECK(full.result->frame.viewshed.state == computeViewshed(model->dem.field, cell, ViewshedOptions{}).state);
    }

    // Lines of a coarse frame are in the full raster's coordinates (inside it, not the coarse one).
    const auto lined = frame(*worker, model, {20, 30}, true, true);
    REQUIRE(lined.result);
    REQUIRE(lined.result->frame.haveLines);
    double maxX = 0.0, maxY = 0.0;
    for (const TerrainLine& l : lined.result->frame.lines)
        for (const glm::dvec3& p : l.points) {
            CHECK(p.x >= -0.5);
            CHECK(p.y >= -0.5);
            maxX = std::max(maxX, p.x);
            maxY = std::max(maxY, p.y);
        }
    CHECK(maxX <= 96.0);
    CHECK(maxY <= 64.0);
    if (!lined.result->frame.lines.empty()) CHECK(maxX > 24.0);  // not left in coarse units

    // A coarse request on an observer outside the raster fails like a full one.
    const auto out = frame(*worker, model, {96, 0}, true);
    CHECK_FALSE(out.result);
    CHECK(out.error.find("outside the raster") != std::string::npos);
}

TEST_CASE("terrain worker: a raster within the budget has no drag level, coarse requests solve it in full") {
    auto worker = makeTerrainWorker();
    const auto first = load(*worker, 6144, {20, 30});
    const auto model = first.result->model;
    CHECK(model->dragFactor == 1);
    CHECK(model->dragField.count() == 0);
    const auto c = frame(*worker, model, {40, 40}, true);
    REQUIRE(c.result);
    CHECK(c.result->frame.factor == 1);
    CHECK(c.result->frame.viewshed.state == computeViewshed(model->dem.field, {40, 40}, ViewshedOptions{}).state);
}

TEST_CASE("terrain worker: a load reports its stages in order, then done") {
    auto worker = makeTerrainWorker();
    auto progress = std::make_shared<TerrainLoadProgress>();
    std::promise<void> go;
    std::shared_future<void> started = go.get_future().share();
    TerrainJob job;
    job.load = [started] {
        started.wait();  // held in the reading stage until the test has looked
        return hillsDem();
    };
    job.source = "hills";
    job.dragCellBudget = 500;
    job.progress = progress;
    const auto id = worker->post(kTerrainLoad, std::move(job));
    std::this_thread::sleep_for(20ms);
    CHECK(progress->stage.load() == TerrainLoadProgress::Reading);
    CHECK(std::string(terrainLoadStageName(progress->stage.load())) == "reading the raster");
    go.set_value();
    auto o = worker->wait(kTerrainLoad, id, 60s);
    REQUIRE(o);
    REQUIRE(o->result);
    CHECK(progress->stage.load() == TerrainLoadProgress::Done);
    const TerrainModel& m = *o->result->model;
    CHECK(m.readMs >= 0.0);
    CHECK(m.buildMs >= m.readMs);
    // The stages' shares increase to 1.
    for (int s = TerrainLoadProgress::Reading; s < TerrainLoadProgress::Done; ++s)
        CHECK(terrainLoadStageStart(s) < terrainLoadStageStart(s + 1));
    CHECK(terrainLoadStageStart(TerrainLoadProgress::Reading) == 0.0);
    CHECK(terrainLoadStageStart(TerrainLoadProgress::Done) == 1.0);
}

TEST_CASE("centralValidCell: the nearest valid cell to the centre, first in row-major order on ties (brute force)") {
    // (It searches rows outward from the centre; a big raster's load no longer scans every cell.)
    std::mt19937 rng(11);
    for (int trial = 0; trial < 60; ++trial) {
        Heightfield f;
        f.nx = 1 + int(rng() % 17);
        f.ny = 1 + int(rng() % 13);
        f.z.assign(f.count(), 1.0f);
        const double holes = double(rng() % 100) / 100.0;
        for (float& z : f.z)
            if (double(rng() % 1000) / 1000.0 < holes) z = std::numeric_limits<float>::quiet_NaN();
        const double cx = 0.5 * (f.nx - 1), cy = 0.5 * (f.ny - 1);
        double best = -1.0;
        glm::ivec2 want(-1);
        for (int r = 0; r < f.ny; ++r)
            for (int c = 0; c < f.nx; ++c) {
                if (!f.valid(c, r)) continue;
                const double d = (c - cx) * (c - cx) + (r - cy) * (r - cy);
                if (best < 0.0 || d < best) best = d, want = {c, r};
            }
        if (best < 0.0) CHECK_THROWS_AS(centralValidCell(f), InputError);
        else CHECK(centralValidCell(f) == want);
    }
}
