// Internals of meshLevelCurves (engine/contours.h), shared with the contour solver and the tracker
// (engine/tracking.h): curves through triangles, distances to curves.
#pragma once

#include "engine/contours.h"

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

namespace vantage::detail {

// {g = 0} through the given triangles of `surface` (all of them when `triangles` is null, count
// then the triangle count), as meshLevelCurves; g: one value per vertex. The curves depend only
// on the triangles that change sign, so a caller that knows them (the contour solver finds the
// cut triangles of hbar and psi~ in one pass) passes only those.
std::vector<ContourCurve3> levelCurvesOnTriangles(const MeshBuffers& surface, const float* g,
                                                  const std::uint32_t* triangles, std::size_t count);

double pointSegmentDistance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b);

// Distances to a set of polylines within a radius: segments hashed into cubes of that size. The
// curves must outlive the index.
class NearCurves {
public:
    NearCurves(const std::vector<ContourCurve3>& curves, double radius);
    // True when p is within the radius of a segment.
    bool near(const glm::dvec3& p) const { return distance(p) <= radius_; }
    // The distance from p to the nearest segment when it is within the radius, else +infinity.
    double distance(const glm::dvec3& p) const;

private:
    glm::ivec3 cell(const glm::dvec3& p) const { return glm::ivec3(glm::floor(p / radius_)); }
    static std::uint64_t key(const glm::ivec3& c) {
        auto u = [](int v) { return std::uint64_t(std::uint32_t(v + (1 << 20)) & 0x1fffffu); };
        return u(c.x) | u(c.y) << 21 | u(c.z) << 42;
    }
    double radius_;
    const std::vector<ContourCurve3>* curves_;
    std::unordered_map<std::uint64_t, std::vector<std::pair<std::uint32_t, std::uint32_t>>> cells_;
};

}  // namespace vantage::detail
