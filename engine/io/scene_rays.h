// The scene key "rays" (engine/io/scene.h): the ray field of the visibility (engine/bending_rays.h).
//   "rays": {"type": "straight"}                                           the default
//   "rays": {"type": "arc", "curvature": K, "toward": [0, 0, -1]}          K >= 0; toward optional
//                                                                          (default down: -y / -z)
//   "rays": {"type": "index", "gradient": [gx, gy, gz], "n0": 1}           n(x) = n0 + g . x; n0
//                                                                          optional (default 1), > 0
// Unknown keys (for the given type) are errors naming the key. Internal to engine/io.
#pragma once

#include "engine/io/scene_json.h"
#include "engine/scene.h"

#include <string>

namespace vantage::scene_json {

// Parses `j` (at JSON path `path`, "rays") into scene.rays.
void parseRays(const Context& ctx, const json& j, const std::string& path, Scene& scene);

// The "rays" member as written by sceneToJson: `  "rays": {...},\n`, or "" for straight rays.
std::string raysJsonLine(const RayField& f, int dimension);

}  // namespace vantage::scene_json
