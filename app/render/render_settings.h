// What the picture shows and how: layer toggles, colours, colour map and range, background.
// Plain data, edited by the panel (app/gui/panel.cpp) and read by SceneRenderer.
#pragma once

#include "app/render/camera.h"
#include "app/render/colormap.h"

#include <glm/glm.hpp>

namespace vantage::render {

// Terrain mode (app/render/terrain_layer.h).
struct TerrainStyle {
    double exaggeration = 1.0;
    bool tint = true;           // visible cells green, hidden darker
    bool shadowSurface = true;  // lowest visible altitude over hidden cells, translucent,
    float shadowMaxDepth = 30.0f;  // drawn up to this height above the ground (metres), fading out
                                   // (far from the observer it climbs high and would veil the view)
    float shadowAlpha = 0.3f;
    glm::vec3 shadowColor{0.45f, 0.35f, 0.85f};
    glm::vec3 observerColor{1.0f, 0.35f, 0.08f};  // orange: stands out from the green viewshed
    glm::vec2 observerXY{0.0f};       // world (set by the viewer)
    glm::dvec3 observerGround{0.0};   // world, exaggerated (the marker's foot; set by the viewer)
};

struct RenderSettings {
    // 3D layers
    bool occluders = true;
    bool visibilityTint = true;  // tint the parts of the occluders the observer sees
    bool shadowSurface = true;   // {psi = 0} in free space, translucent
    float shadowAlpha = 0.45f;
    bool slice = true;
    int sliceAxis = 0;           // slice normal: 0 x, 1 y, 2 z
    float sliceFraction = 0.96f; // position along the axis, fraction of the domain
    float sliceAlpha = 1.0f;
    bool observer = true;
    bool domainBox = true;
    bool colorBar = true;
    // 2D layers
    bool field2D = true;
    int field2DMode = 0;         // 0 psi, 1 phi, 2 none
    bool tint2D = true;          // visible region light, hidden dark
    bool outlines = true;        // {phi = 0}
    bool contours = true;        // {psi = 0}
    // colour map of the slice / 2D field
    Colormap colormap = Colormap::Coolwarm;
    bool autoRange = true;
    glm::vec2 range{-0.1f, 0.1f};
    // colours
    glm::vec3 occluderColor{0.26f, 0.45f, 0.82f};
    glm::vec3 shadowColor{0.88f, 0.16f, 0.12f};
    glm::vec3 observerColor{0.1f, 0.8f, 0.2f};
    // background: a light vertical gradient, or alpha 0 (transparent screenshots)
    bool transparentBackground = false;
    TerrainStyle terrain;
};

// Both cameras; the scene's dimension picks one.
struct CameraState {
    OrbitCamera orbit;
    PlanarView planar;
};

}  // namespace vantage::render
