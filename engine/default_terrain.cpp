#include "engine/default_terrain.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace vantage {

namespace {

// 32-bit integer hash of a lattice point (lowbias32 mixing), in [0, 1).
double hash01(std::int64_t x, std::int64_t y, std::uint32_t seed) {
    std::uint32_t h = std::uint32_t(x) * 0x8da6b343u ^ std::uint32_t(y) * 0xd8163841u ^ seed * 0xcb1ab31fu;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return double(h >> 8) * (1.0 / 16777216.0);
}

double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

// Value noise in [0, 1) on the unit lattice, quintic interpolation.
double valueNoise(double x, double y, std::uint32_t seed) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = std::int64_t(fx), iy = std::int64_t(fy);
    const double tx = fade(x - fx), ty = fade(y - fy);
    const double a = hash01(ix, iy, seed), b = hash01(ix + 1, iy, seed);
    const double c = hash01(ix, iy + 1, seed), d = hash01(ix + 1, iy + 1, seed);
    const double top = a + (b - a) * tx, bottom = c + (d - c) * tx;
    return top + (bottom - top) * ty;
}

// Ridged multifractal-like sum: sharp crests where the noise crosses 1/2. Result in [0, ~1].
// Each octave is rotated (by about 37 degrees more than the last) so that the lattice of the value
// noise does not show as axis-aligned crests.
double ridged(double x, double y, int octaves, std::uint32_t seed) {
    double sum = 0.0, amp = 0.5, norm = 0.0, weight = 1.0;
    const double c = 0.8, s = 0.6;  // cos, sin of 36.87 degrees
    for (int o = 0; o < octaves; ++o) {
        double n = 1.0 - std::abs(2.0 * valueNoise(x, y, seed + std::uint32_t(o) * 101u) - 1.0);
        n = n * n * (0.35 + 0.65 * weight);
        weight = std::clamp(n * 1.4, 0.0, 1.0);
        sum += amp * n;
        norm += amp;
        amp *= 0.48;
        const double rx = 2.03 * (c * x - s * y) + 17.3, ry = 2.03 * (s * x + c * y) + 5.9;
        x = rx;
        y = ry;
    }
    return sum / norm;
}

double fbm(double x, double y, int octaves, std::uint32_t seed) {
    double sum = 0.0, amp = 0.5, norm = 0.0;
    const double c = 0.6, s = 0.8;
    for (int o = 0; o < octaves; ++o) {
        sum += amp * valueNoise(x, y, seed + std::uint32_t(o) * 131u);
        norm += amp;
        amp *= 0.5;
        const double rx = 2.01 * (c * x - s * y) + 3.1, ry = 2.01 * (s * x + c * y) + 11.7;
        x = rx;
        y = ry;
    }
    return sum / norm;
}

double smoothstep(double e0, double e1, double x) {
    double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// (1 - d^2/R^2)^2 inside the radius, 0 outside.
double bump(double dx, double dy, double r) {
    double q = 1.0 - (dx * dx + dy * dy) / (r * r);
    return q > 0.0 ? q * q : 0.0;
}

RasterInfo localInfo(int ny, double cell, const char* name) {
    RasterInfo info;
    info.geoTransform[0] = 0.0;
    info.geoTransform[1] = cell;
    info.geoTransform[2] = 0.0;
    info.geoTransform[3] = double(ny) * cell;
    info.geoTransform[4] = 0.0;
    info.geoTransform[5] = -cell;
    info.driver = "generated";
    info.path = name;
    return info;
}

}  // namespace

