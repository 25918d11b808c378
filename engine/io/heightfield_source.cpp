#include "engine/io/heightfield_source.h"

#include "engine/error.h"
#include "engine/io/raster_io.h"

#include <cstdint>
#include <string>

namespace vantage {

Heightfield resampleHeightfield(const Heightfield& in, const HeightfieldOccluder::Source& source) {
    const bool cropped = source.crop[2] > 0;
    int c0 = 0, r0 = 0, nc = in.nx, nr = in.ny;
    if (cropped) {
        const auto& c = source.crop;
        if (std::int64_t(c[0]) + c[2] > in.nx || std::int64_t(c[1]) + c[3] > in.ny)
            throw InputError("crop", "crop", "the crop [" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " +
                                 std::to_string(c[2]) + ", " + std::to_string(c[3]) +
                                 "] does not fit in the raster of " + std::to_string(in.nx) + " x " +
                                 std::to_string(in.ny) + " cells");
        c0 = c[0], r0 = c[1], nc = c[2], nr = c[3];
    }
    const int k = source.stride;
    Heightfield out;
    out.nx = (nc + k - 1) / k;
    out.ny = (nr + k - 1) / k;
    if (out.nx < 2 || out.ny < 2)
        throw InputError(cropped ? "crop" : "file", cropped ? "crop" : "file",
                         "the heightfield needs at least 2 x 2 cells, got " + std::to_string(out.nx) + " x " +
                             std::to_string(out.ny) + (k > 1 ? " (after the stride)" : ""));
    const double cx = source.cellSize > 0.0 ? source.cellSize : in.cellX;
    const double cy = source.cellSize > 0.0 ? source.cellSize : in.cellY;
    out.cellX = cx * k;
    out.cellY = cy * k;
    out.z.resize(out.count());
    bool anyValid = false;
    for (int r = 0; r < out.ny; ++r)
        for (int c = 0; c < out.nx; ++c) {
            const float z = in.z[in.index(c0 + c * k, r0 + r * k)];
            anyValid = anyValid || z == z;
            out.z[out.index(c, r)] = z == z ? float(z * source.verticalScale) : z;
        }
    if (!anyValid) throw InputError("file", "file", "every cell of the heightfield is nodata");
    return out;
}

std::shared_ptr<const Heightfield> loadHeightfield(const HeightfieldOccluder::Source& source) {
    Dem dem;
    try {
        dem = readDemOrHeightmap(source.file, source.cellSize > 0.0 ? source.cellSize : 1.0, 1.0);
    } catch (const InputError& e) {
        throw InputError("file", "file", e.what());
    }
    return std::make_shared<const Heightfield>(resampleHeightfield(dem.field, source));
}

}  // namespace vantage
