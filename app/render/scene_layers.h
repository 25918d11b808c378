// The layers of the scene mode (analytic occluders on a grid, 2D and 3D), each a ViewLayer with
// its own options and panel widgets (view_layer.h):
//
//   3D  OccludersLayer       {phi = 0}, lit, the parts the observer sees tinted; in the window
//                            through the per-view G-buffer cache (occluder_gbuffer.h)
//       PsiSliceLayer        an axis-aligned slice through psi, colour-mapped, psi = 0 marked
//       SegmentsLayer        the domain box
//       ShadowBoundaryLayer  {psi = 0} in free space (FrameResult::shadowBoundary), translucent
//   2D  Field2DViewLayer     psi or phi over the domain, visible region tinted
//       SegmentsLayer        occluder outlines {phi = 0}, visibility contours {psi = 0}
//   both ColorBarViewLayer   the colour bar of the colour-mapped field
#pragma once

#include "app/render/colorbar_layer.h"
#include "app/render/field2d_layer.h"
#include "app/render/lines_layer.h"
#include "app/render/mesh_layer.h"
#include "app/render/occluder_gbuffer.h"
#include "app/render/slice_layer.h"
#include "app/render/view_layer.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace vantage::render {

class OccludersLayer : public ViewLayer {
public:
    struct Options {
        bool tintSeen = true;  // tint the parts the observer sees (needs psi)
        glm::vec3 color{0.26f, 0.45f, 0.82f};
    };
    Options options;

    // The full mesh, and optionally a lighter one drawn while the camera moves (interactive).
    // cell: the grid spacing (where psi is probed off the surface for the tint).
    void setMesh(const MeshBuffers& full, const MeshBuffers* coarse, double cell);
    void setHaveFrame(bool have) { haveFrame_ = have; }
    std::size_t triangleCount() const { return full_.triangleCount(); }

    std::string_view name() const override { return "occluders {phi = 0}"; }
    LayerPass pass() const override { return LayerPass::Opaque; }
    bool hasData() const override { return !full_.empty(); }
    bool drawsBackground(const ViewContext& ctx) const override { return ctx.interactive; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    MeshStyle style() const;
    MeshLayer full_, coarse_;
    OccluderGBuffer gbuffer_;
    std::uint64_t version_ = 0;
    glm::vec2 heightRamp_{0.0f};
    float probe_ = 0.01f;
    bool haveFrame_ = false;
};

class PsiSliceLayer : public ViewLayer {
public:
    struct Options {
        int axis = 0;             // slice normal: 0 x, 1 y, 2 z
        float fraction = 0.96f;   // position along the axis, fraction of the domain
        float alpha = 1.0f;
    };
    Options options;

    void setDomain(const glm::vec3& lo, const glm::vec3& hi) { lo_ = lo, hi_ = hi; }
    void setHaveFrame(bool have) { haveFrame_ = have; }

    std::string_view name() const override { return "slice through psi"; }
    LayerPass pass() const override { return LayerPass::Opaque; }
    bool hasData() const override { return haveFrame_; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    SliceLayer slice_;
    glm::vec3 lo_{0.0f}, hi_{1.0f};
    bool haveFrame_ = false;
};

// A shadow surface, translucent: by default {psi = 0} in free space (FrameResult::shadowBoundary);
// with other texts and colour, {psi~ = 0} (FrameResult::shadowTilde).
class ShadowBoundaryLayer : public ViewLayer {
public:
    struct Options {
        float alpha = 0.45f;
        glm::vec3 color{0.88f, 0.16f, 0.12f};
        bool fullGrid = false;  // mesh it on every grid node (the mode reads this for its requests)
    };
    Options options;

    ShadowBoundaryLayer() = default;
    ShadowBoundaryLayer(std::string name, std::string description, Options o)
        : options(o), name_(std::move(name)), description_(std::move(description)) {}

    void upload(const MeshBuffers& mesh) { mesh_.upload(mesh); }
    std::size_t triangleCount() const { return mesh_.triangleCount(); }

    std::string_view name() const override { return name_; }
    std::string_view description() const override { return description_; }
    LayerPass pass() const override { return LayerPass::Translucent; }
    bool hasData() const override { return !mesh_.empty(); }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    MeshLayer mesh_;
    std::string name_ = "shadow boundary {psi = 0}";
    std::string description_ = "The boundary of the shadow volume in free space: the level set psi = 0 where phi > 0";
};

// Line segments with a colour and a width: the domain box, 2D outlines and contours, the
// horizons and terminators (3D: with a depth bias, on the occluders).
class SegmentsLayer : public ViewLayer {
public:
    struct Options {
        glm::vec4 color{0.0f, 0.0f, 0.0f, 1.0f};
        float width = 2.0f;  // window pixels
        float depthBias = 0.0f;  // NDC depth toward the eye (curves on a surface: see LinesLayer)
        float zScale = 1.0f;     // vertical scale applied when drawn (terrain: the exaggeration)
    };
    Options options;

    SegmentsLayer(std::string name, std::string description, LayerPass pass, Options o)
        : options(o), name_(std::move(name)), description_(std::move(description)), pass_(pass) {}
    void upload(const std::vector<glm::vec3>& segmentEnds) { lines_.upload(segmentEnds); }
    std::size_t segmentCount() const { return lines_.segmentCount(); }

    std::string_view name() const override { return name_; }
    std::string_view description() const override { return description_; }
    LayerPass pass() const override { return pass_; }
    bool hasData() const override { return lines_.segmentCount() > 0; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    LinesLayer lines_;
    std::string name_, description_;
    LayerPass pass_;
};

class Field2DViewLayer : public ViewLayer {
public:
    struct Options {
        int mode = 0;      // 0 psi, 1 phi, 2 none (grey)
        bool tint = true;  // visible region light, hidden dark
        glm::vec3 occluderColor{0.22f, 0.38f, 0.70f};
    };
    Options options;

    void setDomain(const glm::vec2& lo, const glm::vec2& hi) { field_.setDomain(lo, hi); }
    std::string_view name() const override { return "field"; }
    std::string_view description() const override { return "psi or phi over the domain through the colour map"; }
    LayerPass pass() const override { return LayerPass::Opaque; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    Field2DLayer field_;
};

// The colour bar; `title` names the field shown, or returns empty when none is colour-mapped.
class ColorBarViewLayer : public ViewLayer {
public:
    explicit ColorBarViewLayer(std::function<std::string()> title) : title_(std::move(title)) {}
    std::string_view name() const override { return "colour bar"; }
    LayerPass pass() const override { return LayerPass::Overlay; }
    bool hasData() const override { return !title_().empty(); }
    void draw(const ViewContext& ctx) override;

private:
    std::function<std::string()> title_;
    ColorBarLayer bar_;
};

// z range over which the occluder colour ramps from grey (ground) to the base colour.
glm::vec2 groundRamp(const MeshBuffers& mesh);

}  // namespace vantage::render
