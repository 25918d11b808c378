#include "engine/dynamics.h"

#include "engine/error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace vantage {

namespace {

template <int D>
void checkGrid(const Field<D>& phi, const char* what) {
    for (int a = 0; a < D; ++a)
        if (phi.grid.n[a] < 3)
            throw InputError(std::string(what) + ": the grid needs at least 3 nodes per axis, got " +
                                 std::to_string(phi.grid.n[a]) + " on axis " + std::to_string(a),
                             "phi");
    if (phi.values.size() != phi.grid.count()) throw InputError(std::string(what) + ": phi does not fit its grid", "phi");
}

// The node c moved inside by one where it sits on a face (the stencils below need both
// neighbours): the stencil of the next interior node, first order at the faces.
template <int D>
typename Grid<D>::IVec interior(const Grid<D>& g, typename Grid<D>::IVec c) {
    for (int a = 0; a < D; ++a) c[a] = std::clamp(c[a], 1, g.n[a] - 2);
    return c;
}

template <int D>
double at(const Field<D>& f, typename Grid<D>::IVec c, int a, int da, int b = 0, int db = 0) {
    c[a] += da;
    if (db != 0) c[b] += db;
    return double(f.at(c));
}

// Central differences at a node: gradient, and D^2 phi (second differences on the diagonal, the
// 4-point stencil off it).
template <int D>
typename Grid<D>::Vec nodeGradient(const Field<D>& f, typename Grid<D>::IVec c) {
    c = interior(f.grid, c);
    typename Grid<D>::Vec g;
    for (int a = 0; a < D; ++a) g[a] = (at(f, c, a, 1) - at(f, c, a, -1)) / (2.0 * f.grid.spacing[a]);
    return g;
}

template <int D>
glm::mat<D, D, double> nodeHessian(const Field<D>& f, typename Grid<D>::IVec c) {
    c = interior(f.grid, c);
    glm::mat<D, D, double> H(0.0);
    const double f0 = double(f.at(c));
    for (int a = 0; a < D; ++a) {
        const double ha = f.grid.spacing[a];
        H[a][a] = (at(f, c, a, 1) - 2.0 * f0 + at(f, c, a, -1)) / (ha * ha);
        for (int b = a + 1; b < D; ++b) {
            const double v = (at(f, c, a, 1, b, 1) - at(f, c, a, 1, b, -1) - at(f, c, a, -1, b, 1) + at(f, c, a, -1, b, -1)) /
                             (4.0 * ha * f.grid.spacing[b]);
            H[a][b] = H[b][a] = v;
        }
    }
    return H;
}

// Multilinear interpolation of a per-node quantity q(node) to x (the cell's 2^D corners).
template <int D, class T, class Q>
T interpolate(const Grid<D>& g, const typename Grid<D>::Vec& x, Q&& q) {
    const typename Grid<D>::Vec s = g.toIndex(x);
    typename Grid<D>::IVec base;
    double t[D];
    for (int a = 0; a < D; ++a) {
        const double qa = std::clamp(std::isnan(s[a]) ? 0.0 : s[a], 0.0, double(g.n[a] - 1));
        base[a] = std::min(int(std::floor(qa)), g.n[a] - 2);
        t[a] = qa - base[a];
    }
    T acc(0.0);
    for (int corner = 0; corner < (1 << D); ++corner) {
        typename Grid<D>::IVec c = base;
        double w = 1.0;
        for (int a = 0; a < D; ++a) {
            const int bit = (corner >> a) & 1;
            c[a] += bit;
            w *= bit ? t[a] : 1.0 - t[a];
        }
        if (w != 0.0) acc += w * q(c);
    }
    return acc;
}

}  // namespace

template <int D>
typename Grid<D>::Vec gradientAt(const Field<D>& phi, const typename Grid<D>::Vec& x) {
    checkGrid(phi, "gradient");
    return interpolate<D, typename Grid<D>::Vec>(phi.grid, x,
                                                 [&](const typename Grid<D>::IVec& c) { return nodeGradient(phi, c); });
}

template <int D>
glm::mat<D, D, double> hessianAt(const Field<D>& phi, const typename Grid<D>::Vec& x) {
    checkGrid(phi, "hessian");
    return interpolate<D, glm::mat<D, D, double>>(phi.grid, x,
                                                  [&](const typename Grid<D>::IVec& c) { return nodeHessian(phi, c); });
}

template <int D>
HorizonVelocity<D> horizonVelocity(const Field<D>& phi, const typename Grid<D>::Vec& x,
                                   const typename Grid<D>::Vec& xo, const typename Grid<D>::Vec& xoDot,
                                   double kappaMin) {
    using Vec = typename Grid<D>::Vec;
    using Mat = glm::mat<D, D, double>;
    if (!(kappaMin >= 0.0) || !std::isfinite(kappaMin))
        throw InputError("horizon velocity: kappaMin must be finite and >= 0", "kappaMin");
    const Vec g = gradientAt(phi, x);
    const Mat H = hessianAt(phi, x);
    HorizonVelocity<D> out;
    const double gl = glm::length(g);
    const Vec s = x - xo;
    const double sl = glm::length(s);
    if (!(gl > 0.0) || !(sl > 0.0)) {
        out.singular = true;  // no normal, or the observer on the surface: no horizon to move
        return out;
    }
    const Vec n = g / gl;
    const Mat P = Mat(1.0) - glm::outerProduct(n, n);
    // w = P D^2 phi P (x - x_o): |grad phi| II (x - x_o)  (eq. 3.4, App. A.4)
    const Vec w = P * (H * (P * s));
    const double wl = glm::length(w);
    const double kappaRay = wl / (gl * sl);  // |II r|, r = s / |s|
    out.normalCurvature = glm::dot(w, s) / (gl * sl * sl);  // r . II r
    if (!(kappaRay > kappaMin) || !std::isfinite(kappaRay)) {
        out.singular = true;
        return out;
    }
    out.velocity = w * (glm::dot(xoDot, g) / (wl * wl));  // x' = w (x_o' . grad phi) / |w|^2
    return out;
}

template glm::dvec2 gradientAt<2>(const Field<2>&, const glm::dvec2&);
template glm::dvec3 gradientAt<3>(const Field<3>&, const glm::dvec3&);
template glm::dmat2 hessianAt<2>(const Field<2>&, const glm::dvec2&);
template glm::dmat3 hessianAt<3>(const Field<3>&, const glm::dvec3&);
template HorizonVelocity<2> horizonVelocity<2>(const Field<2>&, const glm::dvec2&, const glm::dvec2&, const glm::dvec2&,
                                               double);
template HorizonVelocity<3> horizonVelocity<3>(const Field<3>&, const glm::dvec3&, const glm::dvec3&, const glm::dvec3&,
                                               double);

}  // namespace vantage
