// The interactive viewer (app/gui) driven directly, in a hidden window (needs a display: the "gl"
// label runs under xvfb-run): the observer's validation (outside the domain, inside an occluder:
// refused, last valid kept, the reason shown), a drag through the InputController (on the plane
// facing the camera), keys, opening good and bad scene files (and dropping them on the window: the
// handler, which xdotool cannot reach), the registered layers, numbered screenshots with scale
// and transparency; and the GL-free helpers (percentiles, history, surface tracing, path of the
// benchmark, size parsing). The workers' job functions are tested GL-free in test_scene_jobs.cpp
// and test_terrain_jobs.cpp.
//
// Built only with the app (VANTAGE_HAVE_GUI, set where app/gui/CMakeLists.txt links vantage_gui).
#ifdef VANTAGE_HAVE_GUI

#include "app/gui/bench.h"
#include "app/gui/frame_stats.h"
#include "app/gui/gl_window.h"
#include "app/gui/gui_commands.h"
#include "app/gui/input_controller.h"
#include "app/gui/screenshot.h"
#include "app/gui/viewer.h"
#include "engine/error.h"
#include "engine/io/scene.h"

#include <doctest/doctest.h>
#include <stb/stb_image.h>  // libstb (Debian) contains the implementation

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

using namespace vantage;
using namespace vantage::gui;
namespace fs = std::filesystem;

namespace {

const char* kBoxScene = R"({
  "dimension": 3,
  "domain": {"min": [0, 0, 0], "max": [1, 1, 1]},
  "resolution": 33,
  "occluders": [{"type": "box", "min": [0.35, 0.3, 0.0], "max": [0.55, 0.7, 0.6]}],
  "observer": [0.15, 0.5, 0.3]
})";

const char* kScene2D = R"({
  "dimension": 2,
  "resolution": 65,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.2}],
  "observer": [0.1, 0.5]
})";

struct TempDir {
    fs::path dir;
    TempDir() {
        std::string tmpl = (fs::temp_directory_path() / "vantage_viewer_XXXXXX").string();
        REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
        dir = tmpl;
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    fs::path write(const std::string& name, const std::string& text) const {
        std::ofstream(dir / name) << text;
        return dir / name;
    }
};

WindowOptions hiddenWindow() { return WindowOptions::hidden({480, 320}); }

Scene boxScene() { return parseScene(kBoxScene, "box.json"); }

glm::dvec2 toPixel(Viewer& v, const glm::dvec3& p) {
    glm::ivec2 vp = v.sceneRect().size;
    const OrbitCamera& cam = v.camera().orbit;
    glm::dvec4 c = cam.projectionD(double(vp.x) / vp.y) * cam.viewD() * glm::dvec4(p, 1.0);
    return {(c.x / c.w + 1.0) * 0.5 * vp.x, (1.0 - c.y / c.w) * 0.5 * vp.y};
}

}  // namespace

TEST_CASE("viewer: an observer outside the domain or inside an occluder is refused and the last one kept") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, boxScene(), FrameRequest{});
    viewer.waitUntilReady();
    const glm::dvec3 start = viewer.observer();
    CHECK(start == glm::dvec3(0.15, 0.5, 0.3));
    REQUIRE(viewer.sceneMode()->result() != nullptr);

    CHECK_FALSE(viewer.tryMoveObserver({1.2, 0.5, 0.3}));
    CHECK(viewer.observer() == start);
    CHECK(viewer.observerStatus().find("outside the domain") != std::string::npos);

    CHECK_FALSE(viewer.tryMoveObserver({0.45, 0.5, 0.3}));  // inside the box
    CHECK(viewer.observer() == start);
    CHECK(viewer.observerStatus().find("occluder") != std::string::npos);

    CHECK(viewer.tryMoveObserver({0.15, 0.2, 0.5}));
    CHECK(viewer.observerStatus().empty());
    REQUIRE(viewer.waitIdle());
    CHECK(viewer.sceneMode()->result()->observer == glm::dvec3(0.15, 0.2, 0.5));
}

