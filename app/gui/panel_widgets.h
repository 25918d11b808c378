// Small ImGui helpers shared by the panel host and the modes' panel sections.
#pragma once

#include <imgui.h>

#include <string>

namespace vantage::gui {

inline const ImVec4 kErrorColor(1.0f, 0.42f, 0.38f, 1.0f);
inline const ImVec4 kWarnColor(1.0f, 0.78f, 0.3f, 1.0f);
inline const ImVec4 kDimColor(0.65f, 0.67f, 0.7f, 1.0f);

void wrappedColored(const ImVec4& c, const std::string& text);
// "solving... N ms" with the bar filled by elapsed / expected (at most 95 %).
void solvingProgress(double solvingMs, double expectedMs);

}  // namespace vantage::gui
