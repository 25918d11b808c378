// The cumulative visibility of a trajectory (paper Fig. 13), as ViewLayers the trajectory tool
// (app/gui/trajectory_tool.h) adds to the active mode's layer stack. Both are named "cumulative
// {...}" (command line: --show cumulative / --hide cumulative) and colour the three classes
//
//     hidden for all time     dark violet   kCumulativeColors[0]
//     visible at some time    amber         kCumulativeColors[1]
//     visible for all time    green         kCumulativeColors[2]
//
//   CumulativeTerrainLayer  draped over the terrain mesh (terrain.vert + cumulative_terrain.frag),
//                           per full-resolution cell, mixed with the height colour and lit
//   CumulativeFieldLayer    scene mode: a quad of the nodes' classes, 2D over the domain, 3D in
//                           the plane of the psi slice (cumulative_quad.*); nodes inside an
//                           occluder are left out; in the opaque pass, before the marker
#pragma once

#include "app/render/gl_resources.h"
#include "app/render/layer.h"
#include "app/render/render_settings.h"
#include "app/render/view_layer.h"
#include "engine/grid.h"
#include "engine/terrain.h"
#include "engine/terrain_mesh.h"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vantage::render {

inline constexpr std::array<glm::vec3, 3> kCumulativeColors{
    glm::vec3(0.30f, 0.22f, 0.50f),  // hidden for all time
    glm::vec3(0.98f, 0.68f, 0.12f),  // visible at some time
    glm::vec3(0.12f, 0.72f, 0.24f),  // visible for all time
};

class CumulativeTerrainLayer : public ViewLayer {
public:
    struct Options {
        float alpha = 1.0f;  // opacity over the terrain
        float mix = 0.7f;    // class colour vs height colour
    };
    Options options;

    explicit CumulativeTerrainLayer(const TerrainStyle& style);
    void setTerrain(const TerrainMesh& mesh, const Heightfield& field, glm::dvec2 heightRange);
    // Per cell, row 0 first (TrajectoryClass 0 / 1 / 2; 3: none); empty: nothing to draw.
    void setClasses(const std::vector<std::uint8_t>& classes, int nx, int ny);
    bool haveClasses() const { return haveClasses_; }

    std::string_view name() const override { return "cumulative {hidden always / sometimes / always visible}"; }
    std::string_view description() const override {
        return "Visibility along the trajectory (paper Fig. 13): each cell seen by no sample (violet), by some "
               "(amber) or by every one (green) of the frames recorded or played back";
    }
    LayerPass pass() const override { return LayerPass::Translucent; }
    bool hasData() const override { return haveClasses_ && indexCount_ > 0; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    const TerrainStyle& style_;
    ShaderProgram program_;
    VertexArrayName vao_;
    BufferName positions_, normals_, indices_;
    TextureName classes_;
    std::size_t indexCount_ = 0;
    glm::ivec2 cells_{0};
    glm::vec2 cellSize_{1.0f}, heightRange_{0.0f, 1.0f};
    bool haveClasses_ = false;
};

// What a CumulativeFieldLayer shows: its name, description, and the three classes' colours and
// legend labels (a class without a label is left out of the legend). The default is the trajectory's.
struct FieldClassStyle {
    std::string name = "cumulative {hidden always / sometimes / always visible}";
    std::string description =
        "Visibility along the trajectory (paper Fig. 13), from min and max of psi over the frames recorded "
        "or played back: hidden for all time (violet), visible at some time (amber), visible for all time "
        "(green); 3D: in the plane of the psi slice";
    std::array<glm::vec3, 3> colors = kCumulativeColors;
    std::array<std::string, 3> labels{"hidden for all time", "visible at some time", "visible for all time"};
};

class CumulativeFieldLayer : public ViewLayer {
public:
    struct Options {
        float alpha = 1.0f;  // (the current frame's psi below would tint the classes)
    };
    Options options;

    explicit CumulativeFieldLayer(FieldClassStyle style = {});
    // The plane's nodes' classes (s along world axis axes.x, t along axes.y, s fastest), the
    // grid's node 0 and spacing (world), and the quad's corners (world).
    void setClasses(const std::vector<std::uint8_t>& classes, glm::ivec2 size, glm::ivec2 axes, glm::vec3 origin,
                    glm::vec3 spacing, const std::array<glm::vec3, 4>& corners);
    // Every node of a 2D grid, classOf(node index), drawn over the grid's domain.
    void setGridClasses(const Grid2& grid, const std::function<std::uint8_t(std::size_t)>& classOf);
    // 3D: the nodes of the grid plane nearest to `fraction` along `axis`, classOf(node index), drawn
    // in the plane at that fraction of the box [lo, hi] (the psi slice's plane).
    void setSliceClasses(const Grid3& grid, int axis, float fraction, glm::vec3 lo, glm::vec3 hi,
                         const std::function<std::uint8_t(std::size_t)>& classOf);
    void clear() { haveClasses_ = false; }
    bool haveClasses() const { return haveClasses_; }

    std::string_view name() const override { return style_.name; }
    std::string_view description() const override { return style_.description; }
    const FieldClassStyle& style() const { return style_; }
    // Opaque (blended by its own alpha): drawn before the observer's marker (the tool inserts it
    // before that layer), so the marker stays on top of it.
    LayerPass pass() const override { return LayerPass::Opaque; }
    bool hasData() const override { return haveClasses_; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    FieldClassStyle style_;
    ShaderProgram program_;
    VertexArrayName vao_;
    BufferName vbo_;
    TextureName classes_;
    glm::ivec2 size_{0}, axes_{0, 1};
    glm::vec3 origin_{0.0f}, spacing_{1.0f};
    bool haveClasses_ = false;
};

}  // namespace vantage::render
