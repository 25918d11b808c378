// libFuzzer target: PNG heightmaps (engine/io/raster_io.h, readPngHeightmap: stb_image).
#include "fuzz_input.h"

#include "engine/io/raster_io.h"

using namespace vantage;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string path = fuzz::inputDir().write("in.png", data, size);
    fuzz::expectCleanError([&] { (void)readPngHeightmap(path, 1.0, 1.0); });
    return 0;
}
