#include "engine/format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vantage {

int decimalsForSpacing(double spacing) {
    if (!(spacing > 0.0) || !std::isfinite(spacing)) return -1;
    // 1e-9: a spacing that is an exact power of ten (0.01) gives its own count (4), not one more.
    const double d = std::ceil(-std::log10(spacing / 100.0) - 1e-9);
    return int(std::clamp(d, 0.0, 15.0));
}

std::string formatNumber(double v, int decimals) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    if (decimals < 0) {
        std::snprintf(buf, sizeof buf, "%.9g", v);
        return buf;
    }
    if (v != 0.0 && std::abs(v) < 0.5 * std::pow(10.0, -decimals))
        decimals = int(std::ceil(-std::log10(std::abs(v)) - 1e-12));
    std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 30), v);
    std::string s = buf;
    if (s.find('.') != std::string::npos) {
        while (s.back() == '0') s.pop_back();
        if (s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
}

std::string formatPoint(const glm::dvec3& p, int dim, int decimals) {
    std::string s = "(";
    for (int a = 0; a < dim; ++a) s += (a ? ", " : "") + formatNumber(p[a], decimals);
    return s + ")";
}

}  // namespace vantage
