#include "engine/level_set.h"

#include "engine/parallel.h"
#include "engine/redistance.h"

#include <cmath>
#include <limits>
#include <thread>
#include <vector>
#include <algorithm>
#include <stdexcept>
#include <utility>

namespace vantage {

namespace {

// Distance from point c to the segment [a, b].
template <int D>
double pointSegmentDistance(const typename Grid<D>::Vec& c, const typename Grid<D>::Vec& a,
                            const typename Grid<D>::Vec& b) {
    auto ab = b - a;
    double L2 = glm::dot(ab, ab);
    double t = L2 > 0.0 ? std::clamp(glm::dot(c - a, ab) / L2, 0.0, 1.0) : 0.0;
    return glm::length(a + t * ab - c);
}

// Minimum of a convex function f on [0, 1] by golden-section search.
template <class F>
double convexMin01(F&& f) {
    const double invPhi = 0.5 * (std::sqrt(5.0) - 1.0);
    double lo = 0.0, hi = 1.0;
    double x1 = hi - invPhi * (hi - lo), x2 = lo + invPhi * (hi - lo);
    double f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < 80 && hi - lo > 1e-13; ++it) {
        if (f1 <= f2) {
            hi = x2; x2 = x1; f2 = f1;
            x1 = hi - invPhi * (hi - lo); f1 = f(x1);
        } else {
            lo = x1; x1 = x2; f1 = f2;
            x2 = lo + invPhi * (hi - lo); f2 = f(x2);
        }
    }
    return std::min({f1, f2, f(0.0), f(1.0)});
}

// Bilinear surface of a heightfield at (x, y): height and gradient (clamped outside the
// rectangle of cell centres: constant extension, zero gradient across the clamped axis; on its
// border the gradient of the border cell).
struct SurfaceSample {
    double h;       // -infinity: no terrain (a nodata corner with nonzero weight)
    double dx, dy;  // gradient (0 where clamped or undefined)
};

SurfaceSample surfaceAt(const HeightfieldOccluder& hf, double x, double y) {
    const Heightfield& f = *hf.field;
    constexpr double inf = std::numeric_limits<double>::infinity();
    double u = (x - hf.origin.x) / f.cellX, v = (y - hf.origin.y) / f.cellY;  // v: rows from the south
    const bool clampU = !(u >= 0.0 && u <= f.nx - 1), clampV = !(v >= 0.0 && v <= f.ny - 1);
    u = std::clamp(u, 0.0, double(f.nx - 1));
    v = std::clamp(v, 0.0, double(f.ny - 1));
    int i0 = std::min(int(std::floor(u)), f.nx - 2), j0 = std::min(int(std::floor(v)), f.ny - 2);
    double s = u - i0, t = v - j0;
    // A corner whose weight is below this counts as absent: a point on a grid line joining two
    // valid centres (computed with rounding) must not pick up a nodata neighbour.
    constexpr double kTiny = 1e-12;
    if (s < kTiny) s = 0.0;
    if (s > 1.0 - kTiny) s = 1.0;
    if (t < kTiny) t = 0.0;
    if (t > 1.0 - kTiny) t = 1.0;
    const int rowS = f.ny - 1 - j0, rowN = rowS - 1;  // south and north rows of the cell of centres
    const double h00 = f.z[f.index(i0, rowS)], h10 = f.z[f.index(i0 + 1, rowS)];
    const double h01 = f.z[f.index(i0, rowN)], h11 = f.z[f.index(i0 + 1, rowN)];
    const double w00 = (1 - s) * (1 - t), w10 = s * (1 - t), w01 = (1 - s) * t, w11 = s * t;
    double h = 0.0;
    for (auto [w, z] : {std::pair{w00, h00}, {w10, h10}, {w01, h01}, {w11, h11}}) {
        if (w == 0.0) continue;
        if (std::isnan(z)) return {-inf, 0.0, 0.0};
        h += w * z;
    }
    double dx = clampU ? 0.0 : ((1 - t) * (h10 - h00) + t * (h11 - h01)) / f.cellX;
    double dy = clampV ? 0.0 : ((1 - s) * (h01 - h00) + s * (h11 - h10)) / f.cellY;
    if (!std::isfinite(dx)) dx = 0.0;  // on an edge next to nodata: slope along the edge only
    if (!std::isfinite(dy)) dy = 0.0;
    return {hf.origin.z + h, dx, dy};
}

}  // namespace

// ---- heightfields ------------------------------------------------------------------------------

