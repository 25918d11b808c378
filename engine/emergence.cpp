// Emergence-time estimates (paper §3.6, Figs. 18-19): see engine/emergence.h for the definitions
// of the clearance g_k(t) and the two estimates.
#include "engine/emergence.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <variant>

namespace vantage {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <int D>
struct SurfaceSample {
    typename Grid<D>::Vec y{0.0};  // on the surface
    typename Grid<D>::Vec n{0.0};  // outward unit normal there
};

// A ball: equally spaced on the circle (2D), a Fibonacci sphere (3D).
template <int D>
void ballSamples(const Ball<D>& b, int count, std::vector<SurfaceSample<D>>& out) {
    using Vec = typename Grid<D>::Vec;
    for (int i = 0; i < count; ++i) {
        Vec n(0.0);
        if constexpr (D == 2) {
            const double a = 2.0 * std::numbers::pi * i / count;
            n = Vec(std::cos(a), std::sin(a));
        } else {
            const double z = 1.0 - (2.0 * i + 1.0) / count;
            const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
            const double a = std::numbers::pi * (3.0 - std::sqrt(5.0)) * i;  // the golden angle
            n = Vec(rho * std::cos(a), rho * std::sin(a), z);
        }
        out.push_back({b.center + b.radius * n, n});
    }
}

// A box: a regular grid of points on each face (its edges and corners included, so that a point
// on an edge appears once per face, with that face's normal), about `count` in all, shared out by
// the faces' measures (lengths in 2D, areas in 3D); at least 2 points per axis of a face.
template <int D>
void boxSamples(const Box<D>& b, int count, std::vector<SurfaceSample<D>>& out) {
    using Vec = typename Grid<D>::Vec;
    const Vec e = b.max - b.min;
    // The measure of a face normal to axis a: the product of the other extents.
    auto faceMeasure = [&](int a) {
        double m = 1.0;
        for (int c = 0; c < D; ++c)
            if (c != a) m *= e[c];
        return m;
    };
    double total = 0.0;
    for (int a = 0; a < D; ++a) total += 2.0 * faceMeasure(a);
    for (int a = 0; a < D; ++a) {
        const double share = total > 0.0 ? count * faceMeasure(a) / total : count / (2.0 * D);
        for (int side = 0; side < 2; ++side) {
            Vec n(0.0);
            n[a] = side == 0 ? -1.0 : 1.0;
            const double fixed = side == 0 ? b.min[a] : b.max[a];
            if constexpr (D == 2) {
                const int c = 1 - a;
                const int m = std::max(2, int(std::lround(share)) + 1);
                for (int i = 0; i < m; ++i) {
                    Vec y(0.0);
                    y[a] = fixed;
                    y[c] = b.min[c] + e[c] * i / (m - 1);
                    out.push_back({y, n});
                }
            } else {
                const int c0 = (a + 1) % 3, c1 = (a + 2) % 3;
                // m0 x m1 points with m0 / m1 about e[c0] / e[c1] and m0 m1 about the share.
                const double ratio = e[c1] > 0.0 ? e[c0] / e[c1] : 1.0;
                const int m0 = std::max(2, int(std::lround(std::sqrt(std::max(share, 1.0) * ratio))) + 1);
                const int m1 = std::max(2, int(std::lround(std::max(share, 1.0) / std::max(1, m0 - 1))) + 1);
                for (int i = 0; i < m0; ++i)
                    for (int j = 0; j < m1; ++j) {
                        Vec y(0.0);
                        y[a] = fixed;
                        y[c0] = b.min[c0] + e[c0] * i / (m0 - 1);
                        y[c1] = b.min[c1] + e[c1] * j / (m1 - 1);
                        out.push_back({y, n});
                    }
            }
        }
    }
}

template <int D>
std::vector<SurfaceSample<D>> surfaceSamples(const Primitive<D>& prim, int count) {
    std::vector<SurfaceSample<D>> s;
    if (const auto* ball = std::get_if<Ball<D>>(&prim)) ballSamples<D>(*ball, count, s);
    else boxSamples<D>(std::get<Box<D>>(prim), count, s);
    return s;
}

// Whether the segment [a, b] enters the open interior of a primitive: exactly when the min of its
// signed distance over the segment is < 0 (primitiveMinOnSegment), without the minimisation. A
// ball: the distance from its centre to the segment below the radius. A box: the slab test, the
// parameter interval inside every open slab min < p_a < max meeting [0, 1] in more than a point.
template <int D>
bool segmentBlocked(const Primitive<D>& prim, const typename Grid<D>::Vec& a, const typename Grid<D>::Vec& b) {
    const typename Grid<D>::Vec ab = b - a;
    if (const auto* ball = std::get_if<Ball<D>>(&prim)) {
        const double L2 = glm::dot(ab, ab);
        const double t = L2 > 0.0 ? std::clamp(glm::dot(ball->center - a, ab) / L2, 0.0, 1.0) : 0.0;
        return glm::length(a + t * ab - ball->center) < ball->radius;
    }
    const Box<D>& box = std::get<Box<D>>(prim);
    double t0 = 0.0, t1 = 1.0;
    for (int k = 0; k < D; ++k) {
        if (ab[k] == 0.0) {
            if (!(a[k] > box.min[k] && a[k] < box.max[k])) return false;
            continue;
        }
        double ta = (box.min[k] - a[k]) / ab[k], tb = (box.max[k] - a[k]) / ab[k];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (!(t0 < t1)) return false;
    }
    return true;
}

// The clearance of primitive k from one observer position, over its samples. Keeps, per sample,
// the occluder that blocked it last (tried first next time: the same occluder usually blocks the
// same ray at nearby times) and the sample that was best last time (tried first: it sets a high
// floor early, and the floor prunes the others).
template <int D>
class Clearance {
public:
    using Vec = typename Grid<D>::Vec;
    Clearance(const Occluders<D>& occ, int k, int samples)
        : occ_(occ), k_(k), samples_(surfaceSamples<D>(occ.primitives[std::size_t(k)], samples)),
          blocker_(samples_.size(), -1) {}

