// The occluder table of the scene parser (one entry per "type" of engine/io/scene.h: sphere,
// circle, box, heightfield, mesh) and the default grid of a scene with heightfields. A new kind of
// occluder adds a parse function and a row in kOccluderTypes (scene_occluders.cpp). Internal to
// engine/io.
#pragma once

#include "engine/io/scene_json.h"
#include "engine/scene.h"

#include <string>

namespace vantage::scene_json {

// Parses occluder object `j` (at JSON path `path`) into the scene's occluders of its dimension.
void parseOccluder(const Context& ctx, const json& j, const std::string& path, Scene& scene);

// Default domain and resolution of a scene with heightfields (see engine/io/scene.h).
void defaultHeightfieldGrid(const Context& ctx, Scene& scene, bool domainGiven, bool resolutionGiven);

// max > min on every axis of the scene's dimension, else an error at `path`.
void checkMinMax(const Context& ctx, const std::string& path, const glm::dvec3& lo, const glm::dvec3& hi);

}  // namespace vantage::scene_json