glm::dvec3 HeightfieldOccluder::cellCentre(int col, int row) const {
    const Heightfield& f = *field;
    return {origin.x + col * f.cellX, origin.y + (f.ny - 1 - row) * f.cellY,
            origin.z + double(f.z[f.index(col, row)])};
}

glm::dvec3 HeightfieldOccluder::boundsMin() const {
    double lo = std::numeric_limits<double>::infinity();
    for (float z : field->z)
        if (z == z) lo = std::min(lo, double(z));
    return {origin.x, origin.y, origin.z + lo};
}

glm::dvec3 HeightfieldOccluder::boundsMax() const {
    double hi = -std::numeric_limits<double>::infinity();
    for (float z : field->z)
        if (z == z) hi = std::max(hi, double(z));
    return {origin.x + (field->nx - 1) * field->cellX, origin.y + (field->ny - 1) * field->cellY,
            origin.z + hi};
}

double HeightfieldOccluder::height(double x, double y) const { return surfaceAt(*this, x, y).h; }

double HeightfieldOccluder::phi(const glm::dvec3& p) const {
    SurfaceSample s = surfaceAt(*this, p.x, p.y);
    if (!std::isfinite(s.h)) return std::numeric_limits<double>::infinity();
    return (p.z - s.h) / std::sqrt(1.0 + s.dx * s.dx + s.dy * s.dy);
}

double HeightfieldOccluder::minGapOnSegment(const glm::dvec3& a, const glm::dvec3& b) const {
    const Heightfield& f = *field;
    const glm::dvec3 ab = b - a;
    auto gap = [&](double t) {
        glm::dvec3 p = a + t * ab;
        return p.z - surfaceAt(*this, p.x, p.y).h;  // +inf where there is no terrain
    };
    // Parameters of the crossings with the lines of cell centres x = x_c, y = y_r.
    std::vector<double> ts{0.0, 1.0};
    auto addCrossings = [&](double a0, double d, double o, double h, int n) {
        if (d == 0.0) return;
        double lo = std::min(a0, a0 + d), hi = std::max(a0, a0 + d);
        int k0 = std::max(0, int(std::ceil((lo - o) / h))), k1 = std::min(n - 1, int(std::floor((hi - o) / h)));
        for (int k = k0; k <= k1; ++k) {
            double t = (o + k * h - a0) / d;
            if (t > 0.0 && t < 1.0) ts.push_back(t);
        }
    };
    addCrossings(a.x, ab.x, origin.x, f.cellX, f.nx);
    addCrossings(a.y, ab.y, origin.y, f.cellY, f.ny);
    std::sort(ts.begin(), ts.end());
    double m = std::numeric_limits<double>::infinity();
    double g0 = gap(ts[0]);
    m = std::min(m, g0);
    for (std::size_t k = 1; k < ts.size(); ++k) {
        const double t0 = ts[k - 1], t1 = ts[k];
        const double g1 = gap(t1);
        m = std::min(m, g1);
        if (t1 > t0) {
            // Inside one cell of centres the gap is a quadratic g0 + B s + A s^2 in s in [0, 1]:
            // fit it through s = 0, 1/2, 1 and take its vertex when it is an interior minimum.
            const double gm = gap(0.5 * (t0 + t1));
            if (std::isfinite(g0) && std::isfinite(g1) && std::isfinite(gm)) {
                const double A = 2.0 * (g0 + g1 - 2.0 * gm), B = g1 - g0 - A;
                if (A > 0.0) {
                    const double sv = -B / (2.0 * A);
                    if (sv > 0.0 && sv < 1.0) m = std::min(m, gap(t0 + sv * (t1 - t0)));
                }
            }
        }
        g0 = g1;
    }
    return m;
}

// ---- occluder sets -----------------------------------------------------------------------------

namespace {

template <int D>
double primitivesPhi(const Occluders<D>& occ, const typename Grid<D>::Vec& p) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto& prim : occ.primitives) d = std::min(d, signedDistance<D>(prim, p));
    return d;
}

}  // namespace

template <int D>
double Occluders<D>::phi(const typename Grid<D>::Vec& p) const {
    double d = primitivesPhi(*this, p);
    if constexpr (D == 3) {
        for (const auto& hf : heightfields) d = std::min(d, hf.phi(p));
        for (const auto& mesh : meshes) d = std::min(d, mesh.phi(p));
    }
    return d;
}

template <int D>
double primitiveMinOnSegment(const Primitive<D>& prim, const typename Grid<D>::Vec& a,
                             const typename Grid<D>::Vec& b) {
    if (const auto* ball = std::get_if<Ball<D>>(&prim))
        return pointSegmentDistance<D>(ball->center, a, b) - ball->radius;
    return convexMin01([&](double t) { return signedDistance<D>(prim, a + t * (b - a)); });
}

