// The occluder surface, cached per view (deferred shading).
//
// The occluder mesh is static for a scene and has hundreds of thousands of triangles, which a
// software rasteriser (Mesa llvmpipe) cannot draw every frame in budget. While the observer is
// dragged the camera does not move, so the geometry pass (world position, normal, depth per
// pixel) is rendered only when the view, the target size or the mesh change; every frame the
// composite pass shades that G-buffer with the current psi (the "seen" tint) in one full-screen
// pass, draws the background where there is no occluder, and writes the cached depth so the
// layers drawn after it are depth-tested correctly.
//
// While the camera moves the G-buffer would be re-rendered every frame and then composited (five
// passes over the screen in all); instead, a moving view draws the coarse mesh directly into the
// target (shaders/motion.*: lit per pixel, the seen amount looked up in psi per vertex), then the
// background over the pixels it left (depth 1): two passes. The first frame whose view is the
// same as the previous one renders the full mesh into the G-buffer, as above.
//
// Used for the interactive window; `vantage render` and screenshots draw the mesh directly
// (multisampled).
#pragma once

#include "app/render/layer.h"
#include "app/render/mesh_layer.h"

#include <glm/glm.hpp>

#include <cstdint>

namespace vantage::render {

class OccluderGBuffer {
public:
    OccluderGBuffer();
    // Re-renders the G-buffer unless the view, size, mesh version and style are those of the
    // last call. A new view with a `coarse` mesh (given and not empty) is not cached: composite()
    // draws `coarse` directly (see above); a view unchanged since the previous call is rendered
    // with the full `mesh`: camera motion stays fluid, and the full detail comes back on the
    // first still frame. Returns true if it re-rendered. Restores the draw framebuffer
    // `restoreFbo`.
    bool update(const MeshLayer& mesh, const MeshLayer* coarse, std::uint64_t meshVersion, const MeshStyle& style,
                const ViewContext& ctx, GLuint restoreFbo);
    // Whether this frame shows the coarse mesh (drawn directly while the view changes).
    bool coarse() const { return coarse_; }
    // The seen amount at half resolution (this frame's psi), then a full-screen pass into
    // `targetFbo`: shaded occluders + background, with depth.
    void composite(const ViewContext& ctx, const MeshStyle& style, bool transparent, const glm::vec4& skyTop,
                   const glm::vec4& skyBottom, GLuint targetFbo) const;
    void invalidate() { valid_ = false; }
    // Whether the last composite copied the depth with glBlitFramebuffer (true) or wrote it from
    // the shader (false: the target's depth format differs from the G-buffer's).
    bool blitsDepth() const { return depthCopy_.works(); }

private:
    void allocate(glm::ivec2 size);
    void drawMoving(const ViewContext& ctx, const MeshStyle& style, bool transparent, const glm::vec4& skyTop,
                    const glm::vec4& skyBottom) const;

    FramebufferName fbo_, seenFbo_;
    TextureName probe_, litBase_, litSeen_, depth_, seen_;
    glm::ivec2 seenSize_{0};
    VertexArrayName emptyVao_;
    glm::ivec2 size_{0};
    glm::mat4 viewProj_{0.0f};
    std::uint64_t version_ = 0;
    MeshStyle style_;
    bool valid_ = false;
    bool coarse_ = false;  // this frame draws the coarse mesh directly (the cache is not valid)
    const MeshLayer* moving_ = nullptr;  // that mesh
    ShaderProgram motion_;  // motion.vert/frag
    mutable DepthCopy depthCopy_;
};

}  // namespace vantage::render
