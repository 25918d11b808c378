// Visibility along bending rays (§2.2, eq. 2.8, Fig. 5 of Tsai et al. 2004). See bending_rays.h.
#include "engine/bending_rays.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"
#include "engine/timing.h"
#include "engine/visibility.h"

#include <algorithm>
#include <barrier>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace vantage {

std::string_view rayFieldTypeName(RayField::Type t) {
    switch (t) {
        case RayField::Type::Straight: return "straight";
        case RayField::Type::Arc: return "arc";
        case RayField::Type::Index: return "index";
    }
    return "?";
}

namespace {

[[noreturn]] void raysError(const std::string& what) { throw InputError("rays", "rays", what); }

double norm3(const glm::dvec3& v, int D) {
    double s = 0.0;
    for (int a = 0; a < D; ++a) s += v[a] * v[a];
    return std::sqrt(s);
}

template <int D>
typename Grid<D>::Vec firstD(const glm::dvec3& v) {
    typename Grid<D>::Vec r;
    for (int a = 0; a < D; ++a) r[a] = v[a];
    return r;
}

template <int D>
glm::dvec3 toDvec3(const typename Grid<D>::Vec& p) {
    glm::dvec3 v(0.0);
    for (int a = 0; a < D; ++a) v[a] = p[a];
    return v;
}

// 2 sinh^2(y/2) = cosh(y) - 1 without the cancellation for small y.
inline double coshm1(double y) {
    const double s = std::sinh(0.5 * y);
    return 2.0 * s * s;
}

}  // namespace

void checkRayField(const RayField& f, int D) {
    auto finite = [D](const glm::dvec3& v) {
        for (int a = 0; a < D; ++a)
            if (!std::isfinite(v[a])) return false;
        return true;
    };
    switch (f.type) {
        case RayField::Type::Straight: return;
        case RayField::Type::Arc:
            if (!std::isfinite(f.curvature) || f.curvature < 0.0)
                raysError("curvature: expected a number >= 0, got " + formatNumber(f.curvature));
            if (!finite(f.toward) || !(norm3(f.toward, D) > 0.0))
                raysError("toward: expected a direction of non-zero length");
            return;
        case RayField::Type::Index:
            if (!finite(f.gradient)) raysError("gradient: expected finite numbers");
            if (!std::isfinite(f.n0) || !(f.n0 > 0.0))
                raysError("n0: expected a positive number, got " + formatNumber(f.n0));
            return;
    }
}

// ------------------------------------------------------------------------------ curves

template <int D>
typename RayCurve<D>::Vec RayCurve<D>::point(double t) const {
    t = std::clamp(t, 0.0, 1.0);
    switch (type) {
        case RayField::Type::Straight: return from + t * (to - from);
        case RayField::Type::Arc: {
            // q in [-g, g]; along c: L/2 + sin(q)/K; along nrm: R (cos g - cos q) < 0 (the bulge
            // away from `toward`), written without cancellation.
            const double q = -g + 2.0 * g * t;
            const double alongC = 0.5 * L + std::sin(q) / K;
            const double alongN = -(2.0 / K) * std::sin(0.5 * (g + q)) * std::sin(0.5 * (g - q));
            return from + alongC * c + alongN * nrm;
        }
        case RayField::Type::Index: {
            // The catenary x(tau) = x_o + a(tau) gu + pb tau e (bending_rays.h).
            const double tau = t * tauEnd, y = G * tau;
            const double a = (no * coshm1(y) + pa * std::sinh(y)) / G;
            return from + a * gu + (pb * tau) * e;
        }
    }
    return from;
}

template <int D>
typename RayCurve<D>::Vec RayCurve<D>::tangent(double t) const {
    t = std::clamp(t, 0.0, 1.0);
    switch (type) {
        case RayField::Type::Straight: {
            const double l = glm::length(to - from);
            return l > 0.0 ? (to - from) / l : Vec(0.0);
        }
        case RayField::Type::Arc: {
            const double q = -g + 2.0 * g * t;
            return std::cos(q) * c + std::sin(q) * nrm;
        }
        case RayField::Type::Index: {
            // p = n dx/ds: along gu it is dn/dtau / G = no sinh(G tau) + pa cosh(G tau), along e pb.
            const double y = G * t * tauEnd;
            const Vec p = (no * std::sinh(y) + pa * std::cosh(y)) * gu + pb * e;
            return p / glm::length(p);
        }
    }
    return Vec(0.0);
}

