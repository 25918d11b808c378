#include "app/render/terrain_layers.h"

#include <imgui.h>

namespace vantage::render {

void TerrainSurfaceLayer::draw(const ViewContext& ctx) {
    glDisable(GL_BLEND);
    gpu_.draw(ctx, style_, 0);
    glEnable(GL_BLEND);
}

void TerrainSurfaceLayer::drawOptions() { ImGui::Checkbox("tint visible / hidden", &style_.tint); }

void LowestVisibleLayer::draw(const ViewContext& ctx) { gpu_.draw(ctx, style_, 1); }

void LowestVisibleLayer::drawOptions() {
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::SliderFloat("##lowestalpha", &style_.lowestAlpha, 0.05f, 1.0f, "opacity %.2f");
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::SliderFloat("##lowestdepth", &style_.lowestMaxDepth, 1.0f, 2000.0f, "up to %.0f m above ground",
                       ImGuiSliderFlags_Logarithmic);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("Drawn where it is at most this high above the ground, fading out (far from the observer "
                          "it climbs high and would veil the view)");
}

}  // namespace vantage::render
