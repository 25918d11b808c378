#include "app/render/scene_renderer.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace vantage::render {

namespace {

// The 3D view of the orbit camera for ctx.viewport, and a head light above the camera's
// left shoulder (the 3D scenes and terrain mode light the same way).
void setPerspective(ViewContext& ctx, const OrbitCamera& cam) {
    const double aspect = double(ctx.viewport.x) / double(ctx.viewport.y);
    ctx.view = cam.view();
    ctx.projection = cam.projection(aspect);
    ctx.viewProj = ctx.projection * ctx.view;
    ctx.eye = glm::vec3(cam.eye());
    const glm::dvec3 f = cam.forward(), u = cam.up(), r = cam.right();
    ctx.lightDir = glm::vec3(glm::normalize(-0.75 * f + 0.55 * u - 0.35 * r));
}

const glm::vec4 kSkyTop(0.74f, 0.82f, 0.92f, 1.0f);
const glm::vec4 kSkyBottom(0.97f, 0.975f, 0.98f, 1.0f);

template <int D>
glm::vec2 minMax(const Field<D>& f) {
    if (f.values.empty()) return {-1.0f, 1.0f};
    auto [lo, hi] = std::minmax_element(f.values.begin(), f.values.end());
    return {*lo, *hi};
}

// z range over which the occluder colour ramps from grey (ground) to the base colour.
glm::vec2 groundRamp(const MeshBuffers& mesh) {
    std::vector<float> z;
    z.reserve(mesh.vertexCount());
    for (std::size_t i = 2; i < mesh.positions.size(); i += 3) z.push_back(mesh.positions[i]);
    if (z.size() < 2) return {0.0f, 0.0f};
    std::size_t k = z.size() / 50;  // 2nd percentile: the ground, ignoring a few stray vertices
    std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(k), z.end());
    float lo = z[k];
    float hi = *std::max_element(z.begin(), z.end());
    if (!(hi > lo)) return {0.0f, 0.0f};
    return {lo, lo + 0.14f * (hi - lo)};
}

}  // namespace

SceneRenderer::SceneRenderer()
    : programs_(Programs::build()),
      occluders_(std::make_unique<MeshLayer>()),
      coarseOccluders_(std::make_unique<MeshLayer>()),
      shadow_(std::make_unique<MeshLayer>()),
      sphere_(std::make_unique<MeshLayer>()),
      disc_(std::make_unique<MeshLayer>()),
      box_(std::make_unique<LinesLayer>()),
      outlines_(std::make_unique<LinesLayer>()),
      contours_(std::make_unique<LinesLayer>()),
      ring_(std::make_unique<LinesLayer>()),
      slice_(std::make_unique<SliceLayer>()),
      field2d_(std::make_unique<Field2DLayer>()),
      colorBar_(std::make_unique<ColorBarLayer>()),
      background_(std::make_unique<OverlayBatch>()),
      gbuffer_(std::make_unique<OccluderGBuffer>()),
      terrain_(std::make_unique<TerrainLayer>()),
      stick_(std::make_unique<LinesLayer>()) {
    sphere_->upload(unitSphere());
    disc_->upload(unitDisc());
    colormap_.set(Colormap::Coolwarm);
}

SceneRenderer::~SceneRenderer() = default;

std::size_t SceneRenderer::occluderTriangles() const { return occluders_->triangleCount(); }
std::size_t SceneRenderer::shadowTriangles() const { return shadow_->triangleCount(); }

void SceneRenderer::setTerrain(const TerrainMesh& mesh, const Heightfield& field, glm::dvec2 range) {
    terrain_->setTerrain(mesh, field, range);
    terrainMode_ = true;
    hasScene_ = true;
    dimension_ = 3;
    clearFrame();
    occluders_->upload(MeshBuffers{});
    coarseOccluders_->upload(MeshBuffers{});
    gbuffer_->invalidate();
    ++sceneVersion_;
}

