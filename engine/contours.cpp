#include "engine/contours.h"

#include "engine/error.h"

#include <algorithm>
#include <string>

namespace vantage {

namespace {

// d phi / d x_a at node c: central inside, second-order one-sided at the faces.
template <int D>
double partial(const Field<D>& f, typename Grid<D>::IVec c, int a) {
    const Grid<D>& g = f.grid;
    const int n = g.n[a], i = c[a];
    const double h = g.spacing[a];
    auto at = [&](int k) {
        typename Grid<D>::IVec q = c;
        q[a] = k;
        return double(f.at(q));
    };
    if (i == 0) return (-3.0 * at(0) + 4.0 * at(1) - at(2)) / (2.0 * h);
    if (i == n - 1) return (3.0 * at(n - 1) - 4.0 * at(n - 2) + at(n - 3)) / (2.0 * h);
    return (at(i + 1) - at(i - 1)) / (2.0 * h);
}

}  // namespace

template <int D>
Field<D> horizonFunction(const Field<D>& phi, const typename Grid<D>::Vec& observer) {
    const Grid<D>& g = phi.grid;
    for (int a = 0; a < D; ++a)
        if (g.n[a] < 3)
            throw InputError("horizon function: the grid needs at least 3 nodes per axis, got " +
                                 std::to_string(g.n[a]) + " on axis " + std::to_string(a),
                             "phi");
    if (phi.values.size() != g.count()) throw InputError("horizon function: phi does not fit its grid", "phi");
    Field<D> hbar(g);
    for (std::size_t idx = 0; idx < g.count(); ++idx) {
        const typename Grid<D>::IVec c = g.coord(idx);
        const typename Grid<D>::Vec r = g.node(c) - observer;
        double v = 0.0;
        for (int a = 0; a < D; ++a) v += r[a] * partial(phi, c, a);  // eq. 3.1
        hbar.values[idx] = float(v);
    }
    return hbar;
}

template <int D>
Field<D> carvedLevelSet(const Field<D>& phi, const Field<D>& hbar) {
    if (phi.grid.n != hbar.grid.n || phi.values.size() != hbar.values.size())
        throw InputError("carved level set: phi and hbar must share a grid", "hbar");
    Field<D> out(phi.grid);
    for (std::size_t i = 0; i < phi.values.size(); ++i) out.values[i] = std::max(phi.values[i], -hbar.values[i]);
    return out;
}

std::vector<HorizonPoint2> horizonPoints(const Field2& phi, const Field2& hbar, const Field2& psi) {
    if (phi.grid.n != hbar.grid.n || phi.grid.n != psi.grid.n)
        throw InputError("horizon points: phi, hbar and psi must share a grid", "hbar");
    std::vector<HorizonPoint2> out;
    for (const auto& line : marchingSquares(phi, 0.0f).lines) {
        for (std::size_t k = 0; k + 1 < line.size(); ++k) {
            const double a = hbar.sample(line[k]), b = hbar.sample(line[k + 1]);
            // A crossing: hbar < 0 at one end, >= 0 at the other (each zero counted once).
            if ((a < 0.0) == (b < 0.0)) continue;
            const double t = std::clamp(a / (a - b), 0.0, 1.0);
            HorizonPoint2 p;
            p.point = line[k] + t * (line[k + 1] - line[k]);
            p.psi = psi.sample(p.point);
            out.push_back(p);
        }
    }
    return out;
}

template Field<2> horizonFunction<2>(const Field<2>&, const Grid<2>::Vec&);
template Field<3> horizonFunction<3>(const Field<3>&, const Grid<3>::Vec&);
template Field<2> carvedLevelSet<2>(const Field<2>&, const Field<2>&);
template Field<3> carvedLevelSet<3>(const Field<3>&, const Field<3>&);

}  // namespace vantage
