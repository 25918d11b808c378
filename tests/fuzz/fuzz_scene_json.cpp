// libFuzzer target: scene files (engine/io/scene.h, loadScene), including the heightfield, mesh
// and raster files they name: the input is written as scene.json next to small files the seeds
// reference (h.asc, a 3 x 3 DEM; cube.obj), so references resolve.
#include "fuzz_input.h"

#include "engine/io/scene.h"

#include <cstdint>

using namespace vantage;

namespace {
const char kAsc[] = "ncols 3\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n0 1 2\n3 4 5\n6 7 8\n";  // a 3 x 3 DEM
const char kCube[] =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
    "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const bool ready = [] {
        fuzz::inputDir().write("h.asc", reinterpret_cast<const std::uint8_t*>(kAsc), sizeof kAsc - 1);
        fuzz::inputDir().write("cube.obj", reinterpret_cast<const std::uint8_t*>(kCube), sizeof kCube - 1);
        return true;
    }();
    (void)ready;
    const std::string path = fuzz::inputDir().write("scene.json", data, size);
    fuzz::expectCleanError([&] { (void)loadScene(path); });
    return 0;
}
