// Terrain mode's layer: the heightfield mesh (engine/terrain_mesh.h, metres) lit and tinted by the
// viewshed, and the shadow surface (the same mesh lifted to the lowest visible altitude, only
// over hidden cells, translucent), with shaders/terrain.*. The viewshed is uploaded per frame as
// two full-resolution textures (cell state R8UI, lowest visible altitude R32F); the mesh only
// when the terrain changes; the vertical exaggeration is a uniform.
#pragma once

#include "app/render/layer.h"
#include "app/render/render_settings.h"
#include "engine/terrain.h"
#include "engine/terrain_mesh.h"

#include <glm/glm.hpp>

namespace vantage::render {

class TerrainLayer {
public:
    TerrainLayer();
    // Throws std::runtime_error when the raster exceeds GL_MAX_TEXTURE_SIZE.
    void setTerrain(const TerrainMesh& mesh, const Heightfield& field, glm::dvec2 heightRange);
    void setViewshed(const Viewshed& v);
    void clearViewshed() { haveFrame_ = false; }
    bool hasFrame() const { return haveFrame_; }
    std::size_t triangleCount() const { return indexCount_ / 3; }
    // pass 0: opaque terrain; pass 1: the shadow surface (call with blending on, depth writes off).
    void draw(const ViewContext& ctx, const TerrainStyle& style, int pass) const;

private:
    ShaderProgram program_;
    VertexArrayName vao_;
    BufferName positions_, normals_, indices_;
    TextureName state_, lowest_;
    std::size_t indexCount_ = 0;
    glm::ivec2 cells_{0};
    glm::vec2 cellSize_{1.0f};
    glm::vec2 heightRange_{0.0f, 1.0f};
    bool haveFrame_ = false;
};

}  // namespace vantage::render
