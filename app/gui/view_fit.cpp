#include "app/gui/view_fit.h"

#include <algorithm>
#include <cmath>

namespace vantage::gui {

void fitBoxTightly(OrbitCamera& cam, const glm::dvec3& lo, const glm::dvec3& hi, double aspect) {
    cam.fit(lo, hi, aspect);
    const double radius = 0.5 * glm::length(hi - lo);
    // Projected bounds of the corners in NDC (false if a corner is behind the eye).
    auto bounds = [&](const OrbitCamera& c, glm::dvec2& mn, glm::dvec2& mx) {
        OrbitCamera t = c;
        t.nearPlane = 1e-4 * c.distance;
        glm::dmat4 vp = t.projectionD(aspect) * t.viewD();
        mn = glm::dvec2(1e30);
        mx = glm::dvec2(-1e30);
        for (int k = 0; k < 8; ++k) {
            glm::dvec3 p(k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z);
            glm::dvec4 q = vp * glm::dvec4(p, 1.0);
            if (q.w <= 1e-12) return false;
            glm::dvec2 n(q.x / q.w, q.y / q.w);
            mn = glm::min(mn, n);
            mx = glm::max(mx, n);
        }
        return true;
    };
    auto fits = [&](double d) {
        OrbitCamera c = cam;
        c.distance = d;
        glm::dvec2 mn, mx;
        return bounds(c, mn, mx) && mn.x >= -0.8 && mx.x <= 0.8 && mn.y >= -0.88 && mx.y <= 0.88;
    };
    for (int iter = 0; iter < 4; ++iter) {
        double a = radius * 1e-3, b = cam.distance;
        for (int i = 0; i < 20 && !fits(b); ++i) b *= 1.25;
        for (int i = 0; i < 40; ++i) {
            double m = 0.5 * (a + b);
            (fits(m) ? b : a) = m;
        }
        cam.distance = b;
        // Centre the projected box: shift the target in the view plane.
        glm::dvec2 mn, mx;
        if (!bounds(cam, mn, mx)) break;
        glm::dvec2 c = 0.5 * (mn + mx);
        double halfH = cam.distance * std::tan(0.5 * cam.fovY), halfW = halfH * aspect;
        cam.target += cam.right() * (c.x * halfW) + cam.up() * (c.y * halfH);
    }
    const double reach = radius + glm::length(cam.target - 0.5 * (lo + hi));
    cam.nearPlane = std::max(0.5 * (cam.distance - reach), 1e-4 * cam.distance);
    cam.farPlane = 2.0 * (cam.distance + reach);
}

}  // namespace vantage::gui
