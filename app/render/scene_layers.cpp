#include "app/render/scene_layers.h"

#include <glm/gtc/matrix_transform.hpp>
#include <imgui.h>

#include <algorithm>
#include <vector>

namespace vantage::render {

glm::vec2 groundRamp(const MeshBuffers& mesh) {
    std::vector<float> z;
    z.reserve(mesh.vertexCount());
    for (std::size_t i = 2; i < mesh.positions.size(); i += 3) z.push_back(mesh.positions[i]);
    if (z.size() < 2) return {0.0f, 0.0f};
    std::size_t k = z.size() / 50;  // 2nd percentile: the ground, ignoring a few stray vertices
    std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(k), z.end());
    float lo = z[k];
    float hi = *std::max_element(z.begin(), z.end());
    if (!(hi > lo)) return {0.0f, 0.0f};
    return {lo, lo + 0.14f * (hi - lo)};
}

// ---- occluders ---------------------------------------------------------------------------------

void OccludersLayer::setMesh(const MeshBuffers& full, const MeshBuffers* coarse, double cell) {
    full_.upload(full);
    coarse_.upload(coarse ? *coarse : MeshBuffers{});
    heightRamp_ = groundRamp(full);
    probe_ = float(1.5 * cell);
    ++version_;
    gbuffer_.invalidate();
}

MeshStyle OccludersLayer::style() const {
    MeshStyle st;
    st.color = options.color;
    st.colorLow = glm::vec3(0.62f, 0.64f, 0.68f);
    st.heightRange = heightRamp_;
    st.visibilityTint = options.tintSeen && haveFrame_;
    st.probe = probe_;
    return st;
}

void OccludersLayer::draw(const ViewContext& ctx) {
    const MeshStyle st = style();
    if (ctx.interactive) {
        gbuffer_.update(full_, &coarse_, version_, st, ctx, ctx.targetFbo);
        gbuffer_.composite(ctx, st, ctx.transparent, ctx.skyTop, ctx.skyBottom, ctx.targetFbo);
        return;
    }
    full_.setStyle(st);
    full_.draw(ctx);
}

void OccludersLayer::drawOptions() {
    ImGui::Checkbox("tint what the observer sees", &options.tintSeen);
    ImGui::ColorEdit3("colour##occluders", &options.color.x, ImGuiColorEditFlags_NoInputs);
}

// ---- slice -------------------------------------------------------------------------------------

void PsiSliceLayer::draw(const ViewContext& ctx) {
    slice_.set(lo_, hi_, options.axis, options.fraction, options.alpha);
    if (options.alpha < 1.0f) glDepthMask(GL_FALSE);
    slice_.draw(ctx);
    glDepthMask(GL_TRUE);
}

void PsiSliceLayer::drawOptions() {
    ImGui::RadioButton("x##slice", &options.axis, 0);
    ImGui::SameLine();
    ImGui::RadioButton("y##slice", &options.axis, 1);
    ImGui::SameLine();
    ImGui::RadioButton("z##slice", &options.axis, 2);
    ImGui::SliderFloat("at##slice", &options.fraction, 0.0f, 1.0f, "%.3f");
    ImGui::SliderFloat("opacity##slice", &options.alpha, 0.05f, 1.0f, "%.2f");
}

// ---- shadow boundary ---------------------------------------------------------------------------

void ShadowBoundaryLayer::draw(const ViewContext& ctx) {
    MeshStyle st;
    st.color = options.color;
    st.alpha = options.alpha;
    st.simple = true;
    mesh_.setStyle(st);
    mesh_.draw(ctx);
}

void ShadowBoundaryLayer::drawOptions() {
    const std::string id = "##" + name_;
    ImGui::SliderFloat(("opacity" + id).c_str(), &options.alpha, 0.05f, 1.0f, "%.2f");
    ImGui::SameLine();
    ImGui::ColorEdit3((id + "colour").c_str(), &options.color.x, ImGuiColorEditFlags_NoInputs);
    ImGui::Checkbox(("full grid" + id).c_str(), &options.fullGrid);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("Mesh the shadow boundary on every grid node (default: a coarser subgrid on fine\n"
                          "grids, which keeps software-rendered frames fast; pictures from `vantage render`\n"
                          "always use the full grid)");
}

// ---- segments ----------------------------------------------------------------------------------

void SegmentsLayer::draw(const ViewContext& ctx) {
    lines_.setStyle(options.color, options.width);
    lines_.setDepthBias(options.depthBias);
    if (options.zScale == 1.0f) {
        lines_.draw(ctx);
        return;
    }
    ViewContext scaled = ctx;
    scaled.viewProj = ctx.viewProj * glm::scale(glm::mat4(1.0f), glm::vec3(1.0f, 1.0f, options.zScale));
    lines_.draw(scaled);
}

void SegmentsLayer::drawOptions() {
    const std::string id = "##" + name_;
    ImGui::ColorEdit4(("colour" + id).c_str(), &options.color.x, ImGuiColorEditFlags_NoInputs);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(120.0f);
    ImGui::SliderFloat(("width" + id).c_str(), &options.width, 0.5f, 8.0f, "%.1f px");
}

// ---- 2D field ----------------------------------------------------------------------------------

void Field2DViewLayer::draw(const ViewContext& ctx) {
    Field2DStyle st;
    st.mode = options.mode;
    st.tint = options.tint;
    st.occluderColor = options.occluderColor;
    field_.setStyle(st);
    field_.draw(ctx);
}

void Field2DViewLayer::drawOptions() {
    ImGui::SetNextItemWidth(90.0f);
    ImGui::Combo("##field2d", &options.mode, "psi\0phi\0none\0\0");
    ImGui::SameLine();
    ImGui::Checkbox("tint visible##field2d", &options.tint);
}

// ---- colour bar --------------------------------------------------------------------------------

void ColorBarViewLayer::draw(const ViewContext& ctx) {
    bar_.setTitle(title_());
    bar_.draw(ctx);
}

}  // namespace vantage::render
