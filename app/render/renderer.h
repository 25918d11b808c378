// Draws a view mode's registered layers (view_layer.h) for a camera into the framebuffer that is
// bound: the window's default framebuffer, or an OffscreenTarget for `vantage render` and
// screenshots. It owns what all layers share (the shader programs, the colour-map texture, the
// background) and nothing of any mode: the mode says how its view is set up (ViewSetup) and
// what is drawn (its LayerStack).
//
// Order: the background (unless a layer paints it, like the occluder G-buffer composite), then the
// visible layers pass by pass in registration order: opaque (depth test and writes), translucent
// (depth writes off), overlays (no depth). In a planar (2D) view nothing is depth-tested.
//
// Translucent layers blend with glBlendFuncSeparate(SRC_ALPHA, ONE_MINUS_SRC_ALPHA, ONE,
// ONE_MINUS_SRC_ALPHA), so alpha accumulates (opaque geometry keeps alpha 1; over a transparent
// background the colour is premultiplied, which image.h's unpremultiply undoes).
#pragma once

#include "app/render/colormap_texture.h"
#include "app/render/field_texture.h"
#include "app/render/layer.h"
#include "app/render/overlay.h"
#include "app/render/render_settings.h"
#include "app/render/view_layer.h"

#include <glm/glm.hpp>

#include <memory>

namespace vantage::render {

// How a mode's view is set up: the camera kind, the fields the layers sample, the colour range.
struct ViewSetup {
    bool planar = false;                 // 2D: PlanarView, else the orbit camera
    const FieldTexture* psi = nullptr;   // current psi (3D volume or 2D field), may be empty
    const FieldTexture* phi = nullptr;   // the scene's phi (2D)
    glm::vec2 range{-1.0f, 1.0f};        // colour-map range (RenderSettings::autoRange resolved)
};

class Renderer {
public:
    Renderer();  // needs a current GL 3.3 context
    ~Renderer();

    // Clears the whole bound framebuffer, then draws into the viewport (origin = lower-left
    // corner, size). pixelScale: target pixels per window pixel (line widths, text and markers
    // scale with it). interactive: the window, where layers may draw through their caches.
    void render(LayerStack& layers, const ViewSetup& setup, const RenderSettings& settings, const CameraState& camera,
                glm::ivec2 origin, glm::ivec2 size, float pixelScale, bool interactive);

    const Programs& programs() const { return programs_; }

private:
    Programs programs_;
    ColormapTexture colormap_;
    std::unique_ptr<OverlayBatch> background_;
};

// A diverging map centres its range on psi = 0; others span [lo, hi] (a degenerate range is
// widened to +-1 around it). The auto range of the colour-mapped fields.
glm::vec2 autoColorRange(glm::vec2 minMax, Colormap map);

}  // namespace vantage::render
