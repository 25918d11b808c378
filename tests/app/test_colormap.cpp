// Tests of app/render/colormap.h: names, endpoints, monotone luminance of the sequential maps,
// symmetry of the diverging map, clamping, texture data.
#include "app/render/colormap.h"

#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>

using namespace vantage;

namespace {
bool near(const glm::vec3& a, const glm::vec3& b, float tol) {
    return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}
}  // namespace

TEST_CASE("colormap names are distinct and in enum order") {
    const auto names = colormapNames();
    REQUIRE(names.size() == 4);
    CHECK(names[0] == colormapName(Colormap::Viridis));
    CHECK(names[1] == colormapName(Colormap::Coolwarm));
    CHECK(names[2] == colormapName(Colormap::Magma));
    CHECK(names[3] == colormapName(Colormap::Gray));
    CHECK(std::set<std::string_view>(names.begin(), names.end()).size() == 4);
    CHECK(colormapName(Colormap::Viridis) == "viridis");
}

TEST_CASE("viridis and magma: matplotlib endpoints, strictly increasing luminance") {
    CHECK(near(sampleColormap(Colormap::Viridis, 0.0f), {0.267004f, 0.004874f, 0.329415f}, 1e-6f));
    CHECK(near(sampleColormap(Colormap::Viridis, 1.0f), {0.993248f, 0.906157f, 0.143936f}, 1e-6f));
    CHECK(near(sampleColormap(Colormap::Viridis, 0.5f), {0.127568f, 0.566949f, 0.550556f}, 3e-3f));
    CHECK(near(sampleColormap(Colormap::Magma, 0.0f), {0.001462f, 0.000466f, 0.013866f}, 1e-6f));
    CHECK(near(sampleColormap(Colormap::Magma, 1.0f), {0.987053f, 0.991438f, 0.749504f}, 1e-6f));
    for (Colormap c : {Colormap::Viridis, Colormap::Magma, Colormap::Gray}) {
        double prev = -1.0;
        int bad = 0;
        for (int i = 0; i <= 1000; ++i) {
            double l = relativeLuminance(sampleColormap(c, float(i) / 1000.0f));
            if (!(l > prev)) ++bad;
            prev = l;
        }
        CHECK(bad == 0);
    }
}

TEST_CASE("coolwarm: blue to red through a light grey, lightness symmetric about 0.5") {
    CHECK(near(sampleColormap(Colormap::Coolwarm, 0.0f), {0.230f, 0.299f, 0.754f}, 0.01f));
    CHECK(near(sampleColormap(Colormap::Coolwarm, 1.0f), {0.706f, 0.016f, 0.150f}, 0.01f));
    const glm::vec3 mid = sampleColormap(Colormap::Coolwarm, 0.5f);
    CHECK(std::abs(mid.r - mid.g) < 0.03f);
    CHECK(std::abs(mid.g - mid.b) < 0.03f);
    CHECK(mid.g > 0.8f);
    double prev = -1.0;
    for (int i = 0; i <= 500; ++i) {
        float t = float(i) / 1000.0f;  // [0, 0.5]
        glm::vec3 lo = sampleColormap(Colormap::Coolwarm, t), hi = sampleColormap(Colormap::Coolwarm, 1.0f - t);
        double ll = relativeLuminance(lo), lh = relativeLuminance(hi);
        CHECK(ll == doctest::Approx(lh).epsilon(0.01));  // same lightness at t and 1 - t
        CHECK(ll > prev);                                 // brightest in the middle
        prev = ll;
        if (t < 0.45f) {
            CHECK(lo.b > lo.r);  // cool side
            CHECK(hi.r > hi.b);  // warm side
        }
    }
}

TEST_CASE("colormap: t is clamped to [0, 1], NaN maps to 0, RGBA8 texture data") {
    for (Colormap c : {Colormap::Viridis, Colormap::Coolwarm, Colormap::Magma, Colormap::Gray}) {
        CHECK(sampleColormap(c, -3.0f) == sampleColormap(c, 0.0f));
        CHECK(sampleColormap(c, 7.0f) == sampleColormap(c, 1.0f));
        CHECK(sampleColormap(c, std::nanf("")) == sampleColormap(c, 0.0f));
        for (int i = 0; i <= 100; ++i) {
            glm::vec3 v = sampleColormap(c, i / 100.0f);
            for (int k = 0; k < 3; ++k) {
                CHECK(v[k] >= 0.0f);
                CHECK(v[k] <= 1.0f);
            }
        }
        const auto tex = colormapRGBA8(c, 64);
        REQUIRE(tex.size() == 64 * 4);
        for (int i = 0; i < 64; ++i) {
            glm::vec3 want = sampleColormap(c, float(i) / 63.0f);
            for (int k = 0; k < 3; ++k) CHECK(std::abs(int(tex[std::size_t(i * 4 + k)]) - want[k] * 255.0f) <= 0.5f + 1e-3f);
            CHECK(tex[std::size_t(i * 4 + 3)] == 255);
        }
    }
    CHECK(sampleColormap(Colormap::Gray, 0.25f) == glm::vec3(0.25f));
}
