// Cameras for the viewer, GL-free: an orbit camera around a target (3D) and a top-down planar
// view (2D). Matrices follow the OpenGL conventions (right-handed, clip z in [-1, 1]); world z is up.
#pragma once

#include "engine/ray.h"

#include <glm/glm.hpp>

namespace vantage {

struct OrbitCamera {
    glm::dvec3 target{0.0};
    double distance = 3.0;
    double yaw = 0.6;    // radians, around world z, 0 looks along -x (eye on +x side)
    double pitch = 0.5;  // radians, elevation of the eye above the target's horizontal plane
    double fovY = 0.8;   // vertical field of view, radians
    double nearPlane = 0.01;
    double farPlane = 100.0;  // (near/far set by fit)

    glm::dvec3 eye() const;
    glm::dvec3 up() const;  // camera up vector (orthogonal to the view direction); z is up in world
    glm::dvec3 forward() const;  // unit, from eye to target
    glm::dvec3 right() const;    // unit, forward x up
    glm::mat4 view() const;
    glm::mat4 projection(double aspect) const;
    glm::dmat4 viewD() const;                     // double-precision versions of the above
    glm::dmat4 projectionD(double aspect) const;
    void orbit(double dYaw, double dPitch);  // pitch clamped to (-pi/2, pi/2)
    void pan(double dxPixels, double dyPixels, int viewportHeight);  // moves target in view plane
    void zoom(double factor);  // distance *= factor, clamped > 0
    // Whole box in view for any aspect >= `aspect` (target at the centre, yaw/pitch kept; near/far
    // bracket the box).
    void fit(const glm::dvec3& boxMin, const glm::dvec3& boxMax, double aspect = 1.0);
};

// The ray from the eye through a pixel (pixel (0,0) is the top-left corner of the top-left pixel;
// pixel centres are at half-integers). Uses the aspect viewport.x / viewport.y.
Ray pickRay(const OrbitCamera& cam, const glm::dvec2& pixel, const glm::ivec2& viewport);

// 2D top-down view: world rectangle <-> pixels, zoom/pan. Pixel (0,0) is the top-left corner,
// pixel y grows downward, world y upward; `center` is the world point at the viewport centre.
struct PlanarView {
    glm::dvec2 center{0.5};
    double pixelsPerUnit = 500;

    glm::dvec2 toWorld(const glm::dvec2& px, const glm::ivec2& viewport) const;
    glm::dvec2 toPixel(const glm::dvec2& w, const glm::ivec2& viewport) const;
    // Orthographic world -> clip matrix (world z passes through unchanged in [-1, 1]).
    glm::mat4 projection(const glm::ivec2& viewport) const;
    // Centres [lo, hi] and zooms so it fills the viewport with a 5% margin.
    void fit(glm::dvec2 lo, glm::dvec2 hi, glm::ivec2 viewport);
    // Zooms by `factor` keeping the world point under pixel `px` fixed.
    void zoomAt(double factor, const glm::dvec2& px, const glm::ivec2& viewport);
    // Moves the view by a pixel drag (the world follows the cursor).
    void pan(const glm::dvec2& dPixels);
};

}  // namespace vantage
