// libFuzzer target: volumes (engine/io/volume_io.h): VTK legacy files, and .raw + .json pairs.
// The first byte picks the format and, for .raw, the next two give the JSON header's length
// (the rest of the input is the raw data).
#include "fuzz_input.h"

#include "engine/io/volume_io.h"

using namespace vantage;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const bool three = data[0] & 2;
    if ((data[0] & 1) == 0) {
        const std::string path = fuzz::inputDir().write("in.vtk", data + 1, size - 1);
        fuzz::expectCleanError([&] {
            if (three) (void)readVolume<3>(path);
            else (void)readVolume<2>(path);
        });
        return 0;
    }
    if (size < 3) return 0;
    const std::size_t headerLen = std::min<std::size_t>(size - 3, std::size_t(data[1]) | std::size_t(data[2]) << 8);
    fuzz::inputDir().write("in.json", data + 3, headerLen);
    const std::string path = fuzz::inputDir().write("in.raw", data + 3 + headerLen, size - 3 - headerLen);
    fuzz::expectCleanError([&] {
        if (three) (void)readVolume<3>(path);
        else (void)readVolume<2>(path);
    });
    return 0;
}