template <int D>
double RayCurve<D>::length() const {
    switch (type) {
        case RayField::Type::Straight: return glm::length(to - from);
        case RayField::Type::Arc: return 2.0 * g / K;
        case RayField::Type::Index: {
            // s = int n dtau = (no sinh(G tau) + pa (cosh(G tau) - 1)) / G.
            const double y = G * tauEnd;
            return (no * std::sinh(y) + pa * coshm1(y)) / G;
        }
    }
    return 0.0;
}

template <int D>
typename RayCurve<D>::Vec RayCurve<D>::pointBack(double sigma) const {
    if (type == RayField::Type::Index) {
        // dtau = ds / n, with n at x (sigma is about one cell: n barely changes over it).
        const double y = G * tauEnd;
        const double nx = no * std::cosh(y) + pa * std::sinh(y);
        return point(tauEnd > 0.0 ? 1.0 - sigma / (nx * tauEnd) : 0.0);
    }
    const double l = length();
    return point(l > 0.0 ? 1.0 - sigma / l : 0.0);
}

template <int D>
RayFieldGeometry<D>::RayFieldGeometry(const RayField& field, const Vec& observer) : field_(field), observer_(observer) {
    checkRayField(field, D);
    if (field.type == RayField::Type::Arc) {
        toward_ = firstD<D>(field.toward);
        toward_ /= glm::length(toward_);
    } else if (field.type == RayField::Type::Index) {
        const Vec g = firstD<D>(field.gradient);
        G_ = glm::length(g);
        if (G_ > 0.0) gu_ = g / G_;
        no_ = field.n0 + glm::dot(g, observer);
        if (!(no_ > 0.0))
            raysError("the refractive index at the observer is " + formatNumber(no_) + " (n0 + gradient . x_o); it must be > 0");
    }
}

template <int D>
RayCurve<D> RayFieldGeometry<D>::curveTo(const Vec& x) const {
    RayCurve<D> cv;
    cv.from = observer_;
    cv.to = x;
    const Vec d = x - observer_;
    const double L = glm::length(d);
    if (L == 0.0) return cv;  // straight, of length 0
    if (field_.type == RayField::Type::Arc) {
        const double K = field_.curvature;
        const Vec c = d / L;
        Vec nrm = toward_ - glm::dot(toward_, c) * c;
        const double nl = glm::length(nrm);
        // K = 0, or x straight along `toward` from x_o (no plane is singled out): straight.
        if (K * L < 1e-12 || nl < 1e-12) return cv;
        if (K * L > 2.0)
            raysError("curvature " + formatNumber(K) + ": no arc of radius " + formatNumber(1.0 / K) +
                      " joins the observer and the point " + formatPoint(toDvec3<D>(x), D) + " (" +
                      formatNumber(L) + " apart; at most the diameter)");
        cv.type = RayField::Type::Arc;
        cv.c = c;
        cv.nrm = nrm / nl;
        cv.K = K;
        cv.L = L;
        cv.g = std::asin(std::min(1.0, 0.5 * K * L));
        return cv;
    }
    if (field_.type == RayField::Type::Index) {
        const double nx = field_.n0 + glm::dot(firstD<D>(field_.gradient), x);
        if (!(nx > 0.0))
            raysError("the refractive index at " + formatPoint(toDvec3<D>(x), D) + " is " + formatNumber(nx) +
                      " (n0 + gradient . x); it must be > 0 on the grid");
        if (G_ * L < 1e-12 * no_) return cv;  // no gradient to speak of: straight
        const double as = glm::dot(d, gu_);
        const Vec bv = d - as * gu_;
        const double bs = glm::length(bv);
        if (bs < 1e-12 * L) return cv;  // along the gradient: the ray is straight
        const double G = G_, no = no_;
        // a at x as a function of the launch angle theta from gu (bending_rays.h), minus a*.
        auto f = [&](double theta) {
            const double s = std::sin(theta);
            const double y = G * bs / (no * s);
            if (!(y < 700.0)) return std::numeric_limits<double>::max();
            return (no * coshm1(y) + no * std::cos(theta) * std::sinh(y)) / G - as;
        };
        // f -> +inf at theta -> 0 (launched along the gradient) and theta -> pi (launched against
        // it: the ray turns back up); its minimum theta_m is the envelope of the rays (a caustic).
        // The direct ray is the root in (0, theta_m].
        const double eps = 1e-12;
        double lo = eps, hi = std::numbers::pi - eps;
        const double phiG = 0.5 * (std::sqrt(5.0) - 1.0);
        double m1 = hi - phiG * (hi - lo), m2 = lo + phiG * (hi - lo);
        double f1 = f(m1), f2 = f(m2);
        for (int it = 0; it < 200 && hi - lo > 1e-13; ++it) {
            // A point with f <= 0 left of the minimum: the root lies before it, no need to go on.
            if (f1 <= 0.0) { hi = m1; break; }
            if (f2 <= 0.0) { hi = m2; break; }
            if (f1 < f2) {
                hi = m2;
                m2 = m1; f2 = f1;
                m1 = hi - phiG * (hi - lo); f1 = f(m1);
            } else {
                lo = m1;
                m1 = m2; f1 = f2;
                m2 = lo + phiG * (hi - lo); f2 = f(m2);
            }
        }
        double tm = hi;
        if (f(tm) > 0.0) {
            tm = 0.5 * (lo + hi);
            if (f(tm) > 0.0)
                raysError("the index field's rays from the observer do not reach the point " +
                          formatPoint(toDvec3<D>(x), D) + " (it lies beyond their envelope: a smaller gradient or a "
                          "smaller domain)");
        }
        // Root of f on (eps, tm]: f(eps) > 0 >= f(tm). Illinois (regula falsi) with bisection steps.
        double a = eps, b = tm, fa = f(a), fb = f(b);
        int side = 0;
        for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
            double m;
            if (fa == std::numeric_limits<double>::max() || it % 4 == 3) m = 0.5 * (a + b);
            else m = (a * fb - b * fa) / (fb - fa);
            if (!(m > a && m < b)) m = 0.5 * (a + b);
            const double fm = f(m);
            if (fm == 0.0) { a = b = m; break; }
            if (fm > 0.0) {
                a = m; fa = fm;
                if (side == -1) fb *= 0.5;
                side = -1;
            } else {
                b = m; fb = fm;
                if (side == 1 && fa != std::numeric_limits<double>::max()) fa *= 0.5;
                side = 1;
            }
        }
        const double theta = b;  // f(b) <= 0: the ray reaches a* by b*
        cv.type = RayField::Type::Index;
        cv.gu = gu_;
        cv.e = bv / bs;
        cv.G = G;
        cv.no = no;
        cv.pa = no * std::cos(theta);
        cv.pb = no * std::sin(theta);
        cv.tauEnd = bs / cv.pb;
        return cv;
    }
    return cv;
}

