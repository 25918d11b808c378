// The GL primitives' interface, and what everything drawn gets to draw with.
//
// A primitive (MeshLayer, LinesLayer, SliceLayer, ...) owns its GPU data (uploaded by its own
// methods) and draws into whatever framebuffer is bound, with the view in ViewContext. The things
// a view mode registers and the panel lists are ViewLayers (view_layer.h), built from these.
#pragma once

#include "app/render/gl_resources.h"

#include <glm/glm.hpp>

namespace vantage::render {

class FieldTexture;
class ColormapTexture;

// Shader programs shared by all layers (built once per GL context).
struct Programs {
    ShaderProgram surface;  // surface.vert/frag: lit meshes
    ShaderProgram slice;    // slice.vert/frag: psi slice through the volume
    ShaderProgram field2d;  // field2d.vert/frag: 2D phi/psi
    ShaderProgram lines;    // lines.vert/geom/frag: wide lines
    ShaderProgram overlay;  // overlay.vert/frag: screen-space overlay
    ShaderProgram gbuffer;  // surface.vert + gbuffer.frag: occluder geometry pass
    ShaderProgram composite;  // composite.vert/frag: shade the occluder G-buffer + background
    ShaderProgram seen;       // composite.vert + seen.frag: seen amount of the cached occluders
    ShaderProgram occluders;  // composite.vert + occluders.frag: occluder pixels (depth blitted)
    ShaderProgram sky;        // composite.vert + sky.frag: background pixels (depth blitted)
    ShaderProgram translucent;  // surface.vert + translucent.frag: the shadow boundary
    static Programs build();
};

// Texture units, fixed per sampler so layers never fight over them.
inline constexpr int kUnitPsi = 0;
inline constexpr int kUnitPhi = 1;
inline constexpr int kUnitColormap = 2;
inline constexpr int kUnitGBuffer = 3;  // 3..7: the occluder G-buffer textures

struct ViewContext {
    glm::mat4 view{1.0f}, projection{1.0f}, viewProj{1.0f};
    glm::vec3 eye{0.0f};
    glm::vec3 lightDir{0.0f, 0.0f, 1.0f};  // unit, toward the key light
    glm::ivec2 viewport{1};                // viewport size in pixels
    glm::ivec2 origin{0};                  // its lower-left corner in the framebuffer
    float pixelScale = 1.0f;               // target pixels per window pixel (2, 4 for scaled screenshots)
    bool planar = false;                   // 2D top-down view
    double pixelsPerUnit = 1.0;            // 2D: target pixels per world unit
    const Programs* programs = nullptr;
    const FieldTexture* psi = nullptr;     // current psi (3D volume or 2D field), may be empty
    const FieldTexture* phi = nullptr;     // the scene's phi
    const ColormapTexture* colormap = nullptr;
    glm::vec2 range{-1.0f, 1.0f};          // colour-map range
    bool interactive = false;              // the window (caches allowed), not an offscreen picture
    bool transparent = false;              // transparent background (alpha 0)
    GLuint targetFbo = 0;                  // the framebuffer being drawn into
    glm::vec4 skyTop{0.74f, 0.82f, 0.92f, 1.0f}, skyBottom{0.97f, 0.975f, 0.98f, 1.0f};  // background
};

class Layer {
public:
    virtual ~Layer() = default;
    virtual void draw(const ViewContext& ctx) const = 0;
};

}  // namespace vantage::render
