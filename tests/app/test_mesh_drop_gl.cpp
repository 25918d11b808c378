// The viewer opens triangle meshes (issue 11, docs/meshes.md): a mesh file dropped on the window
// (or typed into the panel: both end in Viewer::openFile) becomes a scene with that mesh as its
// only occluder (meshScene), and a mesh that encloses nothing is refused with its reason while
// the current scene stays. Needs a display (label "gl").
#ifdef VANTAGE_HAVE_GUI
#include "app/gui/gl_window.h"
#include "app/gui/viewer.h"
#include "engine/io/mesh_source.h"
#include "engine/io/scene.h"

#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>

using namespace vantage;
using namespace vantage::gui;

TEST_CASE("viewer: a dropped mesh file opens as a scene around the mesh, an open sheet is refused") {
    const std::string cube = std::string(VANTAGE_SOURCE_DIR) + "/assets/meshes/cube.obj";
    // meshScene itself (GL-free): the domain around the unit cube, the observer in free space.
    const Scene s = meshScene(cube, 65);
    REQUIRE(s.occluders3.meshes.size() == 1);
    CHECK(s.domainMin.x == doctest::Approx(-0.15));
    CHECK(s.domainMin.z == doctest::Approx(-0.15));
    CHECK(s.domainMax.x >= 1.15 - 1e-12);
    CHECK(s.resolution.x == 65);
    CHECK(s.occluders3.phi(s.observer) > 0.0);

    vantage::testing::TempDir tmp("mesh_drop");
    GlWindow window(WindowOptions::hidden({480, 320}));
    Viewer viewer(window, parseScene(R"({"dimension": 3, "resolution": 17, "observer": [0.1, 0.5, 0.5]})", "empty.json"),
                  FrameRequest{});
    viewer.waitUntilReady();

    viewer.drop({cube});
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    CHECK(viewer.openError().empty());
    REQUIRE(viewer.sceneMode() != nullptr);
    REQUIRE(viewer.sceneMode()->model() != nullptr);
    CHECK(viewer.mode()->source().find("cube.obj") != std::string::npos);
    viewer.frame();  // draws

    // One triangle: encloses nothing (found when phi is sampled, on the worker).
    const auto sheet = tmp.path / "sheet.obj";
    std::ofstream(sheet) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    viewer.drop({sheet.string()});
    viewer.frame();
    REQUIRE(viewer.waitIdle());
    CHECK(viewer.openError().find("encloses nothing") != std::string::npos);
    CHECK(viewer.mode()->source().find("cube.obj") != std::string::npos);  // the cube stays
    viewer.frame();
}
#endif
