// The renderer: owns the shader programs, the field textures and one layer object per kind of
// thing drawn, and draws the whole picture for a camera into the framebuffer that is bound (the
// window's default framebuffer, or an OffscreenTarget for `vantage render` and screenshots).
//
//   3D: background, occluders {phi = 0} (lit, visible parts tinted), slice through psi, observer
//       sphere (and a faint see-through copy where it is hidden), shadow boundary {psi = 0}
//       (translucent), domain box, colour bar.
//   2D: background, phi/psi field (visible region tinted), occluder outlines, psi = 0 contours,
//       observer disc, colour bar.
//
// Translucent layers blend with glBlendFuncSeparate(SRC_ALPHA, ONE_MINUS_SRC_ALPHA, ONE,
// ONE_MINUS_SRC_ALPHA), so alpha accumulates (opaque geometry keeps alpha 1; over a transparent
// background the colour is premultiplied, which image.h's unpremultiply undoes).
#pragma once

#include "app/render/colorbar_layer.h"
#include "app/render/colormap_texture.h"
#include "app/render/field2d_layer.h"
#include "app/render/field_texture.h"
#include "app/render/layer.h"
#include "app/render/lines_layer.h"
#include "app/render/mesh_layer.h"
#include "app/render/occluder_gbuffer.h"
#include "app/render/overlay.h"
#include "app/render/render_settings.h"
#include "app/render/slice_layer.h"
#include "app/render/terrain_layer.h"
#include "engine/pipeline.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <memory>

namespace vantage::render {

class SceneRenderer {
public:
    SceneRenderer();  // needs a current GL 3.3 context
    ~SceneRenderer();

    // Uploads what depends on the scene only (occluder mesh or outlines, phi texture, domain).
    // coarseOccluders (optional): a lighter occluder mesh, drawn into the G-buffer cache while the
    // view changes from frame to frame (camera motion); the full mesh is drawn once it is still.
    void setScene(const SceneModel& model, const MeshBuffers* coarseOccluders = nullptr);
    // Uploads one frame's result (psi texture, shadow surface or contours, auto range).
    void setFrame(const FrameResult& result);
    void clearFrame();
    // Terrain mode (until the next setScene): the heightfield mesh and, per frame, its viewshed.
    // render() then draws the terrain, the observer (a sphere at `observer`, the eye, on a stick
    // from settings.terrain.observerGround) and the shadow surface.
    void setTerrain(const TerrainMesh& mesh, const Heightfield& field, glm::dvec2 heightRange);
    void setTerrainFrame(const Viewshed& v);
    bool terrainMode() const { return terrainMode_; }
    void setObserverRadius(double r) { observerRadius_ = r; }
    bool hasFrame() const { return hasFrame_; }

    // Draws the picture into the viewport (origin = lower-left corner, size) of the bound
    // framebuffer, clearing the whole framebuffer first. pixelScale: target pixels per window
    // pixel (line widths, text and markers scale with it). cachedOccluders: draw the occluders
    // through the per-view G-buffer cache (the interactive window; see occluder_gbuffer.h)
    // instead of rasterising the mesh (offscreen pictures).
    void render(const RenderSettings& settings, const CameraState& camera, const glm::dvec3& observer,
                glm::ivec2 origin, glm::ivec2 size, float pixelScale, bool cachedOccluders = false);

    // The colour-map range used with these settings (auto: from the current psi, or phi).
    glm::vec2 range(const RenderSettings& settings) const;
    glm::vec2 autoRange(Colormap map) const;
    // Radius of the observer's sphere in world units (3D).
    double observerRadius() const { return observerRadius_; }
    std::size_t occluderTriangles() const;
    std::size_t shadowTriangles() const;
    int dimension() const { return dimension_; }

private:
    void render3D(const RenderSettings& s, const CameraState& camera, const glm::dvec3& observer, ViewContext& ctx,
                  bool cachedOccluders, GLuint targetFbo);
    MeshStyle occluderStyle(const RenderSettings& s) const;
    void render2D(const RenderSettings& s, const CameraState& camera, const glm::dvec3& observer, ViewContext& ctx);
    void renderTerrain(const RenderSettings& s, const CameraState& camera, const glm::dvec3& observer, ViewContext& ctx);
    void drawBackground(const RenderSettings& s, const ViewContext& ctx);

    Programs programs_;
    ColormapTexture colormap_;
    FieldTexture phi_, psi_;
    std::unique_ptr<MeshLayer> occluders_, coarseOccluders_, shadow_, sphere_, disc_;
    std::unique_ptr<LinesLayer> box_, outlines_, contours_, ring_;
    std::unique_ptr<SliceLayer> slice_;
    std::unique_ptr<Field2DLayer> field2d_;
    std::unique_ptr<ColorBarLayer> colorBar_;
    std::unique_ptr<OverlayBatch> background_;
    std::unique_ptr<OccluderGBuffer> gbuffer_;
    std::unique_ptr<TerrainLayer> terrain_;
    std::unique_ptr<LinesLayer> stick_;
    bool terrainMode_ = false;
    std::uint64_t sceneVersion_ = 0;

    int dimension_ = 3;
    bool hasScene_ = false, hasFrame_ = false;
    glm::dvec3 domainMin_{0.0}, domainMax_{1.0};
    double cell_ = 0.01;
    double observerRadius_ = 0.01;
    glm::vec2 heightRange_{0.0f};
    glm::vec2 psiMinMax_{-1.0f, 1.0f}, phiMinMax_{-1.0f, 1.0f};
};

}  // namespace vantage::render
