// Internals of meshLevelCurves (engine/contours.h), shared with the contour solver.
#pragma once

#include "engine/contours.h"

#include <cstdint>
#include <vector>

namespace vantage::detail {

// {g = 0} through the given triangles of `surface` (all of them when `triangles` is null, count
// then the triangle count), as meshLevelCurves; g: one value per vertex. The curves depend only
// on the triangles that change sign, so a caller that knows them (the contour solver finds the
// cut triangles of hbar and psi~ in one pass) passes only those.
std::vector<ContourCurve3> levelCurvesOnTriangles(const MeshBuffers& surface, const float* g,
                                                  const std::uint32_t* triangles, std::size_t count);

}  // namespace vantage::detail