Dem defaultTerrain() {
    const int n = kDefaultTerrainSize;
    Dem dem;
    dem.field.nx = dem.field.ny = n;
    dem.field.cellX = dem.field.cellY = kDefaultTerrainCell;
    dem.field.z.resize(std::size_t(n) * std::size_t(n));
    dem.info = localInfo(n, kDefaultTerrainCell, "default terrain");
    const double pi = 3.14159265358979323846;
    for (int row = 0; row < n; ++row) {
        const double v = (row + 0.5) / n;  // 0 north .. 1 south
        for (int col = 0; col < n; ++col) {
            const double u = (col + 0.5) / n;  // 0 west .. 1 east
            // Warp the domain a little so ridges are not aligned with the lattice.
            const double wx = 0.25 * (fbm(3.0 * u + 7.1, 3.0 * v + 1.3, 3, 11u) - 0.5);
            const double wy = 0.25 * (fbm(3.0 * u + 2.7, 3.0 * v + 9.4, 3, 23u) - 0.5);
            const double r = ridged(4.0 * (u + wx), 4.0 * (v + wy), 7, 7u);
            const double hills = fbm(2.0 * u, 2.0 * v, 4, 5u);
            double h = 180.0 + 340.0 * r * (0.45 + 0.8 * hills) + 120.0 * hills;
            h += 330.0 * bump(u - 0.25, v - 0.28, 0.42);  // the massif in the north-west
            h += 140.0 * bump(u - 0.8, v - 0.3, 0.3);      // a lower dome in the north-east
            // The valley: a river winding from west to east across the south, flowing east.
            const double centre = 0.74 + 0.07 * std::sin(2.0 * pi * (1.2 * u + 0.1)) + 0.03 * std::sin(2.0 * pi * 3.1 * u);
            const double d = std::abs(v - centre);
            const double floor = 170.0 - 40.0 * u;
            const double carve = 1.0 - smoothstep(0.015, 0.16, d);
            h = h + (floor + 25.0 * smoothstep(0.0, 0.04, d) - h) * 0.92 * carve;
            dem.field.z[dem.field.index(col, row)] = float(h);
        }
    }
    return dem;
}

glm::ivec2 defaultTerrainObserver() { return {250, 300}; }

Dem defaultCity() {
    const int n = kDefaultCitySize;
    const int street = 12, block = 44, period = street + block, offset = 6;
    Dem dem;
    dem.field.nx = dem.field.ny = n;
    dem.field.cellX = dem.field.cellY = 1.0;
    dem.field.z.resize(std::size_t(n) * std::size_t(n));
    dem.info = localInfo(n, 1.0, "default city");
    auto ground = [](double col, double row) { return 48.0 - 0.007 * (col + row); };
    for (int row = 0; row < n; ++row)
        for (int col = 0; col < n; ++col) {
            double h = ground(col, row);
            const int bx = (col - offset) / period, by = (row - offset) / period;
            const int lx = (col - offset) - bx * period, ly = (row - offset) - by * period;
            if (col >= offset && row >= offset && lx < block && ly < block) {
                // A block: pick its layout and heights from the hash of its index.
                const double g = ground(offset + bx * period, offset + by * period);  // flat roofs
                const double r0 = hash01(bx, by, 3u), r1 = hash01(bx, by, 5u);
                auto floors = [&](double r) { return 3.0 * std::floor(2.0 + 13.0 * r); };  // 6 .. 45 m
                const bool plaza = bx == 2 && by == 2;
                const bool tower = bx == 3 && by == 1;
                double b = 0.0;  // building height above g, 0 = none
                const int setback = 3;
                const bool inside = lx >= setback && ly >= setback && lx < block - setback && ly < block - setback;
                if (plaza) {
                    b = 0.0;
                } else if (tower) {
                    if (lx >= 12 && lx < 32 && ly >= 12 && ly < 32) b = 70.0;
                    else if (inside) b = 9.0;
                } else if (inside) {
                    const int layout = int(r0 * 4.0);
                    if (layout == 0) {
                        b = floors(r1);
                    } else if (layout == 1) {  // two buildings split along x with a 4 m gap
                        if (lx < 20) b = floors(r1);
                        else if (lx >= 24) b = floors(hash01(bx, by, 9u));
                    } else if (layout == 2) {  // four
                        const int q = (lx >= 22 ? 1 : 0) + (ly >= 22 ? 2 : 0);
                        const bool gap = (lx >= 20 && lx < 24) || (ly >= 20 && ly < 24);
                        if (!gap) b = floors(hash01(bx * 2 + (q & 1), by * 2 + (q >> 1), 13u));
                    } else {  // a courtyard block
                        const bool court = lx >= 13 && lx < 31 && ly >= 13 && ly < 31;
                        if (!court) b = floors(0.5 * r1);
                    }
                }
                if (b > 0.0) h = g + b;
            }
            dem.field.z[dem.field.index(col, row)] = float(h);
        }
    return dem;
}

glm::ivec2 defaultCityObserver() { return {140, 140}; }

}  // namespace vantage
