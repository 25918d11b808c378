#include "app/render/colormap.h"

#include "app/render/colormap_tables.h"

#include <algorithm>
#include <cmath>

namespace vantage {

namespace {

using colormap_data::kMagma;
using colormap_data::kTableSize;
using colormap_data::kViridis;
using colormap_data::Table;

// Linear interpolation between the two rows around t (row i at t = i / (size - 1)).
glm::vec3 sampleTable(const Table& table, float t) {
    float x = t * float(kTableSize - 1);
    int i = std::min(int(x), int(kTableSize) - 2);
    float u = x - float(i);
    return table[std::size_t(i)] * (1.0f - u) + table[std::size_t(i) + 1] * u;
}

// --- Moreland's diverging map in Msh space (K. Moreland, "Diverging Color Maps for Scientific
// Visualization", ISVC 2009). Msh is polar CIELAB: M = |Lab|, s = acos(L / M), h = atan2(b, a).

constexpr double kPi = 3.14159265358979323846;
constexpr double kWhiteX = 0.95047, kWhiteY = 1.0, kWhiteZ = 1.08883;  // D65

struct Msh {
    double m, s, h;
};

double labFInv(double t) {
    return t > 6.0 / 29.0 ? t * t * t : (116.0 * t - 16.0) * 27.0 / 24389.0;
}
double toSrgb(double c) {
    c = std::clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

glm::vec3 mshToSrgb(const Msh& c) {
    double L = c.m * std::cos(c.s);
    double a = c.m * std::sin(c.s) * std::cos(c.h);
    double b = c.m * std::sin(c.s) * std::sin(c.h);
    double fy = (L + 16.0) / 116.0;
    double X = kWhiteX * labFInv(fy + a / 500.0);
    double Y = kWhiteY * labFInv(fy);
    double Z = kWhiteZ * labFInv(fy - b / 200.0);
    double r = 3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z;
    double g = -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z;
    double bl = 0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z;
    return {float(toSrgb(r)), float(toSrgb(g)), float(toSrgb(bl))};
}

// Hue of an unsaturated colour interpolated towards a saturated one (Moreland's AdjustHue).
double adjustHue(const Msh& sat, double mUnsat) {
    if (sat.m >= mUnsat) return sat.h;
    double spin = sat.s * std::sqrt(mUnsat * mUnsat - sat.m * sat.m) / (sat.m * std::sin(sat.s));
    return sat.h > -kPi / 3.0 ? sat.h + spin : sat.h - spin;
}

// Moreland's cool-warm endpoints, in Msh: both have M = 80 and s = 1.08, so their CIELAB
// lightness L = M cos s is equal and the map's lightness is symmetric about t = 1/2.
// (sRGB about (0.230, 0.299, 0.754) and (0.706, 0.016, 0.150).)
constexpr Msh kCool{80.0, 1.08, -1.1};
constexpr Msh kWarm{80.0, 1.08, 0.5};

glm::vec3 sampleCoolwarm(float tf) {
    double t = tf;
    // The endpoints are saturated and more than 60 degrees apart in hue: pass through white,
    // Mmid = max(M1, M2, 88).
    double mMid = std::max({kCool.m, kWarm.m, 88.0});
    Msh a, b;
    if (t < 0.5) {
        a = kCool;
        b = {mMid, 0.0, 0.0};
        t = 2.0 * t;
    } else {
        a = {mMid, 0.0, 0.0};
        b = kWarm;
        t = 2.0 * t - 1.0;
    }
    if (a.s < 0.05 && b.s > 0.05) a.h = adjustHue(b, a.m);
    else if (b.s < 0.05 && a.s > 0.05) b.h = adjustHue(a, b.m);
    Msh c{(1 - t) * a.m + t * b.m, (1 - t) * a.s + t * b.s, (1 - t) * a.h + t * b.h};
    return mshToSrgb(c);
}

}  // namespace

std::string_view colormapName(Colormap c) {
    switch (c) {
        case Colormap::Viridis: return "viridis";
        case Colormap::Coolwarm: return "coolwarm";
        case Colormap::Magma: return "magma";
        case Colormap::Gray: return "gray";
    }
    return "unknown";
}

std::vector<std::string_view> colormapNames() {
    return {colormapName(Colormap::Viridis), colormapName(Colormap::Coolwarm),
            colormapName(Colormap::Magma), colormapName(Colormap::Gray)};
}

glm::vec3 sampleColormap(Colormap c, float t) {
    if (!(t >= 0.0f)) t = 0.0f;  // also maps NaN to 0
    if (t > 1.0f) t = 1.0f;
    switch (c) {
        case Colormap::Viridis: return sampleTable(kViridis, t);
        case Colormap::Magma: return sampleTable(kMagma, t);
        case Colormap::Coolwarm: return sampleCoolwarm(t);
        case Colormap::Gray: return glm::vec3(t);
    }
    return glm::vec3(t);
}

std::vector<std::uint8_t> colormapRGBA8(Colormap c, int n) {
    n = std::max(n, 2);
    std::vector<std::uint8_t> out(std::size_t(n) * 4);
    for (int i = 0; i < n; ++i) {
        glm::vec3 rgb = sampleColormap(c, float(i) / float(n - 1));
        for (int k = 0; k < 3; ++k)
            out[std::size_t(i) * 4 + std::size_t(k)] =
                std::uint8_t(std::lround(std::clamp(rgb[k], 0.0f, 1.0f) * 255.0f));
        out[std::size_t(i) * 4 + 3] = 255;
    }
    return out;
}

double relativeLuminance(const glm::vec3& srgb) {
    auto lin = [](double u) {
        return u <= 0.04045 ? u / 12.92 : std::pow((u + 0.055) / 1.055, 2.4);
    };
    return 0.2126 * lin(srgb.r) + 0.7152 * lin(srgb.g) + 0.0722 * lin(srgb.b);
}

}  // namespace vantage