// ------------------------------------------------------------------------------ the solver

namespace {

// Per-node flags of the sweep.
constexpr std::uint16_t kPositive = 1;       // bits 0..2: d_a > 0 (the upwind node is at a lower index)
constexpr std::uint16_t kZero = 1 << 3;      // bits 3..5: zero weight on axis a (any order fits)
constexpr std::uint16_t kNear = 1 << 6;      // within one cell of the observer: psi(x') = phi(x_o)
constexpr std::uint16_t kOutside = 1 << 7;   // the curve enters the cell from outside the grid
constexpr int kAxisShift = 8;                // bits 8..9: the axis of the upwind face
constexpr std::uint16_t kAll = 1 << 10;      // a seam node: updated in every sweep (see solve)
// Blocks of the parallel sweeps: up to kBlockRow nodes along x (long rows keep the sweep streaming
// through memory), kBlock along the other axes.
constexpr int kBlock = 16;
constexpr int kBlockRow = 256;

// Whether pred(q) holds for a node q of the upwind face that the update of node ci reads (App.
// A.1: axis A one step back, every other axis with a non-zero weight d_b between c_b and
// c_b - sign(d_b)): the 2^(D-1) corners, those of zero weight left out.
template <int D, class Coord, class Pred>
bool anyUpwindRead(const Coord& ci, const float* dv, int A, Pred&& pred) {
    for (int corner = 0; corner < (1 << D); ++corner) {
        if ((corner >> A) & 1) continue;
        auto q = ci;
        q[A] += dv[A] > 0.0f ? -1 : 1;
        bool used = true;
        for (int b = 0; b < D && used; ++b) {
            if (b == A || !((corner >> b) & 1)) continue;
            if (dv[b] == 0.0f) used = false;
            else q[b] += dv[b] > 0.0f ? -1 : 1;
        }
        if (used && pred(q)) return true;
    }
    return false;
}

}  // namespace

