// ContourTracker: horizons and terminators advected by their motion laws (paper §3.2-3.6). See
// tracking.h for the method; the steps of one advance() are:
//   1. the horizon band around {hbar = 0} on {|phi| <= band}, grad phi and P D^2 phi P at its
//      nodes (they do not change during the step: phi is fixed, only x_o moves);
//   2. the generator field P (§3.5) by the star-shaped sweep, the terminator band around
//      {psi~ = 0}, and per node its generator x* (P moved onto the ray and refined), or the rule
//      that the node follows its own horizon;
//   3. hbar and psi~ advected over [t0, t1] (engine/advection.h), the velocity at each RK stage from
//      the observer's position x_o(s) = x_o0 + s (x_o1 - x_o0);
//   4. psi by the sweep at x_o1, the contours cut from the advected fields (ContourSolver::extract),
//      the velocities at the contour points;
//   5. the drift against the static answer, and a re-seed when it is too large.
#include "engine/tracking.h"

#include "engine/dynamics.h"
#include "engine/error.h"
#include "engine/mesh_curves.h"
#include "engine/parallel.h"
#include "engine/star_order.h"
#include "engine/timing.h"
#include "engine/visibility.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

namespace vantage {

std::string_view reseedCauseName(ReseedCause c) {
    switch (c) {
        case ReseedCause::Start: return "start";
        case ReseedCause::Drift: return "drift";
        case ReseedCause::Speed: return "speed";
        case ReseedCause::Emergence: return "emergence";
        case ReseedCause::Request: return "request";
    }
    return "unknown";
}

void checkOptions(const TrackOptions& o) {
    checkOptions(o.contours);
    checkOptions(o.advection);
    auto positive = [](double v, const char* name, const char* what) {
        if (!(v > 0.0) || !std::isfinite(v))
            throw InputError(name, name, std::string("expected ") + what + ", got " + std::to_string(v));
    };
    positive(o.bandCells, "bandCells", "a positive number of cells");
    if (o.bandCells < 2.0)
        throw InputError("bandCells", "bandCells",
                         "expected at least 2 cells (the zero set moves up to a cell per sub-step, and the "
                         "extraction reads the cells around it), got " + std::to_string(o.bandCells));
    positive(o.tubeCells, "tubeCells", "a positive number of cells");
    positive(o.flatRadiusCells, "flatRadiusCells", "a positive number of cells");
    positive(o.maxSpeedRatio, "maxSpeedRatio", "a positive ratio");
    if (!(o.rDotNMin >= 0.0 && o.rDotNMin < 1.0))
        throw InputError("rDotNMin", "rDotNMin", "expected a number in [0, 1), got " + std::to_string(o.rDotNMin));
    if (!std::isfinite(o.driftToleranceCells))
        throw InputError("driftToleranceCells", "driftToleranceCells", "expected a finite number of cells");
    if (o.driftCheckEvery < 0)
        throw InputError("driftCheckEvery", "driftCheckEvery",
                         "expected 0 (never) or a positive frame count, got " + std::to_string(o.driftCheckEvery));
}

// ---- distances between contours -----------------------------------------------------------

namespace {

template <class Dist>
double directed(std::size_t n, Dist&& distanceOf) {
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, distanceOf(i));
    return worst;
}

std::size_t pointCount(const std::vector<ContourCurve3>& c) {
    std::size_t n = 0;
    for (const ContourCurve3& curve : c) n += curve.points.size();
    return n;
}

}  // namespace

double contourDistance(const std::vector<ContourPoint2>& a, const std::vector<ContourPoint2>& b) {
    if (a.empty() && b.empty()) return 0.0;
    if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
    auto nearest = [](const glm::dvec2& p, const std::vector<ContourPoint2>& set) {
        double best = std::numeric_limits<double>::infinity();
        for (const ContourPoint2& q : set) best = std::min(best, glm::length(p - q.point));
        return best;
    };
    return std::max(directed(a.size(), [&](std::size_t i) { return nearest(a[i].point, b); }),
                    directed(b.size(), [&](std::size_t i) { return nearest(b[i].point, a); }));
}

double contourDistance(const std::vector<ContourCurve3>& a, const std::vector<ContourCurve3>& b) {
    const std::size_t na = pointCount(a), nb = pointCount(b);
    if (na == 0 && nb == 0) return 0.0;
    if (na == 0 || nb == 0) return std::numeric_limits<double>::infinity();
    // Segments hashed in cubes of a radius that grows until every point finds a neighbour (the
    // curves are usually within a cell or two of each other: one pass).
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const auto* set : {&a, &b})
        for (const ContourCurve3& c : *set)
            for (const glm::dvec3& p : c.points) {
                lo = glm::min(lo, p);
                hi = glm::max(hi, p);
            }
    const double extent = std::max(glm::length(hi - lo), 1e-300);
    double seg = 0.0;
    std::size_t segs = 0;
    for (const auto* set : {&a, &b})
        for (const ContourCurve3& c : *set)
            for (std::size_t k = 0; k + 1 < c.points.size(); ++k, ++segs) seg += glm::length(c.points[k + 1] - c.points[k]);
    double radius = std::max(segs ? 4.0 * seg / double(segs) : extent, extent * 1e-6);
    while (true) {
        const detail::NearCurves nearA(a, radius), nearB(b, radius);
        double worst = 0.0;
        auto side = [&](const std::vector<ContourCurve3>& from, const detail::NearCurves& to) {
            for (const ContourCurve3& c : from)
                for (const glm::dvec3& p : c.points) {
                    // A lone point (a curve of one point) has no segment: its distance is to the point.
                    worst = std::max(worst, to.distance(p));
                }
        };
        side(a, nearB);
        side(b, nearA);
        if (std::isfinite(worst) || radius >= 2.0 * extent) {
            if (!std::isfinite(worst)) {
                // Curves of single points only on one side: brute force.
                auto nearestPoint = [](const glm::dvec3& p, const std::vector<ContourCurve3>& set) {
                    double best = std::numeric_limits<double>::infinity();
                    for (const ContourCurve3& c : set)
                        for (std::size_t k = 0; k < c.points.size(); ++k) {
                            best = std::min(best, glm::length(p - c.points[k]));
                            if (k + 1 < c.points.size())
                                best = std::min(best, detail::pointSegmentDistance(p, c.points[k], c.points[k + 1]));
                        }
                    return best;
                };
                worst = 0.0;
                for (const ContourCurve3& c : a)
                    for (const glm::dvec3& p : c.points) worst = std::max(worst, nearestPoint(p, b));
                for (const ContourCurve3& c : b)
                    for (const glm::dvec3& p : c.points) worst = std::max(worst, nearestPoint(p, a));
            }
            return worst;
        }
        radius *= 4.0;
    }
}

