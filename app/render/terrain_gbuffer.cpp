#include "app/render/terrain_gbuffer.h"

namespace vantage::render {

TerrainGBuffer::TerrainGBuffer()
    : geometry_(ShaderProgram::fromEmbedded("terrain.vert", "terrain_gbuffer.frag")),
      composite_(ShaderProgram::fromEmbedded("composite.vert", "terrain_composite.frag")),
      compositeDepth_(ShaderProgram::fromEmbedded("composite.vert", "terrain_composite_depth.frag")),
      emptyVao_(makeVertexArray()) {}

void TerrainGBuffer::allocate(glm::ivec2 size) {
    fbo_ = makeFramebuffer();
    colors_ = makeRenderTexture(GL_RGBA32UI, GL_RGBA_INTEGER, GL_UNSIGNED_INT, size);
    depth_ = makeRenderTexture(GL_DEPTH24_STENCIL8, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8, size);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colors_.id(), 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_TEXTURE_2D, depth_.id(), 0);
    const GLenum buffers[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, buffers);
    requireCompleteFramebuffer("terrain G-buffer");
    size_ = size;
}

void TerrainGBuffer::begin(const Key& key) {
    if (!fbo_ || size_ != key.size) allocate(key.size);
    beginGeometryPass(fbo_.id(), size_);
    const GLuint zero[4] = {0u, 0u, 0u, 0u};
    glClearBufferuiv(GL_COLOR, 0, zero);
    glClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
    key_ = key;
    valid_ = false;
}

void TerrainGBuffer::end(GLuint restoreFbo, glm::ivec2 origin, glm::ivec2 viewport) {
    glBindFramebuffer(GL_FRAMEBUFFER, restoreFbo);
    glViewport(origin.x, origin.y, viewport.x, viewport.y);
    valid_ = true;
}

void TerrainGBuffer::composite(const ShaderProgram*& used, GLuint targetFbo, glm::ivec2 origin) {
    // The target gets the cached depth: copied with glBlitFramebuffer when the formats allow (the
    // colour pass then shades only terrain pixels, selected by the early depth test), otherwise
    // written by the shader.
    const bool blitted = depthCopy_.copy(fbo_.id(), targetFbo, size_, origin);
    used = blitted ? &composite_ : &compositeDepth_;
    used->use();
    glActiveTexture(GLenum(GL_TEXTURE0 + firstUnit_));
    glBindTexture(GL_TEXTURE_2D, colors_.id());
    glActiveTexture(GLenum(GL_TEXTURE0 + firstUnit_ + 1));
    glBindTexture(GL_TEXTURE_2D, depth_.id());
    glActiveTexture(GL_TEXTURE0);
    used->set("uG", firstUnit_);
    used->set("uOrigin", glm::vec2(origin));
    glEnable(GL_DEPTH_TEST);
    if (blitted) {
        used->set("uDepth", 1.0f);
        glDepthFunc(GL_GREATER);  // at depth 1: terrain pixels only
        glDepthMask(GL_FALSE);
    } else {
        used->set("uGDepth", firstUnit_ + 1);
        used->set("uDepth", 0.0f);
        glDepthFunc(GL_LESS);
        glDepthMask(GL_TRUE);
    }
}

void TerrainGBuffer::drawComposite() const {
    glBindVertexArray(emptyVao_.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
}

}  // namespace vantage::render
