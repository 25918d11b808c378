#include "engine/minmax_pyramid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace vantage {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A float not below v (v >= 0): bounds stored in float must stay bounds.
float floatAbove(double v) {
    float f = float(v);
    if (double(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
    return f;
}

}  // namespace

MinMaxPyramid::MinMaxPyramid(const HeightfieldOccluder& hf) {
    const Heightfield& f = *hf.field;
    ox_ = hf.origin.x;
    oy_ = hf.origin.y;
    oz_ = hf.origin.z;
    cx_ = f.cellX;
    cy_ = f.cellY;
    px_ = f.nx - 1;
    py_ = f.ny - 1;
    Level base;
    base.nx = px_;
    base.ny = py_;
    const std::size_t n = std::size_t(px_) * std::size_t(py_);
    base.lo.resize(n);
    base.hi.resize(n);
    base.slope2.resize(n);
    for (int j = 0; j < py_; ++j) {
        const int rowS = f.ny - 1 - j, rowN = rowS - 1;  // the patch's south and north rows
        for (int i = 0; i < px_; ++i) {
            const float h00 = f.z[f.index(i, rowS)], h10 = f.z[f.index(i + 1, rowS)];
            const float h01 = f.z[f.index(i, rowN)], h11 = f.z[f.index(i + 1, rowN)];
            float lo = std::numeric_limits<float>::infinity(), hi = -lo;
            bool nodata = false;
            for (float z : {h00, h10, h01, h11}) {
                if (z != z) {
                    nodata = true;
                    continue;
                }
                lo = std::min(lo, z);
                hi = std::max(hi, z);
            }
            // A nodata corner: no terrain inside the patch, walls down to -infinity on its edges.
            if (nodata && hi >= lo) lo = -std::numeric_limits<float>::infinity();
            // |dH/dx| is largest on the south or north edge, |dH/dy| on the west or east edge
            // (surfaceAt sets a non-finite component to 0).
            auto absOr0 = [](double v) { return std::isfinite(v) ? std::abs(v) : 0.0; };
            const double gx = std::max(absOr0((double(h10) - h00) / cx_), absOr0((double(h11) - h01) / cx_));
            const double gy = std::max(absOr0((double(h01) - h00) / cy_), absOr0((double(h11) - h10) / cy_));
            const std::size_t k = std::size_t(i) + std::size_t(px_) * std::size_t(j);
            base.lo[k] = lo;
            base.hi[k] = hi;
            base.slope2[k] = floatAbove(gx * gx + gy * gy);
        }
    }
    levels_.push_back(std::move(base));
    while (levels_.back().nx > 1 || levels_.back().ny > 1) {
        const Level& c = levels_.back();
        Level p;
        p.nx = (c.nx + 1) / 2;
        p.ny = (c.ny + 1) / 2;
        const std::size_t m = std::size_t(p.nx) * std::size_t(p.ny);
        p.lo.assign(m, std::numeric_limits<float>::infinity());
        p.hi.assign(m, -std::numeric_limits<float>::infinity());
        p.slope2.assign(m, 0.0f);
        for (int j = 0; j < c.ny; ++j)
            for (int i = 0; i < c.nx; ++i) {
                const std::size_t k = std::size_t(i) + std::size_t(c.nx) * std::size_t(j);
                const std::size_t q = std::size_t(i / 2) + std::size_t(p.nx) * std::size_t(j / 2);
                p.lo[q] = std::min(p.lo[q], c.lo[k]);
                p.hi[q] = std::max(p.hi[q], c.hi[k]);
                p.slope2[q] = std::max(p.slope2[q], c.slope2[k]);
            }
        levels_.push_back(std::move(p));
    }
}

MinMaxPyramid::Bounds MinMaxPyramid::block(int l, int i, int j) const {
    const Level& L = levels_[std::size_t(l)];
    const std::size_t k = std::size_t(i) + std::size_t(L.nx) * std::size_t(j);
    return {oz_ + double(L.lo[k]), oz_ + double(L.hi[k]), double(L.slope2[k])};
}

void MinMaxPyramid::footprint(int l, int i, int j, double& x0, double& x1, double& y0, double& y1) const {
    x0 = i == 0 ? -kInf : ox_ + double(i << l) * cx_;
    x1 = ((i + 1) << l) >= px_ ? kInf : ox_ + double((i + 1) << l) * cx_;
    y0 = j == 0 ? -kInf : oy_ + double(j << l) * cy_;
    y1 = ((j + 1) << l) >= py_ ? kInf : oy_ + double((j + 1) << l) * cy_;
}

MinMaxPyramid::Bounds MinMaxPyramid::bounds(double x0, double x1, double y0, double y1) const {
    // Patch index ranges (clamped: outside the raster the surface is the border's).
    auto patch = [](double u, int n) {
        if (!(u >= 0.0)) return 0;  // also NaN
        return u >= double(n - 1) ? n - 1 : int(std::floor(u));
    };
    const int i0 = patch((x0 - ox_) / cx_, px_), i1 = patch((x1 - ox_) / cx_, px_);
    const int j0 = patch((y0 - oy_) / cy_, py_), j1 = patch((y1 - oy_) / cy_, py_);
    int l = 0;
    while (l + 1 < levels() && ((i1 >> l) - (i0 >> l) > 1 || (j1 >> l) - (j0 >> l) > 1)) ++l;
    Bounds b{kInf, -kInf, 0.0};
    for (int j = j0 >> l; j <= j1 >> l; ++j)
        for (int i = i0 >> l; i <= i1 >> l; ++i) {
            const Bounds c = block(l, i, j);
            b.lo = std::min(b.lo, c.lo);
            b.hi = std::max(b.hi, c.hi);
            b.slope2 = std::max(b.slope2, c.slope2);
        }
    return b;
}

double MinMaxPyramid::boxDistance2(int l, int i, int j, const glm::dvec3& p) const {
    const Level& L = levels_[std::size_t(l)];
    const std::size_t k = std::size_t(i) + std::size_t(L.nx) * std::size_t(j);
    const double lo = oz_ + double(L.lo[k]), hi = oz_ + double(L.hi[k]);
    if (!(lo <= hi)) return kInf;  // no surface in the block
    double x0, x1, y0, y1;
    footprint(l, i, j, x0, x1, y0, y1);
    const double dx = std::max({x0 - p.x, 0.0, p.x - x1});
    const double dy = std::max({y0 - p.y, 0.0, p.y - y1});
    const double dz = std::max({lo - p.z, 0.0, p.z - hi});
    return dx * dx + dy * dy + dz * dz;
}

double MinMaxPyramid::distanceLowerBound(const glm::dvec3& p, double cap) const {
    if (levels_.empty()) return cap;
    double best2 = cap * cap;
    struct Entry {
        int l, i, j;
        double d2;
    };
    // Each level pushes at most 4 children after popping their parent: 3 per level + 1.
    std::array<Entry, 4 * 32> stack;
    int top = 0;
    const int L = levels() - 1;
    stack[top++] = {L, 0, 0, boxDistance2(L, 0, 0, p)};
    while (top > 0) {
        const Entry e = stack[--top];
        if (!(e.d2 < best2)) continue;
        if (e.l == 0) {
            best2 = e.d2;
            continue;
        }
        const Level& C = levels_[std::size_t(e.l - 1)];
        Entry kids[4];
        int nk = 0;
        for (int dj = 0; dj < 2; ++dj)
            for (int di = 0; di < 2; ++di) {
                const int i = 2 * e.i + di, j = 2 * e.j + dj;
                if (i >= C.nx || j >= C.ny) continue;
                const double d2 = boxDistance2(e.l - 1, i, j, p);
                if (d2 < best2) kids[nk++] = {e.l - 1, i, j, d2};
            }
        // Nearest child on top of the stack: the first leaf reached is a good bound.
        std::sort(kids, kids + nk, [](const Entry& a, const Entry& b) { return a.d2 > b.d2; });
        for (int k = 0; k < nk; ++k) stack[top++] = kids[k];
    }
    return best2 < cap * cap ? std::sqrt(best2) : cap;
}

std::size_t MinMaxPyramid::bytes() const {
    std::size_t b = 0;
    for (const Level& L : levels_) b += (L.lo.size() + L.hi.size() + L.slope2.size()) * sizeof(float);
    return b;
}

}  // namespace vantage
