#include "app/gui/input_controller.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vantage::gui {

namespace {

constexpr double kOrbitRadiansPerPixel = 0.008;


// Horizontal unit vectors of the view (for arrow keys): right and forward projected on z = 0.
void horizontalAxes(const OrbitCamera& cam, glm::dvec3& right, glm::dvec3& forward) {
    right = cam.right();
    right.z = 0.0;
    if (glm::length(right) < 1e-9) right = glm::dvec3(1.0, 0.0, 0.0);
    right = glm::normalize(right);
    forward = glm::dvec3(-right.y, right.x, 0.0);  // z x right
}

}  // namespace

std::optional<glm::dvec3> traceLevel(const Field3& phi, const Ray& ray, double level) {
    const Grid3& g = phi.grid;
    auto span = clipRayToBox(ray, g.origin, g.maxCorner());
    if (!span) return std::nullopt;
    const double h = g.minSpacing();
    double t = span->x;
    for (int it = 0; it < 100000 && t <= span->y; ++it) {
        glm::dvec3 p = ray.origin + t * ray.dir;
        double d = phi.sample(p) - level;
        if (d <= 0.05 * h) return p;
        t += std::max(d, 0.25 * h);
    }
    return std::nullopt;
}

void InputController::mouseDown(MouseButton b, glm::dvec2 px, bool shift, InputContext& ctx) {
    last_ = px;
    if (b == MouseButton::Left && !shift) {
        if (ctx.dimension == 3) {
            Ray ray = pickRay(ctx.camera->orbit, px, ctx.viewport);
            // A slightly larger pick radius makes a small sphere easy to grab.
            auto t = intersectSphere(ray, ctx.observer, 1.35 * ctx.observerRadius);
            if (!t) {  // another observer's marker: the nearest one hit becomes the current one
                int picked = -1;
                for (std::size_t k = 0; k < ctx.otherObservers.size(); ++k)
                    if (auto tk = intersectSphere(ray, ctx.otherObservers[k], 1.35 * ctx.observerRadius);
                        tk && (!t || *tk < *t)) {
                        t = tk;
                        picked = int(k);
                    }
                if (t && ctx.selectObserver) {
                    ctx.observer = ctx.otherObservers[std::size_t(picked)];
                    ctx.selectObserver(picked);
                } else {
                    t.reset();
                }
            }
            if (t) {
                glm::dvec3 hit = ray.origin + *t * ray.dir;
                mode_ = Mode::DragObserver;
                planePoint_ = ctx.observer;
                planeNormal_ = -ctx.camera->orbit.forward();
                // Grab the centre: the offset is measured in the drag plane, so the sphere does
                // not jump toward the camera.
                auto tp = intersectPlane(ray, planePoint_, planeNormal_);
                grabOffset_ = tp ? ctx.observer - (ray.origin + *tp * ray.dir) : ctx.observer - hit;
                standoff_ = ctx.model && ctx.model->dimension == 3 ? ctx.model->phi3.sample(ctx.observer) : 0.0;
                return;
            }
            // Terrain: a press on the ground right under the marker grabs it too.
            if (ctx.pickSurface) {
                if (auto g = ctx.pickSurface(ray)) {
                    glm::dvec2 d(g->x - ctx.observer.x, g->y - ctx.observer.y);
                    if (glm::length(d) <= 1.35 * ctx.observerRadius) {
                        mode_ = Mode::DragObserver;
                        return;
                    }
                }
            }
        } else {
            glm::dvec2 op = ctx.camera->planar.toPixel(glm::dvec2(ctx.observer), ctx.viewport);
            bool hit = glm::length(op - px) <= 1.6 * ctx.discRadiusPixels + 2.0;
            for (std::size_t k = 0; !hit && ctx.selectObserver && k < ctx.otherObservers.size(); ++k) {
                glm::dvec2 ok = ctx.camera->planar.toPixel(glm::dvec2(ctx.otherObservers[k]), ctx.viewport);
                if (glm::length(ok - px) <= 1.6 * ctx.discRadiusPixels + 2.0) {
                    hit = true;
                    ctx.observer = ctx.otherObservers[k];
                    ctx.selectObserver(int(k));
                }
            }
            if (hit) {
                mode_ = Mode::DragObserver;
                glm::dvec2 w = ctx.camera->planar.toWorld(px, ctx.viewport);
                grabOffset_ = glm::dvec3(ctx.observer.x - w.x, ctx.observer.y - w.y, 0.0);
                return;
            }
        }
        mode_ = ctx.dimension == 3 ? Mode::Orbit : Mode::Pan;
        return;
    }
    mode_ = Mode::Pan;
}

