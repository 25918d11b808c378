// Terrain mode's layer: the heightfield mesh (engine/terrain_mesh.h, metres) lit and tinted by the
// viewshed, and the shadow surface (the same mesh lifted to the lowest visible altitude, only
// over hidden cells, translucent), with shaders/terrain.*. The viewshed is uploaded per frame as
// two full-resolution textures (cell state R8UI, lowest visible altitude R32F); the mesh only
// when the terrain changes; the vertical exaggeration is a uniform. A viewshed computed on the
// raster's level-k copy (a drag over a big raster: app/gui/terrain_jobs.h) goes to a second pair
// of textures of that size, and the shaders look a full-resolution cell (c, r) up at (c / k, r / k)
// (uLevel): a drag uploads k^2 times less, and the full-resolution pair keeps its allocation.
//
// What a frame costs on a software rasteriser is kept down in two ways:
//   - In the window (a single-sampled target), once the camera has stayed still for a frame the
//     terrain's top faces are rasterised once into a G-buffer (terrain_gbuffer.h) and every later
//     frame with the same view only re-shades it with the new viewshed in one full-screen pass
//     (the walls of city models are drawn directly after it). While the camera moves, and for
//     offscreen pictures (multisampled), the whole mesh is drawn directly. The cached pass-0
//     terrain must be the first thing drawn with depth in the frame (its depth is copied in).
//   - The shadow surface is drawn with only the triangles that can show a fragment: those over at
//     least one hidden cell (with a one-cell margin) that are not walls, and not entirely deeper
//     than the fade-out depth (uShadowMaxDepth; the depth is interpolated linearly, so a triangle
//     whose three corners are deeper is discarded everywhere). The index list is rebuilt on the
//     CPU when the viewshed, the exaggeration or that depth change.
#pragma once

#include "app/render/layer.h"
#include "app/render/render_settings.h"
#include "app/render/terrain_gbuffer.h"
#include "engine/terrain.h"
#include "engine/terrain_mesh.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace vantage::render {

class TerrainLayer {
public:
    TerrainLayer();
    // Throws std::runtime_error when the raster exceeds GL_MAX_TEXTURE_SIZE.
    void setTerrain(const TerrainMesh& mesh, const Heightfield& field, glm::dvec2 heightRange);
    // factor: the level the viewshed was computed at (1: the full raster; k: its level-k copy,
    // ceil(nx / k) x ceil(ny / k) cells). A viewshed of another size is ignored.
    void setViewshed(const Viewshed& v, int factor = 1);
    int viewshedFactor() const { return factor_; }
    void clearViewshed() { haveFrame_ = false; }
    bool hasFrame() const { return haveFrame_; }
    std::size_t triangleCount() const { return indexCount_ / 3; }
    // Triangles of the shadow surface drawn by the last pass 1 (after the culling above).
    std::size_t shadowTrianglesDrawn() const { return shadowIndexCount_ / 3; }
    // pass 0: opaque terrain; pass 1: the shadow surface (call with blending on, depth writes off).
    void draw(const ViewContext& ctx, const TerrainStyle& style, int pass) const;
    // Whether the last pass 0 re-shaded the cached G-buffer (true) or drew the mesh.
    bool lastDrawCached() const { return lastCached_; }

private:
    void setUniforms(const ShaderProgram& p, const ViewContext& ctx, const TerrainStyle& s, int pass) const;
    void bindViewshed(const ShaderProgram& p) const;
    void drawMesh(GLuint vao, std::size_t count) const;
    void updateShadowIndices(const TerrainStyle& s) const;

    ShaderProgram program_;
    VertexArrayName vao_, shadowVao_, topVao_, wallVao_;
    BufferName positions_, normals_, indices_, shadowIndices_, topIndices_, wallIndices_;
    TextureName state_, lowest_;
    TextureName coarseState_, coarseLowest_;  // a level-k viewshed (allocated on first use)
    glm::ivec2 coarseSize_{0};
    int factor_ = 1;                          // the level of the viewshed shown
    BufferName lowestBuffer_;  // pass 1's attribute 2: vertexLowest_
    std::size_t indexCount_ = 0, topIndexCount_ = 0, wallIndexCount_ = 0;
    glm::ivec2 cells_{0};
    glm::vec2 cellSize_{1.0f};
    glm::vec2 heightRange_{0.0f, 1.0f};
    bool haveFrame_ = false;

    // The G-buffer cache (pass 0, interactive).
    mutable TerrainGBuffer gbuffer_;
    mutable TerrainGBuffer::Key lastKey_;
    mutable bool lastCached_ = false;
    std::uint64_t meshVersion_ = 0;

    // The shadow surface's culling (CPU copies of what it needs).
    struct Triangle {
        std::uint32_t v[3];
        std::int32_t c0, c1, r0, r1;  // the full-resolution cells under it, one-cell margin, clamped
    };
    std::vector<Triangle> shadowCandidates_;  // the mesh's non-wall triangles
    std::vector<float> vertexGround_;         // z of each vertex (metres)
    std::vector<glm::ivec2> vertexCorner_;    // the raster corner of each vertex (terrain.vert's i, j)
    std::vector<float> vertexLowest_;         // this viewshed: mean lowest visible altitude at each vertex
    std::vector<std::uint8_t> hiddenBlocks_;  // this viewshed: any hidden cell in each block
    glm::ivec2 blocks_{0};
    int blockSize_ = 1;
    std::uint64_t viewshedVersion_ = 0;
    bool depthCull_ = false;  // the viewshed has the lowest visible altitudes
    mutable std::vector<std::uint32_t> shadowScratch_;
    mutable std::size_t shadowIndexCount_ = 0;
    mutable std::uint64_t shadowVersion_ = ~std::uint64_t(0);
    mutable float shadowMaxDepth_ = -1.0f, shadowLift_ = -1.0f;
};

}  // namespace vantage::render