void keepVisible(Contours2& c) {
    auto hidden = [](const ContourPoint2& p) { return !p.visible; };
    std::erase_if(c.horizons, hidden);
    std::erase_if(c.terminators, hidden);
}
void keepVisible(Contours3& c) {
    auto hidden = [](const ContourCurve3& k) { return !k.visible; };
    std::erase_if(c.horizons, hidden);
    std::erase_if(c.terminators, hidden);
}

// ---- the tracker -----------------------------------------------------------------------------

namespace {

template <int D>
using VecOf = typename Grid<D>::Vec;
template <int D>
using MatOf = glm::mat<D, D, double>;

// The band of the tracker: the tube around the current contours. Seeds: the corners of the cells
// holding the contour points; then bandCells rounds of 26-neighbour growth inside
// {|phi| <= bandCells h} (and psi >= psiMin when psi is not null: the visible side). The contours
// are {phi = 0} n {u = 0}, so u is needed only around that curve: a band around the whole of
// {u = 0} n {|phi| <= band h} would also hold the sheets where u changes sign inside thin bodies
// (hbar flips at the medial plane of the city's ground slab: a third of the grid). A contour that
// appears away from the tracked ones cannot be advected into existence: the drift check re-seeds.
// Nodes ascending.
template <int D>
void buildContourBand(const std::vector<typename Grid<D>::Vec>& seeds, const Field<D>& phi, const float* psi, float psiMin,
                      double bandCells, NarrowBand<D>& band, std::vector<std::uint8_t>& mark,
                      std::vector<std::uint32_t>& front) {
    const Grid<D>& g = phi.grid;
    const std::size_t n = g.count();
    const float tube = float(bandCells * g.minSpacing());
    const int rounds = int(std::floor(bandCells));
    const float* F = phi.values.data();
    band.grid = g;
    band.nodes.clear();
    mark.assign(n, 0);
    front.clear();
    auto admit = [&](std::size_t j) {
        if (mark[j] || !(std::abs(F[j]) <= tube) || (psi && !(psi[j] >= psiMin))) return;
        mark[j] = 1;
        front.push_back(std::uint32_t(j));
        band.nodes.push_back(std::uint32_t(j));
    };
    for (const auto& p : seeds) {
        const auto q = g.toIndex(p);
        typename Grid<D>::IVec base;
        bool ok = true;
        for (int a = 0; a < D; ++a) {
            if (!std::isfinite(q[a])) ok = false;
            base[a] = ok ? std::clamp(int(std::floor(q[a])), 0, g.n[a] - 2) : 0;
        }
        if (!ok) continue;
        for (int corner = 0; corner < (1 << D); ++corner) {
            typename Grid<D>::IVec c = base;
            for (int a = 0; a < D; ++a) c[a] += (corner >> a) & 1;
            admit(g.index(c));
        }
    }
    std::vector<std::uint32_t> current;
    for (int round = 0; round < rounds && !front.empty(); ++round) {
        current.swap(front);
        front.clear();
        for (std::uint32_t idx : current) {
            const auto c = g.coord(idx);
            for (int code = 0; code < (D == 2 ? 9 : 27); ++code) {
                typename Grid<D>::IVec q;
                int cc = code;
                bool inside = true;
                for (int a = 0; a < D; ++a) {
                    q[a] = c[a] + (cc % 3) - 1;
                    cc /= 3;
                    inside = inside && q[a] >= 0 && q[a] < g.n[a];
                }
                if (inside) admit(g.index(q));
            }
        }
    }
    std::sort(band.nodes.begin(), band.nodes.end());
}

// The points of contours (seeds of the bands).
template <int D>
void appendPoints(const std::vector<ContourPoint2>& c, std::vector<typename Grid<D>::Vec>& out) {
    if constexpr (D == 2)
        for (const ContourPoint2& p : c) out.push_back(p.point);
}
template <int D>
void appendPoints(const std::vector<ContourCurve3>& c, std::vector<typename Grid<D>::Vec>& out) {
    if constexpr (D == 3)
        for (const ContourCurve3& k : c) out.insert(out.end(), k.points.begin(), k.points.end());
}

// visibleOnly: the bands reach this many cells (plus the band) into the shadows, so that a contour
// coming out of a shadow between two drift checks (every 8 frames; the shadow boundaries move about
// as fast as the observer) has been advected all along.
constexpr double kHiddenMarginCells = 8.0;

// Threads for a loop over `work` items: one below kParallelMin (starting threads costs more than
// the loop, and on a busy machine much more), else `threads`.
constexpr std::size_t kParallelMin = 8192;
constexpr std::size_t kSweepParallelMin = std::size_t(1) << 18;
inline int threadsFor(std::size_t work, int threads) { return work < kParallelMin ? 1 : threads; }

// fn(tid, b0, b1) on `threads` threads, [b0, b1) the tid-th of equal blocks of [0, n).
template <class F>
void forBlocks(std::size_t n, int threads, F&& fn) {
    parallel::runThreads(threads, [&](int tid) {
        fn(tid, n * std::size_t(tid) / std::size_t(threads), n * std::size_t(tid + 1) / std::size_t(threads));
    });
}

// The minimum of f on [lo, hi] (unimodal there) by golden-section search: the midpoint of the
// bracket after `iterations` steps (each shrinks it by 0.618).
template <class F>
double goldenMinimum(F&& f, double lo, double hi, int iterations) {
    constexpr double kGolden = 0.6180339887498949;
    double c1 = hi - kGolden * (hi - lo), c2 = lo + kGolden * (hi - lo);
    double f1 = f(c1), f2 = f(c2);
    for (int it = 0; it < iterations; ++it) {
        if (f1 <= f2) {
            hi = c2, c2 = c1, f2 = f1;
            c1 = hi - kGolden * (hi - lo);
            f1 = f(c1);
        } else {
            lo = c1, c1 = c2, f1 = f2;
            c2 = lo + kGolden * (hi - lo);
            f2 = f(c2);
        }
    }
    return 0.5 * (lo + hi);
}

// autoStatic: frames recomputed after advection was found the costlier, before it is tried again.
constexpr int kStaticFrames = 120;

// Per terminator-band node: how it moves.
enum class TildeMode : std::uint8_t { Terminator, OwnHorizon };

}  // namespace

