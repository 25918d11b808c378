#include "app/render/terrain_layer.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace vantage::render {

namespace {

constexpr int kUnitState = 8;
constexpr int kUnitLowest = 9;

void nearestTexture(GLuint tex) {
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

}  // namespace

TerrainLayer::TerrainLayer()
    : program_(ShaderProgram::fromEmbedded("terrain.vert", "terrain.frag")),
      vao_(makeVertexArray()),
      positions_(makeBuffer()),
      normals_(makeBuffer()),
      indices_(makeBuffer()),
      state_(makeTexture()),
      lowest_(makeTexture()) {
    bindMeshAttributes(vao_.id(), positions_.id(), normals_.id(), indices_.id());
}

void TerrainLayer::setTerrain(const TerrainMesh& t, const Heightfield& f, glm::dvec2 range) {
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    if (f.nx > maxSize || f.ny > maxSize)
        throw std::runtime_error("the raster (" + std::to_string(f.nx) + " x " + std::to_string(f.ny) +
                                 " cells) is larger than this GPU's largest texture (" + std::to_string(maxSize) + ")");
    const MeshBuffers& m = t.mesh;
    glBindBuffer(GL_ARRAY_BUFFER, positions_.id());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(m.positions.size() * sizeof(float)), m.positions.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, normals_.id());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(m.normals.size() * sizeof(float)), m.normals.data(), GL_STATIC_DRAW);
    glBindVertexArray(vao_.id());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(m.indices.size() * sizeof(std::uint32_t)), m.indices.data(),
                 GL_STATIC_DRAW);
    glBindVertexArray(0);
    indexCount_ = m.indices.size();
    cells_ = {f.nx, f.ny};
    cellSize_ = glm::vec2(float(f.cellX), float(f.cellY));
    heightRange_ = glm::vec2(range);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    nearestTexture(state_.id());
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R8UI, f.nx, f.ny, 0, GL_RED_INTEGER, GL_UNSIGNED_BYTE, nullptr);
    nearestTexture(lowest_.id());
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, f.nx, f.ny, 0, GL_RED, GL_FLOAT, nullptr);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D, 0);
    haveFrame_ = false;
}

void TerrainLayer::setViewshed(const Viewshed& v) {
    if (v.nx != cells_.x || v.ny != cells_.y) return;
    static_assert(sizeof(CellState) == 1);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glBindTexture(GL_TEXTURE_2D, state_.id());
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, v.nx, v.ny, GL_RED_INTEGER, GL_UNSIGNED_BYTE, v.state.data());
    glBindTexture(GL_TEXTURE_2D, lowest_.id());
    if (v.lowestVisible.size() == v.state.size())  // (optional in the engine; the viewer always asks for it)
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, v.nx, v.ny, GL_RED, GL_FLOAT, v.lowestVisible.data());
    glBindTexture(GL_TEXTURE_2D, 0);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    haveFrame_ = true;
}

void TerrainLayer::draw(const ViewContext& ctx, const TerrainStyle& s, int pass) const {
    if (indexCount_ == 0) return;
    if (pass == 1 && !haveFrame_) return;
    program_.use();
    program_.set("uViewProj", ctx.viewProj);
    program_.set("uExaggeration", float(s.exaggeration));
    program_.set("uPass", pass);
    glUniform2i(program_.location("uCells"), cells_.x, cells_.y);
    program_.set("uCellSize", cellSize_);
    program_.set("uLift", 0.02f * float(std::max(cellSize_.x, cellSize_.y)) / float(s.exaggeration));
    program_.set("uTint", s.tint);
    program_.set("uHaveFrame", haveFrame_);
    program_.set("uHeightRange", heightRange_);
    program_.set("uEye", ctx.eye);
    program_.set("uObserverXY", s.observerXY);
    program_.set("uShadowColor", s.shadowColor);
    program_.set("uAlpha", s.shadowAlpha);
    program_.set("uShadowMaxDepth", s.shadowMaxDepth);
    glActiveTexture(GL_TEXTURE0 + kUnitState);
    glBindTexture(GL_TEXTURE_2D, state_.id());
    glActiveTexture(GL_TEXTURE0 + kUnitLowest);
    glBindTexture(GL_TEXTURE_2D, lowest_.id());
    glActiveTexture(GL_TEXTURE0);
    program_.set("uState", kUnitState);
    program_.set("uLowest", kUnitLowest);
    glBindVertexArray(vao_.id());
    glDrawElements(GL_TRIANGLES, GLsizei(indexCount_), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
}

}  // namespace vantage::render
