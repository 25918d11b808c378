#include "engine/ray.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vantage {

std::optional<double> intersectSphere(const Ray& ray, const glm::dvec3& c, double r) {
    glm::dvec3 oc = ray.origin - c;
    double b = glm::dot(ray.dir, oc);
    double cc = glm::dot(oc, oc) - r * r;
    double disc = b * b - cc;
    if (disc < 0.0) return std::nullopt;
    double s = std::sqrt(disc);
    double t0 = -b - s, t1 = -b + s;
    if (t0 >= 0.0) return t0;
    if (t1 >= 0.0) return t1;
    return std::nullopt;
}

std::optional<double> intersectPlane(const Ray& ray, const glm::dvec3& p, const glm::dvec3& n) {
    double denom = glm::dot(n, ray.dir);
    if (std::abs(denom) < 1e-15 * glm::length(n)) return std::nullopt;
    double t = glm::dot(n, p - ray.origin) / denom;
    if (!(t >= 0.0)) return std::nullopt;
    return t;
}

std::optional<glm::dvec2> clipRayToBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi) {
    double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        if (std::abs(ray.dir[a]) < 1e-15) {
            if (ray.origin[a] < lo[a] || ray.origin[a] > hi[a]) return std::nullopt;
            continue;
        }
        double ta = (lo[a] - ray.origin[a]) / ray.dir[a], tb = (hi[a] - ray.origin[a]) / ray.dir[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) return std::nullopt;
    }
    return glm::dvec2(t0, t1);
}

}  // namespace vantage