template <int D>
struct ContourTracker<D>::Impl {
    TrackOptions options;
    ContourSolver<D> solver;       // static solves and the extraction of the advected fields
    VisibilitySolver<D> psiSolver; // psi of the advected frames
    const Field<D>* phi = nullptr;
    const MeshBuffers* surface = nullptr;
    bool started = false;
    bool staticPsi = true;  // psi() is solver.psi() (a static frame), else psiSolver.psi()

    Field<D> hbar, psiTilde;
    ContoursOf<D> contours, staticContours;
    ContourVelocitiesOf<D> velocities;
    TrackStats stats;
    std::vector<Reseed> reseeds;
    Vec observer{0.0}, observerVelocity{0.0};
    double time = 0.0;
    int frame = 0;
    bool reseedPending = false;
    ReseedCause pendingCause = ReseedCause::Request;
    double lastDrift = 0.0;
    // autoStatic bookkeeping.
    double advectedSum = 0.0;
    int advectedFrames = 0, staticFramesLeft = 0;
    bool staticOutrun = false;  // the static frames are for outrun terminators (else for cost)
    double advectedMean = -1.0, staticCost = -1.0;

    // Bands and their per-node data.
    NarrowBand<D> bandH, bandT;
    std::vector<Vec> gradH;
    std::vector<MatOf<D>> projH;
    std::vector<Vec> gradT, genPos, genGrad;
    std::vector<MatOf<D>> genProj;
    std::vector<TildeMode> modeT;
    Field<D> rho;  // the generator field P as the distance along the ray (generatorSweep)
    bool rhoCurrent = false;  // rho is this step's (false after a static frame: the contour points' generators by rayGenerator)
    std::vector<std::uint8_t> mark;  // band building scratch
    std::vector<std::uint32_t> front;
    std::vector<Vec> seeds;
    std::vector<Vec> posH, posT;  // band node positions
    Advector<D> advectH, advectT;

    double h() const { return phi->grid.minSpacing(); }
    // The horizon law's singular threshold at a point s = x - x_o from the observer (tracking.h).
    double kappaMinAt(const Vec& s) const {
        return std::max(1.0 / (options.flatRadiusCells * h()), 1.0 / (options.maxSpeedRatio * glm::length(s)));
    }
    int threads() const { return parallel::resolveThreads(options.advection.threads); }
    const Field<D>& psi() const { return staticPsi ? solver.psi() : psiSolver.psi(); }
    // visibleOnly: the bands keep to psi >= visibleMin() (psi at the step's start).
    const float* visibleMask() const { return options.visibleOnly ? psi().values.data() : nullptr; }
    float visibleMin() const { return float(-(options.bandCells + kHiddenMarginCells) * h()); }

    void reseed(const Vec& x, ReseedCause cause, double drift);
    void generatorSweep(const Vec& xo);
    bool generatorOf(const Vec& x, const Vec& xo, std::ptrdiff_t atNode, Vec& out, bool refine = true) const;
    bool rayGenerator(const Vec& x, const Vec& xo, Vec& out) const;
    void prepareHorizonBand();
    void buildTildeBand();
    void prepareTildeBand(const Vec& xo);
    // The velocities at the contour points; returns the terminator points whose law moves them
    // farther than `reach` over dt (the band cannot carry them).
    std::size_t contourVelocities(const Vec& xo, const Vec& xoDot, double dt = 0.0);
    Vec horizonVelocityAt(const Vec& p, const Vec& xo, const Vec& xoDot) const;
    // lawSpeed: the law's |v~| (0 where singular or without a generator).
    Vec terminatorVelocityAt(const Vec& p, const Vec& xo, const Vec& xoDot, double* lawSpeed = nullptr) const;
};

template <int D>
void ContourTracker<D>::Impl::reseed(const Vec& x, ReseedCause cause, double drift) {
    const auto t0 = SteadyClock::now();
    solver.solve(*phi, x, surface);
    hbar = solver.hbar();
    if (options.advectTerminators && options.contours.terminators) psiTilde = solver.psiTilde();
    else psiTilde = Field<D>();
    staticContours = solver.contours();
    contours = staticContours;
    if (options.visibleOnly) keepVisible(contours);
    staticPsi = true;
    rhoCurrent = false;
    stats.reseeded = true;
    stats.cause = cause;
    stats.staticMs += msSince(t0);
    staticCost = stats.staticMs;  // autoStatic's reference
    advectedSum = 0.0;
    advectedFrames = 0;
    reseeds.push_back({frame, time, cause, drift});
}

