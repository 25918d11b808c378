// Several observers in the viewer's scene mode (app/gui/scene_mode.h, issue 11), in a hidden window
// (label gl: under xvfb-run): observers added, selected by a press on their marker and dragged,
// removed; the frame counts them (FrameResult::seenCount = the engine's MultiObserverSolver); the
// layer "observers {seen by all / by none}" appears with the second observer and draws, at the
// nodes' places in the picture, the seen-by-all colour where every observer sees the node and the
// seen-by-none colour where none does; with one observer the scene mode is as before.
// From the command line (`gui/render SCENE --observers FILE`, app/cli/observers_cli.h): the file's
// observers at start-up (their count and fractions those of `solve --observers` on the same
// file), kept through the panel's Resolve where still in free space, listed in --state-out, and
// the errors naming FILE:LINE before any window opens.
#if defined(VANTAGE_HAVE_GUI) && defined(VANTAGE_BINARY)

#include "app/cli/common.h"
#include "app/cli/observers_cli.h"
#include "app/gui/gl_window.h"
#include "app/gui/input_controller.h"
#include "app/gui/viewer.h"
#include "engine/io/scene.h"
#include "engine/multi_observer.h"

#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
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

namespace {

// Two circles with a gap of 0.02 between them (x = 0.49 .. 0.51): the gap's middle (0.5, 0.5) is
// free space on a fine grid (phi = 0.01 at the node there) but inside the sampled occluders on a
// grid of 16 x 16 (its nearest nodes, 1/30 from the gap's middle, are inside the circles).
const char* kTwoCircles = R"({
  "dimension": 2,
  "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.3, 0.5], "radius": 0.19},
                {"type": "circle", "center": [0.7, 0.5], "radius": 0.19}],
  "observer": [0.05, 0.9]
})";
// Four observers in the points-file format (a comment, a blank line, commas): the first the
// current one, the second in the gap.
const char* kFourObservers = "# four observers\n0.05 0.9\n0.5, 0.5\n\n0.9 0.1  # low right\n0.5 0.9\n";
const std::vector<glm::dvec3> kFour{{0.05, 0.9, 0.0}, {0.5, 0.5, 0.0}, {0.9, 0.1, 0.0}, {0.5, 0.9, 0.0}};

std::vector<glm::dvec2> planar(const std::vector<glm::dvec3>& v) {
    std::vector<glm::dvec2> out;
    for (const auto& p : v) out.emplace_back(p);
    return out;
}

glm::dvec3 jsonPoint(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

}  // namespace