    struct Result {
        double g = -kInf;  // max over the facing samples (see evaluate)
        int best = -1;     // the sample that gave it (-1: no facing sample)
    };

    // full: g_k itself (max over the facing samples of the min over the others of their segment
    // minima). !full: only its sign is right: g = 0 at the first sample no occluder hides (its
    // clearance is >= 0, so g >= 0), -inf when every facing sample is hidden (g < 0); a segment is
    // hidden exactly when it enters the open interior of another occluder (segmentBlocked), which
    // is the sign of its clearance without the segment minima.
    Result evaluate(const Vec& x, bool full) {
        Result r;
        const std::size_t n = samples_.size();
        const std::size_t first = best_ < n ? best_ : 0;
        for (std::size_t q = 0; q < n; ++q) {
            const std::size_t s = (first + q) % n;
            const SurfaceSample<D>& smp = samples_[s];
            if (!(glm::dot(smp.y - x, smp.n) < 0.0)) continue;  // faces away (its own body hides it)
            if (!full) {
                if (!blocked(x, s)) {
                    r.g = 0.0;
                    r.best = int(s);
                    break;
                }
                continue;
            }
            const double m = rayClearance(x, s, r.g);
            if (m >= r.g && (m > r.g || r.best < 0)) {
                r.g = m;
                r.best = int(s);
            }
        }
        if (r.best >= 0) best_ = std::size_t(r.best);
        return r;
    }

    const Vec& samplePoint(int s) const { return samples_[std::size_t(s)].y; }

private:
    // min over the occluders j != k of the min of phi_j on [x, y_s]; stops as soon as it drops
    // below `floor` (the sample cannot matter then) and returns that value.
    double rayClearance(const Vec& x, std::size_t s, double floor) {
        const Vec& y = samples_[s].y;
        double m = kInf;
        const int hint = blocker_[s];
        const int np = int(occ_.primitives.size());
        auto visit = [&](int j) {
            double v;
            if (j < np) {
                const Primitive<D>& prim = occ_.primitives[std::size_t(j)];
                // A box lies inside the ball around its centre through its corners, so its signed
                // distance is at least that ball's: when the ball's segment minimum (closed form)
                // is no lower than m, the box's (a golden-section search) cannot lower m.
                if (const auto* box = std::get_if<Box<D>>(&prim)) {
                    const Ball<D> bound{0.5 * (box->min + box->max), 0.5 * glm::length(box->max - box->min)};
                    if (primitiveMinOnSegment<D>(Primitive<D>(bound), x, y) >= m) return false;
                }
                v = primitiveMinOnSegment<D>(prim, x, y);
            } else {
                v = heightfieldGap(j - np, x, y);
            }
            if (v < m) m = v;
            if (m < floor) {
                blocker_[s] = j;
                return true;
            }
            return false;
        };
        if (hint >= 0 && visit(hint)) return m;
        const int total = int(occ_.count());
        for (int j = 0; j < total; ++j)
            if (j != k_ && j != hint && visit(j)) return m;
        return m;
    }

