#include "app/render/camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace vantage {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxPitch = kPi / 2 - 1e-3;  // strictly inside (-pi/2, pi/2): forward never parallel to z
constexpr double kMinDistance = 1e-6;
}  // namespace

// ------------------------------------------------------------------------------ OrbitCamera

glm::dvec3 OrbitCamera::eye() const {
    double cp = std::cos(pitch);
    return target + distance * glm::dvec3(cp * std::cos(yaw), cp * std::sin(yaw), std::sin(pitch));
}
glm::dvec3 OrbitCamera::forward() const {
    double cp = std::cos(pitch);
    return -glm::dvec3(cp * std::cos(yaw), cp * std::sin(yaw), std::sin(pitch));
}
glm::dvec3 OrbitCamera::right() const {
    // forward x z, normalised; cos(pitch) > 0 keeps it non-zero.
    return glm::dvec3(-std::sin(yaw), std::cos(yaw), 0.0);
}
glm::dvec3 OrbitCamera::up() const { return glm::cross(right(), forward()); }

glm::dmat4 OrbitCamera::viewD() const { return glm::lookAt(eye(), target, up()); }
glm::dmat4 OrbitCamera::projectionD(double aspect) const {
    return glm::perspective(fovY, aspect, nearPlane, farPlane);
}
glm::mat4 OrbitCamera::view() const { return glm::mat4(viewD()); }
glm::mat4 OrbitCamera::projection(double aspect) const { return glm::mat4(projectionD(aspect)); }

void OrbitCamera::orbit(double dYaw, double dPitch) {
    yaw = std::remainder(yaw + dYaw, 2 * kPi);
    pitch = std::clamp(pitch + dPitch, -kMaxPitch, kMaxPitch);
}

void OrbitCamera::pan(double dxPixels, double dyPixels, int viewportHeight) {
    // World units per pixel in the plane through the target (the scene follows the cursor:
    // dragging right moves the target left, dragging down (pixel y grows down) moves it up).
    double perPixel = 2.0 * distance * std::tan(fovY / 2) / double(std::max(viewportHeight, 1));
    target += (-dxPixels * right() + dyPixels * up()) * perPixel;
}

void OrbitCamera::zoom(double factor) {
    if (!(factor > 0.0) || !std::isfinite(factor)) return;
    distance = std::max(distance * factor, kMinDistance);
}

void OrbitCamera::fit(const glm::dvec3& boxMin, const glm::dvec3& boxMax, double aspect) {
    target = 0.5 * (boxMin + boxMax);
    double radius = std::max(0.5 * glm::length(boxMax - boxMin), kMinDistance);
    // The bounding sphere must sit inside the cone of the smaller half field of view; the
    // frustum (a pyramid) contains that cone. 5% margin.
    double halfY = fovY / 2;
    double halfX = std::atan(std::tan(halfY) * std::max(aspect, 1e-6));
    double half = std::min(halfX, halfY);
    distance = 1.05 * radius / std::sin(half);
    nearPlane = std::max(0.5 * (distance - radius), 1e-4 * distance);
    farPlane = 2.0 * (distance + radius);
}

// ------------------------------------------------------------------------------ rays

Ray pickRay(const OrbitCamera& cam, const glm::dvec2& pixel, const glm::ivec2& viewport) {
    double w = std::max(viewport.x, 1), h = std::max(viewport.y, 1);
    double ndcX = 2.0 * pixel.x / w - 1.0;
    double ndcY = 1.0 - 2.0 * pixel.y / h;
    double ty = std::tan(cam.fovY / 2), tx = ty * (w / h);
    glm::dvec3 d = cam.forward() + cam.right() * (ndcX * tx) + cam.up() * (ndcY * ty);
    return {cam.eye(), glm::normalize(d)};
}

// ------------------------------------------------------------------------------ PlanarView

glm::dvec2 PlanarView::toWorld(const glm::dvec2& px, const glm::ivec2& viewport) const {
    return {center.x + (px.x - 0.5 * viewport.x) / pixelsPerUnit,
            center.y - (px.y - 0.5 * viewport.y) / pixelsPerUnit};
}

glm::dvec2 PlanarView::toPixel(const glm::dvec2& w, const glm::ivec2& viewport) const {
    return {0.5 * viewport.x + (w.x - center.x) * pixelsPerUnit,
            0.5 * viewport.y - (w.y - center.y) * pixelsPerUnit};
}

glm::mat4 PlanarView::projection(const glm::ivec2& viewport) const {
    double hw = 0.5 * viewport.x / pixelsPerUnit, hh = 0.5 * viewport.y / pixelsPerUnit;
    return glm::mat4(glm::ortho(center.x - hw, center.x + hw, center.y - hh, center.y + hh, -1.0, 1.0));
}

void PlanarView::fit(glm::dvec2 lo, glm::dvec2 hi, glm::ivec2 viewport) {
    center = 0.5 * (lo + hi);
    glm::dvec2 ext = glm::max(hi - lo, glm::dvec2(1e-12));
    double ppu = std::min(std::max(viewport.x, 1) / ext.x, std::max(viewport.y, 1) / ext.y);
    pixelsPerUnit = ppu / 1.05;
}

void PlanarView::zoomAt(double factor, const glm::dvec2& px, const glm::ivec2& viewport) {
    if (!(factor > 0.0) || !std::isfinite(factor)) return;
    glm::dvec2 w = toWorld(px, viewport);
    pixelsPerUnit *= factor;
    // Keep w under px: center = w - (px - viewport/2) / ppu (y flipped).
    center.x = w.x - (px.x - 0.5 * viewport.x) / pixelsPerUnit;
    center.y = w.y + (px.y - 0.5 * viewport.y) / pixelsPerUnit;
}

void PlanarView::pan(const glm::dvec2& dPixels) {
    center.x -= dPixels.x / pixelsPerUnit;
    center.y += dPixels.y / pixelsPerUnit;
}

}  // namespace vantage
