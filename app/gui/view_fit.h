// Framing a box in the orbit camera, shared by the scene and terrain modes' home and fit views.
#pragma once

#include "app/render/camera.h"

#include <glm/glm.hpp>

namespace vantage::gui {

// Like OrbitCamera::fit (same direction), but framing the box's projected corners rather than its
// bounding sphere: the target moves so the projected box is centred, and the distance is the one
// at which the corners just fill |x| <= 0.8 (room for the colour bar), |y| <= 0.88.
void fitBoxTightly(OrbitCamera& cam, const glm::dvec3& lo, const glm::dvec3& hi, double aspect);

}  // namespace vantage::gui
