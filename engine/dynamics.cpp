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
typename Grid<D>::Vec gradientAtNode(const Field<D>& phi, const typename Grid<D>::IVec& c) {
    return nodeGradient(phi, c);
}

template <int D>
glm::mat<D, D, double> hessianAtNode(const Field<D>& phi, const typename Grid<D>::IVec& c) {
    return nodeHessian(phi, c);
}

template <int D>
glm::mat<D, D, double> projectedHessian(const typename Grid<D>::Vec& grad, const glm::mat<D, D, double>& hessian) {
    using Mat = glm::mat<D, D, double>;
    const double gl = glm::length(grad);
    if (!(gl > 0.0)) return Mat(0.0);
    const typename Grid<D>::Vec n = grad / gl;
    const Mat P = Mat(1.0) - glm::outerProduct(n, n);
    return P * hessian * P;
}

template <int D>
HorizonVelocity<D> horizonLaw(const typename Grid<D>::Vec& g, const glm::mat<D, D, double>& M,
                              const typename Grid<D>::Vec& s, const typename Grid<D>::Vec& xoDot, double kappaMin) {
    using Vec = typename Grid<D>::Vec;
    HorizonVelocity<D> out;
    const double gl = glm::length(g);
    const double sl = glm::length(s);
    if (!(gl > 0.0) || !(sl > 0.0)) {
        out.singular = true;  // no normal, or the observer on the surface: no horizon to move
        return out;
    }
    // w = P D^2 phi P (x - x_o): |grad phi| II (x - x_o)  (eq. 3.4, App. A.4)
    const Vec w = M * s;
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

template <int D>
HorizonVelocity<D> horizonVelocity(const Field<D>& phi, const typename Grid<D>::Vec& x,
                                   const typename Grid<D>::Vec& xo, const typename Grid<D>::Vec& xoDot,
                                   double kappaMin) {
    if (!(kappaMin >= 0.0) || !std::isfinite(kappaMin))
        throw InputError("horizon velocity: kappaMin must be finite and >= 0", "kappaMin");
    const typename Grid<D>::Vec g = gradientAt(phi, x);
    return horizonLaw<D>(g, projectedHessian<D>(g, hessianAt(phi, x)), x - xo, xoDot, kappaMin);
}

template <int D>
TerminatorVelocity<D> terminatorLaw(const typename Grid<D>::Vec& g, const typename Grid<D>::Vec& s,
                                    const typename Grid<D>::Vec& sGen, const typename Grid<D>::Vec& genVelocity,
                                    const typename Grid<D>::Vec& xoDot, double rDotNMin) {
    using Vec = typename Grid<D>::Vec;
    using Mat = glm::mat<D, D, double>;
    TerminatorVelocity<D> out;
    const double gl = glm::length(g), sl = glm::length(s), sgl = glm::length(sGen);
    if (!(gl > 0.0) || !(sl > 0.0) || !(sgl > 0.0)) {
        out.singular = true;
        return out;
    }
    const Vec n = g / gl, r = s / sl;
    out.rDotN = glm::dot(r, n);
    if (!(std::abs(out.rDotN) > rDotNMin)) {
        out.singular = true;  // the terminator meets its horizon: 1 / (r . n) blows up (eq. 3.6)
        return out;
    }
    // A.5: P_r x' = q = P_r (x_o' + |s| / |s*| (x*' - x_o')), grad phi . x' = 0.
    const Mat Pr = Mat(1.0) - glm::outerProduct(r, r);
    const Vec q = Pr * (xoDot + (sl / sgl) * (genVelocity - xoDot));
    out.velocity = q - (glm::dot(n, q) / out.rDotN) * r;
    return out;
}

template <int D>
TerminatorVelocity<D> terminatorVelocity(const Field<D>& phi, const typename Grid<D>::Vec& x,
                                         const typename Grid<D>::Vec& generator,
                                         const typename Grid<D>::Vec& generatorVelocity,
                                         const typename Grid<D>::Vec& xo, const typename Grid<D>::Vec& xoDot,
                                         double rDotNMin) {
    if (!(rDotNMin >= 0.0) || !std::isfinite(rDotNMin))
        throw InputError("terminator velocity: rDotNMin must be finite and >= 0", "rDotNMin");
    return terminatorLaw<D>(gradientAt(phi, x), x - xo, generator - xo, generatorVelocity, xoDot, rDotNMin);
}

template glm::dvec2 gradientAt<2>(const Field<2>&, const glm::dvec2&);
template glm::dvec3 gradientAt<3>(const Field<3>&, const glm::dvec3&);
template glm::dmat2 hessianAt<2>(const Field<2>&, const glm::dvec2&);
template glm::dmat3 hessianAt<3>(const Field<3>&, const glm::dvec3&);
template glm::dvec2 gradientAtNode<2>(const Field<2>&, const glm::ivec2&);
template glm::dvec3 gradientAtNode<3>(const Field<3>&, const glm::ivec3&);
template glm::dmat2 hessianAtNode<2>(const Field<2>&, const glm::ivec2&);
template glm::dmat3 hessianAtNode<3>(const Field<3>&, const glm::ivec3&);
template glm::dmat2 projectedHessian<2>(const glm::dvec2&, const glm::dmat2&);
template glm::dmat3 projectedHessian<3>(const glm::dvec3&, const glm::dmat3&);
template HorizonVelocity<2> horizonLaw<2>(const glm::dvec2&, const glm::dmat2&, const glm::dvec2&, const glm::dvec2&, double);
template HorizonVelocity<3> horizonLaw<3>(const glm::dvec3&, const glm::dmat3&, const glm::dvec3&, const glm::dvec3&, double);
template TerminatorVelocity<2> terminatorLaw<2>(const glm::dvec2&, const glm::dvec2&, const glm::dvec2&, const glm::dvec2&,
                                                const glm::dvec2&, double);
template TerminatorVelocity<3> terminatorLaw<3>(const glm::dvec3&, const glm::dvec3&, const glm::dvec3&, const glm::dvec3&,
                                                const glm::dvec3&, double);
template TerminatorVelocity<2> terminatorVelocity<2>(const Field<2>&, const glm::dvec2&, const glm::dvec2&, const glm::dvec2&,
                                                     const glm::dvec2&, const glm::dvec2&, double);
template TerminatorVelocity<3> terminatorVelocity<3>(const Field<3>&, const glm::dvec3&, const glm::dvec3&, const glm::dvec3&,
                                                     const glm::dvec3&, const glm::dvec3&, double);
template HorizonVelocity<2> horizonVelocity<2>(const Field<2>&, const glm::dvec2&, const glm::dvec2&, const glm::dvec2&,
                                               double);
template HorizonVelocity<3> horizonVelocity<3>(const Field<3>&, const glm::dvec3&, const glm::dvec3&, const glm::dvec3&,
                                               double);

}  // namespace vantage