void SceneRenderer::setTerrainFrame(const Viewshed& v) {
    terrain_->setViewshed(v);
    hasFrame_ = true;
}

void SceneRenderer::renderTerrain(const RenderSettings& s, const CameraState& camera, const glm::dvec3& observer,
                                  ViewContext& ctx) {
    setPerspective(ctx, camera.orbit);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    terrain_->draw(ctx, s.terrain, 0);
    glEnable(GL_BLEND);
    if (s.observer) {
        // The stick from the ground to the eye, then the sphere at the eye; both also drawn faintly
        // where the terrain hides them.
        // The mast goes a little above the eye, so a 2 m eye on a 10 km terrain is still found.
        const glm::vec3 ground(s.terrain.observerGround), eye(observer);
        stick_->upload({ground, eye + glm::vec3(0.0f, 0.0f, 4.0f * float(observerRadius_))});
        MeshStyle st;
        st.color = s.terrain.observerColor;
        st.specular = 0.35f;
        glm::mat4 model = glm::translate(glm::mat4(1.0f), eye) * glm::scale(glm::mat4(1.0f), glm::vec3(float(observerRadius_)));
        sphere_->setModel(model);
        for (int hidden = 0; hidden < 2; ++hidden) {
            if (hidden) {
                glDepthFunc(GL_GREATER);
                glDepthMask(GL_FALSE);
            }
            stick_->setStyle(glm::vec4(0.15f, 0.05f, 0.02f, hidden ? 0.4f : 1.0f), 3.0f * ctx.pixelScale);
            stick_->draw(ctx);
            st.alpha = hidden ? 0.35f : 1.0f;
            sphere_->setStyle(st);
            sphere_->draw(ctx);
        }
        glDepthFunc(GL_LESS);
        glDepthMask(GL_TRUE);
    }
    if (s.terrain.shadowSurface && hasFrame_) {
        glDepthMask(GL_FALSE);
        terrain_->draw(ctx, s.terrain, 1);
        glDepthMask(GL_TRUE);
    }
}

void SceneRenderer::setScene(const SceneModel& model, const MeshBuffers* coarseOccluders) {
    terrainMode_ = false;
    terrain_->clearViewshed();
    dimension_ = model.dimension;
    domainMin_ = model.scene.domainMin;
    domainMax_ = model.scene.domainMax;
    if (dimension_ == 3) {
        cell_ = model.phi3.grid.minSpacing();
        occluders_->upload(model.occluderMesh);
        coarseOccluders_->upload(coarseOccluders ? *coarseOccluders : MeshBuffers{});
        phi_.clear();  // (3D: only psi is sampled on the GPU)
        phiMinMax_ = minMax(model.phi3);
        box_->upload(boxSegments(glm::vec3(domainMin_), glm::vec3(domainMax_)));
        outlines_->upload({});
        heightRange_ = groundRamp(model.occluderMesh);
        double diag = glm::length(domainMax_ - domainMin_);
        observerRadius_ = std::max(0.016 * diag, 1.5 * cell_);
    } else {
        domainMin_.z = domainMax_.z = 0.0;
        cell_ = model.phi2.grid.minSpacing();
        occluders_->upload(MeshBuffers{});
        coarseOccluders_->upload(MeshBuffers{});
        phi_.upload(model.phi2);
        phiMinMax_ = minMax(model.phi2);
        box_->upload({});
        outlines_->upload(polylineSegments(model.occluderOutline));
        field2d_->setDomain(glm::vec2(domainMin_), glm::vec2(domainMax_));
        observerRadius_ = 0.0;
    }
    hasScene_ = true;
    ++sceneVersion_;
    gbuffer_->invalidate();
    clearFrame();
}

void SceneRenderer::setFrame(const FrameResult& r) {
    if (r.dimension == 3) {
        psi_.upload(r.psi3);
        psiMinMax_ = minMax(r.psi3);
        shadow_->upload(r.shadowSurface);
        contours_->upload({});
    } else {
        psi_.upload(r.psi2);
        psiMinMax_ = minMax(r.psi2);
        shadow_->upload(MeshBuffers{});
        contours_->upload(polylineSegments(r.visibleContours));
    }
    hasFrame_ = true;
}

