// meshLevelCurves (engine/contours.h): {g = 0} on a triangle mesh as ordered polylines.
#include "engine/contours.h"
#include "engine/mesh_curves.h"

#include "engine/error.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>

namespace vantage {

namespace detail {

double pointSegmentDistance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * ab));
}

NearCurves::NearCurves(const std::vector<ContourCurve3>& curves, double radius) : radius_(radius), curves_(&curves) {
    if (!(radius > 0.0)) return;
    for (std::uint32_t c = 0; c < curves.size(); ++c)
        for (std::uint32_t k = 0; k + 1 < curves[c].points.size(); ++k) {
            const glm::dvec3 &a = curves[c].points[k], &b = curves[c].points[k + 1];
            const glm::ivec3 lo = cell(glm::min(a, b)), hi = cell(glm::max(a, b));
            for (int z = lo.z; z <= hi.z; ++z)
                for (int y = lo.y; y <= hi.y; ++y)
                    for (int x = lo.x; x <= hi.x; ++x) cells_[key({x, y, z})].push_back({c, k});
        }
}

double NearCurves::distance(const glm::dvec3& p) const {
    double best = std::numeric_limits<double>::infinity();
    if (cells_.empty()) return best;
    const glm::ivec3 c = cell(p);
    for (int z = c.z - 1; z <= c.z + 1; ++z)
        for (int y = c.y - 1; y <= c.y + 1; ++y)
            for (int x = c.x - 1; x <= c.x + 1; ++x) {
                auto it = cells_.find(key({x, y, z}));
                if (it == cells_.end()) continue;
                for (const auto& [cu, k] : it->second) {
                    const auto& pts = (*curves_)[cu].points;
                    best = std::min(best, pointSegmentDistance(p, pts[k], pts[k + 1]));
                }
            }
    return best <= radius_ ? best : std::numeric_limits<double>::infinity();
}

std::vector<ContourCurve3> levelCurvesOnTriangles(const MeshBuffers& surface, const float* g,
                                                  const std::uint32_t* triangles, std::size_t count) {
    const std::size_t nv = surface.vertexCount();
    // Crossings, one per cut mesh edge (key: the vertex pair, smaller index first).
    std::unordered_map<std::uint64_t, std::int32_t> crossingOf;
    crossingOf.reserve(2 * count + 16);
    std::vector<glm::dvec3> points;
    std::vector<std::array<std::int32_t, 2>> links;  // up to two neighbours per crossing
    const float* P = surface.positions.data();
    auto positive = [&](std::uint32_t v) { return g[v] >= 0.0f; };  // NaN: negative
    auto crossing = [&](std::uint32_t a, std::uint32_t b) -> std::int32_t {
        if (a > b) std::swap(a, b);
        const std::uint64_t key = std::uint64_t(a) << 32 | b;
        auto [it, fresh] = crossingOf.try_emplace(key, std::int32_t(points.size()));
        if (!fresh) return it->second;
        const double ga = g[a], gb = g[b];
        double t = ga / (ga - gb);
        // 1e-3 of the edge from its ends, as marching cubes keeps its vertices off the nodes.
        if (!(t >= 1e-3)) t = 1e-3;
        if (t > 1.0 - 1e-3) t = 1.0 - 1e-3;
        const glm::dvec3 pa(P[3 * a], P[3 * a + 1], P[3 * a + 2]), pb(P[3 * b], P[3 * b + 1], P[3 * b + 2]);
        points.push_back(pa + t * (pb - pa));
        links.push_back({-1, -1});
        return it->second;
    };
    auto addLink = [&](std::int32_t u, std::int32_t w) {
        auto& lu = links[std::size_t(u)];
        auto& lw = links[std::size_t(w)];
        if (lu[0] == w || lu[1] == w) return;  // already joined (a doubled triangle)
        if (lu[1] >= 0 || lw[1] >= 0) return;  // non-manifold: keep the first two links
        (lu[0] < 0 ? lu[0] : lu[1]) = w;
        (lw[0] < 0 ? lw[0] : lw[1]) = u;
    };
    for (std::size_t k = 0; k < count; ++k) {
        const std::size_t t = triangles ? triangles[k] : k;
        const std::uint32_t v[3] = {surface.indices[3 * t], surface.indices[3 * t + 1], surface.indices[3 * t + 2]};
        if (v[0] >= nv || v[1] >= nv || v[2] >= nv) continue;
        const bool s[3] = {positive(v[0]), positive(v[1]), positive(v[2])};
        if (s[0] == s[1] && s[1] == s[2]) continue;
        // Exactly two of the three edges change sign.
        std::int32_t c[2];
        int m = 0;
        for (int e = 0; e < 3; ++e)
            if (s[e] != s[(e + 1) % 3]) c[m++] = crossing(v[e], v[(e + 1) % 3]);
        addLink(c[0], c[1]);
    }

    // Chains: open ones from their ends (one link), then the closed loops.
    std::vector<ContourCurve3> out;
    std::vector<std::uint8_t> used(points.size(), 0);
    auto walk = [&](std::int32_t start) {
        ContourCurve3 curve;
        std::int32_t prev = -1, cur = start;
        while (cur >= 0 && !used[std::size_t(cur)]) {
            used[std::size_t(cur)] = 1;
            curve.points.push_back(points[std::size_t(cur)]);
            const auto& l = links[std::size_t(cur)];
            const std::int32_t next = l[0] != prev ? l[0] : l[1];
            prev = cur;
            cur = next;
        }
        if (cur == start && curve.points.size() >= 3) {
            curve.points.push_back(points[std::size_t(start)]);
            curve.closed = true;
        }
        if (curve.points.size() >= 2) out.push_back(std::move(curve));
    };
    for (std::size_t k = 0; k < points.size(); ++k)
        if (!used[k] && links[k][1] < 0) walk(std::int32_t(k));
    for (std::size_t k = 0; k < points.size(); ++k)
        if (!used[k]) walk(std::int32_t(k));
    return out;
}

}  // namespace detail

std::vector<ContourCurve3> meshLevelCurves(const MeshBuffers& surface, const std::vector<float>& g) {
    const std::size_t nv = surface.vertexCount();
    if (g.size() != nv)
        throw InputError("mesh level curves: " + std::to_string(g.size()) + " values for a mesh of " +
                             std::to_string(nv) + " vertices",
                         "g");
    return detail::levelCurvesOnTriangles(surface, g.data(), nullptr, surface.triangleCount());
}

}  // namespace vantage
