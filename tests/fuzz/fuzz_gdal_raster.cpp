// libFuzzer target: the GDAL-module path of readDem (engine/io/raster_io.h; the module
// libvantage_gdal.so, loaded on demand), through ESRI ASCII grids (.asc: a text header GDAL
// parses, then the values).
#include "fuzz_input.h"

#include "engine/io/raster_io.h"

using namespace vantage;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string path = fuzz::inputDir().write("in.asc", data, size);
    fuzz::expectCleanError([&] { (void)readDem(path, 1); });
    return 0;
}
