// `vantage render --trajectory FILE` end to end (label gl: under xvfb-run): the trajectory is played
// through and the cumulative layer (app/render/cumulative_layers.h) shows the three classes of the
// paper's Fig. 13 where the engine puts them.
//   - 2D scene (default_2d.json at 129^2, a planar camera, transparent background, only the
//     cumulative layer shown): each pixel's colour is its node's class from min / max of psi
//     over the samples (CumulativeVisibility on the sweep's psi, computed here), occluder insides
//     left transparent.
//   - the default terrain (seen from straight above, exaggeration 1): the centre of each cell
//     whose 5 x 5 neighbourhood has one class in `vantage viewshed --trajectory` (the counts of
//     the same samples) is drawn in that class's colour.
//   - the viewer driven directly: a recording while the observer moves frame by frame, its
//     accumulation (one frame per result), playback through the frame loop to the last sample.
#include "app/render/camera.h"
#ifdef VANTAGE_HAVE_GUI
#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "engine/terrain.h"

#include <imgui.h>
#endif
#include "engine/io/raster_io.h"
#include "engine/io/scene.h"
#include "engine/level_set.h"
#include "engine/trajectory.h"
#include "engine/visibility.h"
#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

using namespace vantage;
using namespace vantage::testing;

namespace {

const std::string kScene2D = std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/default_2d.json";
const std::string kTerrain = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";

// The class a 2D pixel shows: the nearest of the three class colours (the quad is drawn over a
// transparent background, so un-premultiplied it is the colour itself); -1 when transparent.
const std::array<std::array<double, 3>, 3> kColors{{{0.30, 0.22, 0.50}, {0.98, 0.68, 0.12}, {0.12, 0.72, 0.24}}};
int nearestClass(const std::uint8_t* px) {
    if (px[3] < 128) return -1;
    int best = 0;
    double bestD = 1e9;
    for (int c = 0; c < 3; ++c) {
        double d = 0.0;
        for (int k = 0; k < 3; ++k) d += std::pow(px[k] / 255.0 - kColors[std::size_t(c)][std::size_t(k)], 2.0);
        if (d < bestD) bestD = d, best = c;
    }
    return best;
}

// On the terrain the class colour is mixed with the height colour and lit: told apart by hue
// (green: g above r and b; violet: b above g; amber: r > g > b).
int terrainClass(const std::uint8_t* px) {
    const int r = px[0], g = px[1], b = px[2];
    if (px[3] < 128) return -1;
    if (g > r && g > b) return 2;
    if (b > g) return 0;
    if (r > g && g > b) return 1;
    return -1;
}

}  // namespace

