#include "app/render/marker_layer.h"

#include <glm/gtc/matrix_transform.hpp>
#include <imgui.h>

namespace vantage::render {

ObserverMarkerLayer::ObserverMarkerLayer(Shape shape, glm::vec3 color) : shape_(shape) {
    options.color = color;
    if (shape == Shape::Disc) disc_.upload(unitDisc());
    else sphere_.upload(unitSphere());
}

void ObserverMarkerLayer::setPosition(const glm::dvec3& eye, const glm::dvec3& ground) {
    eye_ = eye;
    ground_ = ground;
}

void ObserverMarkerLayer::draw(const ViewContext& ctx) {
    drawOne(ctx, eye_, options.color);
    if (shape_ != Shape::Mast)
        for (const glm::dvec3& o : others_) drawOne(ctx, o, options.otherColor);
}

void ObserverMarkerLayer::drawOne(const ViewContext& ctx, const glm::dvec3& eyePos, const glm::vec3& color) {
    if (shape_ == Shape::Disc) {
        const float rWorld = float(kDiscRadiusPixels * ctx.pixelScale / ctx.pixelsPerUnit);
        const glm::vec3 c(float(eyePos.x), float(eyePos.y), 0.0f);
        MeshStyle st;
        st.color = color * 0.8f;
        st.specular = 0.0f;
        disc_.setStyle(st);
        disc_.setModel(glm::translate(glm::mat4(1.0f), c) * glm::scale(glm::mat4(1.0f), glm::vec3(rWorld)));
        disc_.draw(ctx);
        ring_.upload(circleSegments(c, rWorld, 40));
        ring_.setStyle(glm::vec4(0.02f, 0.2f, 0.05f, 1.0f), 1.5f);
        ring_.draw(ctx);
        return;
    }
    const glm::vec3 eye(eyePos);
    const float r = float(radius_);
    if (shape_ == Shape::Mast)  // a little above the eye, so a 2 m eye on a 10 km terrain is found
        mast_.upload({glm::vec3(ground_), eye + glm::vec3(0.0f, 0.0f, 4.0f * r)});
    MeshStyle st;
    st.color = color;
    st.specular = 0.35f;
    sphere_.setModel(glm::translate(glm::mat4(1.0f), eye) * glm::scale(glm::mat4(1.0f), glm::vec3(r)));
    // Then where it is hidden behind geometry: a faint see-through copy.
    for (int hidden = 0; hidden < 2; ++hidden) {
        if (hidden) {
            glDepthFunc(GL_GREATER);
            glDepthMask(GL_FALSE);
        }
        if (shape_ == Shape::Mast) {
            mast_.setStyle(glm::vec4(0.15f, 0.05f, 0.02f, hidden ? 0.4f : 1.0f), 3.0f * ctx.pixelScale);
            mast_.draw(ctx);
        }
        st.alpha = hidden ? 0.35f : 1.0f;
        sphere_.setStyle(st);
        sphere_.draw(ctx);
    }
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
}

void ObserverMarkerLayer::drawOptions() {
    ImGui::ColorEdit3("colour##observer", &options.color.x, ImGuiColorEditFlags_NoInputs);
    if (!others_.empty()) {
        ImGui::SameLine();
        ImGui::ColorEdit3("others##observer", &options.otherColor.x, ImGuiColorEditFlags_NoInputs);
    }
}

}  // namespace vantage::render
