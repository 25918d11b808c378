// Every input the fuzz targets (tests/fuzz, scripts/fuzz) found a defect with is kept in
// tests/fuzz/regressions/TARGET/ and must now be refused cleanly: the loader throws InputError
// naming the file (no crash, no sanitizer report, no huge allocation: the ASan/UBSan pass of
// scripts/test runs this too).
#include "engine/error.h"
#include "engine/io/geotiff.h"
#include "engine/io/raster_io.h"
#include "engine/io/scene.h"
#include "engine/io/volume_io.h"
#include "engine/trajectory.h"

#include <doctest/doctest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include <sys/resource.h>

using namespace vantage;
namespace fs = std::filesystem;

TEST_CASE("fuzz regressions: each found input is refused with an InputError naming the file") {
    const std::map<std::string, std::function<void(const std::string&)>> loaders = {
        {"png_heightmap", [](const std::string& p) { (void)readPngHeightmap(p, 1.0, 1.0); }},
        // The fast path may decline (nullopt: GDAL's turn); readDem, which runs it first, must refuse.
        {"geotiff", [](const std::string& p) { (void)geotiff::readGeoTiff(p, 1), (void)readDem(p, 1); }},
        {"gdal_raster", [](const std::string& p) { (void)readDem(p, 1); }},
        {"scene_json", [](const std::string& p) { (void)loadScene(p); }},
        {"trajectory", [](const std::string& p) { (void)readTrajectory<3>(p); }},
        {"volume", [](const std::string& p) { (void)readVolume<3>(p); }},
    };
    const fs::path root = fs::path(VANTAGE_SOURCE_DIR) / "tests/fuzz/regressions";
    // Peak resident memory (KiB), to see that no input made a loader fill a buffer of its declared
    // size: several of them declare 1-6 GB of cells in a few hundred bytes.
    auto peakKiB = [] {
        rusage u{};
        getrusage(RUSAGE_SELF, &u);
        return long(u.ru_maxrss);
    };
    const long peakBefore = peakKiB();
    int count = 0;
    for (const auto& dir : fs::directory_iterator(root)) {
        const std::string target = dir.path().filename().string();
        REQUIRE_MESSAGE(loaders.count(target) == 1, "no loader for regressions/" << target);
        for (const auto& file : fs::directory_iterator(dir.path())) {
            const std::string path = file.path().string();
            CAPTURE(path);
            std::string message;
            try {
                loaders.at(target)(path);
            } catch (const InputError& e) {
                message = e.what();
            }
            CHECK(message.find(path) != std::string::npos);
            MESSAGE(target << ": " << message);
            ++count;
        }
    }
    CHECK(count >= 1);
    MESSAGE("peak resident memory grew by " << (peakKiB() - peakBefore) / 1024 << " MiB over the regressions");
    CHECK(peakKiB() - peakBefore < 256 * 1024);
}
