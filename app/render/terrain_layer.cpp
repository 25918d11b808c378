#include "app/render/terrain_layer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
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

// Metres the shadow surface is lifted above the lowest visible altitude (terrain.vert's uLift).
float shadowLift(glm::vec2 cellSize, double exaggeration) {
    return 0.02f * float(std::max(cellSize.x, cellSize.y)) / float(exaggeration);
}

}  // namespace

TerrainLayer::TerrainLayer()
    : program_(ShaderProgram::fromEmbedded("terrain.vert", "terrain.frag")),
      vao_(makeVertexArray()),
      shadowVao_(makeVertexArray()),
      topVao_(makeVertexArray()),
      wallVao_(makeVertexArray()),
      positions_(makeBuffer()),
      normals_(makeBuffer()),
      indices_(makeBuffer()),
      shadowIndices_(makeBuffer()),
      topIndices_(makeBuffer()),
      wallIndices_(makeBuffer()),
      state_(makeTexture()),
      lowest_(makeTexture()),
      lowestBuffer_(makeBuffer()) {
    bindMeshAttributes(vao_.id(), positions_.id(), normals_.id(), indices_.id());
    bindMeshAttributes(shadowVao_.id(), positions_.id(), normals_.id(), shadowIndices_.id());
    // Attribute 2 (pass 1 only): the shadow surface's altitude at each vertex, streamed per viewshed.
    glBindVertexArray(shadowVao_.id());
    glBindBuffer(GL_ARRAY_BUFFER, lowestBuffer_.id());
    glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, sizeof(float), nullptr);
    glEnableVertexAttribArray(2);
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    bindMeshAttributes(topVao_.id(), positions_.id(), normals_.id(), topIndices_.id());
    bindMeshAttributes(wallVao_.id(), positions_.id(), normals_.id(), wallIndices_.id());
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
    factor_ = 1;
    ++meshVersion_;
    gbuffer_.invalidate();
    lastKey_ = {};

    // The shadow surface's candidates: the triangles that are not walls (terrain.frag discards
    // wall fragments in pass 1; |normal z| < 1e-4 at all three corners means it at every
    // fragment), with the cells under each.
    blockSize_ = std::max(1, t.stride);
    blocks_ = {(f.nx + blockSize_ - 1) / blockSize_, (f.ny + blockSize_ - 1) / blockSize_};
    const std::size_t vertices = m.positions.size() / 3;
    vertexGround_.resize(vertices);
    vertexCorner_.resize(vertices);
    for (std::size_t i = 0; i < vertices; ++i) {
        vertexGround_[i] = m.positions[3 * i + 2];
        // terrain.vert: the corner (i, j) = (round(x / cx), ny - round(y / cy)).
        vertexCorner_[i] = glm::ivec2(int(std::lround(m.positions[3 * i] / cellSize_.x)),
                                      f.ny - int(std::lround(m.positions[3 * i + 1] / cellSize_.y)));
    }
    shadowCandidates_.clear();
    shadowCandidates_.reserve(m.indices.size() / 3);
    // The G-buffer holds the top faces (no corner with a horizontal normal: no fragment is a wall);
    // the others are drawn directly.
    std::vector<std::uint32_t> tops, walls;
    tops.reserve(m.indices.size());
    auto wall = [&](std::uint32_t v) { return std::abs(m.normals[3 * std::size_t(v) + 2]) < 1e-4f; };
    for (std::size_t k = 0; k + 2 < m.indices.size(); k += 3) {
        Triangle tri{{m.indices[k], m.indices[k + 1], m.indices[k + 2]}, 0, 0, 0, 0};
        const bool anyWall = wall(tri.v[0]) || wall(tri.v[1]) || wall(tri.v[2]);
        (anyWall ? walls : tops).insert((anyWall ? walls : tops).end(), tri.v, tri.v + 3);
        if (wall(tri.v[0]) && wall(tri.v[1]) && wall(tri.v[2])) continue;
        float x0 = m.positions[3 * std::size_t(tri.v[0])], x1 = x0, y0 = m.positions[3 * std::size_t(tri.v[0]) + 1], y1 = y0;
        for (int c = 1; c < 3; ++c) {
            x0 = std::min(x0, m.positions[3 * std::size_t(tri.v[c])]);
            x1 = std::max(x1, m.positions[3 * std::size_t(tri.v[c])]);
            y0 = std::min(y0, m.positions[3 * std::size_t(tri.v[c]) + 1]);
            y1 = std::max(y1, m.positions[3 * std::size_t(tri.v[c]) + 1]);
        }
        // terrain.frag's cellAt: column floor(x / cx), row ny - 1 - floor(y / cy), clamped.
        auto clampC = [&](double c) { return std::int32_t(std::clamp(c, 0.0, double(f.nx - 1))); };
        auto clampR = [&](double r) { return std::int32_t(std::clamp(r, 0.0, double(f.ny - 1))); };
        tri.c0 = clampC(std::floor(double(x0) / f.cellX) - 1.0);
        tri.c1 = clampC(std::floor(double(x1) / f.cellX) + 1.0);
        tri.r0 = clampR(double(f.ny - 1) - std::floor(double(y1) / f.cellY) - 1.0);
        tri.r1 = clampR(double(f.ny - 1) - std::floor(double(y0) / f.cellY) + 1.0);
        shadowCandidates_.push_back(tri);
    }
    glBindVertexArray(topVao_.id());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(tops.size() * sizeof(std::uint32_t)), tops.data(), GL_STATIC_DRAW);
    glBindVertexArray(wallVao_.id());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(walls.size() * sizeof(std::uint32_t)), walls.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);
    topIndexCount_ = tops.size();
    wallIndexCount_ = walls.size();
    vertexLowest_.assign(vertices, 0.0f);
    glBindBuffer(GL_ARRAY_BUFFER, lowestBuffer_.id());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertexLowest_.size() * sizeof(float)), vertexLowest_.data(), GL_STREAM_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    hiddenBlocks_.assign(std::size_t(blocks_.x) * std::size_t(blocks_.y), 0);
    shadowIndexCount_ = 0;
    shadowVersion_ = ~std::uint64_t(0);
}