TEST_CASE("render --trajectory, 2D scene: every pixel has its node's class from min and max psi over the samples") {
    Sandbox box;
    // Along y = 0.5, between the occluders, 12 samples.
    std::string text = "# t x y\n";
    Trajectory<2> tr;
    for (int k = 0; k < 12; ++k) {
        const double t = k / 10.0, x = 0.2 + 0.6 * k / 11.0;
        char line[96];
        std::snprintf(line, sizeof line, "%.17g %.17g 0.5\n", t, x);
        text += line;
        tr.push_back({t, {x, 0.5}, 0});
    }
    writeText(box / "walk.txt", text);
    const int W = 640, H = 640;
    Result r = box.run("render '" + kScene2D +
                       "' --resolution 129 --trajectory walk.txt --camera 0.5,0.5,1.0 --size 640x640 --transparent "
                       "--hide field,occluder-outlines,visibility-contours,observer,colour-bar,trajectory,"
                       "visible-horizons,visible-terminators --screenshot c.png");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const Image img = readPng(box / "c.png");
    REQUIRE(img.width == W);
    REQUIRE(img.height == H);

    // The engine's classes on the same grid.
    Scene scene = loadScene(kScene2D);
    scene.resolution = glm::ivec3(129, 129, 1);
    const Grid2 g = scene.grid<2>();
    const Field2 phi = sampleLevelSet(g, scene.occluders2);
    CumulativeVisibility<2> acc;
    acc.reset(g);
    for (const auto& s : tr) acc.add(computeVisibility(phi, s.position, SweepOptions{VisibilityMethod::Sweep, 2}));
    const Field2 classes = acc.classes();
    auto classAt = [&](int i, int j) { return phi.at({i, j}) < 0.0f ? -1 : int(classes.at({i, j})); };

    PlanarView view;
    view.center = {0.5, 0.5};
    view.pixelsPerUnit = double(W) / 1.0;
    std::array<std::size_t, 3> checked{0, 0, 0};
    std::size_t wrong = 0, inside = 0, insideWrong = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const glm::dvec2 w = view.toWorld({x + 0.5, y + 0.5}, {W, H});
            if (!g.contains(w)) continue;
            const glm::dvec2 q = g.toIndex(w);
            const int i = int(std::lround(q.x)), j = int(std::lround(q.y));
            // Only pixels whose node and its 8 neighbours share one class (edges are a pixel wide).
            const int c = classAt(i, j);
            bool uniform = true;
            for (int dj = -1; dj <= 1 && uniform; ++dj)
                for (int di = -1; di <= 1 && uniform; ++di) {
                    const int ii = std::clamp(i + di, 0, g.n.x - 1), jj = std::clamp(j + dj, 0, g.n.y - 1);
                    uniform = classAt(ii, jj) == c;
                }
            if (!uniform) continue;
            const int shown = nearestClass(img.at(x, y));
            if (c < 0) {
                ++inside;
                insideWrong += shown != -1;
                continue;
            }
            ++checked[std::size_t(c)];
            wrong += shown != c;
        }
    const std::size_t total = checked[0] + checked[1] + checked[2];
    MESSAGE("2D: pixels checked: hidden always " << checked[0] << ", sometimes " << checked[1] << ", always "
                                                 << checked[2] << "; wrong " << wrong << "; inside occluders "
                                                 << inside << " (" << insideWrong << " drawn)");
    CHECK(checked[0] > 1000);
    CHECK(checked[1] > 1000);
    CHECK(checked[2] > 1000);
    CHECK(double(wrong) < 0.005 * double(total));  // (overlay text of other layers may cover a few)
    CHECK(inside > 1000);
    CHECK(double(insideWrong) < 0.005 * double(inside));
}