    // Whether [x, y_s] enters another occluder (the one that blocked it last tried first).
    bool blocked(const Vec& x, std::size_t s) {
        const Vec& y = samples_[s].y;
        const int np = int(occ_.primitives.size());
        auto hits = [&](int j) {
            const bool b = j < np ? segmentBlocked<D>(occ_.primitives[std::size_t(j)], x, y)
                                  : heightfieldGap(j - np, x, y) < 0.0;
            if (b) blocker_[s] = j;
            return b;
        };
        const int hint = blocker_[s];
        if (hint >= 0 && hits(hint)) return true;
        const int total = int(occ_.count());
        for (int j = 0; j < total; ++j)
            if (j != k_ && j != hint && hits(j)) return true;
        return false;
    }

    double heightfieldGap(int h, const Vec& x, const Vec& y) const {
        if constexpr (D == 3) {
            const std::size_t nh = occ_.heightfields.size();  // then the meshes (Occluders::count)
            if (std::size_t(h) < nh) return occ_.heightfields[std::size_t(h)].minGapOnSegment(x, y);
            return occ_.meshes[std::size_t(h) - nh].minOnSegment(x, y);
        }
        (void)h, (void)x, (void)y;
        return kInf;
    }

    const Occluders<D>& occ_;
    int k_;
    std::vector<SurfaceSample<D>> samples_;
    std::vector<int> blocker_;
    std::size_t best_ = 0;
};

template <int D>
void checkPoint(const typename Grid<D>::Vec& v, const char* field, const char* what) {
    for (int a = 0; a < D; ++a)
        if (!std::isfinite(v[a]))
            throw InputError(field, what, "coordinate " + std::to_string(a) + " is not a finite number");
}

template <int D>
glm::dvec3 toDvec3(const typename Grid<D>::Vec& v) {
    glm::dvec3 p(0.0);
    for (int a = 0; a < D; ++a) p[a] = v[a];
    return p;
}

}  // namespace

void checkOptions(const EmergenceOptions& o) {
    if (!(std::isfinite(o.lookAhead) && o.lookAhead > 0.0))
        throw InputError("lookAhead", "lookAhead",
                         "expected a positive finite time to look ahead, got " + formatNumber(o.lookAhead));
    if (o.steps < 1)
        throw InputError("steps", "steps", "expected 1 or more, got " + std::to_string(o.steps));
    if (!(std::isfinite(o.timeTolerance) && o.timeTolerance > 0.0 && o.timeTolerance < 1.0))
        throw InputError("timeTolerance", "timeTolerance",
                         "expected a number in (0, 1) (a fraction of lookAhead), got " +
                             formatNumber(o.timeTolerance));
    if (o.samplesPerOccluder < 4)
        throw InputError("samplesPerOccluder", "samplesPerOccluder",
                         "expected 4 or more, got " + std::to_string(o.samplesPerOccluder));
    if (o.threads < 0)
        throw InputError("threads", "threads",
                         "expected 0 (all hardware threads) or more, got " + std::to_string(o.threads));
}

template <int D>
double emergenceClearance(const Occluders<D>& occluders, int k, const typename Grid<D>::Vec& observer,
                          int samplesPerOccluder) {
    if (k < 0 || k >= int(occluders.primitives.size()))
        throw InputError("k", "k",
                         "expected a primitive index 0 .. " + std::to_string(int(occluders.primitives.size()) - 1) +
                             ", got " + std::to_string(k));
    if (samplesPerOccluder < 4)
        throw InputError("samplesPerOccluder", "samplesPerOccluder",
                         "expected 4 or more, got " + std::to_string(samplesPerOccluder));
    checkPoint<D>(observer, "observer", "observer");
    Clearance<D> c(occluders, k, samplesPerOccluder);
    return c.evaluate(observer, /*full=*/true).g;
}

