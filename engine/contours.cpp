#include "engine/contours.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/mesh_curves.h"
#include "engine/parallel.h"
#include "engine/timing.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <string>
#include <unordered_map>

namespace vantage {

namespace {

// Rows of a grid (lines of nodes along x): D == 2 row j, D == 3 row j + ny * k.
template <int D>
std::size_t rowCount(const Grid<D>& g) {
    return g.count() / std::size_t(g.n[0]);
}

// Splits rows [0, rows) into `threads` contiguous blocks and runs fn(r0, r1) on each.
template <class F>
void forRowBlocks(int threads, std::size_t rows, F&& fn) {
    threads = std::max(1, std::min<int>(threads, int(std::max<std::size_t>(rows / 4, 1))));
    parallel::runThreads(threads, [&](int tid) {
        const std::size_t r0 = rows * std::size_t(tid) / std::size_t(threads);
        const std::size_t r1 = rows * std::size_t(tid + 1) / std::size_t(threads);
        if (r0 < r1) fn(r0, r1);
    });
}

// The three-point difference along one axis at index i of n: central inside, second-order
// one-sided (-3 f0 + 4 f1 - f2) / 2h at the faces; offsets in index steps, coefficients of 1 / 2h.
struct Stencil {
    int off[3];
    double coef[3];
};
inline Stencil stencilAt(int i, int n) {
    if (i == 0) return {{0, 1, 2}, {-3.0, 4.0, -1.0}};
    if (i == n - 1) return {{0, -1, -2}, {3.0, -4.0, 1.0}};
    return {{1, -1, 0}, {1.0, -1.0, 0.0}};
}

// hbar (eq. 3.1) on rows [r0, r1), and phi~ = max(phi, -hbar) when pt is not null. Per row the
// y (and z) stencils are fixed, so the inner loop over x is branch-free (it vectorises); the x
// faces are done apart.
template <int D>
void horizonRows(const Field<D>& phi, const typename Grid<D>::Vec& obs, float* hb, float* pt,
                 std::size_t r0, std::size_t r1) {
    const Grid<D>& g = phi.grid;
    const int nx = g.n[0];
    // Double precision (the products are of order |x - x_o|; in float the exactness on quadratics
    // of the tests would be lost to rounding), four nodes per AVX instruction.
    const double ihx = 0.5 / g.spacing[0], ihy = 0.5 / g.spacing[1], ihz = 0.5 / g.spacing[D - 1];
    const double x0 = g.origin[0] - obs[0], hx = g.spacing[0];
    for (std::size_t r = r0; r < r1; ++r) {
        const int j = int(r % std::size_t(g.n[1]));
        const int k = D == 3 ? int(r / std::size_t(g.n[1])) : 0;
        const std::size_t base = r * std::size_t(nx);
        const float* __restrict c = phi.values.data() + base;
        const Stencil sy = stencilAt(j, g.n[1]);
        const std::ptrdiff_t strideY = g.stride(1);
        const float* __restrict y0 = c + sy.off[0] * strideY;
        const float* __restrict y1 = c + sy.off[1] * strideY;
        const float* __restrict y2 = c + sy.off[2] * strideY;
        const double cy0 = sy.coef[0] * ihy, cy1 = sy.coef[1] * ihy, cy2 = sy.coef[2] * ihy;
        const double ry = g.origin[1] + g.spacing[1] * j - obs[1];
        // 2D: a zero z term (the row itself, coefficient 0).
        const Stencil sz = D == 3 ? stencilAt(k, g.n[D - 1]) : Stencil{{0, 0, 0}, {0.0, 0.0, 0.0}};
        const std::ptrdiff_t strideZ = D == 3 ? g.stride(D - 1) : 0;
        const float* __restrict z0 = c + sz.off[0] * strideZ;
        const float* __restrict z1 = c + sz.off[1] * strideZ;
        const float* __restrict z2 = c + sz.off[2] * strideZ;
        const double cz0 = sz.coef[0] * ihz, cz1 = sz.coef[1] * ihz, cz2 = sz.coef[2] * ihz;
        const double rz = D == 3 ? g.origin[D - 1] + g.spacing[D - 1] * k - obs[D - 1] : 0.0;
        float* __restrict H = hb + base;
        auto node = [&](int i, double dx) {
            const double dy = cy0 * y0[i] + cy1 * y1[i] + cy2 * y2[i];
            const double dz = cz0 * z0[i] + cz1 * z1[i] + cz2 * z2[i];
            return float((x0 + hx * i) * dx + ry * dy + rz * dz);
        };
        H[0] = node(0, (-3.0 * c[0] + 4.0 * c[1] - c[2]) * ihx);
        if (sy.coef[2] == 0.0 && sz.coef[2] == 0.0) {
            // Interior rows (all but the faces in y and z): central differences only, two loads
            // per axis.
            for (int i = 1; i < nx - 1; ++i) {
                const double dx = (double(c[i + 1]) - double(c[i - 1])) * ihx;
                const double dy = (double(y0[i]) - double(y1[i])) * ihy;
                const double dz = D == 3 ? (double(z0[i]) - double(z1[i])) * ihz : 0.0;
                H[i] = float((x0 + hx * i) * dx + ry * dy + rz * dz);
            }
        } else {
            for (int i = 1; i < nx - 1; ++i) H[i] = node(i, (double(c[i + 1]) - double(c[i - 1])) * ihx);
        }
        H[nx - 1] = node(nx - 1, (3.0 * c[nx - 1] - 4.0 * c[nx - 2] + c[nx - 3]) * ihx);
        if (pt) {
            // (A second pass over the row, still in L1.)
            float* __restrict T = pt + base;
            for (int i = 0; i < nx; ++i) T[i] = std::max(c[i], -H[i]);
        }
    }
}

template <int D>
void checkHorizonInput(const Field<D>& phi) {
    const Grid<D>& g = phi.grid;
    for (int a = 0; a < D; ++a)
        if (g.n[a] < 3)
            throw InputError("horizon function: the grid needs at least 3 nodes per axis, got " +
                                 std::to_string(g.n[a]) + " on axis " + std::to_string(a),
                             "phi");
    if (phi.values.size() != g.count()) throw InputError("horizon function: phi does not fit its grid", "phi");
}

// hbar into `hbar` and (if not null) phi~ into `phiTilde`, reusing their storage.
template <int D>
void horizonInto(const Field<D>& phi, const typename Grid<D>::Vec& observer, Field<D>& hbar,
                 Field<D>* phiTilde, int threads) {
    checkHorizonInput(phi);
    const Grid<D>& g = phi.grid;
    hbar.grid = g;
    hbar.values.resize(g.count());
    if (phiTilde) {
        phiTilde->grid = g;
        phiTilde->values.resize(g.count());
    }
    float* hb = hbar.values.data();
    float* pt = phiTilde ? phiTilde->values.data() : nullptr;
    forRowBlocks(threads, rowCount(g), [&](std::size_t r0, std::size_t r1) { horizonRows<D>(phi, observer, hb, pt, r0, r1); });
}

bool sameGrid2(const Grid2& a, const Grid2& b) { return a.n == b.n && a.origin == b.origin && a.spacing == b.spacing; }
bool sameGrid3(const Grid3& a, const Grid3& b) { return a.n == b.n && a.origin == b.origin && a.spacing == b.spacing; }
template <int D>
bool sameGrid(const Grid<D>& a, const Grid<D>& b) {
    if constexpr (D == 2) return sameGrid2(a, b);
    else return sameGrid3(a, b);
}

// Where a function sampled at the two ends of a segment changes sign (a < 0 at one end, >= 0 at
// the other: each zero counted once), as the parameter t in [0, 1]; -1 when it does not.
inline double crossing(double a, double b) {
    if ((a < 0.0) == (b < 0.0)) return -1.0;
    return std::clamp(a / (a - b), 0.0, 1.0);
}

// The crossings of f (bilinear) along the polylines of {phi = 0}.
std::vector<glm::dvec2> crossingsAlong(const Polylines& lines, const Field2& f) {
    std::vector<glm::dvec2> out;
    for (const auto& line : lines.lines) {
        double a = line.empty() ? 0.0 : f.sample(line[0]);
        for (std::size_t k = 0; k + 1 < line.size(); ++k) {
            const double b = f.sample(line[k + 1]);
            const double t = crossing(a, b);
            if (t >= 0.0) out.push_back(line[k] + t * (line[k + 1] - line[k]));
            a = b;
        }
    }
    return out;
}

using detail::NearCurves;

// Splits curves into runs by a per-point label: -1 drops the point (and the segments touching
// it), 0 / 1 are hidden / visible runs. Between two kept points with different labels the run
// boundary is placed where `level` (linear along the segment) crosses zero, and both runs end
// there, so that the visible and hidden runs of a curve join up. A closed curve that keeps one
// label throughout stays closed; otherwise its first and last runs are joined when they meet.
template <class Label, class Level>
void splitRuns(const std::vector<ContourCurve3>& curves, Label&& label, Level&& level,
               std::vector<ContourCurve3>& out) {
    std::vector<int> lab;
    std::vector<double> lev;
    for (const ContourCurve3& c : curves) {
        const std::size_t n = c.points.size();
        if (n < 2) continue;
        lab.resize(n);
        lev.resize(n);
        bool uniform = true;
        for (std::size_t k = 0; k < n; ++k) {
            lab[k] = label(c.points[k]);
            lev[k] = level(c.points[k]);
            if (lab[k] != lab[0]) uniform = false;
        }
        if (uniform) {
            if (lab[0] < 0) continue;
            ContourCurve3 r = c;
            r.visible = lab[0] == 1;
            out.push_back(std::move(r));
            continue;
        }
        const std::size_t first = out.size();
        ContourCurve3 run;
        auto flush = [&] {
            if (run.points.size() >= 2) out.push_back(run);
            run.points.clear();
        };
        for (std::size_t k = 0; k < n; ++k) {
            if (lab[k] < 0) {
                flush();
                continue;
            }
            if (k > 0 && lab[k - 1] >= 0 && lab[k - 1] != lab[k]) {
                const double t = std::clamp(lev[k - 1] / (lev[k - 1] - lev[k]), 0.0, 1.0);
                const glm::dvec3 q = c.points[k - 1] + t * (c.points[k] - c.points[k - 1]);
                run.points.push_back(q);
                flush();
                run.visible = lab[k] == 1;
                run.points.push_back(q);
            } else if (run.points.empty()) {
                run.visible = lab[k] == 1;
            }
            run.points.push_back(c.points[k]);
        }
        flush();
        // A closed curve: the last run ends at the first point, where the first run starts.
        if (c.closed && out.size() - first >= 2 && lab.front() >= 0) {
            ContourCurve3& head = out[first];
            ContourCurve3& tail = out.back();
            if (tail.visible == head.visible && tail.points.back() == head.points.front()) {
                tail.points.insert(tail.points.end(), head.points.begin() + 1, head.points.end());
                head = std::move(tail);
                out.pop_back();
            }
        }
        for (std::size_t r = first; r < out.size(); ++r) out[r].closed = false;
    }
}

}  // namespace

template <int D>
Field<D> horizonFunction(const Field<D>& phi, const typename Grid<D>::Vec& observer) {
    Field<D> hbar;
    horizonInto<D>(phi, observer, hbar, nullptr, 1);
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
    for (const glm::dvec2& q : crossingsAlong(marchingSquares(phi, 0.0f), hbar)) {
        HorizonPoint2 p;
        p.point = q;
        p.psi = psi.sample(q);
        out.push_back(p);
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Horizons and terminators

void checkOptions(const ContourOptions& options) {
    checkOptions(options.sweep);
    if (options.sweep.method == VisibilityMethod::Exact)
        throw InputError("method", "method", "contours need a grid solve (sweep or pde), got exact");
    auto nonNegative = [](double v, const char* name) {
        if (!(std::isfinite(v) && v >= 0.0))
            throw InputError(name, name, "expected a finite number >= 0, got " + formatNumber(v));
    };
    nonNegative(options.orthogonalizeCells, "orthogonalizeCells");
    nonNegative(options.visibleToleranceCells, "visibleToleranceCells");
}

template <int D>
void orthogonalize(Field<D>& f, const Field<D>& phi, double tauCells, int threadsRequested) {
    if (!(std::isfinite(tauCells) && tauCells >= 0.0))
        throw InputError("orthogonalizeCells", "orthogonalizeCells",
                         "expected a finite number >= 0, got " + formatNumber(tauCells));
    if (!sameGrid<D>(f.grid, phi.grid) || f.values.size() != phi.values.size() || phi.values.size() != phi.grid.count())
        throw InputError("orthogonalize: f and phi must share a grid", "phi");
    if (tauCells == 0.0) return;
    const Grid<D>& g = phi.grid;
    const std::size_t count = g.count();
    const double h = g.minSpacing();
    // CFL 0.5 for |v| = 1: dt * sum_a |v_a| / h_a <= dt * sqrt(sum_a 1 / h_a^2) = 0.5.
    double inv2 = 0.0;
    for (int a = 0; a < D; ++a) inv2 += 1.0 / (g.spacing[a] * g.spacing[a]);
    const double tau = tauCells * h;
    const int steps = std::max(1, int(std::ceil(tau / (0.5 / std::sqrt(inv2)))));
    const double dt = tau / steps;

    // The velocity v = S(phi) grad phi / |grad phi| per node, S(phi) = phi / sqrt(phi^2 + h^2) the
    // smoothed sign of Sussman, Smereka and Osher (1994), so that the nodes next to {phi = 0}
    // move slowly instead of switching direction across it; central differences (one-sided at
    // the faces) for grad phi.
    std::vector<float> vel(static_cast<std::size_t>(D) * count);
    const int threads = parallel::resolveThreads(threadsRequested);
    const std::size_t rows = rowCount(g);
    forRowBlocks(threads, rows, [&](std::size_t r0, std::size_t r1) {
        for (std::size_t p = r0 * std::size_t(g.n[0]); p < r1 * std::size_t(g.n[0]); ++p) {
            const typename Grid<D>::IVec c = g.coord(p);
            double grad[D], len2 = 0.0;
            for (int a = 0; a < D; ++a) {
                const std::ptrdiff_t s = g.stride(a);
                const std::size_t lo = c[a] > 0 ? p - std::size_t(s) : p;
                const std::size_t hi = c[a] < g.n[a] - 1 ? p + std::size_t(s) : p;
                grad[a] = (double(phi.values[hi]) - double(phi.values[lo])) / (double(hi - lo) / double(s) * g.spacing[a]);
                len2 += grad[a] * grad[a];
            }
            const double ph = phi.values[p];
            const double sgn = ph / std::sqrt(ph * ph + h * h);
            const double len = std::sqrt(len2);
            for (int a = 0; a < D; ++a) vel[std::size_t(D) * p + std::size_t(a)] = len > 0.0 ? float(sgn * grad[a] / len) : 0.0f;
        }
    });
    // First-order upwind, explicit Euler (Jacobi: reads the previous step, writes the next):
    //   f_tau + v . grad f = 0, the upwind difference on the side the flow comes from, none
    //   across the domain's faces (inflow there keeps the value).
    std::vector<float> next(count);
    for (int step = 0; step < steps; ++step) {
        const float* cur = f.values.data();
        float* dst = next.data();
        forRowBlocks(threads, rows, [&](std::size_t r0, std::size_t r1) {
            for (std::size_t r = r0; r < r1; ++r) {
                typename Grid<D>::IVec c = g.coord(r * std::size_t(g.n[0]));
                for (int i = 0; i < g.n[0]; ++i) {
                    c[0] = i;
                    const std::size_t p = r * std::size_t(g.n[0]) + std::size_t(i);
                    double rate = 0.0;
                    for (int a = 0; a < D; ++a) {
                        const double v = vel[std::size_t(D) * p + std::size_t(a)];
                        const std::size_t s = std::size_t(g.stride(a));
                        double d = 0.0;
                        if (v > 0.0 && c[a] > 0) d = (double(cur[p]) - cur[p - s]) / g.spacing[a];
                        else if (v < 0.0 && c[a] < g.n[a] - 1) d = (double(cur[p + s]) - cur[p]) / g.spacing[a];
                        rate += v * d;
                    }
                    dst[p] = float(cur[p] - dt * rate);
                }
            }
        });
        f.values.swap(next);
    }
}

MeshBuffers shadowSurfaceTilde(const Field3& psiTilde, const Field3& phiTilde, const Field3& phi) {
    if (!sameGrid<3>(psiTilde.grid, phi.grid) || !sameGrid<3>(phiTilde.grid, phi.grid) ||
        psiTilde.values.size() != phi.grid.count() || phiTilde.values.size() != phi.grid.count() ||
        phi.values.size() != phi.grid.count())
        throw InputError("shadow surface: psi~, phi~ and phi must share a grid", "phi");
    // The mask: a first-order distance to {phi~ <= 0}. In free space (phi >= 0) phi itself: {phi~
    // <= 0} lies inside {phi <= 0}, so phi is at most the distance to it, and it is a signed
    // distance. Inside the bodies where they are not carved (phi~ = phi < 0) too. In the carved
    // parts (phi < 0 < phi~ = -hbar) hbar is no distance (its gradient is about |x - x_o| over the
    // radius of curvature), so phi~ is divided by |grad phi~| (central differences) when that
    // exceeds 1. Cells are meshed only when some corner lies at least kShadowTildeMinCells h from
    // {phi~ <= 0}, and the mesh is clipped there (a smooth edge): the lit surface {psi~ = phi~ = 0} (the visible cut {hbar = 0} inside the bodies,
    // lit faces of non-convex bodies) is left out as the pipeline leaves out the lit surface of
    // {psi = 0}.
    const Grid3& g = phi.grid;
    Field3 keep(g);
    const float* pt = phiTilde.values.data();
    const float* ph = phi.values.data();
    const std::size_t rows = rowCount(g), nx = std::size_t(g.n[0]);
    forRowBlocks(parallel::resolveThreads(0), rows, [&](std::size_t r0, std::size_t r1) {
        for (std::size_t r = r0; r < r1; ++r) {
            const int j = int(r % std::size_t(g.n[1])), k = int(r / std::size_t(g.n[1]));
            float* __restrict out = keep.values.data() + r * nx;
            const float* __restrict in = ph + r * nx;
            bool carved = false;
            for (std::size_t i = 0; i < nx; ++i) {
                out[i] = in[i];
                carved |= in[i] < 0.0f && pt[r * nx + i] > in[i];
            }
            if (!carved) continue;
            for (std::size_t i = 0; i < nx; ++i) {
                const std::size_t p = r * nx + i;
                if (ph[p] >= 0.0f || !(pt[p] > ph[p])) continue;
                const int c[3] = {int(i), j, k};
                double len2 = 0.0;
                for (int a = 0; a < 3; ++a) {
                    const std::size_t s = std::size_t(g.stride(a));
                    const std::size_t lo = c[a] > 0 ? p - s : p, hi = c[a] < g.n[a] - 1 ? p + s : p;
                    const double d = (double(pt[hi]) - pt[lo]) / (double((hi - lo) / s) * g.spacing[a]);
                    len2 += d * d;
                }
                keep.values[p] = float(pt[p] / std::max(1.0, std::sqrt(len2)));
            }
        }
    });
    const float keepMin = float(kShadowTildeMinCells * g.minSpacing());
    MeshBuffers mesh = marchingCubesMasked(psiTilde, keep, keepMin, 0.0f);
    clipMesh(mesh, keep, keepMin);  // a smooth edge 2 h from {phi~ <= 0}, not the cells' staircase
    return mesh;
}

// ---------------------------------------------------------------------------------------------
// ContourSolver

template <int D>
struct ContourSolver<D>::Impl {
    ContourOptions options;
    VisibilitySolver<D> solver, solverTilde;
    Field<D> hbar, phiTilde, psiTildeOwn, empty;
    bool ownTilde = false;  // psiTilde() is psiTildeOwn (evolved), else solverTilde's buffer
    ContoursOf<D> contours;
    ContourTimings timings;

    // The surface {phi = 0}: marching squares (2D) / cubes (3D) of phi, cached for one phi.
    const float* surfaceOf = nullptr;
    Grid<D> surfaceGrid;
    std::size_t surfaceCount = 0;
    Polylines lines2;
    MeshBuffers mesh3;
    MarchingCubes mesher;
    // Trilinear stencils of the surface's vertices on phi's grid, and hbar / psi~ sampled there.
    // Cached for one surface: mesh3 until it is meshed again, or a caller's mesh, known by its
    // vertex array's address and size (as the mesh of phi is cached by phi's address: the viewer
    // passes the scene's mesh, which does not change while the scene is shown).
    struct VertexStencil {
        std::uint32_t base;  // linear index of the cell's corner 0
        float t[3];          // position in the cell
    };
    std::vector<VertexStencil> stencils;
    const float* stencilsOf = nullptr;  // the surface's positions.data() the stencils were made for
    std::size_t stencilsCount = 0;
    Grid<D> stencilsGrid;
    std::vector<float> vertexHbar, vertexTilde;
    std::vector<std::uint8_t> vertexSigns;        // bit 0: hbar >= 0, bit 1: psi~ >= 0
    std::vector<std::uint32_t> cutH, cutT;        // triangles where hbar / psi~ change sign
    std::vector<ContourCurve3> rawH, rawT;

    bool surfaceCached(const Field<D>& phi) const {
        return surfaceOf == phi.values.data() && surfaceCount == phi.values.size() && sameGrid<D>(surfaceGrid, phi.grid);
    }
    void remember(const Field<D>& phi) {
        surfaceOf = phi.values.data();
        surfaceCount = phi.values.size();
        surfaceGrid = phi.grid;
    }

    const Field<D>& psiTilde() const { return ownTilde ? psiTildeOwn : (options.terminators ? solverTilde.psi() : empty); }

    // The contours of hbar and (non-null) psiTilde, visible by psi: solve() passes its own fields,
    // extract() the caller's.
    // Defined for D = 2 and D = 3 only (explicit specializations below; clang 14 does not match
    // out-of-line definitions of members constrained by requires-clauses).
    void extract2(const Field2& phi, const Field2& hbar, const Field2* psiTilde, const Field2& psi);
    void extract3(const Field3& phi, const Field3& hbar, const Field3* psiTilde, const Field3& psi,
                  const MeshBuffers* surface);
};

template <>
void ContourSolver<2>::Impl::extract2(const Field2& phi, const Field2& hbar, const Field2* psiTilde, const Field2& psi) {
    if (!surfaceCached(phi)) {
        lines2 = marchingSquares(phi, 0.0f);
        remember(phi);
    }
    const double h = phi.grid.minSpacing(), tol = options.visibleToleranceCells * h;
    contours.horizons.clear();
    contours.terminators.clear();
    for (const glm::dvec2& q : crossingsAlong(lines2, hbar)) {
        ContourPoint2 p;
        p.point = q;
        p.psi = psi.sample(q);
        p.visible = p.psi >= -tol;
        contours.horizons.push_back(p);
    }
    if (!psiTilde) return;
    const double gap = kTerminatorHorizonCells * h;
    for (const glm::dvec2& q : crossingsAlong(lines2, *psiTilde)) {
        // A terminator lies on a face toward the observer (hbar < 0) and away from the horizons,
        // where psi~ also crosses zero (see kTerminatorHorizonCells).
        if (!(hbar.sample(q) < 0.0)) continue;
        bool nearHorizon = false;
        for (const ContourPoint2& hp : contours.horizons)
            if (glm::length(hp.point - q) <= gap) nearHorizon = true;
        if (nearHorizon) continue;
        ContourPoint2 p;
        p.point = q;
        p.psi = psi.sample(q);
        p.visible = p.psi >= -tol;
        contours.terminators.push_back(p);
    }
}

template <>
void ContourSolver<3>::Impl::extract3(const Field3& phi, const Field3& hbar, const Field3* psiTilde, const Field3& psi,
                                      const MeshBuffers* surface) {
    const Grid3& g = phi.grid;
    const bool own = surface == nullptr;
    if (own) {
        if (!surfaceCached(phi)) {
            mesher.run(phi, 0.0f, mesh3);
            remember(phi);
            stencilsOf = nullptr;  // the new mesh may reuse the old vertex array
        }
        surface = &mesh3;
    }
    const double h = g.minSpacing(), tol = options.visibleToleranceCells * h;
    const std::size_t nv = surface->vertexCount();
    const int threads = parallel::resolveThreads(options.sweep.threads);
    const bool tilde = psiTilde != nullptr;
    if (stencilsOf != surface->positions.data() || stencilsCount != nv || !sameGrid<3>(stencilsGrid, g)) {
        stencils.resize(nv);
        const float* P = surface->positions.data();
        forRowBlocks(threads, nv, [&](std::size_t v0, std::size_t v1) {
            for (std::size_t v = v0; v < v1; ++v) {
                const glm::dvec3 q = g.toIndex(glm::dvec3(P[3 * v], P[3 * v + 1], P[3 * v + 2]));
                int b[3];
                VertexStencil& st = stencils[v];
                for (int a = 0; a < 3; ++a) {
                    const double qa = std::clamp(std::isnan(q[a]) ? 0.0 : q[a], 0.0, double(g.n[a] - 1));
                    b[a] = std::min(int(std::floor(qa)), g.n[a] - 2);
                    st.t[a] = float(qa - b[a]);
                }
                st.base = std::uint32_t(g.index(b[0], b[1], b[2]));
            }
        });
        stencilsOf = surface->positions.data();
        stencilsCount = nv;
        stencilsGrid = g;
    }
    // hbar and psi~ at the vertices (trilinear, as Field::sample), in one pass.
    vertexHbar.resize(nv);
    vertexTilde.resize(tilde ? nv : 0);
    vertexSigns.resize(nv);
    {
        const float* H = hbar.values.data();
        const float* T = tilde ? psiTilde->values.data() : nullptr;
        const std::size_t sy = std::size_t(g.stride(1)), sz = std::size_t(g.stride(2));
        const std::size_t off[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
        forRowBlocks(threads, nv, [&](std::size_t v0, std::size_t v1) {
            for (std::size_t v = v0; v < v1; ++v) {
                const VertexStencil& st = stencils[v];
                const float tx = st.t[0], ty = st.t[1], tz = st.t[2];
                const float w[8] = {(1 - tx) * (1 - ty) * (1 - tz), tx * (1 - ty) * (1 - tz), (1 - tx) * ty * (1 - tz),
                                    tx * ty * (1 - tz),             (1 - tx) * (1 - ty) * tz, tx * (1 - ty) * tz,
                                    (1 - tx) * ty * tz,             tx * ty * tz};
                float a = 0.0f, b = 0.0f;
                for (int c = 0; c < 8; ++c) a += w[c] * H[st.base + off[c]];
                vertexHbar[v] = a;
                if (T) {
                    for (int c = 0; c < 8; ++c) b += w[c] * T[st.base + off[c]];
                    vertexTilde[v] = b;
                }
                vertexSigns[v] = std::uint8_t((a >= 0.0f ? 1 : 0) | (b >= 0.0f ? 2 : 0));
            }
        });
    }
    auto visibleLabel = [&](const glm::dvec3& p) { return psi.sample(p) >= -tol ? 1 : 0; };
    auto visibleLevel = [&](const glm::dvec3& p) { return psi.sample(p) + tol; };

    // The triangles that either level set cuts, in one pass over the mesh (most are cut by
    // neither), then the two level curves, {hbar = 0} and {psi~ = 0}, side by side.
    cutH.clear();
    cutT.clear();
    {
        const std::uint32_t* I = surface->indices.data();
        const std::uint8_t* S = vertexSigns.data();
        const std::size_t nt = surface->triangleCount();
        for (std::size_t t = 0; t < nt; ++t) {
            const std::uint32_t a = I[3 * t], b = I[3 * t + 1], c = I[3 * t + 2];
            if (a >= nv || b >= nv || c >= nv) continue;
            const unsigned differ = unsigned(S[a] ^ S[b]) | unsigned(S[a] ^ S[c]);
            if (differ & 1u) cutH.push_back(std::uint32_t(t));
            if (differ & 2u) cutT.push_back(std::uint32_t(t));
        }
    }
    parallel::runThreads(tilde ? std::min(threads, 2) : 1, [&](int tid) {
        if (tid == 0) rawH = detail::levelCurvesOnTriangles(*surface, vertexHbar.data(), cutH.data(), cutH.size());
        if (tilde && (tid == 1 || threads < 2))
            rawT = detail::levelCurvesOnTriangles(*surface, vertexTilde.data(), cutT.data(), cutT.size());
    });
    contours.horizons.clear();
    splitRuns(rawH, visibleLabel, visibleLevel, contours.horizons);
    contours.terminators.clear();
    if (!tilde) return;
    // The psi~ crossings that are horizons, not terminators (see kTerminatorHorizonCells): on a
    // face turned away from the observer (hbar >= 0) or within the gap of a horizon curve.
    const NearCurves nearHorizon(rawH, kTerminatorHorizonCells * h);
    auto terminatorLabel = [&](const glm::dvec3& p) {
        if (!(hbar.sample(p) < 0.0) || nearHorizon.near(p)) return -1;
        return visibleLabel(p);
    };
    splitRuns(rawT, terminatorLabel, visibleLevel, contours.terminators);
}

template <int D>
ContourSolver<D>::ContourSolver(ContourOptions options) : impl_(std::make_unique<Impl>()) {
    setOptions(options);
}
template <int D>
ContourSolver<D>::~ContourSolver() = default;
template <int D>
ContourSolver<D>::ContourSolver(ContourSolver&&) noexcept = default;
template <int D>
ContourSolver<D>& ContourSolver<D>::operator=(ContourSolver&&) noexcept = default;

template <int D>
void ContourSolver<D>::setOptions(const ContourOptions& options) {
    checkOptions(options);
    impl_->options = options;
    impl_->solver.setOptions(options.sweep);
    impl_->solverTilde.setOptions(options.sweep);
}

template <int D>
const ContoursOf<D>& ContourSolver<D>::solve(const Field<D>& phi, const Vec& observer, const MeshBuffers* surface) {
    Impl& m = *impl_;
    checkOptions(m.options);
    checkHorizonInput(phi);
    checkObserver(phi, observer);  // before any work (the sweeps check it again)
    const int threads = parallel::resolveThreads(m.options.sweep.threads);
    m.timings = {};
    const auto start = SteadyClock::now();

    auto t0 = SteadyClock::now();
    horizonInto<D>(phi, observer, m.hbar, m.options.terminators ? &m.phiTilde : nullptr, threads);
    m.timings.hbarMs = msSince(t0);

    // The sweeps of phi and phi~ are independent: with two threads or more they run side by side,
    // each on half of the threads (a sweep's result does not depend on its thread count; two
    // sweeps of one thread each scale better on two cores than one sweep of two after another).
    const bool together = m.options.terminators && threads >= 2;
    SweepOptions half = m.options.sweep;
    half.threads = together ? std::max(1, threads / 2) : threads;
    m.solver.setOptions(half);
    m.solverTilde.setOptions(half);
    std::exception_ptr failed[2];
    parallel::runThreads(together ? 2 : 1, [&](int tid) {
        try {
            if (tid == 0) {
                const auto s0 = SteadyClock::now();
                m.solver.solve(phi, observer);
                m.timings.solveMs = msSince(s0);
            }
            if (m.options.terminators && (tid == 1 || !together)) {
                const auto s0 = SteadyClock::now();
                m.solverTilde.solve(m.phiTilde, observer);
                m.timings.solveTildeMs = msSince(s0);
            }
        } catch (...) {
            failed[tid] = std::current_exception();
        }
    });
    for (const std::exception_ptr& e : failed)
        if (e) std::rethrow_exception(e);
    const Field<D>& psi = m.solver.psi();

    m.ownTilde = false;
    if (m.options.terminators) {
        if (m.options.orthogonalizeCells > 0.0) {
            t0 = SteadyClock::now();
            m.psiTildeOwn.grid = phi.grid;
            m.psiTildeOwn.values = m.solverTilde.psi().values;
            orthogonalize<D>(m.psiTildeOwn, phi, m.options.orthogonalizeCells, threads);
            m.ownTilde = true;
            m.timings.orthogonalizeMs = msSince(t0);
        }
    }

    t0 = SteadyClock::now();
    if constexpr (D == 2) {
        (void)surface;
        m.extract2(phi, m.hbar, m.options.terminators ? &m.psiTilde() : nullptr, psi);
    } else {
        m.extract3(phi, m.hbar, m.options.terminators ? &m.psiTilde() : nullptr, psi, surface);
    }
    m.timings.extractMs = msSince(t0);
    m.timings.wallMs = msSince(start);
    return m.contours;
}

template <int D>
const ContoursOf<D>& ContourSolver<D>::extract(const Field<D>& phi, const Field<D>& hbar, const Field<D>* psiTilde,
                                               const Field<D>& psi, const MeshBuffers* surface) {
    Impl& m = *impl_;
    checkHorizonInput(phi);
    auto fits = [&](const Field<D>& f, const char* what) {
        if (!sameGrid<D>(f.grid, phi.grid) || f.values.size() != phi.values.size())
            throw InputError(std::string("contours: ") + what + " is not on phi's grid", "phi");
    };
    fits(hbar, "hbar");
    fits(psi, "psi");
    if (!m.options.terminators) psiTilde = nullptr;
    if (psiTilde) fits(*psiTilde, "psi~");
    const auto t0 = SteadyClock::now();
    if constexpr (D == 2) {
        (void)surface;
        m.extract2(phi, hbar, psiTilde, psi);
    } else {
        m.extract3(phi, hbar, psiTilde, psi, surface);
    }
    m.timings.extractMs = msSince(t0);
    return m.contours;
}

template <int D>
const ContoursOf<D>& ContourSolver<D>::contours() const { return impl_->contours; }
template <int D>
const Field<D>& ContourSolver<D>::hbar() const { return impl_->hbar; }
template <int D>
const Field<D>& ContourSolver<D>::phiTilde() const { return impl_->options.terminators ? impl_->phiTilde : impl_->empty; }
template <int D>
const Field<D>& ContourSolver<D>::psi() const { return impl_->solver.psi(); }
template <int D>
const Field<D>& ContourSolver<D>::psiTilde() const { return impl_->psiTilde(); }
template <int D>
const ContourTimings& ContourSolver<D>::timings() const { return impl_->timings; }
template <int D>
const ContourOptions& ContourSolver<D>::options() const { return impl_->options; }
template <int D>
const MeshBuffers& ContourSolver<D>::surface() const requires(D == 3) { return impl_->mesh3; }

template <int D>
ContoursOf<D> computeContours(const Field<D>& phi, const typename Grid<D>::Vec& observer, const ContourOptions& options) {
    ContourSolver<D> solver(options);
    return solver.solve(phi, observer);
}

template Field<2> horizonFunction<2>(const Field<2>&, const Grid<2>::Vec&);
template Field<3> horizonFunction<3>(const Field<3>&, const Grid<3>::Vec&);
template Field<2> carvedLevelSet<2>(const Field<2>&, const Field<2>&);
template Field<3> carvedLevelSet<3>(const Field<3>&, const Field<3>&);
template void orthogonalize<2>(Field<2>&, const Field<2>&, double, int);
template void orthogonalize<3>(Field<3>&, const Field<3>&, double, int);
template class ContourSolver<2>;
template class ContourSolver<3>;
template Contours2 computeContours<2>(const Field<2>&, const Grid<2>::Vec&, const ContourOptions&);
template Contours3 computeContours<3>(const Field<3>&, const Grid<3>::Vec&, const ContourOptions&);

}  // namespace vantage