void SceneRenderer::clearFrame() {
    psi_.clear();
    shadow_->upload(MeshBuffers{});
    contours_->upload({});
    hasFrame_ = false;
}

glm::vec2 SceneRenderer::autoRange(Colormap map) const {
    glm::vec2 mm = hasFrame_ ? psiMinMax_ : phiMinMax_;
    if (!(mm.y > mm.x)) mm = {mm.x - 1.0f, mm.x + 1.0f};
    if (map == Colormap::Coolwarm) {  // diverging: centre on the shadow boundary psi = 0
        float m = std::max(std::abs(mm.x), std::abs(mm.y));
        return {-m, m};
    }
    return mm;
}

glm::vec2 SceneRenderer::range(const RenderSettings& s) const {
    if (s.autoRange || !(s.range.y > s.range.x)) return autoRange(s.colormap);
    return s.range;
}

void SceneRenderer::drawBackground(const RenderSettings& s, const ViewContext& ctx) {
    if (s.transparentBackground) return;
    background_->clear();
    glm::vec2 size(ctx.viewport);
    background_->rect(glm::vec2(0.0f), size, kSkyTop, kSkyBottom);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    background_->draw(ctx);
    glDepthMask(GL_TRUE);
    glEnable(GL_BLEND);
}

void SceneRenderer::render(const RenderSettings& s, const CameraState& camera, const glm::dvec3& observer,
                           glm::ivec2 origin, glm::ivec2 target, float pixelScale, bool cachedOccluders) {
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
    ctx.psi = &psi_;
    ctx.phi = &phi_;
    ctx.colormap = &colormap_;
    ctx.range = range(s);

    const bool deferred = cachedOccluders && hasScene_ && dimension_ == 3 && s.occluders && !occluders_->empty() &&
                          !terrainMode_;
    if (!deferred) drawBackground(s, ctx);
    if (!hasScene_) return;
    if (terrainMode_) {
        renderTerrain(s, camera, observer, ctx);
        glBindVertexArray(0);
        glUseProgram(0);
        return;
    }
    if (dimension_ == 3) render3D(s, camera, observer, ctx, deferred, GLuint(targetFbo));
    else render2D(s, camera, observer, ctx);
    glBindVertexArray(0);
    glUseProgram(0);
}

MeshStyle SceneRenderer::occluderStyle(const RenderSettings& s) const {
    MeshStyle st;
    st.color = s.occluderColor;
    st.colorLow = glm::vec3(0.62f, 0.64f, 0.68f);
    st.heightRange = heightRange_;
    st.visibilityTint = s.visibilityTint && hasFrame_;
    st.probe = float(1.5 * cell_);
    return st;
}

