// Uses the installed engine: the visibility of a circle seen from a point to its left (2D).
#include "engine/level_set.h"
#include "engine/visibility.h"

#include <cmath>
#include <cstdio>

int main() {
    using namespace vantage;
    const Grid<2> grid = Grid<2>::fromDomain({0.0, 0.0}, {1.0, 1.0}, {101, 101});
    Occluders<2> circle;
    circle.primitives.push_back(Ball<2>{{0.5, 0.5}, 0.1});
    const glm::dvec2 observer(0.2, 0.5);
    const Field<2> psi = computeVisibility(sampleLevelSet(grid, circle), observer);  // Algorithm 2.1
    // psi < 0: hidden. Behind the circle (on the ray through its centre) is hidden; in front of it
    // and above its shadow cone (half-angle asin(0.1 / 0.3) = 19.5 degrees) is visible; in front,
    // psi = phi (nothing occludes the segment), the distance to the circle, 0.1.
    const double behind = psi.sample({0.8, 0.5}), front = psi.sample({0.3, 0.5}), above = psi.sample({0.8, 0.9});
    std::printf("behind %s (psi %.4f), front %s (psi %.4f), above %s (psi %.4f), hidden fraction %.4f\n",
                behind < 0 ? "hidden" : "visible", behind, front < 0 ? "hidden" : "visible", front,
                above < 0 ? "hidden" : "visible", above, hiddenFraction(psi));
    return behind < 0 && std::abs(front - 0.1) < 1e-3 && above > 0 ? 0 : 1;
}
