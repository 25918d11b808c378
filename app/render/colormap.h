// Colour maps for scalar fields (psi, phi, slices). GL-free: the viewer uploads colormapRGBA8 as
// a 1D texture (app/render/colormap_texture.h). Viridis and magma are matplotlib's 256-row tables
// (CC0, the data in app/render/colormap_tables.h), interpolated linearly in sRGB between rows;
// coolwarm is Moreland's diverging map computed in Msh space (Moreland 2009).
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <string_view>
#include <vector>

namespace vantage {

enum class Colormap { Viridis, Coolwarm, Magma, Gray };

std::string_view colormapName(Colormap);          // "viridis", "coolwarm", "magma", "gray"
std::vector<std::string_view> colormapNames();    // in enum order
glm::vec3 sampleColormap(Colormap, float t);      // t clamped to [0,1], sRGB in [0,1]
std::vector<std::uint8_t> colormapRGBA8(Colormap, int n = 256);  // 1D texture data, n*4 bytes, alpha 255

// Relative luminance (Rec. 709, of the linearised sRGB), for tests and legends.
double relativeLuminance(const glm::vec3& srgb);

}  // namespace vantage
