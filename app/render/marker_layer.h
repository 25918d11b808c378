// The observer's marker, a ViewLayer: in 3D a sphere at the vantage point (radius in world
// units), in 2D a disc of fixed screen size with a ring, on a terrain a sphere at the eye on a
// mast from the ground. Where geometry hides it, a faint see-through copy keeps it findable.
// Several observers (scene mode): the other observers' markers alike, in their own colour.
#pragma once

#include "app/render/lines_layer.h"
#include "app/render/mesh_layer.h"
#include "app/render/view_layer.h"

#include <glm/glm.hpp>

#include <utility>
#include <vector>

namespace vantage::render {

class ObserverMarkerLayer : public ViewLayer {
public:
    enum class Shape { Sphere, Disc, Mast };
    struct Options {
        glm::vec3 color{0.1f, 0.8f, 0.2f};
        glm::vec3 otherColor{0.55f, 0.95f, 0.35f};  // the other observers' markers
    };
    Options options;

    ObserverMarkerLayer(Shape shape, glm::vec3 color);
    // eye: the vantage point; ground: the mast's foot (Mast only).
    void setPosition(const glm::dvec3& eye, const glm::dvec3& ground = glm::dvec3(0.0));
    // The other observers' markers (Sphere, Disc), drawn after the current one; empty: none.
    void setOthers(std::vector<glm::dvec3> others) { others_ = std::move(others); }
    const std::vector<glm::dvec3>& others() const { return others_; }
    void setRadius(double worldRadius) { radius_ = worldRadius; }  // Sphere, Mast
    double radius() const { return radius_; }
    static constexpr double kDiscRadiusPixels = 9.0;  // Disc

    std::string_view name() const override { return "observer"; }
    LayerPass pass() const override { return LayerPass::Opaque; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    void drawOne(const ViewContext& ctx, const glm::dvec3& eye, const glm::vec3& color);
    Shape shape_;
    MeshLayer sphere_, disc_;
    LinesLayer ring_, mast_;
    glm::dvec3 eye_{0.0}, ground_{0.0};
    double radius_ = 0.01;
    std::vector<glm::dvec3> others_;
};

}  // namespace vantage::render
