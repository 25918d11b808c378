// The terrain surface, cached per view (deferred shading), for the window.
//
// A software rasteriser (Mesa llvmpipe) spends most of a terrain frame rasterising the mesh
// (~100k+ triangles) and shading it. While the observer is dragged the camera does not move, so
// the terrain's top faces are rasterised once into this G-buffer - per pixel the three colours
// it can take (untinted, seen, hidden: RGBA8 each, packed with its cell's index in one RGBA32UI
// texel) and the depth (24 bits + stencil, like the usual default framebuffer, so that it can be
// blitted) - and every frame with a new viewshed only looks up each pixel's cell
// state and writes the colour it selects, with the cached depth, in one full-screen pass
// (shaders/terrain_composite.frag), so the marker and the shadow surface drawn after it are
// depth-tested against the terrain. The colours are computed by the same functions as the direct
// draw (shaders/terrain_shade.glsl) on the same interpolated inputs, so the pictures are the
// same. Walls (city models), whose tint depends on the observer's position and the lowest
// visible altitude, are not cached: TerrainLayer draws them directly after the composite.
#pragma once

#include "app/render/gl_resources.h"

#include <glm/glm.hpp>

#include <cstdint>

namespace vantage::render {

class TerrainGBuffer {
public:
    // What the cached geometry depends on.
    struct Key {
        glm::mat4 viewProj{0.0f};
        glm::vec3 eye{0.0f};
        glm::ivec2 size{0};
        float exaggeration = 0.0f;
        std::uint64_t meshVersion = 0;
        bool operator==(const Key&) const = default;
    };

    TerrainGBuffer();
    bool holds(const Key& key) const { return valid_ && key_ == key; }
    // Binds the G-buffer's framebuffer (allocated for key.size), viewport = all of it, cleared;
    // the caller then draws the mesh with program() and calls end().
    void begin(const Key& key);
    void end(GLuint restoreFbo, glm::ivec2 origin, glm::ivec2 viewport);
    // The geometry-pass program (terrain.vert + terrain_gbuffer.frag).
    const ShaderProgram& program() const { return geometry_; }
    // Copies the cached depth into targetFbo's viewport at origin (or, where the depth formats
    // differ, picks the program that writes it), binds and returns the composite program in
    // `used` with the G-buffer's samplers set (units firstUnit(), firstUnit() + 1) and the depth
    // state for it; the caller sets uState, uTint, uHaveFrame and calls drawComposite().
    void composite(const ShaderProgram*& used, GLuint targetFbo, glm::ivec2 origin);
    void drawComposite() const;
    // Whether the last composite copied the depth with glBlitFramebuffer.
    bool blitsDepth() const { return depthCopy_.works(); }
    void invalidate() { valid_ = false; }

private:
    void allocate(glm::ivec2 size);

    ShaderProgram geometry_, composite_, compositeDepth_;
    FramebufferName fbo_;
    TextureName colors_, depth_;
    VertexArrayName emptyVao_;
    glm::ivec2 size_{0};
    Key key_;
    bool valid_ = false;
    int firstUnit_ = 10;           // texture units 10, 11 (free of the other layers' units)
    DepthCopy depthCopy_;
};

}  // namespace vantage::render