void SceneRenderer::render3D(const RenderSettings& s, const CameraState& camera, const glm::dvec3& observer,
                             ViewContext& ctx, bool cachedOccluders, GLuint targetFbo) {
    setPerspective(ctx, camera.orbit);

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);

    if (cachedOccluders) {
        const MeshStyle style = occluderStyle(s);
        gbuffer_->update(*occluders_, coarseOccluders_.get(), sceneVersion_, style, ctx, targetFbo);
        gbuffer_->composite(ctx, style, s.transparentBackground, kSkyTop, kSkyBottom, targetFbo);
    } else if (s.occluders) {
        occluders_->setStyle(occluderStyle(s));
        occluders_->draw(ctx);
    }
    if (s.slice && hasFrame_) {
        slice_->set(glm::vec3(domainMin_), glm::vec3(domainMax_), s.sliceAxis, s.sliceFraction, s.sliceAlpha);
        if (s.sliceAlpha < 1.0f) glDepthMask(GL_FALSE);
        slice_->draw(ctx);
        glDepthMask(GL_TRUE);
    }
    if (s.observer) {
        glm::mat4 model = glm::translate(glm::mat4(1.0f), glm::vec3(observer)) *
                          glm::scale(glm::mat4(1.0f), glm::vec3(float(observerRadius_)));
        MeshStyle st;
        st.color = s.observerColor;
        st.specular = 0.35f;
        sphere_->setStyle(st);
        sphere_->setModel(model);
        sphere_->draw(ctx);
        // Where the sphere is hidden behind geometry, a faint see-through copy keeps it findable.
        st.alpha = 0.35f;
        sphere_->setStyle(st);
        glDepthFunc(GL_GREATER);
        glDepthMask(GL_FALSE);
        sphere_->draw(ctx);
        glDepthFunc(GL_LESS);
        glDepthMask(GL_TRUE);
    }
    if (s.domainBox) {
        box_->setStyle(glm::vec4(0.25f, 0.28f, 0.33f, 0.55f), 1.25f);
        box_->draw(ctx);
    }
    if (s.shadowSurface && hasFrame_) {
        MeshStyle st;
        st.color = s.shadowColor;
        st.alpha = s.shadowAlpha;
        st.simple = true;
        shadow_->setStyle(st);
        glDepthMask(GL_FALSE);
        shadow_->draw(ctx);
        glDepthMask(GL_TRUE);
    }
    if (s.colorBar && s.slice && hasFrame_) {
        glDisable(GL_DEPTH_TEST);
        colorBar_->setTitle("psi");
        colorBar_->draw(ctx);
    }
}

void SceneRenderer::render2D(const RenderSettings& s, const CameraState& camera, const glm::dvec3& observer,
                             ViewContext& ctx) {
    PlanarView pv = camera.planar;
    pv.pixelsPerUnit *= ctx.pixelScale;
    ctx.planar = true;
    ctx.pixelsPerUnit = pv.pixelsPerUnit;
    ctx.view = glm::mat4(1.0f);
    ctx.projection = pv.projection(ctx.viewport);
    ctx.viewProj = ctx.projection;
    ctx.eye = glm::vec3(float(pv.center.x), float(pv.center.y), 1.0f);
    ctx.lightDir = glm::vec3(0.0f, 0.0f, 1.0f);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);

    if (s.field2D) {
        Field2DStyle st;
        st.mode = s.field2DMode;
        st.tint = s.tint2D;
        st.occluderColor = s.occluderColor * 0.85f;
        field2d_->setStyle(st);
        field2d_->draw(ctx);
    }
    if (s.outlines) {
        outlines_->setStyle(glm::vec4(0.05f, 0.1f, 0.25f, 1.0f), 2.0f);
        outlines_->draw(ctx);
    }
    if (s.contours && hasFrame_) {
        contours_->setStyle(glm::vec4(s.shadowColor, 1.0f), 2.5f);
        contours_->draw(ctx);
    }
    if (s.observer) {
        float rWorld = float(9.0 * ctx.pixelScale / ctx.pixelsPerUnit);
        glm::vec3 c(float(observer.x), float(observer.y), 0.0f);
        MeshStyle st;
        st.color = s.observerColor * 0.8f;
        st.specular = 0.0f;
        disc_->setStyle(st);
        disc_->setModel(glm::translate(glm::mat4(1.0f), c) * glm::scale(glm::mat4(1.0f), glm::vec3(rWorld)));
        disc_->draw(ctx);
        ring_->upload(circleSegments(c, rWorld, 40));
        ring_->setStyle(glm::vec4(0.02f, 0.2f, 0.05f, 1.0f), 1.5f);
        ring_->draw(ctx);
    }
    if (s.colorBar && s.field2D && s.field2DMode != 2) {
        colorBar_->setTitle(s.field2DMode == 1 ? "phi" : "psi");
        colorBar_->draw(ctx);
    }
    glDepthMask(GL_TRUE);
}

}  // namespace vantage::render
