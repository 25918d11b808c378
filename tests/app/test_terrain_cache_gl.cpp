// TerrainLayer's per-view cache (app/render/terrain_gbuffer.h) in a hidden window (needs a
// display: the "gl" label runs under xvfb-run): on a single-sampled target, the second frame of an
// unchanged view re-shades the cached G-buffer, and what it draws - with a new viewshed too, and
// with the shadow surface on top - is the picture a fresh layer draws directly; a multisampled
// target never uses the cache. The default terrain (smooth) and the default city (walls, drawn
// directly after the composite) are both checked.
//
// Built only with the app (VANTAGE_BINARY: then vantage_gui exists, and tests/CMakeLists.txt links
// it into every "_gl" test).
#ifdef VANTAGE_BINARY
#include "app/gui/gl_window.h"
#include "app/render/offscreen_target.h"
#include "app/render/terrain_layer.h"
#include "engine/default_terrain.h"
#include "engine/terrain_mesh.h"

#include <doctest/doctest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cstdlib>
#include <string>

using namespace vantage;
using namespace vantage::render;

namespace {

gui::WindowOptions hiddenWindow() { return gui::WindowOptions::hidden({320, 200}); }

// Pixels whose colour differs at all.
std::size_t differingPixels(const Image& a, const Image& b) {
    REQUIRE(a.rgba.size() == b.rgba.size());
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < a.rgba.size(); i += 4)
        if (a.rgba[i] != b.rgba[i] || a.rgba[i + 1] != b.rgba[i + 1] || a.rgba[i + 2] != b.rgba[i + 2]) ++n;
    return n;
}

struct Frame {
    Image image;
    bool cached = false;
};

// One frame as the terrain mode draws it: the terrain (opaque), then the shadow surface
// (translucent, depth writes off), on a white background.
Frame drawFrame(const TerrainLayer& layer, const OffscreenTarget& target, const ViewContext& ctx,
                const TerrainStyle& style) {
    target.bind();
    glClearColor(1.0f, 1.0f, 1.0f, 1.0f);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    layer.draw(ctx, style, 0);
    Frame f;
    f.cached = layer.lastDrawCached();
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    layer.draw(ctx, style, 1);
    glDepthMask(GL_TRUE);
    f.image = target.read();
    return f;
}

// The same frame from a new layer (its first draw: the mesh, directly).
Frame drawFresh(const TerrainMesh& mesh, const Heightfield& f, glm::dvec2 range, const Viewshed& v,
                const OffscreenTarget& target, const ViewContext& ctx, const TerrainStyle& style) {
    TerrainLayer fresh;
    fresh.setTerrain(mesh, f, range);
    fresh.setViewshed(v);
    return drawFrame(fresh, target, ctx, style);
}

void checkCacheMatchesDirect(const Dem& dem, int stride, glm::ivec2 observerA, glm::ivec2 observerB) {
    const Heightfield& f = dem.field;
    const TerrainMesh mesh = buildTerrainMesh(f, {stride, 1.0, -1.0});
    const glm::dvec2 range = heightRange(f);
    ViewshedOptions vo;
    const Viewshed a = computeViewshed(f, observerA, vo);
    const Viewshed b = computeViewshed(f, observerB, vo);

    const glm::ivec2 size(320, 200);
    OffscreenTarget single(size, 1);
    ViewContext ctx;
    ctx.viewport = size;
    const glm::vec3 centre(float(0.5 * f.nx * f.cellX), float(0.5 * f.ny * f.cellY), float(range.x));
    const float extent = float(std::max(f.nx * f.cellX, f.ny * f.cellY));
    ctx.eye = centre + glm::vec3(-0.3f, -0.9f, 0.7f) * extent;
    ctx.view = glm::lookAt(ctx.eye, centre, glm::vec3(0.0f, 0.0f, 1.0f));
    ctx.projection = glm::perspective(glm::radians(40.0f), float(size.x) / float(size.y), 0.01f * extent, 4.0f * extent);
    ctx.viewProj = ctx.projection * ctx.view;
    TerrainStyle style;
    style.lowestMaxDepth = 1e6f;  // the whole shadow surface, so that it covers much of the picture
    style.observerXY = glm::vec2(cellCentreWorld(f, observerA));

    TerrainLayer layer;
    layer.setTerrain(mesh, f, range);
    layer.setViewshed(a);
    const Frame first = drawFrame(layer, single, ctx, style);
    CHECK_FALSE(first.cached);  // a new view: drawn directly
    const Frame second = drawFrame(layer, single, ctx, style);
    CHECK(second.cached);  // the same view again: the G-buffer
    CHECK(differingPixels(first.image, second.image) == 0);

    // A new viewshed, the view unchanged: re-shaded from the cache, as a fresh layer draws it.
    layer.setViewshed(b);
    style.observerXY = glm::vec2(cellCentreWorld(f, observerB));
    const Frame third = drawFrame(layer, single, ctx, style);
    CHECK(third.cached);
    const Frame reference = drawFresh(mesh, f, range, b, single, ctx, style);
    CHECK_FALSE(reference.cached);
    CHECK(differingPixels(third.image, reference.image) == 0);
    // (and the viewshed did change the picture)
    CHECK(differingPixels(third.image, second.image) > std::size_t(size.x * size.y / 100));

    // The tint switched off: still from the cache, still the direct picture.
    style.tint = false;
    const Frame plain = drawFrame(layer, single, ctx, style);
    CHECK(plain.cached);
    const Frame plainReference = drawFresh(mesh, f, range, b, single, ctx, style);
    CHECK_FALSE(plainReference.cached);
    CHECK(differingPixels(plain.image, plainReference.image) == 0);
    style.tint = true;

    // A multisampled target (offscreen pictures) always gets the mesh.
    OffscreenTarget multi(size, 4);
    CHECK_FALSE(drawFrame(layer, multi, ctx, style).cached);
    CHECK_FALSE(drawFrame(layer, multi, ctx, style).cached);
}

}  // namespace

TEST_CASE("terrain cache: the default terrain re-shaded from the G-buffer is the picture drawn directly") {
    gui::GlWindow window(hiddenWindow());
    checkCacheMatchesDirect(defaultTerrain(), 2, defaultTerrainObserver(), {120, 120});
}

TEST_CASE("terrain cache: the default city (walls drawn after the composite) is the picture drawn directly") {
    gui::GlWindow window(hiddenWindow());
    const Dem city = defaultCity();
    checkCacheMatchesDirect(city, 1, defaultCityObserver(), {40, 60});
}

#endif  // VANTAGE_BINARY
