// Deterministic procedural heightfields: the default terrain and the default city surface model
// shipped in assets/terrain/ (default_terrain.tif, default_city.tif) and opened by the viewer's
// "Default terrain" / "Default city" buttons (generated in memory, so they are always found).
//
// Both use only integer hashing and polynomial interpolation (no std random distributions, whose
// output is implementation-defined), so the same build gives bit-identical heights every run;
// tests/engine/test_default_terrain.cpp checks that the committed assets equal this output
// (and regenerates them with VANTAGE_REGENERATE_ASSETS=1).
//
// Georeferencing: no CRS (local coordinates in metres), north up, origin at the top-left corner.
#pragma once

#include "engine/io/raster_io.h"

#include <glm/glm.hpp>

namespace vantage {

// 512 x 512 cells of 20 m (10.24 km square), heights about 180 to 900 m: ridged fractal hills,
// a higher massif in the north-west, a river valley winding from west to east across the south.
inline constexpr int kDefaultTerrainSize = 512;
inline constexpr double kDefaultTerrainCell = 20.0;
Dem defaultTerrain();
// A good first observer: on a spur above the valley, seeing part of it.
glm::ivec2 defaultTerrainObserver();

// 300 x 300 cells of 1 m: ground sloping gently (about 1 %) from north-west to south-east, a
// street grid (12 m wide streets, 44 m blocks), box buildings of 6 to 45 m on the blocks (some
// blocks split in two or four), a plaza without buildings and a 70 m tower.
inline constexpr int kDefaultCitySize = 300;
Dem defaultCity();
glm::ivec2 defaultCityObserver();  // on the plaza

}  // namespace vantage
