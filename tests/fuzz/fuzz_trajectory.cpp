// libFuzzer target: trajectory files (engine/trajectory.h, readTrajectory: "t x y [z]" lines).
#include "fuzz_input.h"

#include "engine/trajectory.h"

using namespace vantage;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const std::string path = fuzz::inputDir().write("in.txt", data + 1, size - 1);
    fuzz::expectCleanError([&] {
        if (data[0] & 1) (void)readTrajectory<3>(path);
        else (void)readTrajectory<2>(path);
    });
    return 0;
}
