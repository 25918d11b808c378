// The contours' dynamics in the viewer (issue #10, app/gui/scene_dynamics.h, app/render/
// dynamics_layers.h), in a hidden window (label gl: under xvfb-run): after N advected frames the
// velocity arrows are drawn (their colour appears, and vanishes with their layer; `render
// --observer-path --frames` shows them offscreen); a smooth path reports advected frames and no
// re-seed; on a non-convex body (paper Fig. 15) whose horizons break and merge as the observer
// moves, nothing crashes and no contour is lost for long (the advected horizons' count equals the
// static ones' except for a few frames that a re-seed ends); a hidden occluder gets its predicted
// emergence time next to it while the observer moves, and none once it stops.
#ifdef VANTAGE_HAVE_GUI

#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "engine/io/scene.h"
#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <set>
#include <string>

using namespace vantage;
using namespace vantage::gui;

namespace {

const std::string kAssets = std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/";

WindowOptions hiddenWindow() { return WindowOptions::hidden({480, 320}); }

Scene sceneAt(const std::string& file, int n) {
    Scene s = loadScene(kAssets + file);
    s.resolution = s.dimension == 3 ? glm::ivec3(n) : glm::ivec3(n, n, 1);
    return s;
}

// Pixels close to a colour (lines are drawn opaque; antialiasing aside they keep it).
template <class Img>
std::size_t pixelsNear(const Img& img, glm::ivec3 c, int tol = 60) {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
        n += std::abs(int(img.rgba[i]) - c.r) + std::abs(int(img.rgba[i + 1]) - c.g) +
                     std::abs(int(img.rgba[i + 2]) - c.b) <
                 tol;
    return n;
}
const glm::ivec3 kMagenta{235, 31, 199};  // the velocity arrows (dynamics_layers.cpp)

// The scene mode's dynamics with advection forced on every frame (no autoStatic fallback to
// recomputing: these tests are about the advected contours).
SceneDynamics& advecting(SceneMode& mode) {
    mode.dynamics().autoStatic = false;
    return mode.dynamics();
}

// One frame of a path: the observer moved at the fixed time t, solved, uploaded.
void step(Viewer& viewer, const glm::dvec3& p, double t) {
    SceneMode& mode = *viewer.sceneMode();
    mode.dynamics().setFixedTime(t);
    REQUIRE_MESSAGE(viewer.tryMoveObserver(p), viewer.observerStatus());
    REQUIRE(viewer.waitIdle());
    viewer.frame();
}

}  // namespace

TEST_CASE("dynamics: after N advected frames the velocity arrows are drawn, and go with their layer") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, sceneAt("two_spheres.json", 49), FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    advecting(mode);
    const glm::dvec3 a = mode.observer(), b = a + glm::dvec3(0.0, -0.06, 0.0);
    runObserverPath(viewer, a, b, 8);
    const FrameResult& f = *mode.result();
    REQUIRE(f.advected);  // the scene mode advects the contours by default
    CHECK(f.track.frame >= 1);
    CHECK(glm::length(f.observer - b) < 1e-12);
    render::DynamicsLayers& layers = mode.dynamics().layers();
    CHECK(layers.velocities->visible);
    CHECK(layers.velocities->segmentCount() > 20);  // arrows of 3 segments each (shaft, head)
    CHECK(layers.velocities->segmentCount() % 3 == 0);
    viewer.frame();
    const render::Image with = viewer.capture({480, 320}, 1.0f, false, false);
    const std::size_t magenta = pixelsNear(with, kMagenta);
    CHECK(magenta > 40);
    layers.velocities->visible = false;
    const render::Image without = viewer.capture({480, 320}, 1.0f, false, false);
    CHECK(pixelsNear(without, kMagenta) < magenta / 10);
    // Not moving: the arrows stay those of the last step (the engine keeps the last velocities).
}

