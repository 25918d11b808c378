#include "app/render/occluder_gbuffer.h"

#include "app/render/field_texture.h"


namespace vantage::render {

OccluderGBuffer::OccluderGBuffer()
    : emptyVao_(makeVertexArray()), motion_(ShaderProgram::fromEmbedded("motion.vert", "motion.frag")) {}

void OccluderGBuffer::allocate(glm::ivec2 size) {
    fbo_ = makeFramebuffer();
    probe_ = makeRenderTexture(GL_RGBA32F, GL_RGBA, GL_FLOAT, size);
    litBase_ = makeRenderTexture(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, size);
    litSeen_ = makeRenderTexture(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, size);
    // Depth + stencil, like the usual default framebuffer, so glBlitFramebuffer can copy the depth.
    depth_ = makeRenderTexture(GL_DEPTH24_STENCIL8, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8, size);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, probe_.id(), 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, litBase_.id(), 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, litSeen_.id(), 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_TEXTURE_2D, depth_.id(), 0);
    const GLenum buffers[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, buffers);
    requireCompleteFramebuffer("occluder G-buffer");
    seenSize_ = glm::max(size / 2, glm::ivec2(1));
    seen_ = makeRenderTexture(GL_R8, GL_RED, GL_UNSIGNED_BYTE, seenSize_);
    glBindTexture(GL_TEXTURE_2D, seen_.id());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    seenFbo_ = makeFramebuffer();
    glBindFramebuffer(GL_FRAMEBUFFER, seenFbo_.id());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, seen_.id(), 0);
    requireCompleteFramebuffer("occluder seen-amount");
    size_ = size;
}

namespace {

bool sameLighting(const MeshStyle& a, const MeshStyle& b) {
    return a.color == b.color && a.colorLow == b.colorLow && a.heightRange == b.heightRange &&
           a.specular == b.specular && a.seenColor == b.seenColor && a.probe == b.probe;
}

}  // namespace

bool OccluderGBuffer::update(const MeshLayer& mesh, const MeshLayer* coarse, std::uint64_t meshVersion,
                             const MeshStyle& style, const ViewContext& ctx, GLuint restoreFbo) {
    const bool sameView = valid_ && size_ == ctx.viewport && viewProj_ == ctx.viewProj && version_ == meshVersion &&
                          sameLighting(style_, style);
    if (sameView && !coarse_) return false;
    if (!sameView && coarse && !coarse->empty()) {
        // Moving: composite() draws the coarse mesh directly; the next still frame renders the
        // full mesh here (the key below makes that frame's view "the same").
        viewProj_ = ctx.viewProj;
        version_ = meshVersion;
        style_ = style;
        valid_ = true;
        coarse_ = true;
        moving_ = coarse;
        return true;
    }
    moving_ = nullptr;
    if (!fbo_ || size_ != ctx.viewport) allocate(ctx.viewport);
    beginGeometryPass(fbo_.id(), size_);
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    // Closed surface, triangles counter-clockwise seen from outside: back faces can go.
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    const ShaderProgram& p = ctx.programs->gbuffer;
    p.use();
    p.set("uViewProj", ctx.viewProj);
    p.set("uModel", glm::mat4(1.0f));
    setLightingUniforms(p, style, ctx);
    mesh.drawGeometry();
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBindFramebuffer(GL_FRAMEBUFFER, restoreFbo);
    glViewport(ctx.origin.x, ctx.origin.y, ctx.viewport.x, ctx.viewport.y);
    viewProj_ = ctx.viewProj;
    version_ = meshVersion;
    style_ = style;
    valid_ = true;
    coarse_ = false;
    return true;
}

