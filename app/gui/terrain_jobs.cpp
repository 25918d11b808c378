#include "app/gui/terrain_jobs.h"

#include "engine/error.h"
#include "engine/timing.h"

#include <cmath>

namespace vantage::gui {

glm::ivec2 centralValidCell(const Heightfield& f) {
    const double cx = 0.5 * (f.nx - 1), cy = 0.5 * (f.ny - 1);
    double best = -1.0;
    glm::ivec2 cell(-1);
    for (int r = 0; r < f.ny; ++r)
        for (int c = 0; c < f.nx; ++c) {
            if (!f.valid(c, r)) continue;
            double d = (c - cx) * (c - cx) + (r - cy) * (r - cy);
            if (best < 0.0 || d < best) best = d, cell = {c, r};
        }
    if (best < 0.0) throw InputError("the raster has no valid cell (all nodata)");
    return cell;
}

namespace {

struct TerrainJobs {
    ViewshedSolver solver;
    TerrainContourSolver contourSolver;
    TerrainContours contours;  // scratch: the frame's viewshed buffers pass through it
    std::shared_ptr<const TerrainModel> current;

    void solve(const TerrainModel& m, glm::ivec2 cell, const TerrainJob& job, TerrainFrame& f) {
        const ViewshedOptions& o = job.options;
        if (job.contours) {
            TerrainContourOptions co;
            co.viewshed = o;
            co.hiddenHorizons = job.hiddenHorizons;
            co.minLengthCells = job.minLineCells;
            contours.viewshed = std::move(f.viewshed);  // reuse the recycled frame's buffers
            contours.lines = std::move(f.lines);
            contourSolver.solve(m.dem.field, cell, co, contours);
            f.viewshed = std::move(contours.viewshed);
            f.lines = std::move(contours.lines);
            f.solveMs = contours.viewshedMs;
            f.linesMs = contours.extractMs;
        } else {
            const auto t0 = SteadyClock::now();
            solver.solve(m.dem.field, cell, o, f.viewshed);
            f.solveMs = msSince(t0);
            f.lines.clear();
            f.linesMs = 0.0;
        }
        f.haveLines = job.contours;
        f.cell = cell;
        f.options = o;
    }

    bool run(int lane, TerrainJob& job, TerrainJobResult& out) {
        if (lane == kTerrainLoad) {
            const auto t0 = SteadyClock::now();
            auto m = std::make_shared<TerrainModel>();
            m->dem = job.load();
            m->source = job.source;
            const Heightfield& f = m->dem.field;
            TerrainMeshOptions mo;
            mo.stride = terrainStrideFor(f, kTerrainMeshCells);
            m->mesh = buildTerrainMesh(f, mo);
            m->range = heightRange(f);
            m->suggestedExaggeration = suggestedExaggeration(f);
            for (float z : f.z) m->validCells += std::isfinite(z) ? 1u : 0u;
            const glm::ivec2 cell = job.observerCell ? *job.observerCell : centralValidCell(f);
            m->buildMs = msSince(t0);
            solve(*m, cell, job, out.frame);
            out.model = m;
            current = m;
            return true;
        }
        if (!job.model || job.model != current) return false;  // made for a terrain since replaced
        solve(*job.model, job.cell, job, out.frame);
        out.model = job.model;
        return true;
    }
};

}  // namespace

std::unique_ptr<TerrainWorker> makeTerrainWorker(std::function<void()> onDone) {
    auto state = std::make_shared<TerrainJobs>();
    return std::make_unique<TerrainWorker>(
        2, std::vector<int>{kTerrainFrame},
        [state](int lane, TerrainJob& job, TerrainJobResult& out) { return state->run(lane, job, out); },
        std::move(onDone));
}

}  // namespace vantage::gui