// The generator field P (§3.5) by the star-shaped sweep, stored as the paper's rho: P(x) = x_o +
// rho(x) r(x), rho the distance from the observer to the generator along the ray (omega = |x - x_o|
// - rho of §3.5): one float per node instead of D. rho(z) = |z - x_o| on the horizon tube,
// otherwise rho at the point where the node's ray back to the observer leaves its cell (the upwind
// face, as Algorithm 2.1 interpolates psi), the face nodes without a generator left out of the
// average; NaN next to the observer (no horizon between) and off the shadow boundaries.
template <int D>
void ContourTracker<D>::Impl::generatorSweep(const Vec& xo) {
    const Field<D>& f = *phi;
    const Grid<D>& g = f.grid;
    rho.grid = g;
    // Only the box around the terminator band and the horizons is swept (a ray from a band node to
    // its generator lies in it: both ends do, and the box is convex); the rest is "none".
    rho.values.assign(g.count(), std::numeric_limits<float>::quiet_NaN());
    rhoCurrent = true;
    float* R = rho.values.data();
    int lo[D], hi[D];
    {
        for (int k = 0; k < D; ++k) {
            lo[k] = g.n[k];
            hi[k] = -1;
        }
        auto cover = [&](const Vec& q) {
            for (int k = 0; k < D; ++k) {
                if (!std::isfinite(q[k])) return;
                lo[k] = std::min(lo[k], int(std::floor(q[k])));
                hi[k] = std::max(hi[k], int(std::ceil(q[k])));
            }
        };
        for (std::uint32_t idx : bandT.nodes) {
            const auto c = g.coord(idx);
            cover(Vec(c));
        }
        seeds.clear();
        appendPoints<D>(contours.horizons, seeds);
        for (const Vec& p : seeds) cover(g.toIndex(p));
        const int pad = int(std::ceil(options.tubeCells + 2.0));
        for (int k = 0; k < D; ++k) {
            lo[k] = std::max(0, lo[k] - pad);
            hi[k] = std::min(g.n[k] - 1, hi[k] + pad);
        }
        for (int k = 0; k < D; ++k)
            if (lo[k] > hi[k]) return;  // no band: nothing to sweep
    }
    const float* ph = f.values.data();
    const float* hb = hbar.values.data();
    const float* ps = psi().values.data();  // at the step's start (the current observer)
    const double a = options.tubeCells * h();
    const float margin = float((options.bandCells + options.tubeCells + 2.0) * h());
    constexpr float kNone = std::numeric_limits<float>::quiet_NaN();
    const Vec o = g.toIndex(xo);
    star::AxisSplit ax[D];
    std::ptrdiff_t stride[D];
    for (int k = 0; k < D; ++k) {
        const double ok = std::clamp(o[k], 0.0, double(g.n[k] - 1));
        ax[k].n = g.n[k];
        ax[k].c = std::min(int(std::floor(ok)), g.n[k] - 2);
        stride[k] = g.stride(k);
    }
    // |grad hbar| at a node by central differences (one-sided at the faces).
    auto gradHbar = [&](const int* c, std::size_t idx) {
        double s2 = 0.0;
        for (int k = 0; k < D; ++k) {
            const bool below = c[k] > 0, above = c[k] < g.n[k] - 1;
            const double up = above ? hb[idx + stride[k]] : hb[idx], dn = below ? hb[idx - stride[k]] : hb[idx];
            const double d = (up - dn) / (double(int(below) + int(above)) * g.spacing[k]);
            s2 += d * d;
        }
        return std::sqrt(s2);
    };
    auto update = [&](const int* c) {
        std::size_t idx = 0;
        for (int k = 0; k < D; ++k) idx += std::size_t(c[k]) * std::size_t(stride[k]);
        if (!(std::abs(ps[idx]) <= margin)) {  // far from every shadow boundary: not needed
            R[idx] = kNone;
            return;
        }
        double d[D], ad[D];
        for (int k = 0; k < D; ++k) {
            d[k] = c[k] - o[k];
            ad[k] = std::abs(d[k]);
        }
        const double hv = hb[idx];
        if (std::abs(double(ph[idx])) <= a && hv >= 0.0 && hv <= a * gradHbar(c, idx)) {
            typename Grid<D>::IVec ci;
            for (int k = 0; k < D; ++k) ci[k] = c[k];
            R[idx] = float(glm::length(g.node(ci) - xo));
            return;
        }
        int A = 0;
        for (int k = 1; k < D; ++k)
            if (ad[k] > ad[A]) A = k;
        if (ad[A] <= 1.0) {  // the observer's cell: no horizon between
            R[idx] = kNone;
            return;
        }
        // The upwind face (as updateGeneric in visibility.cpp): axis A one step toward the observer,
        // the other axes b at c_b (weight 1 - w_b) and c_b - sign(d_b) (weight w_b).
        const double s = 1.0 / ad[A];
        const std::ptrdiff_t base = std::ptrdiff_t(idx) - (d[A] > 0 ? stride[A] : -stride[A]);
        int others[D - 1], no = 0;
        for (int k = 0; k < D; ++k)
            if (k != A) others[no++] = k;
        double acc = 0.0, wsum = 0.0;
        for (int corner = 0; corner < (1 << (D - 1)); ++corner) {
            double w = 1.0;
            std::ptrdiff_t at = base;
            for (int q = 0; q < D - 1; ++q) {
                const int b = others[q];
                const double wb = std::min(1.0, s * ad[b]);
                if ((corner >> q) & 1) {
                    w *= wb;
                    at += d[b] > 0 ? -stride[b] : stride[b];
                } else {
                    w *= 1.0 - wb;
                }
            }
            if (w == 0.0 || std::isnan(R[at])) continue;
            acc += w * R[at];
            wsum += w;
        }
        R[idx] = wsum > 0.0 ? float(acc / wsum) : kNone;
    };
    // Regions by their number of far axes; those of one level are independent (two threads split them).
    std::vector<star::Region<D>> byLevel[D + 1];
    for (const auto& r : star::allRegions<D>()) byLevel[r.farAxes()].push_back(r);
    const int th = g.count() < kSweepParallelMin ? 1 : std::min(threads(), 2);
    for (int level = 0; level <= D; ++level) {
        const auto& regions = byLevel[level];
        parallel::runThreads(std::min<int>(th, int(regions.size())), [&](int tid) {
            for (std::size_t r = std::size_t(tid); r < regions.size(); r += std::size_t(th))
                star::forEachInRegionBox<D>(ax, regions[r], lo, hi, update);
        });
    }
}

// The generator of x as seen from xo: x_o + rho r (rho the node's when `atNode` >= 0, else
// multilinear at x over the corners that have one), refined to the minimum of phi along the ray
// within (a + 2) h of it (golden section, 10 steps: the bracket shrinks to 1 % of the window;
// refine false: rho's point only, as the bands use it), never closer to x than 2 h. False when
// there is none.
// The generator of a contour point x without a current P (a static frame: a re-seed, autoStatic):
// the minimum of phi along the ray from xo to x, sampled every cell up to 2 h from x and refined
// by golden section over the samples on either side. x is on a shadow boundary, so the ray stays
// in free space and grazes its generator there (phi about 0); none when the minimum exceeds the
// horizon tube (tubeCells + 1 cells).
template <int D>
bool ContourTracker<D>::Impl::rayGenerator(const Vec& x, const Vec& xo, Vec& out) const {
    const Vec seg = x - xo;
    const double L = glm::length(seg), hh = h();
    if (!(L > 3.0 * hh)) return false;
    const double tEnd = 1.0 - 2.0 * hh / L;
    const int n = int(std::ceil(L / hh));
    auto f = [&](double t) { return phi->sample(xo + t * seg); };
    double bestT = 0.0, bestF = std::numeric_limits<double>::infinity();
    for (int k = 1; k <= n; ++k) {
        const double t = std::min(tEnd, double(k) / n);
        const double v = f(t);
        if (v < bestF) bestF = v, bestT = t;
        if (t >= tEnd) break;
    }
    if (!(bestF <= (options.tubeCells + 1.0) * hh)) return false;
    out = xo + goldenMinimum(f, std::max(0.0, bestT - 1.0 / n), std::min(tEnd, bestT + 1.0 / n), 12) * seg;
    return true;
}