TEST_CASE("render --observer-path --frames: the advected contours offscreen, velocity arrows drawn, bad paths fail") {
    using namespace vantage::testing;
    Sandbox box;
    const std::string scene = "'" + kAssets + "two_spheres.json' --resolution 49 --size 480x320";
    Result r = box.run("render " + scene + " --observer-path 0.08,0.38,0.47:0.08,0.32,0.47 --frames 6 --screenshot a.png");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    r = box.run("render " + scene +
                " --observer-path 0.08,0.38,0.47:0.08,0.32,0.47 --frames 6 --screenshot b.png --hide contour-velocities");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    r = box.run("render " + scene + " --screenshot c.png");  // no path: the observer never moved, no arrows
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto a = readPng(box / "a.png"), b = readPng(box / "b.png"), c = readPng(box / "c.png");
    CHECK(pixelsNear(a, kMagenta) > 40);
    CHECK(pixelsNear(b, kMagenta) < pixelsNear(a, kMagenta) / 10);
    CHECK(pixelsNear(c, kMagenta) < pixelsNear(a, kMagenta) / 10);

    r = box.run("render " + scene + " --observer-path 0.08,0.38,0.47 --frames 6 --screenshot d.png");
    CHECK(r.code == 1);
    CHECK(r.err.find("--observer-path: expected") != std::string::npos);
    r = box.run("render " + scene + " --observer-path 0.08,0.38,0.47:0.1,0.2 --frames 6 --screenshot d.png");
    CHECK(r.code == 1);
    CHECK(r.err.find("same number of coordinates") != std::string::npos);
    r = box.run("render " + scene + " --frames 6 --screenshot d.png");
    CHECK(r.code == 1);
    CHECK(r.err.find("--frames needs --observer-path") != std::string::npos);
    // Through the near sphere (centre 0.38, 0.45, 0.5): a frame inside it is refused, no picture.
    r = box.run("render " + scene + " --observer-path 0.08,0.45,0.5:0.6,0.45,0.5 --frames 10 --screenshot d.png");
    CHECK(r.code == 1);
    CHECK(r.err.find("--observer-path: frame") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(box / "d.png"));
}

TEST_CASE("dynamics: a smooth path gives advected frames and no re-seed (2D), the panel's figures") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, sceneAt("two_circles_2d.json", 129), FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    advecting(mode).layers().staticContours->visible = true;  // the overlay: its drift figure too
    const double h = 1.0 / 128;
    const glm::dvec3 start = mode.observer();
    const int frames = 20;
    for (int k = 0; k <= frames; ++k) {
        step(viewer, start + glm::dvec3(0.0, 0.4 * h * k, 0.0), k / 60.0);
        const FrameResult& f = *mode.result();
        INFO("frame " << k);
        REQUIRE(f.advected);
        CHECK(f.track.reseeded == (k == 0));  // the start, then advected every frame
        CHECK(f.reseedCount == 0);
        REQUIRE(f.haveStatic);
        CHECK(f.staticDriftCells >= 0.0);
        CHECK(f.staticDriftCells <= FrameRequest{}.track.driftToleranceCells);
        if (k > 0) CHECK(f.timings.advectMs > 0.0);
    }
    CHECK(mode.result()->track.frame == frames);
    CHECK(mode.dynamics().layers().notes->labels().empty());  // no re-seed: no note
    CHECK(mode.dynamics().layers().staticContours->segmentCount() > 0);
    CHECK(glm::length(mode.dynamics().velocity()) == doctest::Approx(0.4 * h * 60.0).epsilon(1e-6));
    // A panel frame with the dynamics section open draws without trouble.
    viewer.setPanelVisible(true);
    viewer.frame();
}

TEST_CASE("dynamics: a non-convex body (Fig. 15), horizons breaking and merging, no contour lost for long") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, sceneAt("bean_3d.json", 49), FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    advecting(mode).layers().staticContours->visible = true;
    // Past the C's opening, at 1.2 cells a frame.
    const glm::dvec3 a(0.92, 0.12, 0.75), b(0.92, 0.88, 0.75);
    const int frames = 30;
    std::set<std::size_t> staticCounts;
    int mismatchRun = 0, longestMismatch = 0, reseeds = 0;
    for (int k = 0; k <= frames; ++k) {
        step(viewer, a + (b - a) * (double(k) / frames), k / 60.0);
        const FrameResult& f = *mode.result();
        INFO("frame " << k);
        REQUIRE(f.advected);
        REQUIRE(f.haveStatic);
        // Visible horizons (the tracker may leave the hidden ones out: TrackOptions::visibleOnly).
        auto visible = [](const std::vector<ContourCurve3>& c) {
            return std::size_t(std::count_if(c.begin(), c.end(), [](const ContourCurve3& curve) { return curve.visible; }));
        };
        const std::size_t advected = visible(f.contours3.horizons), fixed = visible(f.staticContours3.horizons);
        CHECK(fixed > 0);
        staticCounts.insert(fixed);
        reseeds += f.track.reseeded && k > 0;
        mismatchRun = advected == fixed ? 0 : mismatchRun + 1;
        longestMismatch = std::max(longestMismatch, mismatchRun);
        if (f.track.reseeded) CHECK(advected == fixed);  // a re-seed is the static answer
    }
    // The topology changed along the path (the test would mean nothing otherwise) ...
    CHECK(staticCounts.size() >= 2);
    // ... and the advected horizons followed it: a count that differs is fixed within the
    // tracker's static-check period (a drift re-seed) at the latest.
    CHECK(longestMismatch <= FrameRequest{}.track.driftCheckEvery);
    MESSAGE("bean: static horizon counts " << *staticCounts.begin() << ".." << *staticCounts.rbegin() << ", "
                                           << reseeds << " re-seeds, longest count mismatch " << longestMismatch
                                           << " frames");
    viewer.frame();
    const render::Image img = viewer.capture({480, 320}, 1.0f, false, false);
    CHECK(pixelsNear(img, glm::ivec3(0, 219, 255)) > 30);  // the visible horizons (cyan)
}

