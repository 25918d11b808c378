// The horizon and terminator layers (paper §3.1, Figs. 8-12), in both view modes: four
// SegmentsLayers, toggled one by one in the panel, coloured as in the paper:
//
//   visible horizons      cyan    {phi = 0} n {hbar = 0} n {psi >= 0}
//   visible terminators   yellow  {phi = 0} n {psi~ = 0}, on the visible part of the surface
//   hidden horizons       dim cyan, off by default
//   hidden terminators    dim yellow, off by default
//
// 3D curves lie on the surface they are traced on: they are drawn with the depth test, thick and
// with a small depth bias toward the eye, so the surface never covers them while anything in
// front of it still does. 2D points are drawn as small rings; terrain lines (raster coordinates)
// are placed in the terrain's world frame and follow its vertical exaggeration.
#pragma once

#include "app/render/scene_layers.h"
#include "engine/contours.h"
#include "engine/terrain_contours.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <vector>

namespace vantage {
struct Heightfield;
}

namespace vantage::render {

class ContourLayers {
public:
    // Registers the four layers in `stack` (drawing order: where this is called). planar: the 2D
    // view (no depth bias, rings for points).
    // width: of the visible curves in pixels (the hidden ones are thinner).
    ContourLayers(LayerStack& stack, bool planar, float width = 3.0f);

    // True when any of the four is shown (the mode asks the engine for contours only then).
    bool anyShown() const;
    std::size_t curveCount() const;  // curves (3D, terrain) or points (2D) uploaded, all four together

    void upload(const Contours3& c);
    // 2D: each point a ring of `radius` (world units).
    void upload(const Contours2& c, double radius);
    // Terrain lines (raster coordinates: x = column, y = row, cell centres at integers) in the world
    // frame of engine/terrain_mesh.h; the exaggeration is applied when drawn (setZScale).
    void upload(const std::vector<TerrainLine>& lines, const Heightfield& field);
    void setZScale(float s);
    void clear();

    SegmentsLayer* visibleHorizons = nullptr;
    SegmentsLayer* visibleTerminators = nullptr;
    SegmentsLayer* hiddenHorizons = nullptr;
    SegmentsLayer* hiddenTerminators = nullptr;

private:
    using Segments = std::vector<glm::vec3>;
    // The four layers' segment ends (visible / hidden horizons and terminators) and the count.
    void set(const Segments& vh, const Segments& vt, const Segments& hh, const Segments& ht, std::size_t count);
    std::size_t count_ = 0;
};

}  // namespace vantage::render