void TerrainLayer::setViewshed(const Viewshed& v, int k) {
    k = std::max(k, 1);
    if (v.nx != (cells_.x + k - 1) / k || v.ny != (cells_.y + k - 1) / k) return;
    static_assert(sizeof(CellState) == 1);
    const bool haveLowest = v.lowestVisible.size() == v.state.size();
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (k == 1) {
        glBindTexture(GL_TEXTURE_2D, state_.id());
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, v.nx, v.ny, GL_RED_INTEGER, GL_UNSIGNED_BYTE, v.state.data());
        glBindTexture(GL_TEXTURE_2D, lowest_.id());
        if (haveLowest)  // (optional in the engine; the viewer always asks for it)
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, v.nx, v.ny, GL_RED, GL_FLOAT, v.lowestVisible.data());
    } else {
        const bool fresh = !coarseState_ || coarseSize_ != glm::ivec2(v.nx, v.ny);
        if (fresh) {
            coarseState_ = makeTexture();
            coarseLowest_ = makeTexture();
            coarseSize_ = {v.nx, v.ny};
            nearestTexture(coarseState_.id());
            glTexImage2D(GL_TEXTURE_2D, 0, GL_R8UI, v.nx, v.ny, 0, GL_RED_INTEGER, GL_UNSIGNED_BYTE, nullptr);
            nearestTexture(coarseLowest_.id());
            glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, v.nx, v.ny, 0, GL_RED, GL_FLOAT, nullptr);
        }
        glBindTexture(GL_TEXTURE_2D, coarseState_.id());
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, v.nx, v.ny, GL_RED_INTEGER, GL_UNSIGNED_BYTE, v.state.data());
        glBindTexture(GL_TEXTURE_2D, coarseLowest_.id());
        if (haveLowest) glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, v.nx, v.ny, GL_RED, GL_FLOAT, v.lowestVisible.data());
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    haveFrame_ = true;
    factor_ = k;
    ++viewshedVersion_;

    // For the shadow surface's culling: which blocks hold a hidden cell, and each vertex's lifted
    // altitude as terrain.vert computes it (the mean over the four cells around the corner; on a
    // level-k viewshed the cells are looked up at (c / k, r / k), as the shaders do).
    std::fill(hiddenBlocks_.begin(), hiddenBlocks_.end(), std::uint8_t(0));
    static_assert(std::uint8_t(CellState::Invisible) == 0);
    const std::size_t nx = std::size_t(v.nx), b = std::size_t(blockSize_);
    if (k == 1) {
        for (int r = 0; r < v.ny; ++r) {
            const auto* row = reinterpret_cast<const unsigned char*>(v.state.data()) + std::size_t(r) * nx;
            std::uint8_t* out = hiddenBlocks_.data() + std::size_t(r / blockSize_) * std::size_t(blocks_.x);
            // memchr skims the visible runs; after a hit, the rest of that block needs no look.
            for (std::size_t c = 0; c < nx;) {
                const void* hit = std::memchr(row + c, 0, nx - c);
                if (!hit) break;
                const std::size_t block = std::size_t(static_cast<const unsigned char*>(hit) - row) / b;
                out[block] = 1;
                c = (block + 1) * b;
            }
        }
    } else {
        // A coarse cell covers full-resolution cells [kC, kC + k) x [kR, kR + k) (clipped): it
        // marks every block those touch.
        for (int R = 0; R < v.ny; ++R) {
            const auto* row = reinterpret_cast<const unsigned char*>(v.state.data()) + std::size_t(R) * nx;
            const int br0 = R * k / blockSize_, br1 = (std::min((R + 1) * k, cells_.y) - 1) / blockSize_;
            for (std::size_t C = 0; C < nx; ++C) {
                if (row[C] != 0) continue;
                const int bc0 = int(C) * k / blockSize_, bc1 = (std::min((int(C) + 1) * k, cells_.x) - 1) / blockSize_;
                for (int br = br0; br <= br1; ++br)
                    for (int bc = bc0; bc <= bc1; ++bc)
                        hiddenBlocks_[std::size_t(br) * std::size_t(blocks_.x) + std::size_t(bc)] = 1;
            }
        }
    }
    depthCull_ = haveLowest;
    if (haveLowest) {
        const std::size_t vertices = vertexGround_.size();
        for (std::size_t i = 0; i < vertices; ++i) {
            const glm::ivec2 corner = vertexCorner_[i];
            float sum = 0.0f, n = 0.0f;
            for (int dj = -1; dj <= 0; ++dj)
                for (int di = -1; di <= 0; ++di) {
                    const glm::ivec2 c = corner + glm::ivec2(di, dj);
                    if (c.x >= 0 && c.y >= 0 && c.x < cells_.x && c.y < cells_.y) {
                        sum += v.lowestVisible[std::size_t(c.y / k) * nx + std::size_t(c.x / k)];
                        n += 1.0f;
                    }
                }
            vertexLowest_[i] = sum / std::max(n, 1.0f);
        }
        glBindBuffer(GL_ARRAY_BUFFER, lowestBuffer_.id());
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertexLowest_.size() * sizeof(float)), vertexLowest_.data(),
                     GL_STREAM_DRAW);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
    }
}