template <int D>
bool ContourTracker<D>::Impl::generatorOf(const Vec& x, const Vec& xo, std::ptrdiff_t atNode, Vec& out, bool refine) const {
    if (atNode < 0 && !rhoCurrent) return rayGenerator(x, xo, out);
    if (rho.values.empty()) return false;
    double r = 0.0;
    if (atNode >= 0) {
        r = rho.values[std::size_t(atNode)];
    } else {
        const Grid<D>& g = rho.grid;
        const Vec q = g.toIndex(x);
        typename Grid<D>::IVec base;
        double t[D];
        for (int k = 0; k < D; ++k) {
            const double qk = std::clamp(q[k], 0.0, double(g.n[k] - 1));
            base[k] = std::min(int(std::floor(qk)), g.n[k] - 2);
            t[k] = qk - base[k];
        }
        double acc = 0.0, wsum = 0.0;
        for (int corner = 0; corner < (1 << D); ++corner) {
            typename Grid<D>::IVec c = base;
            double w = 1.0;
            for (int k = 0; k < D; ++k) {
                const int bit = (corner >> k) & 1;
                c[k] += bit;
                w *= bit ? t[k] : 1.0 - t[k];
            }
            const float v = rho.values[g.index(c)];
            if (w == 0.0 || std::isnan(v)) continue;
            acc += w * v;
            wsum += w;
        }
        if (!(wsum > 0.0)) return false;
        r = acc / wsum;
    }
    if (std::isnan(r)) return false;
    const Vec seg = x - xo;
    const double L2 = glm::dot(seg, seg);
    if (!(L2 > 0.0)) return false;
    const double L = std::sqrt(L2), hh = h();
    const double tStar = std::clamp(r / L, 0.0, 1.0);
    const double delta = (options.tubeCells + 2.0) * hh / L;
    double lo = std::max(0.0, tStar - delta), hi = std::min(1.0 - 2.0 * hh / L, tStar + delta);
    if (!(hi > lo)) return false;
    if (!refine) {
        out = xo + std::clamp(tStar, lo, hi) * seg;
        return true;
    }
    auto f = [&](double t) { return phi->sample(xo + t * seg); };
    out = xo + goldenMinimum(f, lo, hi, 10) * seg;
    return true;
}

template <int D>
void ContourTracker<D>::Impl::prepareHorizonBand() {
    const Field<D>& f = *phi;
    seeds.clear();
    appendPoints<D>(contours.horizons, seeds);
    buildContourBand<D>(seeds, f, visibleMask(), visibleMin(), options.bandCells, bandH, mark, front);
    const std::size_t nb = bandH.size();
    gradH.resize(nb);
    projH.resize(nb);
    posH.resize(nb);
    const int th = threadsFor(nb, threads());
    forBlocks(nb, th, [&](int, std::size_t b0, std::size_t b1) {
        for (std::size_t b = b0; b < b1; ++b) {
            const auto c = f.grid.coord(bandH.nodes[b]);
            posH[b] = f.grid.node(c);
            gradH[b] = gradientAtNode<D>(f, c);
            projH[b] = projectedHessian<D>(gradH[b], hessianAtNode<D>(f, c));
        }
    });
}

template <int D>
void ContourTracker<D>::Impl::buildTildeBand() {
    // Seeds: the terminators and the horizons (psi~ also changes sign at every horizon, and that
    // crossing must follow its horizon, or it would be taken for a terminator once 2 h away).
    seeds.clear();
    appendPoints<D>(contours.terminators, seeds);
    appendPoints<D>(contours.horizons, seeds);
    buildContourBand<D>(seeds, *phi, visibleMask(), visibleMin(), options.bandCells, bandT, mark, front);
}

template <int D>
void ContourTracker<D>::Impl::prepareTildeBand(const Vec& xo) {
    const Field<D>& f = *phi;
    const Grid<D>& g = f.grid;
    const std::size_t nb = bandT.size();
    gradT.resize(nb);
    posT.resize(nb);
    genPos.resize(nb);
    genGrad.resize(nb);
    genProj.resize(nb);
    modeT.resize(nb);
    const double own = (options.tubeCells + 1.0) * h();
    const int th = threadsFor(nb, threads());
    forBlocks(nb, th, [&](int, std::size_t b0, std::size_t b1) {
        for (std::size_t b = b0; b < b1; ++b) {
            const std::size_t idx = bandT.nodes[b];
            const auto c = g.coord(idx);
            const Vec x = g.node(c);
            posT[b] = x;
            gradT[b] = gradientAtNode<D>(f, c);
            Vec gen;
            if (!generatorOf(x, xo, std::ptrdiff_t(idx), gen, false)) {
                // No generator: the ray passed no horizon tube (a crossing of psi~ at the node's own
                // horizon next to the observer, or none): the node follows the horizon law.
                modeT[b] = TildeMode::OwnHorizon;
                genProj[b] = projectedHessian<D>(gradT[b], hessianAtNode<D>(f, c));
                continue;
            }
            if (glm::length(gen - x) <= own) {
                // The crossing of psi~ at the node's own horizon: it moves with that horizon.
                modeT[b] = TildeMode::OwnHorizon;
                genProj[b] = projectedHessian<D>(gradT[b], hessianAtNode<D>(f, c));
                continue;
            }
            modeT[b] = TildeMode::Terminator;
            genPos[b] = gen;
            // grad phi and D^2 phi at the generator's nearest node (first order in its position,
            // which is itself P's: within the tube of a cell or two around the horizon; the
            // velocities reported at the contour points refine the generator and interpolate).
            typename Grid<D>::IVec cn;
            const Vec qn = g.toIndex(gen);
            for (int k = 0; k < D; ++k) cn[k] = std::clamp(int(std::lround(qn[k])), 0, g.n[k] - 1);
            genGrad[b] = gradientAtNode<D>(f, cn);
            genProj[b] = projectedHessian<D>(genGrad[b], hessianAtNode<D>(f, cn));
        }
    });
}

