// libFuzzer target: the GeoTIFF fast path (engine/io/geotiff.h: libtiff plus the hand-written
// GeoKey parsing). nullopt (not for the fast path) and InputError are both clean outcomes.
#include "fuzz_input.h"

#include "engine/io/geotiff.h"

using namespace vantage;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string path = fuzz::inputDir().write("in.tif", data, size);
    fuzz::expectCleanError([&] { (void)geotiff::readGeoTiff(path, 1); });
    return 0;
}