template <int D>
struct BendingRaySolver<D>::Impl {
    // Per node: the chord direction to x' in index space, scaled so that its largest component
    // is +-1 (the weights of App. A.1 are then the other components' magnitudes), and flags.
    std::vector<float> dir;
    std::vector<std::uint16_t> flags;
    // Per sweep order: its nodes in blocks (kBlockRow, kBlock), the blocks by wavefront level (see
    // solve).
    struct OrderPlan {
        std::vector<std::uint32_t> nodes;       // the order's non-seam nodes, block after block
        std::vector<std::uint32_t> blockStart;  // per block of the plan: its first entry in nodes (+ end)
        std::vector<std::uint32_t> levelStart;  // per level: its first block (+ end)
        std::vector<std::uint32_t> seams;       // the seam nodes swept after the blocks (see solve)
    };
    std::vector<OrderPlan> plans;
    std::size_t seamCount = 0;
    // What the cached chords were computed for.
    bool valid = false;
    Grid<D> grid;
    Vec observer{0.0};
    RayField field;
    std::size_t outside = 0;
};

template <int D>
BendingRaySolver<D>::BendingRaySolver(RayField field, BendingOptions options)
    : field_(field), options_(options), impl_(std::make_unique<Impl>()) {}
template <int D>
BendingRaySolver<D>::~BendingRaySolver() = default;
template <int D>
BendingRaySolver<D>::BendingRaySolver(BendingRaySolver&&) noexcept = default;
template <int D>
BendingRaySolver<D>& BendingRaySolver<D>::operator=(BendingRaySolver&&) noexcept = default;

template <int D>
void BendingRaySolver<D>::setField(const RayField& f) {
    field_ = f;
}