void TerrainLayer::updateShadowIndices(const TerrainStyle& s) const {
    const float lift = shadowLift(cellSize_, s.exaggeration);
    if (shadowVersion_ == viewshedVersion_ && shadowMaxDepth_ == s.lowestMaxDepth && shadowLift_ == lift) return;
    shadowVersion_ = viewshedVersion_;
    shadowMaxDepth_ = s.lowestMaxDepth;
    shadowLift_ = lift;
    auto tooDeep = [&](std::uint32_t v) {
        return depthCull_ && vertexLowest_[v] + lift - vertexGround_[v] > s.lowestMaxDepth;
    };
    shadowScratch_.clear();
    for (const Triangle& t : shadowCandidates_) {
        if (tooDeep(t.v[0]) && tooDeep(t.v[1]) && tooDeep(t.v[2])) continue;  // (NaN: kept)
        bool hidden = false;
        for (int R = t.r0 / blockSize_; R <= t.r1 / blockSize_ && !hidden; ++R)
            for (int C = t.c0 / blockSize_; C <= t.c1 / blockSize_ && !hidden; ++C)
                hidden = hiddenBlocks_[std::size_t(R) * std::size_t(blocks_.x) + std::size_t(C)] != 0;
        if (!hidden) continue;
        shadowScratch_.insert(shadowScratch_.end(), t.v, t.v + 3);
    }
    glBindVertexArray(shadowVao_.id());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(shadowScratch_.size() * sizeof(std::uint32_t)),
                 shadowScratch_.data(), GL_STREAM_DRAW);
    glBindVertexArray(0);
    shadowIndexCount_ = shadowScratch_.size();
}

