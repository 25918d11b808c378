#include "engine/heightfield_lod.h"

#include "engine/error.h"
#include "engine/parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace vantage {

Heightfield decimateByFactor(const Heightfield& field, int k, int threads) {
    if (k < 1) throw InputError("decimation: the factor must be at least 1, got " + std::to_string(k));
    if (field.nx < 0 || field.ny < 0 || field.z.size() != field.count())
        throw InputError("decimation: the heightfield's heights do not fill its " + std::to_string(field.nx) + " x " +
                         std::to_string(field.ny) + " cells");
    if (k == 1) return field;
    Heightfield d;
    d.nx = (field.nx + k - 1) / k;
    d.ny = (field.ny + k - 1) / k;
    d.cellX = field.cellX * k;
    d.cellY = field.cellY * k;
    d.z.assign(d.count(), std::numeric_limits<float>::quiet_NaN());
    // One coarse row at a time: its k fine rows are summed into per-column accumulators (the
    // fine raster is read once, in order; double sums: a block of 64 x 64 heights of 4000 m
    // adds up exactly enough that a constant block's mean is the constant). Coarse rows are dealt
    // round-robin to the threads; each cell is one thread's, summed in the same order whatever
    // the thread count.
    const int T = std::max(1, std::min(parallel::resolveThreads(threads), d.ny));
    parallel::runThreads(T, [&](int tid) {
        std::vector<double> sum(std::size_t(d.nx));
        std::vector<int> count(std::size_t(d.nx));
        for (int R = tid; R < d.ny; R += T) {
            std::fill(sum.begin(), sum.end(), 0.0);
            std::fill(count.begin(), count.end(), 0);
            const int r1 = std::min((R + 1) * k, field.ny);
            for (int r = R * k; r < r1; ++r) {
                const float* row = field.z.data() + field.index(0, r);
                for (int C = 0; C < d.nx; ++C) {
                    const int c1 = std::min((C + 1) * k, field.nx);
                    double s = 0.0;
                    int n = 0;
                    for (int c = C * k; c < c1; ++c) {
                        const float v = row[c];
                        if (v == v) {  // not NaN (nodata)
                            s += double(v);
                            ++n;
                        }
                    }
                    sum[std::size_t(C)] += s;
                    count[std::size_t(C)] += n;
                }
            }
            float* out = d.z.data() + d.index(0, R);
            for (int C = 0; C < d.nx; ++C)
                if (count[std::size_t(C)] > 0) out[C] = float(sum[std::size_t(C)] / double(count[std::size_t(C)]));
        }
    });
    return d;
}

void decimateGeoTransform(const double fine[6], int k, double coarse[6]) {
    coarse[0] = fine[0];
    coarse[3] = fine[3];
    for (int i : {1, 2, 4, 5}) coarse[i] = fine[i] * double(k);
}

Dem decimateDem(const Dem& dem, int k) {
    Dem d;
    d.field = decimateByFactor(dem.field, k);
    d.info = dem.info;
    decimateGeoTransform(dem.info.geoTransform, k, d.info.geoTransform);
    return d;
}

int lodFactorFor(int nx, int ny, std::size_t maxCells) {
    maxCells = std::max<std::size_t>(maxCells, 1);
    int k = 1;
    auto cells = [&](int f) {
        return std::size_t((std::max(nx, 0) + f - 1) / f) * std::size_t((std::max(ny, 0) + f - 1) / f);
    };
    while (cells(k) > maxCells) k *= 2;
    return k;
}

LodRequest lodRequest(const Heightfield& fine, const Heightfield& coarse, int k, glm::ivec2 cell,
                      const ViewshedOptions& o) {
    LodRequest r;
    r.options = o;
    r.cell = cell / std::max(k, 1);
    if (k <= 1) {
        r.cell = cell;
        return r;
    }
    const double fineGround = double(fine.z[fine.index(cell.x, cell.y)]);
    const double coarseGround = double(coarse.z[coarse.index(r.cell.x, r.cell.y)]);
    if (std::isfinite(fineGround) && std::isfinite(coarseGround)) {
        const double eye = std::max(fineGround + o.observerHeight, coarseGround + o.observerHeight);
        r.options.observerHeight = eye - coarseGround;
    }
    return r;
}

}  // namespace vantage
