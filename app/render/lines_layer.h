// Wide line segments (shaders/lines.*): 2D occluder outlines and visibility contours, the 3D
// domain box. Widths are in window pixels (scaled by ViewContext::pixelScale).
#pragma once

#include "app/render/layer.h"
#include "engine/meshing.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <vector>

namespace vantage::render {

class LinesLayer : public Layer {
public:
    LinesLayer();
    // Pairs of endpoints (size even).
    void upload(const std::vector<glm::vec3>& segmentEnds);
    void setStyle(const glm::vec4& color, float widthPixels) {
        color_ = color;
        width_ = widthPixels;
    }
    // NDC depth offset toward the eye (0: none): curves lying on a surface (horizons,
    // terminators) drawn with the depth test stay in front of that surface.
    void setDepthBias(float bias) { depthBias_ = bias; }
    std::size_t segmentCount() const { return vertexCount_ / 2; }
    void draw(const ViewContext& ctx) const override;

private:
    VertexArrayName vao_;
    BufferName vbo_;
    std::size_t bytes_ = 0, vertexCount_ = 0;
    glm::vec4 color_{0.0f, 0.0f, 0.0f, 1.0f};
    float width_ = 2.0f;
    float depthBias_ = 0.0f;
};

// Segments of polylines at height z.
std::vector<glm::vec3> polylineSegments(const Polylines& lines, float z = 0.0f);
// The 12 edges of a box.
std::vector<glm::vec3> boxSegments(const glm::vec3& lo, const glm::vec3& hi);
// Segments of 3D polylines.
std::vector<glm::vec3> polylineSegments3(const std::vector<std::vector<glm::dvec3>>& lines);
// A circle of radius r around c in the z = c.z plane.
std::vector<glm::vec3> circleSegments(const glm::vec3& c, float r, int segments = 48);

}  // namespace vantage::render