template <int D>
typename ContourTracker<D>::Vec ContourTracker<D>::Impl::horizonVelocityAt(const Vec& p, const Vec& xo,
                                                                           const Vec& xoDot) const {
    const HorizonVelocity<D> v = horizonVelocity<D>(*phi, p, xo, xoDot, kappaMinAt(p - xo));
    return v.singular ? Vec(0.0) : v.velocity;
}

template <int D>
typename ContourTracker<D>::Vec ContourTracker<D>::Impl::terminatorVelocityAt(const Vec& p, const Vec& xo,
                                                                              const Vec& xoDot, double* lawSpeed) const {
    if (lawSpeed) *lawSpeed = 0.0;
    Vec gen;
    if (!generatorOf(p, xo, -1, gen)) return Vec(0.0);
    const HorizonVelocity<D> gv = horizonVelocity<D>(*phi, gen, xo, xoDot, kappaMinAt(gen - xo));
    const TerminatorVelocity<D> tv =
        terminatorVelocity<D>(*phi, p, gen, gv.singular ? Vec(0.0) : gv.velocity, xo, xoDot, options.rDotNMin);
    if (tv.singular) return Vec(0.0);
    if (lawSpeed) *lawSpeed = glm::length(tv.velocity);
    return tv.velocity;
}

template <int D>
std::size_t ContourTracker<D>::Impl::contourVelocities(const Vec& xo, const Vec& xoDot, double dt) {
    const bool moving = glm::length(xoDot) > 0.0;
    // The farthest a contour can move in one frame and stay in its band (the band reaches
    // bandCells cells from the contour; the extraction reads the cell around it).
    const double reach = (options.bandCells - 1.0) * h();
    std::atomic<std::size_t> outrun{0};
    auto terminator = [&](const Vec& p) {
        double speed = 0.0;
        const Vec v = terminatorVelocityAt(p, xo, xoDot, &speed);
        if (dt > 0.0 && speed * dt > reach) outrun.fetch_add(1, std::memory_order_relaxed);
        return v;
    };
    if constexpr (D == 2) {
        velocities.horizons.assign(contours.horizons.size(), glm::dvec2(0.0));
        velocities.terminators.assign(contours.terminators.size(), glm::dvec2(0.0));
        if (!moving) return 0;
        for (std::size_t i = 0; i < contours.horizons.size(); ++i)
            velocities.horizons[i] = horizonVelocityAt(contours.horizons[i].point, xo, xoDot);
        for (std::size_t i = 0; i < contours.terminators.size(); ++i)
            velocities.terminators[i] = terminator(contours.terminators[i].point);
    } else {
        // The curves split between the threads (each point's velocity is independent).
        auto fill = [&](const std::vector<ContourCurve3>& curves, std::vector<std::vector<glm::dvec3>>& out, bool horizon) {
            out.resize(curves.size());
            std::size_t points = 0;
            for (std::size_t c = 0; c < curves.size(); ++c) {
                out[c].assign(curves[c].points.size(), glm::dvec3(0.0));
                points += curves[c].points.size();
            }
            if (!moving) return;
            const int th = threadsFor(points * 64, threads());  // ~64 band nodes' work per point
            parallel::runThreads(th, [&](int tid) {
                for (std::size_t c = std::size_t(tid); c < curves.size(); c += std::size_t(th))
                    for (std::size_t k = 0; k < curves[c].points.size(); ++k)
                        out[c][k] = horizon ? horizonVelocityAt(curves[c].points[k], xo, xoDot)
                                            : terminator(curves[c].points[k]);
            });
        };
        fill(contours.horizons, velocities.horizons, true);
        fill(contours.terminators, velocities.terminators, false);
    }
    return outrun.load();
}

template <int D>
ContourTracker<D>::ContourTracker(TrackOptions options) : impl_(std::make_unique<Impl>()) {
    setOptions(options);
}
template <int D>
ContourTracker<D>::~ContourTracker() = default;
template <int D>
ContourTracker<D>::ContourTracker(ContourTracker&&) noexcept = default;
template <int D>
ContourTracker<D>& ContourTracker<D>::operator=(ContourTracker&&) noexcept = default;

template <int D>
void ContourTracker<D>::setOptions(const TrackOptions& options) {
    checkOptions(options);
    impl_->options = options;
    ContourOptions co = options.contours;
    co.terminators = options.contours.terminators && options.advectTerminators;
    impl_->solver.setOptions(co);
    impl_->psiSolver.setOptions(co.sweep);
    impl_->advectH.setOptions(options.advection);
    impl_->advectT.setOptions(options.advection);
}

template <int D>
const ContoursOf<D>& ContourTracker<D>::start(const Field<D>& phi, const Vec& observer, double t,
                                              const MeshBuffers* surface) {
    Impl& m = *impl_;
    checkOptions(m.options);
    if (!std::isfinite(t)) throw InputError("t", "t", "expected a finite time");
    checkObserver(phi, observer);
    const auto t0 = SteadyClock::now();
    // autoStatic's decision outlives a restart on the same phi (the viewer restarts the tracker
    // after a jump or a pause; the cost comparison is about the scene, not the path).
    const bool samePhi = m.phi == &phi && m.phi->values.data() == phi.values.data() && m.phi->grid.n == phi.grid.n;
    m.phi = &phi;
    m.surface = surface;
    m.started = true;
    m.frame = 0;
    m.time = t;
    m.observer = observer;
    m.observerVelocity = Vec(0.0);
    m.reseeds.clear();
    m.reseedPending = false;
    m.lastDrift = 0.0;
    m.advectedSum = 0.0;
    m.advectedFrames = 0;
    if (!samePhi) {
        m.staticFramesLeft = 0;
        m.advectedMean = -1.0;
    }
    m.staticCost = -1.0;
    m.rho = Field<D>();
    m.rhoCurrent = false;
    m.stats = {};
    m.reseed(observer, ReseedCause::Start, 0.0);
    m.stats.t = t;
    m.contourVelocities(observer, Vec(0.0));
    m.stats.totalMs = msSince(t0);
    return m.contours;
}

