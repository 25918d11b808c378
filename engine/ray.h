// Rays and their intersections with simple shapes (sphere, plane, axis-aligned box): the
// geometry under picking (app/render/camera.h makes the rays) and heightfield hits
// (engine/terrain_mesh.h).
#pragma once

#include <glm/glm.hpp>

#include <optional>

namespace vantage {

struct Ray {
    glm::dvec3 origin, dir;  // dir unit
};

// Smallest t >= 0 with origin + t dir on the sphere (an origin inside gives the exit point);
// nullopt on a miss.
std::optional<double> intersectSphere(const Ray&, const glm::dvec3& c, double r);
// t >= 0 where the ray meets the plane through p with normal n; nullopt when parallel or behind.
std::optional<double> intersectPlane(const Ray&, const glm::dvec3& p, const glm::dvec3& n);
// The parametric interval [t0, t1] (t0 >= 0) of the ray inside the axis-aligned box [lo, hi]
// (slab test; infinite bounds are allowed); nullopt on a miss.
std::optional<glm::dvec2> clipRayToBox(const Ray&, const glm::dvec3& lo, const glm::dvec3& hi);

}  // namespace vantage
