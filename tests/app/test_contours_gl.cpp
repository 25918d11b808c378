// The horizon and terminator layers of the viewer (app/render/contour_layers.h), in a hidden window
// (label gl: under xvfb-run): in the scene mode (two spheres, two circles) and the terrain mode
// (the default terrain), the layers draw exactly what the engine computed, in the paper's colours
// (visible horizons cyan, visible terminators yellow: pixels of those colours appear, and vanish
// with their layer), they are recomputed when the observer moves, the engine skips the second
// sweep when no layer asks for it, and {psi~ = 0} is meshed only while its layer is shown.
// `render --show/--hide` switch layers by short name; an unknown name fails and writes no PNG.
#ifdef VANTAGE_HAVE_GUI

#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "engine/io/scene.h"
#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>

#include <cstddef>
#include <string>

using namespace vantage;
using namespace vantage::gui;

namespace {

const std::string kTwoSpheres = std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/two_spheres.json";
const std::string kTwoCircles = std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/two_circles_2d.json";

WindowOptions hiddenWindow() { return WindowOptions::hidden({480, 320}); }

Scene twoSpheres(int n) {
    Scene s = loadScene(kTwoSpheres);
    s.resolution = {n, n, n};
    return s;
}

// Pixels close to a colour (the lines are drawn opaque; antialiasing aside they keep it).
std::size_t pixelsNear(const render::Image& img, glm::ivec3 c, int tol = 40) {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
        n += std::abs(int(img.rgba[i]) - c.r) + std::abs(int(img.rgba[i + 1]) - c.g) +
                     std::abs(int(img.rgba[i + 2]) - c.b) <
                 tol;
    return n;
}
const glm::ivec3 kCyan{0, 219, 255}, kYellow{255, 214, 0};

std::size_t segments(const std::vector<ContourCurve3>& curves, bool visible) {
    std::size_t n = 0;
    for (const auto& c : curves)
        if (c.visible == visible && c.points.size() >= 2) n += c.points.size() - 1;
    return n;
}

}  // namespace

TEST_CASE("contour layers 3D: two spheres, the engine's curves drawn cyan and yellow, toggled per layer") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, twoSpheres(65), FrameRequest{});
    viewer.waitUntilReady();
    SceneMode& mode = *viewer.sceneMode();
    REQUIRE(viewer.waitIdle());
    const FrameResult& f = *mode.result();
    REQUIRE(f.haveContours);  // the visible horizon and terminator layers are on by default
    // Each sphere has a horizon; the rays grazing the first land on the second: terminators.
    CHECK(segments(f.contours3.horizons, true) > 20);
    CHECK(segments(f.contours3.terminators, true) > 5);
    render::ContourLayers& layers = mode.contourLayers();
    CHECK(layers.visibleHorizons->segmentCount() == segments(f.contours3.horizons, true));
    CHECK(layers.visibleTerminators->segmentCount() == segments(f.contours3.terminators, true));
    CHECK(layers.hiddenHorizons->segmentCount() == segments(f.contours3.horizons, false));
    CHECK_FALSE(layers.hiddenHorizons->visible);  // dim, optional: off by default
    CHECK(f.shadowTilde.triangleCount() == 0);   // {psi~ = 0} only with its layer

    // The picture has cyan and yellow where the layers are, and loses each colour with its layer.
    viewer.frame();
    const render::Image both = viewer.capture({480, 320}, 1.0f, false, false);
    const std::size_t cyan = pixelsNear(both, kCyan), yellow = pixelsNear(both, kYellow);
    CHECK(cyan > 60);
    CHECK(yellow > 15);
    layers.visibleHorizons->visible = false;
    const render::Image noHorizons = viewer.capture({480, 320}, 1.0f, false, false);
    CHECK(pixelsNear(noHorizons, kCyan) < cyan / 10);
    CHECK(pixelsNear(noHorizons, kYellow) >= yellow * 8 / 10);
    layers.visibleTerminators->visible = false;

    // No contour layer shown: the next frame is solved without contours (one sweep).
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    CHECK_FALSE(mode.result()->haveContours);
    CHECK(mode.result()->contours3.horizons.empty());

    // {psi~ = 0} shown: contours again, and its mesh.
    mode.shadowTilde()->visible = true;
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    CHECK(mode.result()->haveContours);
    CHECK(mode.result()->shadowTilde.triangleCount() > 100);
}