TEST_CASE("viewer: dragging the observer moves it on the plane facing the camera, keys move it by a cell") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, boxScene(), FrameRequest{});
    viewer.waitUntilReady();
    viewer.frame();
    const glm::dvec3 start = viewer.observer();
    const glm::dvec3 forward = viewer.camera().orbit.forward();

    InputContext ctx = viewer.inputContext();
    glm::dvec2 px = toPixel(viewer, start);
    viewer.input().mouseDown(MouseButton::Left, px, false, ctx);
    REQUIRE(viewer.input().draggingObserver());
    viewer.input().mouseMove(px + glm::dvec2(0.0, -25.0), ctx);  // up on the screen
    viewer.input().mouseUp(MouseButton::Left, ctx);
    const glm::dvec3 moved = viewer.observer();
    CHECK(glm::length(moved - start) > 0.01);
    CHECK(std::abs(glm::dot(moved - start, forward)) < 1e-6);  // stayed in the drag plane
    CHECK(moved.z > start.z);                                  // screen up is world up-ish here

    // A left press away from the sphere orbits the camera instead.
    ctx = viewer.inputContext();
    const double yaw = viewer.camera().orbit.yaw;
    viewer.input().mouseDown(MouseButton::Left, {2.0, 2.0}, false, ctx);
    CHECK_FALSE(viewer.input().draggingObserver());
    viewer.input().mouseMove({40.0, 2.0}, ctx);
    viewer.input().mouseUp(MouseButton::Left, ctx);
    CHECK(viewer.camera().orbit.yaw != doctest::Approx(yaw));
    CHECK(viewer.observer() == moved);

    // PageUp raises the observer by one grid cell (h = 1/32).
    ctx = viewer.inputContext();
    viewer.input().key(GLFW_KEY_PAGE_UP, false, ctx);
    CHECK(viewer.observer().z == doctest::Approx(moved.z + 1.0 / 32.0));
    ctx = viewer.inputContext();
    viewer.input().key(GLFW_KEY_PAGE_UP, true, ctx);  // shift: ten cells
    CHECK(viewer.observer().z == doctest::Approx(moved.z + 11.0 / 32.0));
    REQUIRE(viewer.waitIdle());
    CHECK(viewer.sceneMode()->result()->observer == viewer.observer());
}

TEST_CASE("viewer: a bad scene file shows an error and leaves the current scene untouched") {
    TempDir tmp;
    GlWindow window(hiddenWindow());
    Viewer viewer(window, boxScene(), FrameRequest{});
    viewer.waitUntilReady();
    const SceneModel* model = viewer.sceneMode()->model();
    const FrameResult* result = viewer.sceneMode()->result();

    viewer.openFile(tmp.write("broken.json", "{\"dimension\": 3,").string());
    CHECK(viewer.openError().find("broken.json") != std::string::npos);
    viewer.openFile((tmp.dir / "missing.json").string());
    CHECK(viewer.openError().find("missing.json") != std::string::npos);
    // Parses, but its observer is inside the occluder: fails when built, on the worker.
    std::string inside = kBoxScene;
    inside.replace(inside.find("[0.15, 0.5, 0.3]"), 16, "[0.45, 0.5, 0.3]");
    viewer.openFile(tmp.write("inside.json", inside).string());
    REQUIRE(viewer.waitIdle());
    CHECK(viewer.openError().find("occluder") != std::string::npos);
    CHECK(viewer.sceneMode()->model() == model);
    CHECK(viewer.sceneMode()->result() == result);
    viewer.frame();  // still draws

    viewer.openFile(tmp.write("flat.json", kScene2D).string());
    REQUIRE(viewer.waitIdle());
    CHECK(viewer.openError().empty());
    REQUIRE(viewer.sceneMode()->model() != nullptr);
    CHECK(viewer.sceneMode()->model()->dimension == 2);
    CHECK(viewer.observer() == glm::dvec3(0.1, 0.5, 0.0));
    viewer.frame();

    // Dropped on the window (GLFW's drop callback ends in Viewer::drop): the last file wins.
    viewer.drop({tmp.write("dropped_2d.json", kScene2D).string(), tmp.write("dropped_3d.json", kBoxScene).string()});
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    CHECK(viewer.openError().empty());
    CHECK(viewer.sceneMode()->model()->dimension == 3);
    CHECK(viewer.mode()->source().find("dropped_3d.json") != std::string::npos);
}