TEST_CASE("render --trajectory, default terrain: cells keep their class from viewshed --trajectory") {
    Sandbox box;
    // A "spy plane" 120 m above the ground from the south-west to the north-east.
    std::string text = "# t X Y height\n";
    for (int k = 0; k < 16; ++k) {
        const double u = k / 15.0;
        char line[128];
        std::snprintf(line, sizeof line, "%.17g %.17g %.17g 120\n", 4.0 * u, 1500.0 + 7000.0 * u, 2500.0 + 5000.0 * u);
        text += line;
    }
    writeText(box / "flight.txt", text);
    Result v = box.run("viewshed '" + kTerrain + "' --trajectory flight.txt --out counts.tif");
    REQUIRE_MESSAGE(v.code == 0, v.err);
    // Straight down on the centre of the 512 x 512 cells of 20 m.
    const int W = 800, H = 800;
    const glm::dvec3 eye(5120.0, 5119.0, 16000.0), target(5120.0, 5120.0, 0.0);
    Result r = box.run("render '" + kTerrain +
                       "' --exaggeration 1 --trajectory flight.txt --camera 5120,5119,16000,5120,5120,0 "
                       "--size 800x800 --transparent --hide observer,trajectory --screenshot t.png");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const Image img = readPng(box / "t.png");
    REQUIRE(img.width == W);

    const Dem counts = readDem(box / "counts.tif");
    const Dem dem = readDem(kTerrain);
    const Heightfield& f = dem.field;
    const std::vector<std::uint32_t> c32(counts.field.z.begin(), counts.field.z.end());
    const std::vector<TrajectoryClass> cls = classifyCounts(c32, 16);
    // The camera as `render --camera` sets it (gui_commands.cpp applyTerrainCamera).
    OrbitCamera cam;
    const glm::dvec3 d = eye - target;
    cam.target = target;
    cam.distance = glm::length(d);
    cam.yaw = std::atan2(d.y, d.x);
    cam.pitch = std::clamp(std::asin(d.z / cam.distance), -1.5697963, 1.5697963);
    cam.nearPlane = 100.0;
    cam.farPlane = 100000.0;
    const glm::dmat4 vp = cam.projectionD(double(W) / double(H)) * cam.viewD();
    std::array<std::size_t, 3> checked{0, 0, 0};
    std::size_t wrong = 0;
    for (int row = 2; row < f.ny - 2; row += 3)
        for (int col = 2; col < f.nx - 2; col += 3) {
            const TrajectoryClass c = cls[f.index(col, row)];
            bool uniform = true;
            for (int dr = -2; dr <= 2 && uniform; ++dr)
                for (int dc = -2; dc <= 2 && uniform; ++dc) uniform = cls[f.index(col + dc, row + dr)] == c;
            if (!uniform) continue;
            const glm::dvec4 p = vp * glm::dvec4((col + 0.5) * f.cellX, (f.ny - 1 - row + 0.5) * f.cellY,
                                                 double(f.z[f.index(col, row)]), 1.0);
            const int px = int((p.x / p.w + 1.0) * 0.5 * W), py = int((1.0 - p.y / p.w) * 0.5 * H);
            if (px < 0 || py < 0 || px >= W || py >= H) continue;
            ++checked[std::size_t(c)];
            wrong += terrainClass(img.at(px, py)) != int(c);
        }
    const std::size_t total = checked[0] + checked[1] + checked[2];
    MESSAGE("terrain: cells checked: hidden always " << checked[0] << ", sometimes " << checked[1] << ", always "
                                                     << checked[2] << "; wrong " << wrong);
    CHECK(checked[0] > 100);
    CHECK(checked[1] > 100);
    CHECK(checked[2] > 20);
    CHECK(double(wrong) < 0.01 * double(total));
}

TEST_CASE("render --trajectory errors: a sample the observer cannot take names FILE:LINE, no picture") {
    Sandbox box;
    writeText(box / "bad.txt", "0 0.3 0.5\n0.1 0.6 0.6\n");  // (0.6, 0.6): the centre of a circle
    Result r = box.run("render '" + kScene2D + "' --resolution 65 --trajectory bad.txt --screenshot x.png");
    CHECK(r.code != 0);
    CHECK(r.err.find("bad.txt:2: ") != std::string::npos);
    CHECK(r.err.find("inside an occluder") != std::string::npos);
    writeText(box / "short.txt", "0 0.3 0.5\n0.1 0.6\n");
    r = box.run("render '" + kScene2D + "' --resolution 65 --trajectory short.txt --screenshot x.png");
    CHECK(r.code != 0);
    CHECK(r.err.find("short.txt:2: expected \"t x y\" (3 numbers), got 2 values") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(box / "x.png"));
}

