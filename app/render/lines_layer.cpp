#include "app/render/lines_layer.h"

#include <cmath>

namespace vantage::render {

LinesLayer::LinesLayer() : vao_(makeVertexArray()), vbo_(makeBuffer()) {
    glBindVertexArray(vao_.id());
    glBindBuffer(GL_ARRAY_BUFFER, vbo_.id());
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glBindVertexArray(0);
}

void LinesLayer::upload(const std::vector<glm::vec3>& ends) {
    bytes_ = uploadBuffer(GL_ARRAY_BUFFER, vbo_.id(), ends.data(), ends.size() * sizeof(glm::vec3), bytes_);
    vertexCount_ = ends.size() & ~std::size_t(1);
}

void LinesLayer::draw(const ViewContext& ctx) const {
    if (vertexCount_ == 0) return;
    const ShaderProgram& p = ctx.programs->lines;
    p.use();
    p.set("uViewProj", ctx.viewProj);
    p.set("uViewport", glm::vec2(ctx.viewport));
    p.set("uWidth", width_ * ctx.pixelScale);
    p.set("uColor", color_);
    p.set("uDepthBias", depthBias_);
    glBindVertexArray(vao_.id());
    glDrawArrays(GL_LINES, 0, GLsizei(vertexCount_));
    glBindVertexArray(0);
}

std::vector<glm::vec3> polylineSegments(const Polylines& lines, float z) {
    std::vector<glm::vec3> out;
    for (const auto& line : lines.lines)
        for (std::size_t i = 1; i < line.size(); ++i) {
            out.emplace_back(float(line[i - 1].x), float(line[i - 1].y), z);
            out.emplace_back(float(line[i].x), float(line[i].y), z);
        }
    return out;
}

std::vector<glm::vec3> polylineSegments3(const std::vector<std::vector<glm::dvec3>>& lines) {
    std::vector<glm::vec3> out;
    for (const auto& line : lines)
        for (std::size_t i = 1; i < line.size(); ++i) {
            out.emplace_back(line[i - 1]);
            out.emplace_back(line[i]);
        }
    return out;
}

std::vector<glm::vec3> boxSegments(const glm::vec3& lo, const glm::vec3& hi) {
    std::vector<glm::vec3> out;
    auto corner = [&](int bits) {
        return glm::vec3(bits & 1 ? hi.x : lo.x, bits & 2 ? hi.y : lo.y, bits & 4 ? hi.z : lo.z);
    };
    for (int a = 0; a < 8; ++a)
        for (int axis = 0; axis < 3; ++axis) {
            int b = a | (1 << axis);
            if (b == a) continue;
            out.push_back(corner(a));
            out.push_back(corner(b));
        }
    return out;
}

std::vector<glm::vec3> circleSegments(const glm::vec3& c, float r, int segments) {
    std::vector<glm::vec3> out;
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < segments; ++i) {
        double a0 = 2.0 * pi * i / segments, a1 = 2.0 * pi * (i + 1) / segments;
        out.push_back(c + r * glm::vec3(float(std::cos(a0)), float(std::sin(a0)), 0.0f));
        out.push_back(c + r * glm::vec3(float(std::cos(a1)), float(std::sin(a1)), 0.0f));
    }
    return out;
}

}  // namespace vantage::render