TEST_CASE("viewer: the scene mode's layers are registered, listed and switchable") {
    GlWindow window(hiddenWindow());
    Viewer viewer(window, boxScene(), FrameRequest{});
    viewer.waitUntilReady();
    SceneMode& mode = *viewer.sceneMode();
    std::vector<std::string> names;
    for (const auto& l : mode.layers().all()) names.emplace_back(l->name());
    CHECK(names == std::vector<std::string>{"occluders {phi = 0}", "slice through psi",
                                            "cumulative {hidden always / sometimes / always visible}", "observer",
                                            "domain box", "visible horizons", "visible terminators",
                                            "hidden horizons", "hidden terminators", "contour velocities",
                                            "static contours", "emergence times", "re-seed notes",
                                            "shadow boundary {psi = 0}", "shadow surface {psi~ = 0}", "colour bar",
                                            "trajectory"});
    // Their short names (render/gui --show, --hide) are unique.
    std::set<std::string> keys;
    for (const auto& n : names) keys.insert(render::layerKey(n));
    CHECK(keys.size() == names.size());
    CHECK(render::layerKey("shadow surface {psi~ = 0}") == "shadow-surface");
    CHECK(mode.layers().findKey("slice-through-psi") == mode.slice());
    REQUIRE(mode.shadowBoundary()->triangleCount() > 0);
    viewer.frame();
    const render::Image with = viewer.capture({240, 160}, 1.0f, false, false);

    // Hiding the shadow boundary: the next frame is solved without meshing it, and the picture
    // changes; showing it again brings it back.
    mode.layers().find("shadow boundary {psi = 0}")->visible = false;
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    viewer.frame();
    CHECK(mode.result()->shadowBoundary.triangleCount() == 0);
    const render::Image without = viewer.capture({240, 160}, 1.0f, false, false);
    CHECK(with.rgba != without.rgba);
    mode.layers().find("shadow boundary {psi = 0}")->visible = true;
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    CHECK(mode.result()->shadowBoundary.triangleCount() > 0);

    // Every layer hidden: only the background is left (one colour per row: the vertical gradient).
    for (const auto& l : mode.layers().all()) l->visible = false;
    const render::Image empty = viewer.capture({240, 160}, 1.0f, false, false);
    bool rowsUniform = true;
    for (int y = 0; y < empty.height; ++y)
        for (int x = 1; x < empty.width; ++x)
            for (int c = 0; c < 4; ++c)
                rowsUniform &= empty.rgba[std::size_t(4 * (y * empty.width + x) + c)] ==
                               empty.rgba[std::size_t(4 * (y * empty.width) + c)];
    CHECK(rowsUniform);
}

TEST_CASE("viewer: screenshots are numbered, never overwrite, honour scale and transparency") {
    TempDir tmp;
    GlWindow window(hiddenWindow());
    Viewer viewer(window, boxScene(), FrameRequest{});
    viewer.waitUntilReady();
    viewer.frame();
    ScreenshotSettings& s = viewer.screenshotSettings();
    s.directory = tmp.dir.string();
    s.scale = 2;
    s.transparent = true;
    std::ofstream(tmp.dir / "screenshot_000002.png") << "not mine";  // must survive

    viewer.requestScreenshot();
    viewer.frame();
    viewer.requestScreenshot();
    viewer.frame();
    viewer.finishScreenshots();
    CHECK(viewer.screenshotStatus().find("wrote") != std::string::npos);
    REQUIRE(fs::exists(tmp.dir / "screenshot_000001.png"));
    REQUIRE(fs::exists(tmp.dir / "screenshot_000003.png"));
    CHECK(fs::file_size(tmp.dir / "screenshot_000002.png") == 8);

    int w = 0, h = 0, n = 0;
    unsigned char* px = stbi_load((tmp.dir / "screenshot_000001.png").string().c_str(), &w, &h, &n, 4);
    REQUIRE(px != nullptr);
    glm::ivec2 fb = window.framebufferSize();
    CHECK(w == 2 * fb.x);
    CHECK(h == 2 * fb.y);
    CHECK(int(px[3]) == 0);  // top-left corner: background, transparent
    stbi_image_free(px);
}