TEST_CASE("contour layers 3D: moving the observer recomputes the curves") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, twoSpheres(49), FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    const auto before = mode.result()->contours3.horizons;
    REQUIRE_FALSE(before.empty());
    REQUIRE(viewer.tryMoveObserver({0.1, 0.7, 0.6}));
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    const auto& after = mode.result()->contours3.horizons;
    REQUIRE_FALSE(after.empty());
    CHECK(after.front().points.front() != before.front().points.front());
    CHECK(mode.contourLayers().visibleHorizons->segmentCount() == segments(after, true));
}

TEST_CASE("contour layers 2D: two circles, horizon and terminator points as rings") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, loadScene(kTwoCircles), FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    const FrameResult& f = *mode.result();
    REQUIRE(f.haveContours);
    std::size_t visibleHorizons = 0, visibleTerminators = 0;
    for (const auto& p : f.contours2.horizons) visibleHorizons += p.visible;
    for (const auto& p : f.contours2.terminators) visibleTerminators += p.visible;
    // The near circle's two tangent contacts are visible; one ray grazing it lands on the far circle.
    CHECK(visibleHorizons >= 2);
    CHECK(visibleTerminators >= 1);
    CHECK(mode.contourLayers().visibleHorizons->segmentCount() == 20 * visibleHorizons);
    CHECK(mode.contourLayers().visibleTerminators->segmentCount() == 20 * visibleTerminators);
    mode.shadowTildeLines()->visible = true;
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    CHECK_FALSE(mode.result()->shadowTildeLines.lines.empty());
}

TEST_CASE("contour layers terrain: the default terrain's horizon and terminator lines, over the terrain") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, defaultTerrainSource(), FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    TerrainMode& mode = *viewer.terrainMode();
    const TerrainFrame& f = *mode.frame();
    REQUIRE(f.haveLines);
    std::size_t horizons = 0, terminators = 0, segs = 0;
    const Heightfield& dem = mode.model()->dem.field;
    for (const TerrainLine& l : f.lines) {
        (l.kind == TerrainLineKind::Horizon ? horizons : terminators) += 1;
        if (l.visible) segs += l.points.size() - 1;
        for (const auto& p : l.points) {  // inside the raster, at terrain height
            CHECK(p.x >= -0.5);
            CHECK(p.x <= dem.nx - 0.5);
            CHECK(p.y >= -0.5);
            CHECK(p.y <= dem.ny - 0.5);
            CHECK(p.z >= mode.model()->range.x - 1e-3);
            CHECK(p.z <= mode.model()->range.y + 1e-3);
        }
    }
    CHECK(horizons > 0);
    CHECK(terminators > 0);
    render::ContourLayers& layers = mode.contourLayers();
    CHECK(layers.visibleHorizons->segmentCount() + layers.visibleTerminators->segmentCount() == segs);
    viewer.frame();
    const render::Image img = viewer.capture({480, 320}, 1.0f, false, false);
    CHECK(pixelsNear(img, kCyan) > 30);

    // Hidden layers: the lines are not extracted.
    layers.visibleHorizons->visible = false;
    layers.visibleTerminators->visible = false;
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    CHECK_FALSE(mode.frame()->haveLines);
    CHECK(mode.frame()->lines.empty());
}

TEST_CASE("render --show / --hide: layers by short name, an unknown one fails and writes no PNG") {
    using namespace vantage::testing;
    Sandbox box;
    Result r = box.run("render '" + kTwoSpheres +
                       "' --resolution 49 --screenshot a.png --size 320x240 --show shadow-surface,hidden-horizons");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    r = box.run("render '" + kTwoSpheres + "' --resolution 49 --screenshot b.png --size 320x240 --hide visible-horizons");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto a = readPng(box / "a.png"), b = readPng(box / "b.png");
    CHECK(a.rgba != b.rgba);
    r = box.run("render '" + kTwoSpheres + "' --resolution 33 --screenshot c.png --show horizons-please");
    CHECK(r.code == 1);
    CHECK(r.err.find("--show: no layer 'horizons-please'") != std::string::npos);
    CHECK(r.err.find("visible-horizons") != std::string::npos);  // the list of layers
    CHECK_FALSE(std::filesystem::exists(box / "c.png"));
    // "help" lists the layers on stdout and stops without a picture.
    r = box.run("render '" + kTwoSpheres + "' --resolution 33 --screenshot d.png --show help");
    CHECK(r.code == 0);
    CHECK(r.out.find("shadow-surface") != std::string::npos);
    CHECK(r.out.find("visible-terminators") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(box / "d.png"));
}

#endif  // VANTAGE_HAVE_GUI