template <int D>
const Field<D>& BendingRaySolver<D>::solve(const Field<D>& phi, const Vec& observer) {
    if (phi.values.size() != phi.grid.count()) throw InputError("phi: field size does not match its grid", "phi");
    checkObserver(phi, observer);
    const Grid<D>& g = phi.grid;
    const std::size_t N = g.count();
    Impl& im = *impl_;
    stats_ = BendingStats{};

    // The observer in index space.
    Vec o = g.toIndex(observer);

    // ---- per-node chords (kept while grid, observer and field are unchanged)
    const bool same = im.valid && im.grid.n == g.n && im.grid.origin == g.origin && im.grid.spacing == g.spacing &&
                      im.observer == observer && im.field == field_;
    if (!same) {
        auto t0 = SteadyClock::now();
        im.valid = false;
        RayFieldGeometry<D> geo(field_, observer);
        im.dir.assign(N * D, 0.0f);
        im.flags.assign(N, 0);
        const int T = parallel::resolveThreads(options_.threads);
        std::vector<std::size_t> outsideCount(static_cast<std::size_t>(T), 0);
        std::vector<std::string> errors(static_cast<std::size_t>(T));
        parallel::runThreads(T, [&](int tid) {
            try {
                const std::size_t lo = N * std::size_t(tid) / std::size_t(T), hi = N * std::size_t(tid + 1) / std::size_t(T);
                for (std::size_t idx = lo; idx < hi; ++idx) {
                    const auto ci = g.coord(idx);
                    double dist = 0.0;  // max-norm distance to the observer in cells
                    for (int a = 0; a < D; ++a) dist = std::max(dist, std::abs(ci[a] - o[a]));
                    if (dist <= 1.0) {
                        im.flags[idx] = kNear;
                        continue;
                    }
                    const Vec x = g.node(ci);
                    const RayCurve<D> cv = geo.curveTo(x);
                    // One cell back along the tangent (the world length to the upwind face) ...
                    const Vec t = cv.tangent(1.0);
                    double m = 0.0;
                    for (int a = 0; a < D; ++a) m = std::max(m, std::abs(t[a]) / g.spacing[a]);
                    const double sigma = 1.0 / m;
                    // ... then the chord to the curve's point there: x' is taken on that chord.
                    Vec dd = (x - cv.pointBack(sigma)) / g.spacing;
                    int A = 0;
                    for (int a = 1; a < D; ++a)
                        if (std::abs(dd[a]) > std::abs(dd[A])) A = a;
                    if (!(std::abs(dd[A]) > 0.0)) {
                        dd = t / g.spacing;
                        for (int a = 1; a < D; ++a)
                            if (std::abs(dd[a]) > std::abs(dd[A])) A = a;
                    }
                    dd /= std::abs(dd[A]);
                    std::uint16_t fl = std::uint16_t(A << kAxisShift);
                    bool out = false;
                    for (int a = 0; a < D; ++a) {
                        float w = float(dd[a]);
                        if (a == A) w = dd[a] > 0 ? 1.0f : -1.0f;
                        w = std::clamp(w, -1.0f, 1.0f);
                        if (w != 0.0f) {
                            const int back = ci[a] + (w > 0.0f ? -1 : 1);
                            if (back < 0 || back >= g.n[a]) {
                                // Off the grid across the face axis: the curve comes from outside.
                                // Across another axis: x' is clamped onto the grid's side.
                                if (a == A) out = true;
                                else w = 0.0f;
                            }
                        }
                        im.dir[idx * D + std::size_t(a)] = w;
                        if (w > 0.0f) fl |= std::uint16_t(kPositive << a);
                        if (w == 0.0f) fl |= std::uint16_t(kZero << a);
                    }
                    if (out) {
                        fl |= kOutside;
                        ++outsideCount[std::size_t(tid)];
                    }
                    im.flags[idx] = fl;
                }
            } catch (const InputError& e) {
                errors[std::size_t(tid)] = e.reason;
            }
        });
        for (const auto& e : errors)
            if (!e.empty()) throw InputError("rays", "rays", e);
        im.outside = 0;
        for (std::size_t c : outsideCount) im.outside += c;
        // Seams: a node whose upwind face has a node that fits another sweep order (the strips
        // around the observer's axis lines, where the face straddles them; with bent rays also
        // where the curves turn) is updated in every sweep, so that chains of such nodes along
        // a seam settle by Gauss-Seidel within a round instead of one step per round. (Marked in
        // a separate array first: the test reads the neighbours' flags.)
        std::vector<std::uint8_t> seam(N, 0);
        parallel::runThreads(T, [&](int tid) {
            const std::size_t lo = N * std::size_t(tid) / std::size_t(T), hi = N * std::size_t(tid + 1) / std::size_t(T);
            for (std::size_t idx = lo; idx < hi; ++idx) {
                const std::uint16_t fl = im.flags[idx];
                if (fl & (kNear | kOutside)) continue;
                const float* dv = im.dir.data() + idx * D;
                const int A = (fl >> kAxisShift) & 3;
                const auto ci = g.coord(idx);
                const bool isSeam = anyUpwindRead<D>(ci, dv, A, [&](const auto& q) {
                    const std::uint16_t fq = im.flags[g.index(q)];
                    if (fq & kNear) return false;  // fixed values
                    const std::uint16_t free = ((fl >> 3) | (fq >> 3)) & 7;
                    return ((fl ^ fq) & 7 & ~free) != 0;
                });
                seam[idx] = isSeam ? 1 : 0;
            }
        });
        im.seamCount = 0;
        for (std::size_t idx = 0; idx < N; ++idx)
            if (seam[idx]) {
                im.flags[idx] |= kAll;
                ++im.seamCount;
            }
        // The nodes of each sweep order. Order `ord`: axis a ascending where bit a is set; a node
        // fits it when each axis with a non-zero weight has its upwind node earlier in it (seam
        // nodes fit every order). The grid is cut into blocks (rows of up to kBlockRow nodes, cut
        // evenly, by kBlock along the other axes); with block
        // coordinates counted in the order's directions, a fitting node's upwind face lies in its
        // own block or in blocks of a smaller level (the sum of the block coordinates). So the
        // blocks of one level can be swept at the same time (a wavefront), each block in the
        // order's lexicographic order.
        int nb[3] = {1, 1, 1};
        int bs[3] = {1, 1, 1};  // block size per axis
        for (int a = 0; a < D; ++a) {
            // (2D: rows of up to 64, so that a level holds several blocks.)
            const int limit = a == 0 ? (D == 3 ? kBlockRow : 64) : kBlock;
            nb[a] = (g.n[a] + limit - 1) / limit;
            bs[a] = (g.n[a] + nb[a] - 1) / nb[a];
            nb[a] = (g.n[a] + bs[a] - 1) / bs[a];
        }
        const int levels = nb[0] + nb[1] + nb[2] - 2;
        im.plans.assign(std::size_t(1) << D, {});
        parallel::runThreads(std::min(T, 1 << D), [&](int tid) {
            const int TT = std::min(T, 1 << D);
            for (int ord = tid; ord < (1 << D); ord += TT) {
                auto& plan = im.plans[std::size_t(ord)];
                const std::uint16_t want = std::uint16_t(ord);
                auto fits = [&](std::uint16_t fl) {
                    if (fl & (kNear | kOutside | kAll)) return false;
                    const std::uint16_t pos = fl & 7, zero = (fl >> 3) & 7;
                    return ((pos ^ want) & ~zero & ((1 << D) - 1)) == 0;
                };
                bool up[3] = {true, true, true};
                for (int a = 0; a < D; ++a) up[a] = (ord >> a) & 1;
                // Node coordinate along axis a at sweep position p (0 = first in the order).
                auto at = [&](int a, int p) { return up[a] ? p : g.n[a] - 1 - p; };
                // Block coordinates and level of a node, in the order's directions.
                auto blockOf = [&](const auto& c, int (&bc)[3]) {
                    int lv = 0;
                    for (int a = 0; a < 3; ++a) {
                        bc[a] = a < D ? (up[a] ? c[a] : g.n[a] - 1 - c[a]) / bs[a] : 0;
                        lv += bc[a];
                    }
                    return lv;
                };
                // A seam node may read a node downwind of the order. It can be swept in its block
                // when none of its reads lies in another block of the same level (swept at the
                // same time by another thread): reads in its own block come from the same thread,
                // those in other blocks are finished (lower level) or untouched until the next
                // level. The others are swept after the blocks, on one thread.
                auto seamInBlock = [&](std::size_t idx, std::uint16_t fl, int level) {
                    const float* dv = im.dir.data() + idx * D;
                    const int A = (fl >> kAxisShift) & 3;
                    const auto ci = g.coord(idx);
                    int own[3];
                    blockOf(ci, own);
                    return !anyUpwindRead<D>(ci, dv, A, [&](const auto& q) {
                        int bq[3];
                        return blockOf(q, bq) == level && (bq[0] != own[0] || bq[1] != own[1] || bq[2] != own[2]);
                    });
                };
                for (int level = 0; level <= levels; ++level) {
                    plan.levelStart.push_back(std::uint32_t(plan.blockStart.size()));
                    for (int bk = 0; bk < nb[2]; ++bk)
                        for (int bj = 0; bj < nb[1]; ++bj) {
                            const int bi = level - bj - bk;
                            if (bi < 0 || bi >= nb[0]) continue;
                            const std::uint32_t first = std::uint32_t(plan.nodes.size());
                            const int pe[3] = {std::min(g.n[0], (bi + 1) * bs[0]), std::min(g.n[1], (bj + 1) * bs[1]),
                                               D == 3 ? std::min(g.n[D - 1], (bk + 1) * bs[2]) : 1};
                            for (int pk = bk * bs[2]; pk < pe[2]; ++pk)
                                for (int pj = bj * bs[1]; pj < pe[1]; ++pj)
                                    for (int pi = bi * bs[0]; pi < pe[0]; ++pi) {
                                        std::size_t idx;
                                        if constexpr (D == 2) idx = g.index(at(0, pi), at(1, pj));
                                        else idx = g.index(at(0, pi), at(1, pj), at(2, pk));
                                        const std::uint16_t fl = im.flags[idx];
                                        if (fits(fl)) plan.nodes.push_back(std::uint32_t(idx));
                                        else if (fl & kAll) {
                                            if (seamInBlock(idx, fl, level)) plan.nodes.push_back(std::uint32_t(idx));
                                            else plan.seams.push_back(std::uint32_t(idx));
                                        }
                                    }
                            if (plan.nodes.size() > first) plan.blockStart.push_back(first);
                        }
                }
                plan.levelStart.push_back(std::uint32_t(plan.blockStart.size()));
                plan.blockStart.push_back(std::uint32_t(plan.nodes.size()));
            }
        });
        im.grid = g;
        im.observer = observer;
        im.field = field_;
        im.valid = true;
        stats_.fieldMs = msSince(t0);
    }
    stats_.outside = im.outside;
    stats_.seams = im.seamCount;

    // ---- the sweeps
    auto t1 = SteadyClock::now();
    psi_.grid = g;
    psi_.values.assign(N, 0.0f);
    const float phiObs = float(phi.sample(observer));
    float* psi = psi_.values.data();
    const float* ph = phi.values.data();
    const float* dir = im.dir.data();
    const std::uint16_t* flags = im.flags.data();
    // Start above the fixed point (psi = phi), so that every update can only lower a value.
    for (std::size_t i = 0; i < N; ++i) psi[i] = (flags[i] & kNear) ? std::min(ph[i], phiObs) : ph[i];

    std::ptrdiff_t stride[D];
    for (int a = 0; a < D; ++a) stride[a] = g.stride(a);

    auto update = [&](std::size_t idx) -> bool {
        const std::uint16_t fl = flags[idx];
        const float* dv = dir + idx * D;
        const int A = (fl >> kAxisShift) & 3;
        // The upwind face (App. A.1): axis A one step back, the others between x_b and
        // x_b - sign(d_b) with weight |d_b|.
        const std::ptrdiff_t base = std::ptrdiff_t(idx) - (dv[A] > 0.0f ? stride[A] : -stride[A]);
        float val;
        if constexpr (D == 2) {
            const int b = 1 - A;
            const float wb = std::abs(dv[b]);
            const std::ptrdiff_t sb = dv[b] > 0.0f ? -stride[b] : stride[b];
            float acc = (1.0f - wb) * psi[base];
            if (wb != 0.0f) acc += wb * psi[base + sb];
            val = acc;
        } else {
            const int b = A == 0 ? 1 : 0;
            const int e = 3 - A - b;
            const float wb = std::abs(dv[b]), we = std::abs(dv[e]);
            const std::ptrdiff_t sb = dv[b] > 0.0f ? -stride[b] : stride[b];
            const std::ptrdiff_t se = dv[e] > 0.0f ? -stride[e] : stride[e];
            float acc = (1.0f - wb) * (1.0f - we) * psi[base];
            if (wb != 0.0f) acc += wb * (1.0f - we) * psi[base + sb];
            if (we != 0.0f) {
                acc += (1.0f - wb) * we * psi[base + se];
                if (wb != 0.0f) acc += wb * we * psi[base + sb + se];
            }
            val = acc;
        }
        const float nv = std::min(ph[idx], val);
        if (nv < psi[idx]) {
            psi[idx] = nv;
            return true;
        }
        return false;
    };

    // Rounds of the 2^D orders until a round changes nothing. The update is monotone (a minimum
    // of phi and non-negative combinations, rounded) and psi starts at phi, above every fixed
    // point, so any order of updates that runs until nothing changes ends at the same values:
    // the greatest fixed point. The answer therefore depends neither on the blocks nor on the
    // thread count (tests check it); only the round count may.
    const int orders = 1 << D;
    const int T = parallel::resolveThreads(options_.threads);
    bool changed = true;
    int rounds = 0;
    std::vector<std::uint8_t> threadChanged(static_cast<std::size_t>(T));
    while (changed && rounds < options_.maxRounds) {
        ++rounds;
        std::fill(threadChanged.begin(), threadChanged.end(), std::uint8_t(0));
        auto sweepBlocks = [&](const typename Impl::OrderPlan& plan, std::uint32_t b0, std::uint32_t b1, bool& ch) {
            for (std::uint32_t e = plan.blockStart[b0]; e < plan.blockStart[b1]; ++e)
                if (update(plan.nodes[e])) ch = true;
        };
        if (T == 1) {
            bool ch = false;
            for (int ord = 0; ord < orders; ++ord) {
                const auto& plan = im.plans[std::size_t(ord)];
                sweepBlocks(plan, 0, std::uint32_t(plan.blockStart.size() - 1), ch);
                for (const std::uint32_t idx : plan.seams)
                    if (update(idx)) ch = true;
            }
            threadChanged[0] = ch;
        } else {
            std::barrier sync(T);
            parallel::runThreads(T, [&](int tid) {
                bool ch = false;
                for (int ord = 0; ord < orders; ++ord) {
                    const auto& plan = im.plans[std::size_t(ord)];
                    for (std::size_t l = 0; l + 1 < plan.levelStart.size(); ++l) {
                        // This level's blocks, split by entries so that threads get equal work.
                        const std::uint32_t lb = plan.levelStart[l], le = plan.levelStart[l + 1];
                        if (lb == le) continue;
                        const std::uint64_t e0 = plan.blockStart[lb], e1 = plan.blockStart[le];
                        const std::uint64_t want0 = e0 + (e1 - e0) * std::uint64_t(tid) / std::uint64_t(T);
                        const std::uint64_t want1 = e0 + (e1 - e0) * std::uint64_t(tid + 1) / std::uint64_t(T);
                        auto firstBlockAt = [&](std::uint64_t entry) {
                            // the first block of the level starting at or after `entry`
                            return std::uint32_t(std::lower_bound(plan.blockStart.begin() + lb, plan.blockStart.begin() + le,
                                                                  std::uint32_t(entry)) - plan.blockStart.begin());
                        };
                        const std::uint32_t b0 = tid == 0 ? lb : firstBlockAt(want0);
                        const std::uint32_t b1 = tid == T - 1 ? le : firstBlockAt(want1);
                        if (b0 < b1) sweepBlocks(plan, b0, b1, ch);
                        sync.arrive_and_wait();
                    }
                    if (tid == 0)
                        for (const std::uint32_t idx : plan.seams)
                            if (update(idx)) ch = true;
                    sync.arrive_and_wait();
                }
                threadChanged[std::size_t(tid)] = ch;
            });
        }
        changed = std::any_of(threadChanged.begin(), threadChanged.end(), [](std::uint8_t c) { return c != 0; });
    }
    stats_.rounds = rounds;
    stats_.sweeps = rounds * orders;
    stats_.converged = !changed;
    stats_.sweepMs = msSince(t1);
    return psi_;
}

