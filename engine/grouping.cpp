// Grouping by scale (paper §2.5): see grouping.h.
#include "engine/grouping.h"

#include "engine/error.h"
#include "engine/redistance.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace vantage {

void checkOptions(const GroupingOptions& o) {
    auto nonNegative = [](double v, const char* field) {
        if (!(v >= 0.0) || !std::isfinite(v))
            throw InputError(field, field, "expected a length >= 0, got " + std::to_string(v));
    };
    nonNegative(o.scale, "group_scale");
    if (o.vanish >= 0.0 || !std::isfinite(o.vanish)) nonNegative(o.vanish, "group_vanish");
    nonNegative(o.perDistance, "group_per_distance");
    for (int k = 0; k < 3; ++k)
        if (!std::isfinite(o.origin[k])) throw InputError("group_origin", "group_origin", "expected a finite point");
}

namespace {

// The scale factor at node idx: 1 + perDistance |x - origin| (1 without growth).
template <int D>
double factorAt(const Grid<D>& g, std::size_t idx, const GroupingOptions& o) {
    if (!(o.perDistance > 0.0)) return 1.0;
    typename Grid<D>::Vec origin;
    for (int a = 0; a < D; ++a) origin[a] = o.origin[a];
    return 1.0 + o.perDistance * glm::length(g.node(g.coord(idx)) - origin);
}

// u <- u + amount * factor(x) at every node.
template <int D>
void offset(Field<D>& u, double amount, const GroupingOptions& o) {
    for (std::size_t idx = 0; idx < u.grid.count(); ++idx)
        u.values[idx] = float(double(u.values[idx]) + amount * factorAt(u.grid, idx, o));
}

// The face-connected components of {f < 0}: label per node (0 outside), the count returned.
template <int D>
std::size_t labelComponents(const Field<D>& f, float level, std::vector<std::uint32_t>& label) {
    const Grid<D>& g = f.grid;
    const std::size_t n = g.count();
    label.assign(n, 0);
    std::vector<std::size_t> stack;
    std::uint32_t components = 0;
    for (std::size_t start = 0; start < n; ++start) {
        if (label[start] || !(f.values[start] < level)) continue;
        label[start] = ++components;
        stack.assign(1, start);
        while (!stack.empty()) {
            const std::size_t idx = stack.back();
            stack.pop_back();
            const auto c = g.coord(idx);
            for (int a = 0; a < D; ++a)
                for (int step : {-1, 1}) {
                    auto q = c;
                    q[a] += step;
                    if (q[a] < 0 || q[a] >= g.n[a]) continue;
                    const std::size_t j = g.index(q);
                    if (label[j] || !(f.values[j] < level)) continue;
                    label[j] = components;
                    stack.push_back(j);
                }
        }
    }
    return components;
}

}  // namespace

template <int D>
Field<D> groupByScale(const Field<D>& phi, const GroupingOptions& o) {
    checkOptions(o);
    Field<D> u = phi;
    if (!o.enabled()) return u;
    bool inside = false;
    for (float v : u.values) inside = inside || v < 0.0f;
    if (!inside) return u;  // nothing to group
    const double S = o.scale, V = o.vanishScale();
    // 1. Dilation by S: phi is the exact distance outside the union, so phi - S is the S-offset.
    offset(u, -S, o);
    redistanceInPlace(u);
    // 2. Erosion by S: the closing, which contains the occluders and fills the gaps under 2 S.
    offset(u, S, o);
    redistanceInPlace(u);
    // 3. The shrink by V more (the erosion by S + V in all): a component of the closing that keeps
    // no node deeper than V vanishes; the others stay whole (an opening by reconstruction).
    std::vector<std::uint32_t> label;
    const std::size_t count = labelComponents(u, 0.0f, label);
    std::vector<std::uint8_t> keep(count + 1, 0);
    for (std::size_t idx = 0; idx < u.grid.count(); ++idx)
        if (label[idx] && !keep[label[idx]] && float(double(u.values[idx]) + V * factorAt(u.grid, idx, o)) < 0.0f)
            keep[label[idx]] = 1;
    bool dropped = false;
    const float outside = float(u.grid.minSpacing());
    for (std::size_t idx = 0; idx < u.grid.count(); ++idx)
        if (label[idx] && !keep[label[idx]]) {
            u.values[idx] = outside;
            dropped = true;
        }
    // Nothing left: redistance gives +kNoInterfaceDistance everywhere (an empty scene).
    if (dropped) redistanceInPlace(u);
    return u;
}

template <int D>
std::size_t countComponents(const Field<D>& f, float level) {
    std::vector<std::uint32_t> label;
    return labelComponents(f, level, label);
}

template Field<2> groupByScale(const Field<2>&, const GroupingOptions&);
template Field<3> groupByScale(const Field<3>&, const GroupingOptions&);
template std::size_t countComponents(const Field<2>&, float);
template std::size_t countComponents(const Field<3>&, float);

}  // namespace vantage
