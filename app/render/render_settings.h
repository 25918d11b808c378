// Plain data the panel (app/gui/panel.cpp) and the command line edit and the renderer reads.
#pragma once

#include "app/render/camera.h"
#include "app/render/colormap.h"

#include <glm/glm.hpp>

namespace vantage::render {

// Terrain mode (app/render/terrain_layer.h): what the terrain primitive draws with, shared by the
// terrain mode's two layers (terrain_layers.h).
struct TerrainStyle {
    double exaggeration = 1.0;
    bool tint = true;               // visible cells green, hidden darker
    // The lowest visible altitude over hidden cells (translucent), drawn up to this height above
    // the ground (metres), fading out: far from the observer it climbs high and would veil the view.
    float lowestMaxDepth = 30.0f;
    float lowestAlpha = 0.3f;
    glm::vec3 lowestColor{0.45f, 0.35f, 0.85f};
    glm::vec3 observerColor{1.0f, 0.35f, 0.08f};  // orange: stands out from the green viewshed
    glm::vec2 observerXY{0.0f};       // world (set by the terrain mode)
    glm::dvec3 observerGround{0.0};   // world, exaggerated (the marker's foot; set by the terrain mode)
};

// What every view shares: the colour map of the coloured fields (the psi slice, the 2D field,
// the colour bar) and the background. Each layer's own options live in the layer
// (view_layer.h); terrain layers share a TerrainStyle, which the terrain mode owns.
struct RenderSettings {
    Colormap colormap = Colormap::Coolwarm;
    bool autoRange = true;
    glm::vec2 range{-0.1f, 0.1f};
    // background: a light vertical gradient, or alpha 0 (transparent screenshots)
    bool transparentBackground = false;
};

// Both cameras; the scene's dimension picks one.
struct CameraState {
    OrbitCamera orbit;
    PlanarView planar;
};

}  // namespace vantage::render