template <int D>
void ContourTracker<D>::requestReseed(ReseedCause cause) {
    impl_->reseedPending = true;
    impl_->pendingCause = cause;
}

template <int D>
const ContoursOf<D>& ContourTracker<D>::advance(const Vec& x1, double t1) {
    Impl& m = *impl_;
    if (!m.started) throw InputError("t", "advance", "the tracker has not been started (call start() first)");
    if (!std::isfinite(t1) || !(t1 > m.time))
        throw InputError("t", "t", "expected a time after " + std::to_string(m.time) + ", got " + std::to_string(t1));
    checkObserver(*m.phi, x1);
    const auto start = SteadyClock::now();
    const Field<D>& phi = *m.phi;
    const Vec x0 = m.observer;
    const double dt = t1 - m.time;
    const Vec xoDot = (x1 - x0) / dt;
    const bool tilde = m.options.advectTerminators && m.options.contours.terminators;
    const int threadsAll = m.threads();
    m.stats = {};
    m.stats.frame = ++m.frame;
    m.stats.t = t1;
    m.time = t1;
    m.observer = x1;
    m.observerVelocity = xoDot;

    bool done = false;
    bool advected = false;
    if (m.reseedPending) {
        m.reseedPending = false;
        m.reseed(x1, m.pendingCause, m.lastDrift);
        done = true;
    } else if (m.staticFramesLeft > 0) {
        // autoStatic: recomputing is cheaper here (see TrackOptions::autoStatic).
        --m.staticFramesLeft;
        const auto s0 = SteadyClock::now();
        m.solver.solve(phi, x1, m.surface);
        m.hbar = m.solver.hbar();
        if (tilde) m.psiTilde = m.solver.psiTilde();
        m.staticContours = m.solver.contours();
        m.contours = m.staticContours;
        if (m.options.visibleOnly) keepVisible(m.contours);
        m.staticPsi = true;
        m.rhoCurrent = false;
        m.stats.staticMode = true;
        m.stats.staticOutrun = m.staticOutrun;
        m.stats.staticMs = msSince(s0);
        m.staticCost = m.stats.staticMs;
        done = true;
    }

    if (!done) {
        // 1-2. Bands, derivatives, generators.
        auto t0 = SteadyClock::now();
        m.prepareHorizonBand();
        if (tilde) {
            const auto g0 = SteadyClock::now();
            m.buildTildeBand();
            m.generatorSweep(x0);
            m.prepareTildeBand(x0);
            m.stats.generatorMs = msSince(g0);
        }
        m.stats.bandNodes = m.bandH.size();
        m.stats.tildeBandNodes = tilde ? m.bandT.size() : 0;

        // 3. Advection, the velocity at each stage from x_o(s).
        // A terminator band node the law would move farther than the band reaches in this frame
        // (a generator close to the observer: |s| / |s*| large) is held (zero velocity, flagged):
        // it bounds the CFL sub-steps, and a visible contour point that fast re-seeds the next
        // frame (outrunTerminators).
        const double rnMin = m.options.rDotNMin, vMax = (m.options.bandCells - 1.0) * m.h() / dt;
        // One stage's velocities: law(b) sets band node b's and says whether it is singular; the
        // singular count of the stage is returned (the advection calls back on this thread).
        auto stage = [&](std::size_t nb, auto&& law) {
            std::atomic<std::size_t> count{0};
            forBlocks(nb, threadsFor(nb, threadsAll), [&](int, std::size_t b0, std::size_t b1) {
                std::size_t local = 0;
                for (std::size_t b = b0; b < b1; ++b) local += law(b);
                count += local;
            });
            return count.load();
        };
        std::size_t singularH = 0, singularT = 0;
        BandVelocity<D> vH = [&](double s, const NarrowBand<D>& band, std::vector<Vec>& v) {
            const Vec xo = x0 + s * (x1 - x0);
            singularH = stage(band.size(), [&](std::size_t b) {
                const Vec sx = m.posH[b] - xo;
                const HorizonVelocity<D> hv = horizonLaw<D>(m.gradH[b], m.projH[b], sx, xoDot, m.kappaMinAt(sx));
                v[b] = hv.velocity;
                return hv.singular;
            });
        };
        BandVelocity<D> vT = [&](double s, const NarrowBand<D>& band, std::vector<Vec>& v) {
            const Vec xo = x0 + s * (x1 - x0);
            singularT = stage(band.size(), [&](std::size_t b) {
                const Vec sx = m.posT[b] - xo;
                if (m.modeT[b] == TildeMode::OwnHorizon) {
                    const HorizonVelocity<D> hv = horizonLaw<D>(m.gradT[b], m.genProj[b], sx, xoDot, m.kappaMinAt(sx));
                    v[b] = hv.velocity;
                    return hv.singular;
                }
                const Vec sGen = m.genPos[b] - xo;
                const HorizonVelocity<D> gv = horizonLaw<D>(m.genGrad[b], m.genProj[b], sGen, xoDot, m.kappaMinAt(sGen));
                const TerminatorVelocity<D> tv =
                    terminatorLaw<D>(m.gradT[b], sx, sGen, gv.singular ? Vec(0.0) : gv.velocity, xoDot, rnMin);
                const bool jump = glm::length(tv.velocity) > vMax;
                v[b] = jump ? Vec(0.0) : tv.velocity;
                return tv.singular || jump;
            });
        };
        t0 = SteadyClock::now();
        const AdvectionStats sh = m.advectH.advect(m.hbar, m.bandH, vH, dt);
        AdvectionStats st;
        if (tilde && sh.ok) st = m.advectT.advect(m.psiTilde, m.bandT, vT, dt);
        m.stats.advectMs = msSince(t0);
        m.stats.substeps = std::max(sh.substeps, st.substeps);
        m.stats.singularHorizon = singularH;
        m.stats.singularTerminator = singularT;
        if (!sh.ok || !st.ok) {
            m.reseed(x1, ReseedCause::Speed, m.lastDrift);
            done = true;
        }
    }

    if (!done) {
        advected = true;
        // 4. psi at the new observer, the contours of the advected fields.
        auto t0 = SteadyClock::now();
        // One sweep: all threads on large grids (it scales), one on small ones (the pipelined
        // wavefront's hand-offs cost more than the sweep there, much more on a busy machine).
        SweepOptions so = m.options.contours.sweep;
        so.threads = phi.grid.count() < kSweepParallelMin ? 1 : threadsAll;
        m.psiSolver.setOptions(so);
        m.psiSolver.solve(phi, x1);
        m.staticPsi = false;
        m.stats.psiMs = msSince(t0);
        t0 = SteadyClock::now();
        m.contours = m.solver.extract(phi, m.hbar, tilde ? &m.psiTilde : nullptr, m.psiSolver.psi(), m.surface);
        if (m.options.visibleOnly) keepVisible(m.contours);
        m.stats.extractMs = msSince(t0);

        // 5. Drift against the static answer.
        t0 = SteadyClock::now();
        const double hh = m.h();
        const bool fullCheck = m.options.driftCheckEvery > 0 && m.frame % m.options.driftCheckEvery == 0;
        if (fullCheck) {
            const auto s0 = SteadyClock::now();
            m.solver.solve(phi, x1, m.surface);
            m.staticContours = m.solver.contours();
            m.stats.staticMs += msSince(s0);
            ContoursOf<D> ref = m.staticContours;  // the same kind of set as contours()
            if (m.options.visibleOnly) keepVisible(ref);
            m.stats.driftHorizonCells = contourDistance(m.contours.horizons, ref.horizons) / hh;
            if (tilde) m.stats.driftTerminatorCells = contourDistance(m.contours.terminators, ref.terminators) / hh;
        }
        m.stats.checkMs = msSince(t0);
        if (fullCheck) m.staticCost = m.stats.staticMs;  // the latest static solve's cost
        const double drift = std::max(m.stats.driftHorizonCells, m.stats.driftTerminatorCells);
        m.lastDrift = drift;
        if (m.options.driftToleranceCells > 0.0 && drift > m.options.driftToleranceCells) {
            if (fullCheck) {
                // The static solve of this frame is the seed.
                m.hbar = m.solver.hbar();
                if (tilde) m.psiTilde = m.solver.psiTilde();
                m.contours = m.staticContours;
                if (m.options.visibleOnly) keepVisible(m.contours);
                m.staticPsi = true;
                m.stats.reseeded = true;
                m.stats.cause = ReseedCause::Drift;
                m.reseeds.push_back({m.frame, t1, ReseedCause::Drift, drift});
            }
        }
    }
    m.stats.outrunTerminators = m.contourVelocities(x1, xoDot, dt);
    // Terminators that would leave their band in a frame at this speed (a shadow cast far behind
    // its edge moves |s| / |s*| times as fast as the observer): the advection cannot carry them,
    // so the next frame re-seeds (unless the caller asked for another cause).
    // With autoStatic the tracker recomputes for the next kStaticFrames frames instead.
    if (m.stats.outrunTerminators > 0 && tilde && !m.stats.staticMode && !m.reseedPending) {
        if (m.options.autoStatic) {
            m.staticFramesLeft = kStaticFrames;
            m.staticOutrun = true;
            m.advectedSum = 0.0;
            m.advectedFrames = 0;
        } else {
            m.reseedPending = true;
            m.pendingCause = ReseedCause::Speed;
        }
    }
    m.stats.totalMs = msSince(start);
    if (advected && !m.stats.reseeded) {
        m.advectedSum += m.stats.totalMs - m.stats.checkMs;  // the check (its static solve) is not advection
        ++m.advectedFrames;
        m.advectedMean = m.advectedSum / m.advectedFrames;
        // autoStatic: after two advected frames (the first after a seed builds the scratch), or at
        // a check, the mean cost of the advected frames since the last decision against the latest
        // static solve (the seed's or a check's).
        const bool decide = m.advectedFrames >= 2 || (m.options.driftCheckEvery > 0 && m.frame % m.options.driftCheckEvery == 0);
        if (decide && m.options.autoStatic && m.staticCost > 0.0 && m.advectedMean > m.staticCost) {
            m.staticFramesLeft = kStaticFrames;
            m.staticOutrun = false;
            m.advectedSum = 0.0;
            m.advectedFrames = 0;
        }
    }
    m.stats.advectedFrameMs = m.advectedMean;
    m.stats.staticFrameMs = m.staticCost;
    return m.contours;
}

