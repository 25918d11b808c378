// Several observers in the viewer's scene mode (app/gui/scene_mode.h, issue 11), in a hidden window
// (label gl: under xvfb-run): observers added, selected by a press on their marker and dragged,
// removed; the frame counts them (FrameResult::seenCount = the engine's MultiObserverSolver); the
// layer "observers {seen by all / by none}" appears with the second observer and draws, at the
// nodes' places in the picture, the seen-by-all colour where every observer sees the node and the
// seen-by-none colour where none does; with one observer the scene mode is as before.
#ifdef VANTAGE_HAVE_GUI

#include "app/gui/gl_window.h"
#include "app/gui/input_controller.h"
#include "app/gui/viewer.h"
#include "engine/io/scene.h"
#include "engine/multi_observer.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

using namespace vantage;
using namespace vantage::gui;

namespace {

const char* kCircle = R"({
  "dimension": 2,
  "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.2}],
  "observer": [0.1, 0.5]
})";

const std::string kTwoSpheres = std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/two_spheres.json";

// Wide enough that the domain is clear of the panel and of the colour bar.
WindowOptions hiddenWindow() { return WindowOptions::hidden({1000, 480}); }

glm::ivec3 rgb255(glm::vec3 c) { return glm::ivec3(glm::round(c * 255.0f)); }

int colourDistance(const render::Image& img, glm::ivec2 px, glm::ivec3 c) {
    const std::size_t i = (std::size_t(px.y) * std::size_t(img.width) + std::size_t(px.x)) * 4;
    return std::abs(int(img.rgba[i]) - c.r) + std::abs(int(img.rgba[i + 1]) - c.g) + std::abs(int(img.rgba[i + 2]) - c.b);
}

std::size_t pixelsNear(const render::Image& img, glm::ivec3 c, int tol = 30) {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
        n += std::abs(int(img.rgba[i]) - c.r) + std::abs(int(img.rgba[i + 1]) - c.g) +
                     std::abs(int(img.rgba[i + 2]) - c.b) <
                 tol;
    return n;
}

// The class the layer shows at a 2D node: 0 seen by none, 2 seen by all, -1 neither (some, or
// inside the occluder); interior: all 8 neighbours of the same class (the pixel at the node then
// shows it whatever the rounding).
int nodeClass(const Field2& count, const Field2& phi, int i, int j, int k) {
    const std::size_t idx = count.grid.index(glm::ivec2(i, j));
    if (phi[idx] < 0.0f) return -1;
    if (!seenByAny(count[idx])) return 0;
    return seenByAll(count[idx], std::size_t(k)) ? 2 : -1;
}

}  // namespace

TEST_CASE("several observers 2D: the seen-by-all and seen-by-none layer drawn at the engine's nodes") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, parseScene(kCircle, "circle.json"), FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    const std::size_t layersBefore = mode.layers().all().size();
    CHECK(mode.observerCount() == 1);
    CHECK(mode.observersLayer() == nullptr);  // one observer: the scene mode as before
    CHECK(mode.result()->observers == 1);
    CHECK(mode.result()->seenCount2.values.empty());

    // Refused where an observer cannot be; then one on the other side of the circle.
    CHECK_FALSE(mode.addObserver({0.5, 0.5, 0.0}));
    CHECK(mode.observerStatus().find("inside an occluder") != std::string::npos);
    CHECK(mode.observerCount() == 1);
    REQUIRE(mode.addObserver({0.9, 0.5, 0.0}));
    REQUIRE(mode.observersLayer() != nullptr);
    CHECK(mode.layers().all().size() == layersBefore + 1);
    CHECK(render::layerKey(mode.observersLayer()->name()) == "observers");
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    const FrameResult& f = *mode.result();
    REQUIRE(f.observers == 2);
    const SceneModel& m = *mode.model();
    const Field2 expected = computeObserverCount<2>(m.phi2, {glm::dvec2(0.1, 0.5), glm::dvec2(0.9, 0.5)});
    CHECK(f.seenCount2.values == expected.values);
    CHECK(f.multi.fractionNone > 0.0);  // the thin lenses above and below the circle
    CHECK(mode.observersLayer()->hasData());

    // The picture: at every interior node of each class the pixel has that class's colour.
    mode.observersLayer()->options.alpha = 1.0f;
    const glm::ivec2 size = viewer.sceneRect().size;
    const render::Image img = viewer.capture(size, 1.0f, false, false);
    REQUIRE(img.width == size.x);
    const auto& colors = mode.observersLayer()->style().colors;
    const glm::ivec3 none = rgb255(colors[0]), all = rgb255(colors[2]);
    const Grid2& g = f.seenCount2.grid;
    std::size_t checked[3] = {0, 0, 0}, wrong[3] = {0, 0, 0};
    const glm::dvec2 markers[2] = {viewer.camera().planar.toPixel(glm::dvec2(0.1, 0.5), size),
                                   viewer.camera().planar.toPixel(glm::dvec2(0.9, 0.5), size)};
    for (int j = 3; j + 3 < g.n.y; ++j)
        for (int i = 3; i + 3 < g.n.x; ++i) {
            const int c = nodeClass(f.seenCount2, m.phi2, i, j, 2);
            if (c < 0) continue;
            bool interior = true;
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) interior &= nodeClass(f.seenCount2, m.phi2, i + di, j + dj, 2) == c;
            if (!interior) continue;
            const glm::dvec2 px = viewer.camera().planar.toPixel(g.node(glm::ivec2(i, j)), size);
            const glm::ivec2 p(int(std::floor(px.x)), int(std::floor(px.y)));
            if (p.x < 0 || p.y < 0 || p.x >= img.width || p.y >= img.height) continue;
            // (The observers' discs are drawn over the layer.)
            if (glm::length(px - markers[0]) < 16.0 || glm::length(px - markers[1]) < 16.0) continue;
            ++checked[c];
            const bool bad = colourDistance(img, p, c == 0 ? none : all) > 24;
            wrong[c] += bad ? 1u : 0u;
        }
    CHECK(checked[0] > 3);
    CHECK(checked[2] > 1000);
    CHECK(wrong[0] == 0);
    CHECK(wrong[2] == 0);
    CHECK(pixelsNear(img, none) > 10);

    // Hidden layer: neither colour is left.
    mode.observersLayer()->visible = false;
    const render::Image hidden = viewer.capture(size, 1.0f, false, false);
    CHECK(pixelsNear(hidden, none) == 0);
    CHECK(pixelsNear(hidden, all) < pixelsNear(img, all) / 20);
    mode.observersLayer()->visible = true;

    // Removed again: one observer, no count, nothing drawn by the layer.
    mode.removeObserver(0);
    CHECK(mode.observerCount() == 1);
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    CHECK(mode.result()->observers == 1);
    CHECK(mode.result()->seenCount2.values.empty());
    CHECK_FALSE(mode.observersLayer()->hasData());
}