void InputController::mouseMove(glm::dvec2 px, InputContext& ctx) {
    glm::dvec2 d = px - last_;
    last_ = px;
    switch (mode_) {
        case Mode::Idle: return;
        case Mode::Orbit: ctx.camera->orbit.orbit(-d.x * kOrbitRadiansPerPixel, d.y * kOrbitRadiansPerPixel); return;
        case Mode::Pan:
            if (ctx.dimension == 3) ctx.camera->orbit.pan(d.x, d.y, ctx.viewport.y);
            else ctx.camera->planar.pan(d);
            return;
        case Mode::DragObserver: break;
    }
    if (!ctx.moveObserver) return;
    if (ctx.dimension == 2) {
        glm::dvec2 w = ctx.camera->planar.toWorld(px, ctx.viewport);
        ctx.moveObserver(glm::dvec3(w.x + grabOffset_.x, w.y + grabOffset_.y, 0.0));
        return;
    }
    Ray ray = pickRay(ctx.camera->orbit, px, ctx.viewport);
    if (ctx.pickSurface) {
        if (auto p = ctx.pickSurface(ray)) ctx.moveObserver(*p);
        return;
    }
    if (ctx.dragMode == DragMode::Surface && ctx.model && ctx.model->dimension == 3) {
        double level = std::max(standoff_, 1.5 * ctx.model->phi3.grid.minSpacing());
        if (auto p = traceLevel(ctx.model->phi3, ray, level)) ctx.moveObserver(*p);
        return;
    }
    if (auto t = intersectPlane(ray, planePoint_, planeNormal_)) ctx.moveObserver(ray.origin + *t * ray.dir + grabOffset_);
}

void InputController::mouseUp(MouseButton, InputContext&) { mode_ = Mode::Idle; }

void InputController::scroll(double dy, glm::dvec2 px, InputContext& ctx) {
    if (dy == 0.0) return;
    if (ctx.dimension == 3) ctx.camera->orbit.zoom(std::pow(0.88, dy));
    else ctx.camera->planar.zoomAt(std::pow(1.0 / 0.88, dy), px, ctx.viewport);
}

void InputController::key(int k, bool shift, InputContext& ctx) {
    if (k == GLFW_KEY_H) {
        if (ctx.homeView) ctx.homeView();
        return;
    }
    if (k == GLFW_KEY_F) {
        if (ctx.fitView) ctx.fitView();
        return;
    }
    double h = 0.01;
    if (ctx.model) h = ctx.model->dimension == 3 ? ctx.model->phi3.grid.minSpacing() : ctx.model->phi2.grid.minSpacing();
    if (ctx.step > 0.0) h = ctx.step;
    const double step = h * (shift ? 10.0 : 1.0);
    glm::dvec3 right(1.0, 0.0, 0.0), forward(0.0, 1.0, 0.0);
    if (ctx.dimension == 3) horizontalAxes(ctx.camera->orbit, right, forward);
    glm::dvec3 delta(0.0);
    switch (k) {
        case GLFW_KEY_LEFT: case GLFW_KEY_A: delta = -right; break;
        case GLFW_KEY_RIGHT: case GLFW_KEY_D: delta = right; break;
        case GLFW_KEY_UP: case GLFW_KEY_W: delta = forward; break;
        case GLFW_KEY_DOWN: case GLFW_KEY_S: delta = -forward; break;
        case GLFW_KEY_PAGE_UP: case GLFW_KEY_E:
            if (ctx.dimension == 3) delta = glm::dvec3(0.0, 0.0, 1.0);
            break;
        case GLFW_KEY_PAGE_DOWN: case GLFW_KEY_Q:
            if (ctx.dimension == 3) delta = glm::dvec3(0.0, 0.0, -1.0);
            break;
        default: return;
    }
    if (delta != glm::dvec3(0.0) && ctx.moveObserver) ctx.moveObserver(ctx.observer + step * delta);
}

}  // namespace vantage::gui