template <int D>
const ContoursOf<D>& ContourTracker<D>::contours() const { return impl_->contours; }
template <int D>
const ContourVelocitiesOf<D>& ContourTracker<D>::velocities() const { return impl_->velocities; }
template <int D>
const ContoursOf<D>& ContourTracker<D>::staticContours() const { return impl_->staticContours; }
template <int D>
const TrackStats& ContourTracker<D>::stats() const { return impl_->stats; }
template <int D>
const std::vector<Reseed>& ContourTracker<D>::reseeds() const { return impl_->reseeds; }
template <int D>
const Field<D>& ContourTracker<D>::hbar() const { return impl_->hbar; }
template <int D>
const Field<D>& ContourTracker<D>::psiTilde() const { return impl_->psiTilde; }
template <int D>
const Field<D>& ContourTracker<D>::psi() const { return impl_->psi(); }
template <int D>
const Field<D>& ContourTracker<D>::generatorDistance() const { return impl_->rho; }
template <int D>
const NarrowBand<D>& ContourTracker<D>::horizonBand() const { return impl_->bandH; }
template <int D>
const NarrowBand<D>& ContourTracker<D>::terminatorBand() const { return impl_->bandT; }
template <int D>
typename ContourTracker<D>::Vec ContourTracker<D>::observer() const { return impl_->observer; }
template <int D>
typename ContourTracker<D>::Vec ContourTracker<D>::observerVelocity() const { return impl_->observerVelocity; }
template <int D>
double ContourTracker<D>::time() const { return impl_->time; }
template <int D>
int ContourTracker<D>::frame() const { return impl_->frame; }
template <int D>
const TrackOptions& ContourTracker<D>::options() const { return impl_->options; }

template class ContourTracker<2>;
template class ContourTracker<3>;

}  // namespace vantage