#ifdef VANTAGE_HAVE_GUI
TEST_CASE("viewer: record while the observer moves, accumulate every frame, play back to the end") {
    gui::GlWindow window(gui::WindowOptions::hidden({480, 320}));
    Scene scene = loadScene(kScene2D);
    scene.resolution = glm::ivec3(65, 65, 1);
    gui::Viewer viewer(window, scene, FrameRequest{});
    viewer.waitUntilReady();
    gui::TrajectoryTool& tool = viewer.trajectory();
    gui::TrajectoryRecorder& rec = tool.recorder();
    tool.record(0.0);  // (the frame clock is ImGui's; the samples are timed from here)
    CHECK(tool.busy());
    int moves = 0;
    for (int k = 0; k <= 10; ++k) {
        moves += viewer.tryMoveObserver({0.25 + 0.05 * k, 0.5, 0.0});
        viewer.frame({}, true);  // waits for the frame's result: one accumulated per frame
    }
    CHECK(moves == 11);
    tool.stop();
    viewer.frame({}, true);
    CHECK_FALSE(tool.busy());
    CHECK(rec.samples().size() >= 2);
    CHECK(rec.samples().back().position == glm::dvec3(0.75, 0.5, 0.0));
    CHECK(tool.accumulatedFrames() >= 11);
    const auto n = tool.classCounts();
    CHECK(n[0] > 0);
    CHECK(n[1] > 0);  // the observer moved: some nodes seen from part of the path only
    CHECK(n[2] > 0);
    CHECK(n[0] + n[1] + n[2] == 65u * 65u);
    render::ViewLayer* layer = viewer.mode()->layers().findKey("cumulative");
    REQUIRE(layer != nullptr);
    CHECK(layer->hasData());
    CHECK(viewer.mode()->layers().findKey("trajectory")->hasData());

    // Played back fast: the observer follows the samples to the last one, frames accumulated again.
    rec.speed = 50.0;
    viewer.tryMoveObserver({0.25, 0.5, 0.0});
    viewer.frame({}, true);
    REQUIRE(tool.play(ImGui::GetTime()));
    CHECK(tool.accumulatedFrames() == 0);
    for (int i = 0; i < 2000 && tool.busy(); ++i) viewer.frame({}, true);
    CHECK_FALSE(tool.busy());
    CHECK(rec.finished());
    viewer.waitIdle();
    viewer.frame({}, true);
    CHECK(glm::length(viewer.observer() - glm::dvec3(0.75, 0.5, 0.0)) < 1e-9);
    CHECK(tool.accumulatedFrames() >= 1);
    // Saved and loaded back: the same samples.
    Sandbox box;
    REQUIRE(rec.save(box / "rec.txt"));
    const auto saved = rec.samples();
    tool.load(box / "rec.txt");
    REQUIRE(rec.samples().size() == saved.size());
    CHECK(rec.samples().back().position == saved.back().position);
    CHECK(rec.samples().back().t == saved.back().t);
}

TEST_CASE("viewer, terrain: the cells visited while recording give the classes of cumulativeViewshed") {
    gui::GlWindow window(gui::WindowOptions::hidden({480, 320}));
    gui::Viewer viewer(window, gui::defaultTerrainSource(), FrameRequest{});
    viewer.waitUntilReady();
    gui::TerrainMode& t = *viewer.terrainMode();
    gui::TrajectoryTool& tool = viewer.trajectory();
    tool.record(0.0);
    std::vector<ObserverSpec> visited;
    t.viewshedOptions().observerHeight = 40.0;
    for (int k = 0; k < 8; ++k) {
        const glm::ivec2 cell(200 + 8 * k, 300 - 4 * k);
        REQUIRE(t.moveObserverCell(cell));
        viewer.frame({}, true);
        visited.push_back({cell, 40.0});
    }
    tool.stop();
    viewer.frame({}, true);
    CHECK(tool.accumulatedFrames() == 8);
    REQUIRE(tool.recorder().samples().size() == 8);
    // The samples are the cells' georeferenced centres at the eye height (the --trajectory format).
    const Dem& dem = t.model()->dem;
    const glm::dvec2 c0 = cellCentre(dem.info, 200, 300);
    CHECK(tool.recorder().samples().front().position == glm::dvec3(c0, 40.0));
    const std::vector<std::uint32_t> counts = cumulativeViewshed(dem.field, visited, t.viewshedOptions());
    const std::vector<TrajectoryClass> cls = classifyCounts(counts, 8);
    std::array<std::size_t, 3> want{0, 0, 0};
    for (std::size_t i = 0; i < cls.size(); ++i)
        if (dem.field.z[i] == dem.field.z[i]) ++want[std::size_t(cls[i])];
    CHECK(tool.classCounts() == want);
    CHECK(want[0] > 0);
    CHECK(want[1] > 0);
    CHECK(want[2] > 0);
    CHECK(viewer.mode()->layers().findKey("cumulative")->hasData());
}
#endif  // VANTAGE_HAVE_GUI
