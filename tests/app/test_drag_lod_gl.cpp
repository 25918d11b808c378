// Drags over big rasters (issue 13) in a hidden window (label "gl": xvfb-run):
//   - TerrainLayer draws a viewshed of the raster's level-k copy exactly as the full-resolution
//     viewshed it stands for (each cell taking its block's state and altitude): the same
//     pictures, drawn directly and from the G-buffer cache, with the shadow surface, on a smooth
//     terrain and on the city (walls use the lowest visible altitude);
//   - the viewer, on a raster over a (small) drag budget: while the marker is dragged the results
//     are coarse (and the panel's line says so), when the drag pauses and after the release the
//     full raster's viewshed is shown; a raster within the budget stays full during a drag;
//   - a load held in its reading stage reports it, and the window's frames go on meanwhile.
#ifdef VANTAGE_HAVE_GUI
#include "app/gui/gl_window.h"
#include "app/gui/terrain_mode.h"
#include "app/gui/viewer.h"
#include "app/render/offscreen_target.h"
#include "app/render/terrain_layer.h"
#include "engine/default_terrain.h"
#include "engine/heightfield_lod.h"
#include "engine/terrain_mesh.h"

#include <doctest/doctest.h>
#include <glm/gtc/matrix_transform.hpp>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <chrono>
#include <cmath>
#include <future>
#include <thread>

using namespace vantage;
using namespace vantage::gui;
using namespace std::chrono_literals;

namespace {

std::size_t differingPixels(const render::Image& a, const render::Image& b) {
    REQUIRE(a.rgba.size() == b.rgba.size());
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < a.rgba.size(); i += 4)
        if (a.rgba[i] != b.rgba[i] || a.rgba[i + 1] != b.rgba[i + 1] || a.rgba[i + 2] != b.rgba[i + 2]) ++n;
    return n;
}

render::Image drawFrame(const render::TerrainLayer& layer, const render::OffscreenTarget& target,
                        const render::ViewContext& ctx, const render::TerrainStyle& style, bool& cached) {
    target.bind();
    glClearColor(1.0f, 1.0f, 1.0f, 1.0f);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    layer.draw(ctx, style, 0);
    cached = layer.lastDrawCached();
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    layer.draw(ctx, style, 1);
    glDepthMask(GL_TRUE);
    return target.read();
}

// The full-resolution viewshed a level-k one stands for: cell (c, r) takes coarse (c / k, r / k).
Viewshed upsample(const Viewshed& v, int k, int nx, int ny) {
    Viewshed u;
    u.nx = nx;
    u.ny = ny;
    u.state.resize(std::size_t(nx) * std::size_t(ny));
    u.lowestVisible.resize(u.state.size());
    for (int r = 0; r < ny; ++r)
        for (int c = 0; c < nx; ++c) {
            const std::size_t i = std::size_t(r) * std::size_t(nx) + std::size_t(c);
            const std::size_t j = std::size_t(r / k) * std::size_t(v.nx) + std::size_t(c / k);
            u.state[i] = v.state[j];
            u.lowestVisible[i] = v.lowestVisible[j];
        }
    return u;
}

void checkLevelDrawsAsUpsampled(const Dem& dem, int stride, glm::ivec2 observer, int k) {
    const Heightfield& f = dem.field;
    const TerrainMesh mesh = buildTerrainMesh(f, {stride, 1.0, -1.0});
    const glm::dvec2 range = heightRange(f);
    const Heightfield coarse = decimateByFactor(f, k);
    const LodRequest q = lodRequest(f, coarse, k, observer, ViewshedOptions{});
    const Viewshed v = computeViewshed(coarse, q.cell, q.options);
    const Viewshed full = upsample(v, k, f.nx, f.ny);

    const glm::ivec2 size(320, 200);
    render::OffscreenTarget single(size, 1);
    render::ViewContext ctx;
    ctx.viewport = size;
    const glm::vec3 centre(float(0.5 * f.nx * f.cellX), float(0.5 * f.ny * f.cellY), float(range.x));
    const float extent = float(std::max(f.nx * f.cellX, f.ny * f.cellY));
    ctx.eye = centre + glm::vec3(-0.3f, -0.9f, 0.7f) * extent;
    ctx.view = glm::lookAt(ctx.eye, centre, glm::vec3(0.0f, 0.0f, 1.0f));
    ctx.projection = glm::perspective(glm::radians(40.0f), float(size.x) / float(size.y), 0.01f * extent, 4.0f * extent);
    ctx.viewProj = ctx.projection * ctx.view;
    render::TerrainStyle style;
    style.lowestMaxDepth = 1e6f;  // the whole shadow surface
    style.observerXY = glm::vec2(cellCentreWorld(f, observer));

    render::TerrainLayer level, reference;
    level.setTerrain(mesh, f, range);
    reference.setTerrain(mesh, f, range);
    level.setViewshed(v, k);
    CHECK(level.viewshedFactor() == k);
    reference.setViewshed(full, 1);
    bool cached = true;
    const render::Image a = drawFrame(level, single, ctx, style, cached);
    CHECK_FALSE(cached);
    const render::Image b = drawFrame(reference, single, ctx, style, cached);
    CHECK(differingPixels(a, b) == 0);
    CHECK(level.shadowTrianglesDrawn() == reference.shadowTrianglesDrawn());
    // The same view again: both from their G-buffers.
    const render::Image a2 = drawFrame(level, single, ctx, style, cached);
    CHECK(cached);
    const render::Image b2 = drawFrame(reference, single, ctx, style, cached);
    CHECK(cached);
    CHECK(differingPixels(a2, b2) == 0);

    // Back to a full-resolution viewshed on the same layer: the level's textures are left.
    const Viewshed exact = computeViewshed(f, observer, ViewshedOptions{});
    level.setViewshed(exact, 1);
    reference.setViewshed(exact, 1);
    CHECK(level.viewshedFactor() == 1);
    CHECK(differingPixels(drawFrame(level, single, ctx, style, cached), drawFrame(reference, single, ctx, style, cached)) == 0);
    // A viewshed whose size is not the level's is ignored.
    level.setViewshed(v, k + 1);
    CHECK(level.viewshedFactor() == 1);
}