TEST_CASE("dynamics: a hidden sphere's emergence time shown next to it while the observer moves") {
    // A small sphere straight behind a larger one; the observer moving sideways at 0.6 per second
    // uncovers it after it has moved about 0.22 (t about 0.37 s).
    const Scene s = parseScene(R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [1, 1, 1]}, "resolution": 33,
        "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.1},
                      {"type": "sphere", "center": [0.8, 0.5, 0.5], "radius": 0.04}],
        "observer": [0.05, 0.5, 0.5]})", "hidden.json");
    GlWindow window(hiddenWindow());
    Viewer viewer(window, s, FrameRequest{});
    viewer.waitUntilReady();
    REQUIRE(viewer.waitIdle());
    SceneMode& mode = *viewer.sceneMode();
    SceneDynamics& d = advecting(mode);
    for (int k = 0; k <= 3; ++k) step(viewer, glm::dvec3(0.05, 0.5 + 0.01 * k, 0.5), k / 60.0);
    REQUIRE(d.waitEmergence(std::chrono::seconds(60)));
    viewer.frame();  // the labels from the estimate
    REQUIRE(d.estimatesApplied() >= 1);
    REQUIRE(d.emergence().size() == 1);
    const EmergenceEstimate& e = d.emergence().front();
    CHECK(e.occluder == 1);
    REQUIRE(std::isfinite(e.time));
    // The exact time from where the estimate was made (the velocity 0.6 along y): the small
    // sphere's edge leaves the big one's cone when atan(y/0.45) - atan(y/0.75) reaches
    // asin(0.1/0.45) - asin(0.04/0.75) (y the offset from the axis; bisection).
    const double need = std::asin(0.1 / 0.45) - std::asin(0.04 / 0.75);
    double lo = 0.0, hi = 0.5;
    for (int i = 0; i < 60; ++i) {
        const double m = 0.5 * (lo + hi);
        (std::atan(m / 0.45) - std::atan(m / 0.75) < need ? lo : hi) = m;
    }
    // The estimate started from some frame k0 of the path (y = 0.01 k0 at t = k0 / 60).
    const double exact = lo / 0.6;  // from y = 0 at t = 0
    CHECK(e.time == doctest::Approx(exact).epsilon(0.15));
    const auto& labels = d.layers().emergence->labels();
    REQUIRE(labels.size() == 1);
    CHECK(labels.front().text.find("emerges in") != std::string::npos);
    CHECK(labels.front().world.x == doctest::Approx(0.8));  // above the small sphere
    CHECK(labels.front().world.z == doctest::Approx(0.54));
    // The observer keeps going past the predicted time: the frame after it re-seeds (cause
    // emergence, §3.6), so the contours of the sphere that came into view appear at once.
    const double te = e.time + 0.01;
    step(viewer, glm::dvec3(0.05, 0.5 + 0.6 * te, 0.5), te);
    step(viewer, glm::dvec3(0.05, 0.5 + 0.6 * (te + 1.0 / 60.0), 0.5), te + 1.0 / 60.0);
    CHECK(mode.result()->track.reseeded);
    CHECK(mode.result()->reseedCause == "emergence");
    CHECK(mode.result()->lastReseedCause == "emergence");

    // The observer stops: no velocity, no prediction.
    d.setFixedTime(5.0);
    viewer.frame();
    CHECK(glm::length(d.velocity()) == 0.0);
    CHECK(d.layers().emergence->labels().empty());
}

#endif  // VANTAGE_HAVE_GUI