void OccluderGBuffer::drawMoving(const ViewContext& ctx, const MeshStyle& style, bool transparent,
                                 const glm::vec4& skyTop, const glm::vec4& skyBottom) const {
    // 1. The coarse mesh, opaque, with depth (the target's depth was cleared: nothing is drawn
    //    before the occluders). Closed surface: back faces can go, as in the G-buffer pass.
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    motion_.use();
    motion_.set("uViewProj", ctx.viewProj);
    motion_.set("uModel", glm::mat4(1.0f));
    setLightingUniforms(motion_, style, ctx);
    moving_->drawGeometry();
    glDisable(GL_CULL_FACE);
    // 2. The background where the mesh left depth 1 (early depth test: those pixels only).
    const ShaderProgram& sky = ctx.programs->sky;
    sky.use();
    sky.set("uTransparent", transparent);
    sky.set("uSkyTop", skyTop);
    sky.set("uSkyBottom", skyBottom);
    sky.set("uViewport", glm::vec2(ctx.viewport));
    sky.set("uOrigin", glm::vec2(ctx.origin));
    sky.set("uDepth", 1.0f);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    glBindVertexArray(emptyVao_.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glEnable(GL_BLEND);
}

void OccluderGBuffer::composite(const ViewContext& ctx, const MeshStyle& style, bool transparent,
                                const glm::vec4& skyTop, const glm::vec4& skyBottom, GLuint targetFbo) const {
    if (!valid_) return;
    if (coarse_ && moving_) {
        drawMoving(ctx, style, transparent, skyTop, skyBottom);
        return;
    }
    const bool tint = style.visibilityTint && ctx.psi && !ctx.psi->empty() && ctx.psi->target() == GL_TEXTURE_3D;
    glBindVertexArray(emptyVao_.id());
    const GLuint textures[5] = {probe_.id(), litBase_.id(), litSeen_.id(), depth_.id(), seen_.id()};
    for (int i = 0; i < 5; ++i) {
        glActiveTexture(GLenum(GL_TEXTURE0 + kUnitGBuffer + i));
        glBindTexture(GL_TEXTURE_2D, textures[i]);
    }
    glDisable(GL_BLEND);
    if (tint) {
        // 1. Seen amount at half resolution (the 3D psi lookups are the expensive part).
        glBindFramebuffer(GL_FRAMEBUFFER, seenFbo_.id());
        glViewport(0, 0, seenSize_.x, seenSize_.y);
        glDisable(GL_DEPTH_TEST);
        const ShaderProgram& s = ctx.programs->seen;
        s.use();
        s.set("uGProbe", kUnitGBuffer + 0);
        s.set("uDepth", 0.0f);
        setLightingUniforms(s, style, ctx);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindFramebuffer(GL_FRAMEBUFFER, targetFbo);
        glViewport(ctx.origin.x, ctx.origin.y, ctx.viewport.x, ctx.viewport.y);
    }
    // 2. The target gets the cached depth: copied with glBlitFramebuffer if the formats allow
    //    (then the occluder and background passes shade only their own pixels, selected by the
    //    early depth test), otherwise written by a one-pass composite shader.
    auto setCommon = [&](const ShaderProgram& p) {
        p.use();
        p.set("uGLitBase", kUnitGBuffer + 1);
        p.set("uGLitSeen", kUnitGBuffer + 2);
        p.set("uGDepth", kUnitGBuffer + 3);
        p.set("uSeen", kUnitGBuffer + 4);
        p.set("uTintStrength", tint ? 1.0f : 0.0f);
        p.set("uTransparent", transparent);
        p.set("uSkyTop", skyTop);
        p.set("uSkyBottom", skyBottom);
        p.set("uViewport", glm::vec2(ctx.viewport));
        p.set("uOrigin", glm::vec2(ctx.origin));
    };
    const bool blitted = depthCopy_.copy(fbo_.id(), targetFbo, size_, ctx.origin);
    glEnable(GL_DEPTH_TEST);
    if (blitted) {
        glDepthMask(GL_FALSE);
        glDepthFunc(GL_GREATER);  // at depth 1: occluder pixels only
        setCommon(ctx.programs->occluders);
        ctx.programs->occluders.set("uDepth", 1.0f);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glDepthFunc(GL_LEQUAL);  // at depth 1: background pixels only
        setCommon(ctx.programs->sky);
        ctx.programs->sky.set("uDepth", 1.0f);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glDepthMask(GL_TRUE);
    } else {
        glDepthFunc(GL_ALWAYS);
        glDepthMask(GL_TRUE);
        setCommon(ctx.programs->composite);
        ctx.programs->composite.set("uDepth", 0.0f);
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glDepthFunc(GL_LESS);
    glEnable(GL_BLEND);
    glBindVertexArray(0);
}

}  // namespace vantage::render