TEST_CASE("several observers 3D: added near the current one, picked and dragged, seen-by-all / none on the slice") {
    GlWindow window(hiddenWindow());
    Scene scene = loadScene(kTwoSpheres);
    scene.resolution = {49, 49, 49};
    Viewer viewer(window, scene, FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    const glm::dvec3 first = mode.observer();

    REQUIRE(mode.addObserverNearby());
    REQUIRE(mode.addObserver({0.9, 0.2, 0.5}));
    CHECK(mode.observerCount() == 3);
    const glm::dvec3 second = mode.otherObservers()[0];
    CHECK(glm::length(second - first) > 0.02);  // apart from the current one, in free space
    CHECK(mode.model()->phi3.sample(second) > 0.0);
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    REQUIRE(mode.result()->observers == 3);
    CHECK(mode.result()->seenCount3.values ==
          computeObserverCount<3>(mode.model()->phi3, {first, second, glm::dvec3(0.9, 0.2, 0.5)}).values);

    // The slice through the z-plane with the most nodes seen by none shows both classes.
    const Field3& count = mode.result()->seenCount3;
    const Grid3& g = count.grid;
    int bestPlane = 0;
    std::size_t bestNone = 0, bestAll = 0;
    for (int k = 0; k < g.n.z; ++k) {
        std::size_t none = 0, all = 0;
        for (int j = 0; j < g.n.y; ++j)
            for (int i = 0; i < g.n.x; ++i) {
                const std::size_t idx = g.index(glm::ivec3(i, j, k));
                if (mode.model()->phi3[idx] < 0.0f) continue;
                none += seenByAny(count[idx]) ? 0u : 1u;
                all += seenByAll(count[idx], 3) ? 1u : 0u;
            }
        if (none > bestNone) bestPlane = k, bestNone = none, bestAll = all;
    }
    REQUIRE(bestNone > 10);
    REQUIRE(bestAll > 10);
    mode.slice()->options.axis = 2;
    mode.slice()->options.fraction = float(bestPlane) / float(g.n.z - 1);
    mode.layers().find("shadow boundary {psi = 0}")->visible = false;  // (translucent: it would tint the slice)
    viewer.frame();  // the mode cuts the classes in the slice's new plane
    mode.observersLayer()->options.alpha = 1.0f;
    const render::Image img = viewer.capture(viewer.sceneRect().size, 1.0f, false, false);
    const auto& colors = mode.observersLayer()->style().colors;
    CHECK(pixelsNear(img, rgb255(colors[2])) > 200);
    CHECK(pixelsNear(img, rgb255(colors[0])) > 20);

    // A press on the second marker makes it current and drags it (the first joins the others).
    viewer.frame();
    InputContext ctx = viewer.inputContext();
    REQUIRE(ctx.otherObservers.size() == 2);
    const glm::ivec2 vp = viewer.sceneRect().size;
    const OrbitCamera& cam = viewer.camera().orbit;
    const glm::dvec4 c = cam.projectionD(double(vp.x) / vp.y) * cam.viewD() * glm::dvec4(second, 1.0);
    const glm::dvec2 px{(c.x / c.w + 1.0) * 0.5 * vp.x, (1.0 - c.y / c.w) * 0.5 * vp.y};
    viewer.input().mouseDown(MouseButton::Left, px, false, ctx);
    REQUIRE(viewer.input().draggingObserver());
    CHECK(mode.observer() == second);
    CHECK(mode.otherObservers()[0] == first);
    viewer.input().mouseMove(px + glm::dvec2(0.0, -12.0), ctx);
    viewer.input().mouseUp(MouseButton::Left, ctx);
    CHECK(glm::length(mode.observer() - second) > 0.005);
    CHECK(mode.observerCount() == 3);
    REQUIRE(viewer.waitIdle());
    CHECK(mode.result()->observer == mode.observer());

    // Delete drops the current one; the next becomes current.
    CHECK(mode.removeCurrentObserver());
    CHECK(mode.observerCount() == 2);
    CHECK(mode.observer() == first);
}

#endif  // VANTAGE_HAVE_GUI