TEST_CASE("several observers from --observers: the file's K observers at start, their count and fractions those of solve --observers") {
    testing::Sandbox box;
    testing::writeText(box / "circles.json", kTwoCircles);
    testing::writeText(box / "obs.txt", kFourObservers);

    // What `gui/render --observers` does before the window: the first point is the scene's
    // observer, the rest wait for the grid.
    cli::SceneOptions so;
    so.scenePath = (box / "circles.json").string();
    cli::LoadedScene ls = cli::loadSceneWithOverrides(so);
    const std::string path = (box / "obs.txt").string();
    const cli::ViewerObservers obs = cli::applyViewerObservers(ls, path);
    CHECK(ls.scene.observer == kFour[0]);
    CHECK(ls.observerOrigin == path + ":2");
    REQUIRE(obs.others == std::vector<glm::dvec3>(kFour.begin() + 1, kFour.end()));
    CHECK(obs.origins == std::vector<std::string>{path + ":3", path + ":5", path + ":6"});

    GlWindow window(hiddenWindow());
    Viewer viewer(window, ls.scene, FrameRequest{});
    viewer.waitUntilReady();
    SceneMode& mode = *viewer.sceneMode();
    mode.addObservers(obs.others, obs.origins);
    CHECK(mode.observerCount() == 4);
    REQUIRE(mode.observersLayer() != nullptr);
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    const FrameResult& f = *mode.result();
    REQUIRE(f.observers == 4);
    CHECK(f.observer == kFour[0]);
    const Field2 expected = computeObserverCount<2>(mode.model()->phi2, planar(kFour));
    CHECK(f.seenCount2.values == expected.values);
    CHECK(mode.observersLayer()->hasData());

    // The fractions the panel shows (and the layer colours) are those of `solve --observers` on
    // the same file: the same grid, the engine's MultiObserverSolver.
    const testing::Result r = box.run("solve circles.json --observers obs.txt --stats s.json");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const nlohmann::json st = nlohmann::json::parse(testing::readText(box / "s.json"));
    REQUIRE(st["observers"].get<int>() == 4);
    CHECK(f.multi.fractionAll == doctest::Approx(st["fraction_all"].get<double>()).epsilon(1e-12));
    CHECK(f.multi.fractionAny == doctest::Approx(st["fraction_any"].get<double>()).epsilon(1e-12));
    CHECK(f.multi.fractionNone == doctest::Approx(st["fraction_none"].get<double>()).epsilon(1e-12));
    CHECK(f.multi.fractionNone > 0.0);
    CHECK(f.multi.fractionAny > f.multi.fractionAll);
    const MultiObserverStats es = countStats<2>(expected, 4);
    CHECK(f.multi.nodesAll == es.nodesAll);
    CHECK(f.multi.nodesAny == es.nodesAny);

    // addObservers checks all before adding any: one inside an occluder names its origin.
    try {
        mode.addObservers({{0.95, 0.95, 0.0}, {0.3, 0.5, 0.0}}, {"a.txt:1", "a.txt:7"});
        FAIL("an observer inside a circle was accepted");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).rfind("a.txt:7: observer (", 0) == 0);
        CHECK(std::string(e.what()).find("inside an occluder") != std::string::npos);
    }
    CHECK(mode.observerCount() == 4);
}

TEST_CASE("several observers: Resolve keeps the other observers still in free space on the new grid and names those dropped") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, parseScene(kTwoCircles, "circles.json"), FrameRequest{});
    viewer.waitUntilReady();
    SceneMode& fine = *viewer.sceneMode();
    fine.addObservers(std::vector<glm::dvec3>(kFour.begin() + 1, kFour.end()), {});
    REQUIRE(fine.observerCount() == 4);
    REQUIRE(fine.model()->phi2.sample(glm::dvec2(0.5, 0.5)) > 0.0);  // the gap is free at 129 x 129

    // Onto 16 x 16: the gap closes on the sampled grid, the other two stay.
    viewer.open(fine.resolved({16, 16, 1}), true);
    REQUIRE(viewer.waitIdle());
    SceneMode& coarse = *viewer.sceneMode();
    REQUIRE(&coarse != &fine);
    REQUIRE(coarse.model()->phi2.grid.n == glm::ivec2(16, 16));
    CHECK(coarse.model()->phi2.sample(glm::dvec2(0.5, 0.5)) < 0.0);
    CHECK(coarse.observer() == kFour[0]);
    CHECK(coarse.otherObservers() == std::vector<glm::dvec3>{kFour[2], kFour[3]});
    CHECK(coarse.observerCount() == 3);
    const std::string status = coarse.observerStatus();
    CHECK_MESSAGE(status.find("kept 2 of 3 other observers") != std::string::npos, status);
    CHECK_MESSAGE(status.find("dropped observer 2 (0.5, 0.5) is") != std::string::npos, status);
    CHECK_MESSAGE(status.find("inside an occluder") != std::string::npos, status);
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    REQUIRE(coarse.result()->observers == 3);
    CHECK(coarse.result()->seenCount2.values ==
          computeObserverCount<2>(coarse.model()->phi2, planar({kFour[0], kFour[2], kFour[3]})).values);
    REQUIRE(coarse.observersLayer() != nullptr);
    CHECK(coarse.observersLayer()->hasData());

    // Back onto a fine grid: every one kept, nothing said (the coarse mode goes when it is replaced).
    const std::vector<glm::dvec3> kept = coarse.otherObservers();
    viewer.open(coarse.resolved({65, 65, 1}), true);
    REQUIRE(viewer.waitIdle());
    SceneMode& again = *viewer.sceneMode();
    CHECK(again.otherObservers() == kept);
    CHECK(again.observerStatus().empty());
}