template <int D>
std::vector<Emergence<D>> estimateEmergence(const Occluders<D>& occluders, const typename Grid<D>::Vec& observer,
                                            const typename Grid<D>::Vec& velocity, double t0,
                                            const EmergenceOptions& options) {
    using Vec = typename Grid<D>::Vec;
    checkOptions(options);
    checkPoint<D>(observer, "observer", "observer");
    checkPoint<D>(velocity, "velocity", "velocity");
    if (!std::isfinite(t0)) throw InputError("t0", "t0", "expected a finite time, got " + formatNumber(t0));
    const double phi0 = occluders.phi(observer);
    if (!(phi0 >= 0.0))
        throw InputError("observer " + formatPoint(toDvec3<D>(observer), D) + " is inside an occluder (phi = " +
                             formatNumber(phi0) + " < 0); move it into free space",
                         "observer");

    const int np = int(occluders.primitives.size());
    std::vector<std::optional<Emergence<D>>> found(static_cast<std::size_t>(np));
    auto at = [&](double t) -> Vec { return observer + (t - t0) * velocity; };
    const double dt = options.lookAhead / options.steps;
    const double tol = options.timeTolerance * options.lookAhead;
    // The step of the difference of firstOrderTime: small against the march's steps (g is smooth
    // between the switches of the best sample and of the blocking occluder).
    const double delta = 1e-4 * options.lookAhead;

    auto one = [&](int k) {
        Clearance<D> c(occluders, k, options.samplesPerOccluder);
        const auto r0 = c.evaluate(observer, true);
        if (r0.g >= 0.0) return;  // visible now: not listed
        Emergence<D> e;
        e.occluder = k;
        e.clearance = r0.g;
        if (r0.best >= 0) e.point = c.samplePoint(r0.best);

        // firstOrderTime: one Newton step from t0, -g / g', g' the right derivative (the
        // observer's way ahead) by the one-sided second-order difference (-3 g(t0) + 4 g(t0 + d)
        // - g(t0 + 2 d)) / (2 d). Not a central difference: g is a max over samples, and at t0 it
        // often has a kink (an observer on the axis of a symmetric scene: the best rays above and
        // below trade places, and a central difference reads 0 there).
        if (std::isfinite(r0.g)) {
            const double g1 = c.evaluate(at(t0 + delta), true).g, g2 = c.evaluate(at(t0 + 2.0 * delta), true).g;
            const double slope = (-3.0 * r0.g + 4.0 * g1 - g2) / (2.0 * delta);
            if (std::isfinite(slope) && slope > 0.0) e.firstOrderTime = t0 - r0.g / slope;
        }

        // time: the first root of g after t0, bracketed by the march and refined by bisection on
        // the sign of g (the sign-only evaluation: a sample is dropped at its first blocker).
        double lo = t0;
        for (int i = 1; i <= options.steps; ++i) {
            const double t = i == options.steps ? t0 + options.lookAhead : t0 + i * dt;
            const auto r = c.evaluate(at(t), false);
            if (r.g >= 0.0) {
                double hi = t;
                int best = r.best;
                while (hi - lo > tol) {
                    const double mid = 0.5 * (lo + hi);
                    const auto rm = c.evaluate(at(mid), false);
                    if (rm.g >= 0.0) {
                        hi = mid;
                        best = rm.best;
                    } else {
                        lo = mid;
                    }
                }
                e.time = hi;
                e.point = c.samplePoint(best);
                break;
            }
            lo = t;
        }
        found[std::size_t(k)] = e;
    };

    const int T = std::max(1, std::min(parallel::resolveThreads(options.threads), np));
    std::atomic<int> next{0};
    parallel::runThreads(T, [&](int) {
        for (int k = next.fetch_add(1); k < np; k = next.fetch_add(1)) one(k);
    });
    std::vector<Emergence<D>> out;
    for (auto& f : found)
        if (f) out.push_back(*f);
    return out;
}

template double emergenceClearance<2>(const Occluders<2>&, int, const Grid<2>::Vec&, int);
template double emergenceClearance<3>(const Occluders<3>&, int, const Grid<3>::Vec&, int);
template std::vector<Emergence<2>> estimateEmergence<2>(const Occluders<2>&, const Grid<2>::Vec&, const Grid<2>::Vec&,
                                                        double, const EmergenceOptions&);
template std::vector<Emergence<3>> estimateEmergence<3>(const Occluders<3>&, const Grid<3>::Vec&, const Grid<3>::Vec&,
                                                        double, const EmergenceOptions&);

}  // namespace vantage
