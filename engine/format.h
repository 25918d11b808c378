// Numbers and points in messages a person reads, at the precision the data warrants: a point on a
// grid of spacing h is given to about a hundredth of h (h = 0.0104 -> 4 decimals), not to the
// 9 significant digits of a double.
#pragma once

#include <glm/glm.hpp>

#include <string>

namespace vantage {

// Decimals that resolve a hundredth of `spacing`: ceil(-log10(spacing / 100)), clamped to
// 0 .. 15 (spacing 0.0104 -> 4, 1 -> 2, 30 -> 1, 1000 -> 0). A spacing that is not finite and
// positive gives -1 (formatNumber's "no fixed precision").
int decimalsForSpacing(double spacing);

// `decimals` >= 0: fixed-point with that many decimals, trailing zeros (and a bare '.') dropped,
// "-0" written "0" (0.608733501 with 4 -> "0.6087", 0.5 -> "0.5"); a non-zero value that would
// round to 0 gets the decimals of its first significant digit (-0.00003 with 4 -> "-0.00003", so
// that "phi = ... < 0" never reads 0). decimals < 0: up to 9
// significant digits ("%.9g"). Non-finite values as "nan", "inf", "-inf".
std::string formatNumber(double v, int decimals = -1);

// "(x, y[, z])": the first `dim` components, each formatNumber(., decimals).
std::string formatPoint(const glm::dvec3& p, int dim, int decimals = -1);

}  // namespace vantage