void TerrainLayer::setUniforms(const ShaderProgram& p, const ViewContext& ctx, const TerrainStyle& s, int pass) const {
    p.use();
    p.set("uViewProj", ctx.viewProj);
    p.set("uExaggeration", float(s.exaggeration));
    p.set("uPass", pass);
    glUniform2i(p.location("uCells"), cells_.x, cells_.y);
    p.set("uCellSize", cellSize_);
    p.set("uLift", shadowLift(cellSize_, s.exaggeration));
    p.set("uTint", s.tint);
    p.set("uHaveFrame", haveFrame_);
    p.set("uHeightRange", heightRange_);
    p.set("uEye", ctx.eye);
    p.set("uObserverXY", s.observerXY);
    p.set("uShadowColor", s.lowestColor);
    p.set("uAlpha", s.lowestAlpha);
    p.set("uShadowMaxDepth", s.lowestMaxDepth);
    bindViewshed(p);
}

void TerrainLayer::bindViewshed(const ShaderProgram& p) const {
    glActiveTexture(GL_TEXTURE0 + kUnitState);
    glBindTexture(GL_TEXTURE_2D, factor_ > 1 ? coarseState_.id() : state_.id());
    glActiveTexture(GL_TEXTURE0 + kUnitLowest);
    glBindTexture(GL_TEXTURE_2D, factor_ > 1 ? coarseLowest_.id() : lowest_.id());
    glActiveTexture(GL_TEXTURE0);
    p.set("uState", kUnitState);
    p.set("uLowest", kUnitLowest);
    p.set("uLevel", factor_);
}

void TerrainLayer::drawMesh(GLuint vao, std::size_t count) const {
    if (count == 0) return;
    glBindVertexArray(vao);
    glDrawElements(GL_TRIANGLES, GLsizei(count), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
}

void TerrainLayer::draw(const ViewContext& ctx, const TerrainStyle& s, int pass) const {
    if (indexCount_ == 0) return;
    if (pass == 1) {
        if (!haveFrame_) return;
        updateShadowIndices(s);
        if (shadowIndexCount_ == 0) return;
        setUniforms(program_, ctx, s, 1);
        glBindVertexArray(shadowVao_.id());
        glDrawElements(GL_TRIANGLES, GLsizei(shadowIndexCount_), GL_UNSIGNED_INT, nullptr);
        glBindVertexArray(0);
        return;
    }
    // Pass 0. The cache is used once the view has been the same for two frames in a row (a moving
    // camera would rebuild it every frame, which costs more than drawing directly), on
    // single-sampled targets (the window): a multisampled one (offscreen pictures) gets the mesh,
    // whose edges the G-buffer could not anti-alias.
    GLint samples = 0;
    glGetIntegerv(GL_SAMPLES, &samples);
    TerrainGBuffer::Key key{ctx.viewProj, ctx.eye, ctx.viewport, float(s.exaggeration), meshVersion_};
    const bool still = key == lastKey_;
    lastKey_ = key;
    lastCached_ = false;
    if (samples > 0 || !(gbuffer_.holds(key) || still)) {
        setUniforms(program_, ctx, s, 0);
        drawMesh(vao_.id(), indexCount_);
        return;
    }
    GLint target = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target);
    if (!gbuffer_.holds(key)) {
        const GLboolean blend = glIsEnabled(GL_BLEND);
        gbuffer_.begin(key);
        setUniforms(gbuffer_.program(), ctx, s, 0);
        drawMesh(topVao_.id(), topIndexCount_);
        gbuffer_.end(GLuint(target), ctx.origin, ctx.viewport);
        if (blend) glEnable(GL_BLEND);
    }
    const ShaderProgram* c = nullptr;
    gbuffer_.composite(c, GLuint(target), ctx.origin);
    c->set("uTint", s.tint);
    c->set("uHaveFrame", haveFrame_);
    glActiveTexture(GL_TEXTURE0 + kUnitState);
    glBindTexture(GL_TEXTURE_2D, factor_ > 1 ? coarseState_.id() : state_.id());
    glActiveTexture(GL_TEXTURE0);
    c->set("uState", kUnitState);
    c->set("uLevel", factor_);
    gbuffer_.drawComposite();
    lastCached_ = true;
    if (wallIndexCount_ > 0) {
        setUniforms(program_, ctx, s, 0);
        drawMesh(wallVao_.id(), wallIndexCount_);
    }
}

}  // namespace vantage::render