template <int D>
Field<D> computeBendingVisibility(const Field<D>& phi, const typename Grid<D>::Vec& observer, const RayField& field,
                                  BendingStats* stats) {
    BendingRaySolver<D> solver(field);
    solver.solve(phi, observer);
    if (stats) *stats = solver.stats();
    return solver.psi();
}

// ------------------------------------------------------------------------------ references

template <int D>
double minAlongCurve(const Occluders<D>& occ, const RayCurve<D>& curve, double step, const Grid<D>* clip) {
    const double len = curve.length();
    const int n = std::max(2, int(std::ceil(len / step)) + 1);
    double best = std::numeric_limits<double>::infinity();
    int bi = n - 1, first = 0;
    // From x back toward the observer, up to where the curve (last) entered the clip grid.
    for (int i = n - 1; i >= 0; --i) {
        const auto p = curve.point(double(i) / double(n - 1));
        if (clip && !clip->contains(p)) {
            first = i + 1;
            break;
        }
        const double v = occ.phi(p);
        if (v < best) {
            best = v;
            bi = i;
        }
    }
    if (!std::isfinite(best)) return 1e30;  // no occluders
    // Golden-section refinement on the two sample intervals around the smallest sample.
    double lo = double(std::max(first, bi - 1)) / double(n - 1), hi = double(std::min(n - 1, bi + 1)) / double(n - 1);
    const double r = 0.5 * (std::sqrt(5.0) - 1.0);
    double m1 = hi - r * (hi - lo), m2 = lo + r * (hi - lo);
    double f1 = occ.phi(curve.point(m1)), f2 = occ.phi(curve.point(m2));
    for (int it = 0; it < 50; ++it) {
        if (f1 < f2) {
            hi = m2; m2 = m1; f2 = f1;
            m1 = hi - r * (hi - lo); f1 = occ.phi(curve.point(m1));
        } else {
            lo = m1; m1 = m2; f1 = f2;
            m2 = lo + r * (hi - lo); f2 = occ.phi(curve.point(m2));
        }
    }
    return std::min({best, f1, f2});
}

