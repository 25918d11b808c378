// The exact R3 line of sight (engine/terrain.h: the reference model) and the exact method's
// re-check of the cells the sweep's bracket leaves uncertain.
#include "engine/terrain.h"
#include "engine/terrain_sweep.h"

#include "engine/parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vantage {

// Max slope (z(c) - c(d) - z_o)/d over crossings c of grid lines strictly between observer and
// target, in double precision; -inf when there is none. Crossings are visited outward from the
// observer (vertical and horizontal lines merged by distance, where the steepest ones usually
// are); the walk stops early, returning a slope > stopAbove, as soon as one exceeds stopAbove.
double terrain_sweep::maxCrossingSlopeR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t,
                                         double ccOverD, double stopAbove) {
    const double dx = t.x - o.x, dy = t.y - o.y;
    const double D = std::sqrt(dx * dx * dem.cellX * dem.cellX + dy * dy * dem.cellY * dem.cellY);
    double best = -std::numeric_limits<double>::infinity();
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    int i = o.x + sx, j = o.y + sy;  // next vertical line x = i, next horizontal line y = j
    const bool hasX = dx != 0, hasY = dy != 0;
    auto fracX = [&] { return hasX && i != t.x ? (i - o.x) / dx : 2.0; };
    auto fracY = [&] { return hasY && j != t.y ? (j - o.y) / dy : 2.0; };
    while (true) {
        const double fx = fracX(), fy = fracY();
        if (fx >= 1.0 && fy >= 1.0) break;
        double frac, zc;
        if (fx <= fy) {  // crossing of the vertical line x = i
            frac = fx;
            double y = o.y + frac * dy;
            int y0 = int(std::floor(y));
            double w = y - y0;
            zc = w == 0.0 ? dem.z[dem.index(i, y0)]
                          : (1 - w) * dem.z[dem.index(i, y0)] + w * dem.z[dem.index(i, y0 + 1)];
            i += sx;
        } else {  // crossing of the horizontal line y = j
            frac = fy;
            double x = o.x + frac * dx;
            int x0 = int(std::floor(x));
            double w = x - x0;
            zc = w == 0.0 ? dem.z[dem.index(x0, j)]
                          : (1 - w) * dem.z[dem.index(x0, j)] + w * dem.z[dem.index(x0 + 1, j)];
            j += sy;
        }
        if (zc != zc) continue;  // nodata never blocks
        const double d = frac * D;
        const double slope = (zc - ccOverD * d * d - zo) / d;
        if (slope > best) {
            best = slope;
            if (best > stopAbove) break;
        }
    }
    return best;
}

bool lineOfSightR3(const Heightfield& dem, glm::ivec2 o, double zo, glm::ivec2 t,
                   double targetHeight, double curvatureCoefficient) {
    if (t == o) return true;
    const double ccOverD = curvatureCoefficient / terrain_sweep::kEarthDiameter;
    double D = std::sqrt(std::pow((t.x - o.x) * dem.cellX, 2) + std::pow((t.y - o.y) * dem.cellY, 2));
    double target = double(dem.z[dem.index(t.x, t.y)]) + targetHeight - ccOverD * D * D;
    double targetSlope = (target - zo) / D;
    // Hidden iff some crossing's terrain rises strictly above the sight line.
    return !(terrain_sweep::maxCrossingSlopeR3(dem, o, zo, t, ccOverD) > targetSlope);
}

long long terrain_sweep::recheckR3(const Heightfield& dem, glm::ivec2 obs, double zo, double ccOverD,
                                   double targetHeight, const std::vector<std::size_t>& uncertain, int T,
                                   Viewshed& out) {
    const int nx = dem.nx;
    const bool wantAlt = !out.lowestVisible.empty();
    std::vector<long long> delta(T, 0);
    parallel::runThreads(T, [&](int tid) {
        std::size_t k0 = uncertain.size() * tid / T, k1 = uncertain.size() * (tid + 1) / T;
        for (std::size_t k = k0; k < k1; ++k) {
            std::size_t c = uncertain[k];
            glm::ivec2 t(int(c % nx), int(c / nx));
            double dx = (t.x - obs.x) * dem.cellX, dy = (t.y - obs.y) * dem.cellY;
            double d2 = dx * dx + dy * dy, d = std::sqrt(d2);
            double curv = ccOverD * d2;
            double zc = dem.z[c];
            double targetSlope = (zc + targetHeight - curv - zo) / d;
            // Visibility alone: stop at the first crossing above the sight line (then
            // hidden). With the lowest visible altitude wanted every crossing is walked, so
            // the max slope, and the altitude, are exact on every re-checked cell.
            const double stop = wantAlt ? std::numeric_limits<double>::infinity() : targetSlope;
            double s = maxCrossingSlopeR3(dem, obs, zo, t, ccOverD, stop);
            bool vis = !(s > targetSlope);
            bool was = out.state[c] == CellState::Visible;
            if (vis != was) delta[tid] += vis ? 1 : -1;
            out.state[c] = vis ? CellState::Visible : CellState::Invisible;
            if (wantAlt)
                out.lowestVisible[c] = std::isfinite(s) ? float(std::max(zc, zo + s * d + curv)) : float(zc);
        }
    });
    long long sum = 0;
    for (long long dlt : delta) sum += dlt;
    return sum;
}

}  // namespace vantage