// Smooth hills on 200 x 160 cells of 10 m.
Dem hills() {
    Dem d;
    Heightfield& f = d.field;
    f.nx = 200;
    f.ny = 160;
    f.cellX = f.cellY = 10.0;
    f.z.resize(f.count());
    for (int r = 0; r < f.ny; ++r)
        for (int c = 0; c < f.nx; ++c)
            f.z[f.index(c, r)] = float(60.0 * std::sin(c * 0.05) * std::cos(r * 0.07) + 0.3 * c);
    return d;
}

glm::dvec2 toPixel(Viewer& v, const glm::dvec3& p) {
    glm::ivec2 vp = v.sceneRect().size;
    const OrbitCamera& cam = v.camera().orbit;
    glm::dvec4 c = cam.projectionD(double(vp.x) / vp.y) * cam.viewD() * glm::dvec4(p, 1.0);
    return {(c.x / c.w + 1.0) * 0.5 * vp.x, (1.0 - c.y / c.w) * 0.5 * vp.y};
}

// One frame whose input moves the dragged marker to a cell (pressing on it first when `press`);
// it waits for the solve it posts.
void dragTo(Viewer& viewer, glm::ivec2 cell, bool press) {
    TerrainMode& mode = *viewer.terrainMode();
    const Heightfield& f = mode.model()->dem.field;
    viewer.frame(
        [&](InputController& in, InputContext& ctx) {
            if (press) in.mouseDown(MouseButton::Left, toPixel(viewer, ctx.observer), false, ctx);
            in.mouseMove(toPixel(viewer, cellCentreWorld(f, cell, mode.exaggeration())), ctx);
        },
        true);
}

// Frames (each applying what has arrived and posting what the drag policy asks) until nothing is
// in flight and the viewshed shown is of level `factor`, or a few seconds have passed.
bool settleAt(Viewer& viewer, int factor) {
    TerrainMode& mode = *viewer.terrainMode();
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < until) {
        viewer.frame();
        viewer.waitIdle(10s);
        if (!mode.stale() && mode.shownFactor() == factor && mode.postedFactor() == factor) return true;
        std::this_thread::sleep_for(10ms);
    }
    return false;
}

TerrainSource hillsSource(std::size_t budget) {
    TerrainSource src;
    src.load = hills;
    src.source = "hills";
    src.observerCell = glm::ivec2(100, 80);
    src.dragCellBudget = budget;
    src.dragPauseMs = 150.0;
    return src;
}

}  // namespace

TEST_CASE("drag level: a level-k viewshed draws as the full-resolution one it stands for (terrain)") {
    GlWindow window(WindowOptions::hidden({320, 200}));
    checkLevelDrawsAsUpsampled(defaultTerrain(), 2, defaultTerrainObserver(), 4);
    checkLevelDrawsAsUpsampled(defaultTerrain(), 1, {120, 120}, 3);
}

TEST_CASE("drag level: a level-k viewshed draws as the full-resolution one it stands for (city walls)") {
    GlWindow window(WindowOptions::hidden({320, 200}));
    checkLevelDrawsAsUpsampled(defaultCity(), 1, defaultCityObserver(), 2);
}