TEST_CASE("gui/render --observers: --state-out lists the observers, render draws their layer, bad files name FILE:LINE") {
    testing::Sandbox box;
    testing::writeText(box / "circles.json", kTwoCircles);
    testing::writeText(box / "obs.txt", kFourObservers);

    // The benchmark drags the current observer; the others stay where the file put them.
    const testing::Result g =
        box.run("gui circles.json --observers obs.txt --bench-frames 3 --size 900x500 --state-out state.json");
    REQUIRE_MESSAGE(g.code == 0, g.err);
    const nlohmann::json st = nlohmann::json::parse(testing::readText(box / "state.json"));
    for (const char* key : {"mode", "observer", "result_observer", "hidden_fraction", "frames", "camera"})
        CHECK_MESSAGE(st.contains(key), key);  // the keys of before, still there
    REQUIRE(st["observers"].size() == 4);
    CHECK(jsonPoint(st["observers"][0]) == jsonPoint(st["observer"]));
    for (std::size_t k = 1; k < 4; ++k) CHECK(jsonPoint(st["observers"][k]) == kFour[k]);
    REQUIRE(st.contains("observers_seen"));
    CHECK(st["observers_seen"]["observers"].get<int>() == 4);
    // The fractions of the result drawn are those of solve --observers for the observers listed
    // (written back as an observers file: the list is in its order).
    REQUIRE(jsonPoint(st["result_observer"]) == jsonPoint(st["observer"]));
    std::string again;
    for (const auto& p : st["observers"]) again += cli::format("%.17g %.17g\n", p[0].get<double>(), p[1].get<double>());
    testing::writeText(box / "again.txt", again);
    const testing::Result s = box.run("solve circles.json --observers again.txt --stats s.json");
    REQUIRE_MESSAGE(s.code == 0, s.err);
    const nlohmann::json ss = nlohmann::json::parse(testing::readText(box / "s.json"));
    for (const char* key : {"fraction_all", "fraction_any", "fraction_none"})
        CHECK_MESSAGE(st["observers_seen"][key].get<double>() == doctest::Approx(ss[key].get<double>()).epsilon(1e-12), key);

    // One observer: the list has it alone, no observers_seen.
    REQUIRE(box.run("gui circles.json --bench-frames 1 --size 900x500 --state-out one.json").code == 0);
    const nlohmann::json one = nlohmann::json::parse(testing::readText(box / "one.json"));
    CHECK(one["observers"].size() == 1);
    CHECK_FALSE(one.contains("observers_seen"));

    // render --observers draws the layer: the seen-by-none colour is in the picture, not without.
    testing::writeText(box / "top.txt", "0.05 0.9\n0.5 0.9\n0.95 0.9\n");  // a wide band above the circles seen by all
    const testing::Result r = box.run("render circles.json --observers top.txt --screenshot multi.png --size 600x400");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    REQUIRE(box.run("render circles.json --screenshot single.png --size 600x400").code == 0);
    // The seen-by-all class is teal, drawn at alpha 0.85 over psi (blue - white - red): pixels
    // whose green and blue stand well above red are the layer's, and psi alone has none.
    auto teal = [](const testing::Image& img) {
        std::size_t n = 0;
        for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
            n += int(img.rgba[i + 1]) > int(img.rgba[i]) + 60 && int(img.rgba[i + 2]) > int(img.rgba[i]) + 50 ? 1u : 0u;
        return n;
    };
    const testing::Image multi = testing::readPng(box / "multi.png"), single = testing::readPng(box / "single.png");
    CHECK(teal(multi) > 20000);  // (the domain is about 350 x 350 pixels, mostly seen by all)
    CHECK(teal(single) < teal(multi) / 50);

    // Errors: FILE:LINE, exit 1, before any window (no display needed), nothing written.
    testing::writeText(box / "bad_line.txt", "0.05 0.9\n0.5 zz\n");
    testing::writeText(box / "outside.txt", "0.05 0.9\n# two\n2 0.5\n");
    testing::writeText(box / "inside.txt", "0.3 0.5\n0.9 0.1\n");
    testing::writeText(box / "three.txt", "0.05 0.9 0.1\n");
    // Without a display: an error from the window would say so instead of the file's.
    const char* display = std::getenv("DISPLAY");
    const std::string savedDisplay = display ? display : "";
    ::unsetenv("DISPLAY");
    struct Case {
        const char* file;
        const char* expected;
    };
    for (const Case& c : {Case{"bad_line.txt", "bad_line.txt:2: "}, Case{"outside.txt", "outside.txt:3: observer (2"},
                          Case{"inside.txt", "inside.txt:1: observer (0.3"}, Case{"three.txt", "three.txt:1: "},
                          Case{"missing.txt", "missing.txt"}})
        for (const char* command : {"gui", "render"}) {
            const std::string args = std::string(command) + " circles.json --observers " + c.file +
                                     (std::string(command) == "render" ? " --screenshot bad.png" : " --state-out bad.json");
            const testing::Result e = box.run(args);
            CHECK_MESSAGE(e.code == 1, args << ": " << e.err);
            CHECK_MESSAGE(e.err.find(c.expected) != std::string::npos, args << ": " << e.err);
            CHECK_FALSE(std::filesystem::exists(box / "bad.png"));
            CHECK_FALSE(std::filesystem::exists(box / "bad.json"));
        }
    // Bent rays: several observers follow straight rays (as solve --observers says).
    testing::writeText(box / "bent.json", R"({"dimension": 2, "resolution": 65, "observer": [0.05, 0.9],
        "rays": {"type": "arc", "curvature": 1.5, "toward": [0, -1]},
        "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.2}]})");
    const testing::Result bent = box.run("render bent.json --observers obs.txt --screenshot bad.png");
    CHECK(bent.code == 1);
    CHECK_MESSAGE(bent.err.find("bends the rays") != std::string::npos, bent.err);
    // Inside occluder: the error says so.
    const testing::Result in = box.run("render circles.json --observers inside.txt --screenshot bad.png");
    CHECK(in.err.find("inside an occluder") != std::string::npos);
    // A raster: the terrain mode has one observer (refused before the raster is read).
    const testing::Result t = box.run("render no_such.tif --observers obs.txt --screenshot bad.png");
    CHECK(t.code == 1);
    CHECK_MESSAGE(t.err.find("--observers: only for scenes") != std::string::npos, t.err);
    // --observer and --observers exclude each other (a usage error).
    CHECK(box.run("render circles.json --observer 0.1,0.1 --observers obs.txt --screenshot bad.png").code == 2);
    if (display) ::setenv("DISPLAY", savedDisplay.c_str(), 1);

    // Grouped by scale, the phi is the grid's only: the points are checked once it is sampled
    // (the window has opened), still FILE:LINE and exit 1, no picture: the first point (the
    // scene's observer) and another one.
    testing::writeText(box / "inside2.txt", "0.05 0.9\n0.9 0.1\n0.3 0.5\n");
    for (const Case& c : {Case{"inside.txt", "inside.txt:1: "}, Case{"inside2.txt", "inside2.txt:3: observer (0.3, 0.5) is inside"}}) {
        const testing::Result e = box.run(std::string("render circles.json --group-scale 0.005 --observers ") + c.file +
                                          " --screenshot bad.png");
        CHECK_MESSAGE(e.code == 1, c.file << ": " << e.err);
        CHECK_MESSAGE(e.err.find(c.expected) != std::string::npos, e.err);
        CHECK_MESSAGE(e.err.find("inside an occluder") != std::string::npos, e.err);
        CHECK_FALSE(std::filesystem::exists(box / "bad.png"));
    }
}

#endif  // VANTAGE_HAVE_GUI && VANTAGE_BINARY
