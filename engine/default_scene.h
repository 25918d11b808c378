// Scenes built into the program, so `vantage solve` (and the GUI) have something to show without
// a file. Deterministic: the same scene on every call and every machine. The same content is
// shipped as assets/scenes/default_city.json and assets/scenes/default_2d.json
// (tests/engine/test_scene_io.cpp checks they agree).
#pragma once

#include "engine/scene.h"

namespace vantage {

// 3D: a procedural city block on [0,1] x [0,1] x [0,0.5]: a ground slab, a 6 x 6 grid of lots
// separated by streets holding buildings of varying heights (some lots split in two, a few
// towers with domes), two parks with spherical tree crowns; the observer hovers just above the
// trees of one park, below most roof tops. 121 x 121 x 61 nodes (cubic cells, h = 1/120).
Scene defaultScene();

// 2D: circles and rectangles in the unit square, 257 x 257 nodes.
Scene defaultScene2D();

}  // namespace vantage
