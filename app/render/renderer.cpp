#include "app/render/renderer.h"

#include <algorithm>
#include <cmath>

namespace vantage::render {

namespace {

// The 3D view of the orbit camera for ctx.viewport, and a head light above the camera's left
// shoulder (the 3D scenes and terrain mode light the same way).
void setPerspective(ViewContext& ctx, const OrbitCamera& cam) {
    const double aspect = double(ctx.viewport.x) / double(ctx.viewport.y);
    ctx.view = cam.view();
    ctx.projection = cam.projection(aspect);
    ctx.viewProj = ctx.projection * ctx.view;
    ctx.eye = glm::vec3(cam.eye());
    const glm::dvec3 f = cam.forward(), u = cam.up(), r = cam.right();
    ctx.lightDir = glm::vec3(glm::normalize(-0.75 * f + 0.55 * u - 0.35 * r));
}

void setPlanar(ViewContext& ctx, const PlanarView& view) {
    PlanarView pv = view;
    pv.pixelsPerUnit *= ctx.pixelScale;
    ctx.planar = true;
    ctx.pixelsPerUnit = pv.pixelsPerUnit;
    ctx.view = glm::mat4(1.0f);
    ctx.projection = pv.projection(ctx.viewport);
    ctx.viewProj = ctx.projection;
    ctx.eye = glm::vec3(float(pv.center.x), float(pv.center.y), 1.0f);
    ctx.lightDir = glm::vec3(0.0f, 0.0f, 1.0f);
}

// GL state of a pass (a layer that changes it restores it). Blending stays on throughout.
void beginPass(LayerPass pass, bool planar) {
    const bool depth = !planar && pass != LayerPass::Overlay;
    if (depth) glEnable(GL_DEPTH_TEST);
    else glDisable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(depth && pass == LayerPass::Opaque ? GL_TRUE : GL_FALSE);
    glEnable(GL_BLEND);  // opaque geometry writes alpha 1; a marker's see-through copy blends
}

}  // namespace

glm::vec2 autoColorRange(glm::vec2 mm, Colormap map) {
    if (!(mm.y > mm.x)) mm = {mm.x - 1.0f, mm.x + 1.0f};
    if (map == Colormap::Coolwarm) {  // diverging: centre on the shadow boundary psi = 0
        float m = std::max(std::abs(mm.x), std::abs(mm.y));
        return {-m, m};
    }
    return mm;
}

Renderer::Renderer() : programs_(Programs::build()), background_(std::make_unique<OverlayBatch>()) {
    colormap_.set(Colormap::Coolwarm);
}

Renderer::~Renderer() = default;

void Renderer::render(LayerStack& layers, const ViewSetup& setup, const RenderSettings& s, const CameraState& camera,
                      glm::ivec2 origin, glm::ivec2 target, float pixelScale, bool interactive) {
    target = glm::max(target, glm::ivec2(1));
    GLint targetFbo = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &targetFbo);
    glViewport(origin.x, origin.y, target.x, target.y);
    if (s.transparentBackground) glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    else glClearColor(1.0f, 1.0f, 1.0f, 1.0f);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glDisable(GL_CULL_FACE);
    glDisable(GL_SCISSOR_TEST);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

    colormap_.set(s.colormap);
    ViewContext ctx;
    ctx.viewport = target;
    ctx.origin = origin;
    ctx.pixelScale = pixelScale;
    ctx.programs = &programs_;
    ctx.psi = setup.psi;
    ctx.phi = setup.phi;
    ctx.colormap = &colormap_;
    ctx.range = setup.range;
    ctx.interactive = interactive;
    ctx.transparent = s.transparentBackground;
    ctx.targetFbo = GLuint(targetFbo);
    if (setup.planar) setPlanar(ctx, camera.planar);
    else setPerspective(ctx, camera.orbit);

    auto shown = [&](const ViewLayer& l) { return l.visible && l.hasData(); };
    bool painted = false;
    for (const auto& l : layers.all()) painted |= shown(*l) && l->drawsBackground(ctx);
    if (!painted && !s.transparentBackground) {
        background_->clear();
        background_->rect(glm::vec2(0.0f), glm::vec2(ctx.viewport), ctx.skyTop, ctx.skyBottom);
        glDisable(GL_BLEND);
        glDisable(GL_DEPTH_TEST);
        glDepthMask(GL_FALSE);
        background_->draw(ctx);
    }
    for (LayerPass pass : {LayerPass::Opaque, LayerPass::Translucent, LayerPass::Overlay}) {
        beginPass(pass, setup.planar);
        for (const auto& l : layers.all())
            if (l->pass() == pass && shown(*l)) l->draw(ctx);
    }
    glDepthMask(GL_TRUE);
    glEnable(GL_BLEND);
    glBindVertexArray(0);
    glUseProgram(0);
}

}  // namespace vantage::render