TEST_CASE("drag policy: coarse results while the marker is dragged, full ones when it pauses and after release") {
    GlWindow window(WindowOptions::hidden({480, 320}));
    // 200 x 160 = 32000 cells over a budget of 3000: level 4 (50 x 40 cells).
    Viewer viewer(window, hillsSource(3000), FrameRequest{});
    viewer.waitUntilReady();
    TerrainMode& mode = *viewer.terrainMode();
    REQUIRE(mode.model()->dragFactor == 4);
    CHECK(mode.shownFactor() == 1);  // the first viewshed is the full one
    viewer.frame();
    const Heightfield& f = mode.model()->dem.field;

    auto checkCoarse = [&] {
        REQUIRE(viewer.input().draggingObserver());
        CHECK(mode.shownFactor() == 4);
        REQUIRE(mode.frame());
        CHECK(mode.frame()->viewshed.nx == 50);
        CHECK(mode.frame()->viewshed.ny == 40);
        CHECK(viewshedLevelText(mode.shownFactor()) ==
              "viewshed: 1/4 resolution while dragging (full when you pause)");
    };
    double slowestMs = 0.0;
    for (int i = 0; i < 6; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        dragTo(viewer, {104 + 5 * i, 80}, i == 0);
        slowestMs = std::max(slowestMs, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        checkCoarse();
    }
    CHECK(mode.observerCell() != glm::ivec2(100, 80));

    // The marker held still (still pressed) longer than the pause: the full raster's viewshed.
    std::this_thread::sleep_for(std::chrono::milliseconds(int(std::min(2.0 * slowestMs + 250.0, 2600.0))));
    REQUIRE(settleAt(viewer, 1));
    CHECK(viewer.input().draggingObserver());
    CHECK(viewshedLevelText(mode.shownFactor()) == "viewshed: full resolution");
    CHECK(mode.frame()->viewshed.state == computeViewshed(f, mode.observerCell(), mode.viewshedOptions()).state);

    // Moving again: coarse again; released: full, for the cell where it was let go.
    dragTo(viewer, {70, 60}, false);
    checkCoarse();
    dragTo(viewer, {60, 50}, false);
    checkCoarse();
    viewer.frame([](InputController& in, InputContext& ctx) { in.mouseUp(MouseButton::Left, ctx); }, true);
    CHECK_FALSE(viewer.input().draggingObserver());
    REQUIRE(settleAt(viewer, 1));
    const glm::ivec2 cell = mode.observerCell();
    CHECK(cell != glm::ivec2(100, 80));
    CHECK(mode.frame()->cell == cell);
    CHECK(mode.frame()->viewshed.nx == f.nx);
    CHECK(mode.frame()->viewshed.state == computeViewshed(f, cell, mode.viewshedOptions()).state);

    // Keys move the observer at full resolution (no drag).
    InputContext ctx = viewer.inputContext();
    viewer.input().key(GLFW_KEY_RIGHT, false, ctx);
    CHECK(mode.postedFactor() == 1);
    REQUIRE(viewer.waitIdle());
}

TEST_CASE("drag policy: a raster within the budget is solved in full during a drag") {
    GlWindow window(WindowOptions::hidden({480, 320}));
    Viewer viewer(window, hillsSource(32000), FrameRequest{});
    viewer.waitUntilReady();
    TerrainMode& mode = *viewer.terrainMode();
    CHECK(mode.model()->dragFactor == 1);
    viewer.frame();
    dragTo(viewer, {110, 80}, true);
    REQUIRE(viewer.input().draggingObserver());
    dragTo(viewer, {120, 80}, false);
    CHECK(mode.postedFactor() == 1);
    CHECK(mode.shownFactor() == 1);
    CHECK(mode.frame()->viewshed.nx == 200);
    viewer.frame([](InputController& in, InputContext& ctx) { in.mouseUp(MouseButton::Left, ctx); }, true);
}

TEST_CASE("load progress: a load held in its reading stage says so, and frames go on meanwhile") {
    GlWindow window(WindowOptions::hidden({480, 320}));
    std::promise<void> go;
    std::shared_future<void> release = go.get_future().share();
    TerrainSource src = hillsSource(3000);
    src.load = [release] {
        release.wait();
        return hills();
    };
    {
        TerrainMode mode(src, ModeHost{}, {});
        std::this_thread::sleep_for(20ms);
        CHECK_FALSE(mode.ready());
        const LoadProgress p = mode.loadProgress();
        CHECK(p.stage == "reading the raster");
        CHECK(p.fraction >= 0.0);
        CHECK(p.fraction < terrainLoadStageStart(TerrainLoadProgress::BuildingMesh));
        go.set_value();
        REQUIRE(mode.waitLoaded(60s));
        CHECK(mode.ready());
        CHECK(mode.loadProgress().stage.empty());
    }
    // The viewer draws frames while its first terrain is still loading (the load is on a worker).
    std::promise<void> go2;
    std::shared_future<void> release2 = go2.get_future().share();
    src.load = [release2] {
        release2.wait();
        return hills();
    };
    Viewer viewer(window, src, FrameRequest{});
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 3; ++i) viewer.frame();
    CHECK(viewer.framesDrawn() >= 3);
    CHECK(viewer.terrainMode() == nullptr);  // not loaded yet
    CHECK(std::chrono::steady_clock::now() - t0 < 30s);
    go2.set_value();
    viewer.waitUntilReady();
    CHECK(viewer.terrainMode() != nullptr);
}

#endif