template <int D>
Field<D> exactBendingVisibility(const Grid<D>& grid, const Occluders<D>& occ, const typename Grid<D>::Vec& observer,
                                const RayField& field, int threads) {
    checkObserver<D>(grid, occ, observer);
    RayFieldGeometry<D> geo(field, observer);
    Field<D> psi(grid);
    const double step = grid.minSpacing() / 8.0;
    const int T = parallel::resolveThreads(threads);
    const std::size_t N = grid.count();
    std::vector<std::string> errors(static_cast<std::size_t>(T));
    parallel::runThreads(T, [&](int tid) {
        try {
            const std::size_t lo = N * std::size_t(tid) / std::size_t(T), hi = N * std::size_t(tid + 1) / std::size_t(T);
            for (std::size_t idx = lo; idx < hi; ++idx)
                psi[idx] = float(minAlongCurve<D>(occ, geo.curveTo(grid.node(grid.coord(idx))), step));
        } catch (const InputError& e) {
            errors[std::size_t(tid)] = e.reason;
        }
    });
    for (const auto& e : errors)
        if (!e.empty()) throw InputError("rays", "rays", e);
    return psi;
}

template struct RayCurve<2>;
template struct RayCurve<3>;
template class RayFieldGeometry<2>;
template class RayFieldGeometry<3>;
template class BendingRaySolver<2>;
template class BendingRaySolver<3>;
template Field<2> computeBendingVisibility<2>(const Field<2>&, const Grid<2>::Vec&, const RayField&, BendingStats*);
template Field<3> computeBendingVisibility<3>(const Field<3>&, const Grid<3>::Vec&, const RayField&, BendingStats*);
template double minAlongCurve<2>(const Occluders<2>&, const RayCurve<2>&, double, const Grid<2>*);
template double minAlongCurve<3>(const Occluders<3>&, const RayCurve<3>&, double, const Grid<3>*);
template Field<2> exactBendingVisibility<2>(const Grid<2>&, const Occluders<2>&, const Grid<2>::Vec&, const RayField&, int);
template Field<3> exactBendingVisibility<3>(const Grid<3>&, const Occluders<3>&, const Grid<3>::Vec&, const RayField&, int);

}  // namespace vantage
