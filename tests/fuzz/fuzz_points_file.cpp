// libFuzzer target: the command line's points and observers files (app/cli): `query --points`
// and `track --points` (readPointsFile, from a file and from a stream), `solve/query/gui
// --observers` (readObserversFile), `viewshed --observers` (readTerrainObserversFile). All are
// "numbers per line, spaces/tabs/commas, # comments" readers of files typed by hand or exported
// from spreadsheets. The first byte picks the reader and the dimension.
#include "fuzz_input.h"

#include "app/cli/observers_cli.h"
#include "app/cli/query.h"
#include "app/cli/viewshed.h"

#include <sstream>

using namespace vantage;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const std::string path = fuzz::inputDir().write("in.txt", data + 1, size - 1);
    const int dim = (data[0] & 1) ? 3 : 2;
    fuzz::expectCleanError([&] {
        switch ((data[0] >> 1) % 4) {
        case 0: {
            std::istringstream none;
            (void)cli::readPointsFile(path, none, dim);
            break;
        }
        case 1: {
            std::istringstream in(std::string(reinterpret_cast<const char*>(data + 1), size - 1));
            (void)cli::readPointsFile("-", in, dim);
            break;
        }
        case 2: (void)cli::readObserversFile(path, dim); break;
        default: (void)cli::readTerrainObserversFile(path); break;
        }
    });
    return 0;
}
