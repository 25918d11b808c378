#include "app/gui/terrain_jobs.h"

#include "engine/error.h"
#include "engine/timing.h"

#include <algorithm>
#include <cmath>

namespace vantage::gui {

glm::ivec2 centralValidCell(const Heightfield& f) {
    // Rows in order of their distance from the centre, until no row can hold a nearer cell (on
    // a raster whose centre is valid: the two middle rows, not all 76 M cells of a big one);
    // ties go to the first cell in row-major order.
    const double cx = 0.5 * (f.nx - 1), cy = 0.5 * (f.ny - 1);
    double best = -1.0;
    glm::ivec2 cell(-1);
    const int r0 = int(std::floor(cy));
    for (int i = 0; i < 2 * f.ny; ++i) {
        const int r = i % 2 == 0 ? r0 - i / 2 : r0 + 1 + i / 2;  // r0, r0 + 1, r0 - 1, r0 + 2, ...
        if (r < 0 || r >= f.ny) continue;
        const double dr2 = (r - cy) * (r - cy);
        if (best >= 0.0 && dr2 > best) break;  // (|r - cy| never decreases along the sequence)
        for (int c = 0; c < f.nx; ++c) {
            if (!f.valid(c, r)) continue;
            const double d = (c - cx) * (c - cx) + dr2;
            if (best < 0.0 || d < best || (d == best && (r < cell.y || (r == cell.y && c < cell.x)))) best = d, cell = {c, r};
        }
    }
    if (best < 0.0) throw InputError("the raster has no valid cell (all nodata)");
    return cell;
}

const char* terrainLoadStageName(int stage) {
    switch (stage) {
        case TerrainLoadProgress::Reading: return "reading the raster";
        case TerrainLoadProgress::BuildingMesh: return "building the mesh";
        case TerrainLoadProgress::BuildingLevels: return "building the drag level";
        case TerrainLoadProgress::FirstViewshed: return "first viewshed";
        default: return "done";
    }
}

double terrainLoadStageStart(int stage) {
    // Shares of the load of a 76 M-cell GeoTIFF (DEFLATE, 2 cores): reading ~75 %, the mesh and
    // the scans ~10 %, the drag level ~5 %, the first viewshed ~10 %.
    static constexpr double kStart[] = {0.0, 0.75, 0.85, 0.9, 1.0};
    return kStart[std::clamp(stage, 0, 4)];
}

namespace {

void setStage(const TerrainJob& job, int stage) {
    if (job.progress) job.progress->stage.store(stage, std::memory_order_relaxed);
}

struct TerrainJobs {
    ViewshedSolver solver;
    TerrainContourSolver contourSolver;
    TerrainContours contours;  // scratch: the frame's viewshed buffers pass through it
    std::shared_ptr<const TerrainModel> current;

    void solve(const TerrainModel& m, glm::ivec2 cell, const TerrainJob& job, TerrainFrame& f) {
        // On the drag level: the observer's coarse cell, its eye at the same altitude
        // (lodRequest); the rest of the options are in metres and hold on any level.
        const int k = job.coarse && m.dragFactor > 1 ? m.dragFactor : 1;
        const Heightfield& field = k > 1 ? m.dragField : m.dem.field;
        ViewshedOptions o = job.options;
        glm::ivec2 at = cell;
        if (k > 1) {
            checkObserverCell(m.dem.field, cell);  // (lodRequest reads its height)
            const LodRequest q = lodRequest(m.dem.field, m.dragField, k, cell, job.options);
            at = q.cell;
            o = q.options;
        }
        if (job.contours) {
            TerrainContourOptions co;
            co.viewshed = o;
            co.hiddenHorizons = job.hiddenHorizons;
            co.minLengthCells = job.minLineCells;
            contours.viewshed = std::move(f.viewshed);  // reuse the recycled frame's buffers
            contours.lines = std::move(f.lines);
            contourSolver.solve(field, at, co, contours);
            f.viewshed = std::move(contours.viewshed);
            f.lines = std::move(contours.lines);
            if (k > 1)  // to the full raster's coordinates
                for (TerrainLine& l : f.lines)
                    for (glm::dvec3& p : l.points) {
                        const glm::dvec2 q = fineRasterCoordinates(glm::dvec2(p), k);
                        p.x = q.x;
                        p.y = q.y;
                    }
            f.solveMs = contours.viewshedMs;
            f.linesMs = contours.extractMs;
        } else {
            const auto t0 = SteadyClock::now();
            solver.solve(field, at, o, f.viewshed);
            f.solveMs = msSince(t0);
            f.lines.clear();
            f.linesMs = 0.0;
        }
        f.haveLines = job.contours;
        f.cell = cell;
        f.options = job.options;
        f.factor = k;
    }

    bool run(int lane, TerrainJob& job, TerrainJobResult& out) {
        if (lane == kTerrainLoad) {
            const auto t0 = SteadyClock::now();
            setStage(job, TerrainLoadProgress::Reading);
            auto m = std::make_shared<TerrainModel>();
            m->dem = job.load();
            m->source = job.source;
            m->readMs = msSince(t0);
            const auto t1 = SteadyClock::now();
            setStage(job, TerrainLoadProgress::BuildingMesh);
            const Heightfield& f = m->dem.field;
            TerrainMeshOptions mo;
            mo.stride = terrainStrideFor(f, kTerrainMeshCells);
            m->mesh = buildTerrainMesh(f, mo);
            m->range = heightRange(f);
            m->suggestedExaggeration = suggestedExaggeration(f);
            for (float z : f.z) m->validCells += std::isfinite(z) ? 1u : 0u;
            const glm::ivec2 cell = job.observerCell ? *job.observerCell : centralValidCell(f);
            m->meshMs = msSince(t1);
            const auto t2 = SteadyClock::now();
            setStage(job, TerrainLoadProgress::BuildingLevels);
            m->dragFactor = lodFactorFor(f.nx, f.ny, job.dragCellBudget);
            if (m->dragFactor > 1) {
                m->dragField = decimateByFactor(f, m->dragFactor);
                for (float z : m->dragField.z) m->dragValidCells += std::isfinite(z) ? 1u : 0u;
            }
            m->levelMs = msSince(t2);
            m->buildMs = msSince(t0);
            setStage(job, TerrainLoadProgress::FirstViewshed);
            solve(*m, cell, job, out.frame);
            setStage(job, TerrainLoadProgress::Done);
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