TEST_CASE("helpers: percentiles, timing history, screenshot names, sizes") {
    CHECK(percentile({}, 50) == 0.0);
    CHECK(percentile({3.0, 1.0, 2.0}, 50) == 2.0);
    CHECK(percentile({1.0, 2.0, 3.0, 4.0}, 50) == 2.5);
    CHECK(percentile({1.0, 2.0, 3.0, 4.0, 5.0}, 95) == doctest::Approx(4.8));
    CHECK(percentile({7.0}, 95) == 7.0);

    TimingHistory h(3);
    for (double v : {1.0, 2.0, 3.0, 4.0}) h.push(Stage::Solve, v);
    CHECK(h.series(Stage::Solve) == std::vector<float>{2.0f, 3.0f, 4.0f});  // oldest first, capacity kept
    CHECK(h.last(Stage::Solve) == 4.0);
    CHECK(h.mean(Stage::Solve) == doctest::Approx(3.0));
    CHECK(h.size(Stage::Render) == 0);

    TempDir tmp;
    int counter = 1;
    std::string a = nextScreenshotPath(tmp.dir.string(), counter);
    CHECK(fs::path(a).filename() == "screenshot_000001.png");
    std::ofstream(tmp.dir / "screenshot_000002.png") << "x";
    std::string b = nextScreenshotPath(tmp.dir.string(), counter);
    CHECK(fs::path(b).filename() == "screenshot_000003.png");

    CHECK(parseSizeOption("--size", "640x480") == glm::ivec2(640, 480));
    CHECK_THROWS_AS(parseSizeOption("--size", "640"), InputError);
    CHECK_THROWS_AS(parseSizeOption("--size", "0x480"), InputError);
    CHECK_THROWS_AS(parseSizeOption("--size", "640x48a"), InputError);
    CHECK_THROWS_AS(parseSizeOption("--size", "99999x10"), InputError);
}

TEST_CASE("helpers: surface drag tracing, benchmark path") {
    // phi of a slab z < 0.2 (exact signed distance), on a 21^3 grid.
    Field3 phi(Grid3::fromDomain({0, 0, 0}, {1, 1, 1}, {21, 21, 21}));
    for (std::size_t i = 0; i < phi.values.size(); ++i) phi.values[i] = float(phi.grid.node(phi.grid.coord(i)).z - 0.2);
    Ray down{{0.5, 0.5, 2.0}, {0.0, 0.0, -1.0}};
    auto hit = traceLevel(phi, down, 0.1);
    REQUIRE(hit);
    CHECK(hit->z == doctest::Approx(0.3).epsilon(0.01));  // phi = 0.1 above the slab
    Ray away{{0.5, 0.5, 2.0}, {0.0, 0.0, 1.0}};
    CHECK_FALSE(traceLevel(phi, away, 0.1));

    // Benchmark path: the longest free symmetric segment along x or y, within 30 % of the domain.
    Scene s = boxScene();
    SceneModel m = buildSceneModel(s);
    DragPath p = chooseDragPath(m, {0.15, 0.5, 0.3});
    CHECK(p.axis == 1);  // along y (x runs into the box at 0.35)
    CHECK(p.amplitude == doctest::Approx(0.3).epsilon(0.05));
    CHECK(dragPathPoint(p, 0, 10) == glm::dvec3(0.15, 0.5, 0.3));
}

#endif  // VANTAGE_HAVE_GUI