template <int D>
double Occluders<D>::minOnSegment(const typename Grid<D>::Vec& a,
                                  const typename Grid<D>::Vec& b) const {
    double m = std::numeric_limits<double>::infinity();
    for (const auto& prim : primitives) m = std::min(m, primitiveMinOnSegment<D>(prim, a, b));
    if constexpr (D == 3) {
        for (const auto& hf : heightfields) m = std::min(m, hf.minGapOnSegment(a, b));
        for (const auto& mesh : meshes) m = std::min(m, mesh.minOnSegment(a, b));
    }
    return m;
}

namespace {

// The heightfield's part of phi on a 3D grid: the slope-normalised vertical gap, column by column
// (H and grad H once per column), then redistanced (fast sweeping) into a signed distance.
Field<3> heightfieldLevelSet(const Grid<3>& grid, const HeightfieldOccluder& hf) {
    Field<3> f(grid);
    const int nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
    const std::size_t layer = std::size_t(nx) * std::size_t(ny);
    const int T = int(std::min<std::size_t>(std::size_t(parallel::resolveThreads(0)),
                                            std::max<std::size_t>(1, layer * nz / 65536)));
    parallel::runThreads(T, [&](int t) {
        for (std::size_t col = layer * t / T; col < layer * (t + 1) / T; ++col) {
            const int i = int(col % nx), j = int(col / nx);
            const glm::dvec3 p = grid.node({i, j, 0});
            const SurfaceSample s = surfaceAt(hf, p.x, p.y);
            const double inv = 1.0 / std::sqrt(1.0 + s.dx * s.dx + s.dy * s.dy);
            for (int k = 0; k < nz; ++k) {
                const double z = grid.origin.z + k * grid.spacing.z;
                f[col + layer * std::size_t(k)] =
                    std::isfinite(s.h) ? float((z - s.h) * inv) : std::numeric_limits<float>::infinity();
            }
        }
    });
    // A surface between two nodes of a column is kept exactly in sign by redistancing (its zero
    // set on the nodes is preserved); the distances are first order accurate near the surface.
    redistanceInPlace(f);
    return f;
}

}  // namespace

template <int D>
Field<D> sampleLevelSet(const Grid<D>& grid, const Occluders<D>& occ) {
    if constexpr (D == 2)
        if (!occ.heightfields.empty())
            throw std::invalid_argument("sampleLevelSet: heightfield occluders exist in 3D only");
    if constexpr (D == 2)
        if (!occ.meshes.empty()) throw std::invalid_argument("sampleLevelSet: mesh occluders are 3D");
    Field<D> phi(grid);
    const std::size_t N = grid.count();
    const int T = int(std::min<std::size_t>(std::size_t(parallel::resolveThreads(0)),
                                            std::max<std::size_t>(1, N / 4096)));
    parallel::runThreads(T, [&](int t) {
        for (std::size_t idx = N * t / T; idx < N * (t + 1) / T; ++idx) {
            double v = primitivesPhi(occ, grid.node(grid.coord(idx)));
            // An empty scene is "everything visible": a large finite value keeps arithmetic finite.
            phi[idx] = std::isfinite(v) ? float(v) : 1e30f;
        }
    });
    if constexpr (D == 3) {
        for (const auto& hf : occ.heightfields) {
            Field<3> h = heightfieldLevelSet(grid, hf);
            for (std::size_t idx = 0; idx < N; ++idx) phi[idx] = std::min(phi[idx], h[idx]);
        }
        for (const auto& mesh : occ.meshes) {
            Field<3> m = meshLevelSet(grid, mesh);
            for (std::size_t idx = 0; idx < N; ++idx) phi[idx] = std::min(phi[idx], m[idx]);
        }
    }
    if (occ.grouping.enabled()) phi = groupByScale(phi, occ.grouping);
    return phi;
}

template double primitiveMinOnSegment<2>(const Primitive<2>&, const Grid<2>::Vec&, const Grid<2>::Vec&);
template double primitiveMinOnSegment<3>(const Primitive<3>&, const Grid<3>::Vec&, const Grid<3>::Vec&);
template struct Occluders<2>;
template struct Occluders<3>;
template Field<2> sampleLevelSet(const Grid<2>&, const Occluders<2>&);
template Field<3> sampleLevelSet(const Grid<3>&, const Occluders<3>&);

}  // namespace vantage
