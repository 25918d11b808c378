// Grouping by scale (paper §2.5, Fig. 7): close small objects merge into ensembles (trees, crowds,
// clouds) and isolated small objects vanish, by mathematical morphology on the level set:
//
//   1. dilate by S:    u1 = d(phi) - S(x)           objects less than 2 S apart merge
//   2. erode by S:     u2 = d(u1) + S(x)            the closing: the occluders, the gaps filled
//   3. shrink by V:    a component of {u2 < 0} with no node deeper than V (d(u2) < -V(x)) vanishes;
//                      the others stay whole
//
// d(.) the signed distance to the zero set (engine/redistance.h, fast sweeping), so each offset is
// exact. Step 3 is §2.5's "shrink the interfaces (erosion by more than S) such that remaining
// small objects disappear", used as a test rather than as the result: the erosion by S + V
// decides which components survive, and those keep their closed shape (an opening by
// reconstruction). So a group keeps its extent (its shadow covers its members' shadows and the
// gaps between them), and an isolated object thinner than 2 V vanishes (V = S by default: an
// isolated ball of radius < S). We chose erosion over §2.5's other suggestion, curvature motion,
// because it is exact and needs no time step: mean curvature flow shrinks small objects faster
// than large ones only in proportion to their curvature, and rounds the groups as it goes.
//
// Scale growing with the distance from the observer (far small things ignored, as in human
// vision): S(x) = S (1 + perDistance |x - origin|), likewise V(x); origin is the observer when the
// scene was loaded (a moving observer does not regroup).
//
// The result is the signed distance to the grouped occluders (to first order, as redistance gives
// it). It is applied to the sampled phi only (sampleLevelSet, when Occluders::grouping is on); the
// occluders' continuous phi (the exact method, the emergence estimate) is the ungrouped one.
#pragma once

#include "engine/grid.h"

#include <glm/glm.hpp>

#include <cstddef>

namespace vantage {

struct GroupingOptions {
    double scale = 0.0;        // S (length units); 0: no grouping
    double vanish = -1.0;      // V (length units): closed components thinner than 2 V vanish; < 0: V = S
    double perDistance = 0.0;  // S and V grow by this factor per unit of distance from `origin`
    glm::dvec3 origin{0.0};    // the observer at load time (z unused in 2D)

    bool enabled() const { return scale > 0.0; }
    double vanishScale() const { return vanish < 0.0 ? scale : vanish; }
};

// InputError naming the field ("group_scale", "group_vanish", "group_per_distance") for a scale
// that is negative or not finite.
void checkOptions(const GroupingOptions& options);

// phi grouped by scale (above). Throws InputError for bad options; a phi without occluders (all
// positive) comes back unchanged.
template <int D>
Field<D> groupByScale(const Field<D>& phi, const GroupingOptions& options);

// The number of connected components of {f < level} (nodes joined across the grid's faces: 4
// neighbours in 2D, 6 in 3D).
template <int D>
std::size_t countComponents(const Field<D>& f, float level = 0.0f);

}  // namespace vantage
