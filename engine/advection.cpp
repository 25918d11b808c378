#include "engine/advection.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"
#include "engine/timing.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <climits>
#include <cmath>
#include <exception>
#include <string>

namespace vantage {

namespace {

template <int D>
bool sameGrid(const Grid<D>& a, const Grid<D>& b) {
    return a.n == b.n && a.origin == b.origin && a.spacing == b.spacing;
}

// The WENO5 approximation from five divided differences v1..v5 ordered toward the node from the
// upwind side (Osher & Fedkiw eq. 3.25-3.33): the three ENO candidates phi_k (eq. 3.25-3.27),
// their smoothness S_k (eq. 3.28-3.30), the weights alpha_k = c_k / (S_k + eps)^2 with
// c = (0.1, 0.6, 0.3) and eps = 1e-6 max v_k^2 + 1e-99 (eq. 3.31-3.33). The normalised weights do
// not change when every S_k and eps are scaled alike, so they are computed from S_k and eps times
// a power of two near 1 / max v^2 (no overflow for any float data, and one division in all
// instead of four), and without branches, so that the batched loop of the advection vectorises:
// all v_k = 0 gives candidates 0 and equal weights, 0; the scaled eps is capped at 1e3 (reached
// only for max |v| < 1e-51, where the weights are within 15 % of the linear ones c_k either way)
// so that the products below stay finite.
inline double weno5(double v1, double v2, double v3, double v4, double v5) {
    const double vmax2 = std::max(std::max(std::max(v1 * v1, v2 * v2), std::max(v3 * v3, v4 * v4)), v5 * v5);
    const double phi1 = v1 * (1.0 / 3.0) - v2 * (7.0 / 6.0) + v3 * (11.0 / 6.0);
    const double phi2 = -v2 * (1.0 / 6.0) + v3 * (5.0 / 6.0) + v4 * (1.0 / 3.0);
    const double phi3 = v3 * (1.0 / 3.0) + v4 * (5.0 / 6.0) - v5 * (1.0 / 6.0);
    const double a1 = v1 - 2.0 * v2 + v3, b1 = v1 - 4.0 * v2 + 3.0 * v3;
    const double a2 = v2 - 2.0 * v3 + v4, b2 = v2 - v4;
    const double a3 = v3 - 2.0 * v4 + v5, b3 = 3.0 * v3 - 4.0 * v4 + v5;
    // inv: a power of two near 1 / vmax2 (any positive factor scales S_k and eps alike and leaves
    // the weights unchanged; a power of two from the exponent bits costs no division). vmax2 = 0
    // or subnormal: 2^1023, then the cap on epsN.
    const std::uint64_t e = (std::bit_cast<std::uint64_t>(vmax2) >> 52) & 0x7ff;
    const double inv = std::bit_cast<double>((std::uint64_t(2046) - std::min<std::uint64_t>(e, 2045)) << 52);
    const double epsN = std::min(1e-6 * (vmax2 * inv) + 1e-99 * inv, 1e3);
    const double q1 = ((13.0 / 12.0) * a1 * a1 + 0.25 * b1 * b1) * inv + epsN;
    const double q2 = ((13.0 / 12.0) * a2 * a2 + 0.25 * b2 * b2) * inv + epsN;
    const double q3 = ((13.0 / 12.0) * a3 * a3 + 0.25 * b3 * b3) * inv + epsN;
    // alpha_k times (q1 q2 q3)^2: q_k in [1e-6, 1e3 + 67], so the products stay in range.
    const double s1 = q1 * q1, s2 = q2 * q2, s3 = q3 * q3;
    const double w1 = 0.1 * s2 * s3, w2 = 0.6 * s1 * s3, w3 = 0.3 * s1 * s2;
    return (w1 * phi1 + w2 * phi2 + w3 * phi3) / (w1 + w2 + w3);
}

// The six stencil values of the upwind WENO5 derivative along one axis (stride s) at node p,
// coordinate c of n, a0..a5 at p + dir*3, p + dir*2, ..., p - dir*2 (dir = -1: u^- from nodes
// p-3..p+2; dir = +1: u^+ from p+3..p-2), into out[0], out[step], ..., out[5 step]: inside the
// grid by offsets, at the faces the missing nodes repeat the face node. Then u^- = weno5(v) with
// v_j = (a_j - a_{j-1}) / h, and u^+ = weno5 of the differences in the order of Osher & Fedkiw,
// (a_{j-1} - a_j) / h, which is -weno5(v) (weno5 is odd): upwindSign.
inline void gatherStencil(const float* u, std::size_t p, std::ptrdiff_t s, int c, int n, int dir, bool inside,
                          double* out, std::size_t step) {
    if (inside) {
        const float* q = u + p;
        const std::ptrdiff_t t = dir * s;
        out[0] = q[3 * t], out[step] = q[2 * t], out[2 * step] = q[t];
        out[3 * step] = q[0], out[4 * step] = q[-t], out[5 * step] = q[-2 * t];
        return;
    }
    for (int k = 0; k < 6; ++k) {
        const int cc = std::clamp(c + dir * (3 - k), 0, n - 1);
        out[std::size_t(k) * step] = u[std::ptrdiff_t(p) + std::ptrdiff_t(cc - c) * s];
    }
}

inline double wenoOfStencil(const double* a, std::size_t step, double ih) {
    const double a0 = a[0], a1 = a[step], a2 = a[2 * step], a3 = a[3 * step], a4 = a[4 * step], a5 = a[5 * step];
    return weno5((a1 - a0) * ih, (a2 - a1) * ih, (a3 - a2) * ih, (a4 - a3) * ih, (a5 - a4) * ih);
}

inline double upwindSign(int dir) { return dir < 0 ? 1.0 : -1.0; }

// Nodes per batch of the advection kernel: the stencils of a batch are gathered, then WENO5 runs
// over them in one branch-free loop (vectorised). Thread blocks start at multiples of it, so a
// node is computed the same way whatever the thread count.
constexpr std::size_t kBatch = 64;

// Splits [0, n) into `threads` contiguous blocks of whole batches: block t starts at batch
// nb t / T (nb the number of batches).
inline std::size_t blockBegin(std::size_t n, int t, int threads) {
    const std::size_t nb = (n + kBatch - 1) / kBatch;
    return std::min(n, nb * std::size_t(t) / std::size_t(threads) * kBatch);
}

// Threads worth using for n items (a block of fewer than ~4096 nodes costs less than a thread).
inline int threadsFor(int requested, std::size_t n) {
    const int t = parallel::resolveThreads(requested);
    return std::max(1, std::min<int>(t, int(std::min<std::size_t>(n / 4096, 1024))));
}

// A barrier for a fixed set of threads that reuses itself phase after phase, allocation free:
// the last to arrive resets the count and bumps the phase; the others spin briefly, then sleep
// on the phase (futex), so that a waiter does not burn the time slice of the thread it waits
// for when the cores are shared. The arrivals' RMWs form a release sequence that the last
// arrival acquires, and the waiters acquire the phase it releases: everything written before
// arriving is visible after the barrier.
class SpinBarrier {
public:
    explicit SpinBarrier(int threads) : threads_(threads) {}
    void arriveAndWait() {
        if (threads_ <= 1) return;
        const int phase = phase_.load(std::memory_order_acquire);
        if (count_.fetch_add(1, std::memory_order_acq_rel) + 1 == threads_) {
            count_.store(0, std::memory_order_relaxed);
            phase_.fetch_add(1, std::memory_order_acq_rel);
            phase_.notify_all();
            return;
        }
        for (int spins = 0; spins < 2000; ++spins) {
            if (phase_.load(std::memory_order_acquire) != phase) return;
#if defined(__x86_64__) || defined(__i386__)
            _mm_pause();
#endif
        }
        while (phase_.load(std::memory_order_acquire) == phase) phase_.wait(phase, std::memory_order_acquire);
    }

private:
    const int threads_;
    alignas(64) std::atomic<int> count_{0};
    alignas(64) std::atomic<int> phase_{0};
};

template <int D>
bool stencilInside(const typename Grid<D>::IVec& c, const Grid<D>& g) {
    for (int a = 0; a < D; ++a)
        if (c[a] < 3 || c[a] > g.n[a] - 4) return false;
    return true;
}

}  // namespace

void checkOptions(const AdvectionOptions& options) {
    if (!(std::isfinite(options.cfl) && options.cfl > 0.0 && options.cfl <= 1.0))
        throw InputError("cfl", "cfl", "expected a number in (0, 1], got " + formatNumber(options.cfl));
    if (options.maxSubsteps < 1)
        throw InputError("maxSubsteps", "maxSubsteps", "expected an integer >= 1, got " + std::to_string(options.maxSubsteps));
    if (options.threads < 0)
        throw InputError("threads", "threads", "expected an integer >= 0 (0: all hardware threads), got " +
                                                   std::to_string(options.threads));
}

template <int D>
void weno5Derivatives(const Field<D>& u, const typename Grid<D>::IVec& c, int a, double& minus, double& plus) {
    const Grid<D>& g = u.grid;
    const std::size_t p = g.index(c);
    const double ih = 1.0 / g.spacing[a];
    const std::ptrdiff_t s = g.stride(a);
    const bool inside = c[a] >= 3 && c[a] <= g.n[a] - 4;
    double st[6];
    gatherStencil(u.values.data(), p, s, c[a], g.n[a], -1, inside, st, 1);
    minus = upwindSign(-1) * wenoOfStencil(st, 1, ih);
    gatherStencil(u.values.data(), p, s, c[a], g.n[a], +1, inside, st, 1);
    plus = upwindSign(+1) * wenoOfStencil(st, 1, ih);
}

template <int D>
void buildNarrowBand(const Field<D>& u, const Field<D>* phi, double bandCells, NarrowBand<D>& band, int threads) {
    const Grid<D>& g = u.grid;
    if (u.values.size() != g.count()) throw InputError("narrow band: u does not fit its grid", "u");
    if (phi && (!sameGrid(phi->grid, g) || phi->values.size() != g.count()))
        throw InputError("narrow band: phi's grid differs from u's", "phi");
    if (!(std::isfinite(bandCells) && bandCells > 0.0))
        throw InputError("bandCells", "bandCells", "expected a finite number > 0, got " + formatNumber(bandCells));
    const double w = bandCells * g.minSpacing();
    const std::size_t nx = std::size_t(g.n[0]), rows = g.count() / nx;
    const float* U = u.values.data();
    const float* P = phi ? phi->values.data() : nullptr;

    // Rows [r0, r1) into out, in index order.
    // Rows [r0, r1) into out, in index order. Per row the y (and z) neighbours' rows and the
    // factors 1 / (steps h) are fixed (one-sided at the faces), so the flags of a row come from a
    // branch-free loop (it vectorises); the x faces are done apart; then the flagged nodes are
    // appended.
    auto scan = [&](std::size_t r0, std::size_t r1, std::vector<std::uint32_t>& out) {
        std::vector<std::uint8_t> flags(nx);
        const double fx = 1.0 / g.spacing[0], fx2 = 0.5 / g.spacing[0];
        for (std::size_t r = r0; r < r1; ++r) {
            const typename Grid<D>::IVec c = g.coord(r * nx);
            const float* row = U + r * nx;
            const float* lo[D];
            const float* hi[D];
            double f[D];
            lo[0] = hi[0] = row;
            f[0] = 0.0;
            for (int a = 1; a < D; ++a) {
                const std::ptrdiff_t s = g.stride(a);
                lo[a] = c[a] > 0 ? row - s : row;
                hi[a] = c[a] < g.n[a] - 1 ? row + s : row;
                f[a] = 1.0 / (double((hi[a] - lo[a]) / s) * g.spacing[a]);
            }
            const float* prow = P ? P + r * nx : nullptr;
            auto flag = [&]<bool Tube>(int i, double dx) {
                double len2 = dx * dx;
                for (int a = 1; a < D; ++a) {
                    const double d = (double(hi[a][i]) - double(lo[a][i])) * f[a];
                    len2 += d * d;
                }
                const double up = std::abs(double(row[i]));
                // |u| finite (NaN fails the comparisons), within the tube when there is one.
                bool in = (up <= 3.5e38) & (up <= w * std::sqrt(len2));
                if constexpr (Tube) in = in & (std::abs(double(prow[i])) <= w);
                return std::uint8_t(in);
            };
            auto flagRow = [&]<bool Tube>() {
                const int n0 = g.n[0];
                flags[0] = flag.template operator()<Tube>(0, (double(row[1]) - double(row[0])) * fx);
                for (int i = 1; i < n0 - 1; ++i)
                    flags[std::size_t(i)] = flag.template operator()<Tube>(i, (double(row[i + 1]) - double(row[i - 1])) * fx2);
                flags[std::size_t(n0 - 1)] = flag.template operator()<Tube>(n0 - 1, (double(row[n0 - 1]) - double(row[n0 - 2])) * fx);
            };
            if (prow) flagRow.template operator()<true>();
            else flagRow.template operator()<false>();
            const int n0 = g.n[0];
            const std::uint32_t base = std::uint32_t(r * nx);
            for (int i = 0; i < n0; ++i)
                if (flags[std::size_t(i)]) out.push_back(base + std::uint32_t(i));
        }
    };

    band.grid = g;
    band.nodes.clear();
    threads = std::max(1, std::min<int>(parallel::resolveThreads(threads), int(std::max<std::size_t>(rows / 16, 1))));
    if (threads == 1) {
        scan(0, rows, band.nodes);
        return;
    }
    std::vector<std::vector<std::uint32_t>> parts(std::size_t(threads - 1));
    std::vector<std::uint32_t>& first = band.nodes;
    parallel::runThreads(threads, [&](int tid) {
        scan(blockBegin(rows, tid, threads), blockBegin(rows, tid + 1, threads), tid == 0 ? first : parts[std::size_t(tid - 1)]);
    });
    std::size_t total = first.size();
    for (const auto& q : parts) total += q.size();
    band.nodes.reserve(total);
    for (const auto& q : parts) band.nodes.insert(band.nodes.end(), q.begin(), q.end());
}

template <int D>
Advector<D>::Advector(const AdvectionOptions& options) : options_(options) {
    checkOptions(options_);
}

template <int D>
void Advector<D>::setOptions(const AdvectionOptions& options) {
    checkOptions(options);
    options_ = options;
}

template <int D>
AdvectionStats Advector<D>::advect(Field<D>& u, const NarrowBand<D>& band, const BandVelocity<D>& velocity, double dt) {
    const auto t0 = SteadyClock::now();
    const Grid<D>& g = u.grid;
    if (!sameGrid(band.grid, g) || u.values.size() != g.count())
        throw InputError("advection: the band's grid differs from u's (or u does not fit its grid)", "u");
    if (!band.nodes.empty() && band.nodes.back() >= g.count())
        throw InputError("advection: the band's nodes do not fit u's grid", "u");
    if (!(std::isfinite(dt) && dt >= 0.0))
        throw InputError("dt", "dt", "expected a finite number >= 0, got " + formatNumber(dt));

    AdvectionStats st;
    const std::size_t N = band.size();
    st.bandNodes = N;
    if (N == 0) {
        st.ms = msSince(t0);
        return st;
    }
    const int threads = threadsFor(options_.threads, N);
    if (partial_.size() < std::size_t(threads)) partial_.resize(std::size_t(threads));
    for (int t = 0; t < threads; ++t) partial_[std::size_t(t)] = Partial{};
    velocity_.resize(N);
    u0_.resize(N);
    next_.resize(N);
    interior_.resize(N);

    using Vec = typename Grid<D>::Vec;
    const std::uint32_t* nodes = band.nodes.data();
    Vec* V = velocity_.data();
    float* U = u.values.data();
    float* U0 = u0_.data();
    float* NX = next_.data();
    std::uint8_t* IN = interior_.data();
    double ih[D];
    std::ptrdiff_t stride[D];
    for (int a = 0; a < D; ++a) {
        ih[a] = 1.0 / g.spacing[a];
        stride[a] = g.stride(a);
    }

    // Non-finite components to 0, counted into the thread's partial.
    auto sanitize = [&](Vec& v, Partial& part) {
        for (int a = 0; a < D; ++a)
            if (!std::isfinite(v[a])) {
                v[a] = 0.0;
                ++part.nonFinite;
            }
    };

    auto callVelocity = [&](double s) {
        velocity(s, band, velocity_);
        ++st.velocityCalls;
        if (velocity_.size() != N) throw InputError("advection: the velocity callback resized v", "velocity");
    };

    // After the velocity at s = 0: sanitised, the CFL rate, and which nodes have their whole
    // stencil inside the grid (the band is fixed for the call).
    auto prepare = [&](int tid, std::size_t k0, std::size_t k1) {
        Partial& part = partial_[std::size_t(tid)];
        // Coordinates by divisions only where the row changes (nodes are sorted).
        const std::size_t nx = std::size_t(g.n[0]);
        std::size_t rowStart = 0;
        typename Grid<D>::IVec c(0);
        for (std::size_t k = k0; k < k1; ++k) {
            sanitize(V[k], part);
            double r = 0.0;
            for (int a = 0; a < D; ++a) r += std::abs(V[k][a]) * ih[a];
            part.rate = std::max(part.rate, r);
            const std::size_t p = nodes[k];
            if (k > k0 && p - rowStart < nx) {
                c[0] = int(p - rowStart);
            } else {
                c = g.coord(p);
                rowStart = p - std::size_t(c[0]);
            }
            IN[k] = stencilInside<D>(c, g) ? 1 : 0;
        }
    };

    // Sub-steps: the smallest n with dt / n * maxRate <= cfl. False: nothing to do (dt = 0 or a
    // zero velocity) or refused.
    int n = 0;
    double h = 0.0;
    auto plan = [&] {
        for (int t = 0; t < threads; ++t) st.maxRate = std::max(st.maxRate, partial_[std::size_t(t)].rate);
        const double cfl = options_.cfl, need = dt * st.maxRate / cfl;
        if (!(need > 0.0)) return false;
        if (!(need <= double(options_.maxSubsteps) + 1.0)) {
            st.ok = false;
            st.substeps = need < double(INT_MAX) ? int(std::ceil(need)) : INT_MAX;
            return false;
        }
        n = std::max(1, int(std::ceil(need)));
        while (dt / n * st.maxRate > cfl) ++n;
        st.substeps = n;
        if (n > options_.maxSubsteps) {
            st.ok = false;
            return false;
        }
        h = dt / n;
        return true;
    };

    // One stage on the nodes [k0, k1): L(u) = -sum_a v_a u_a (u_a the upwind WENO5 derivative;
    // v_a = 0 contributes nothing) from the current u, combined with u0 into NX (u is written
    // only once every node's L is done: the stencils read the band's neighbours).
    //   stage 1: u1 = u0 + h L(u0)
    //   stage 2: u2 = 3/4 u0 + 1/4 (u1 + h L(u1))
    //   stage 3: u3 = 1/3 u0 + 2/3 (u2 + h L(u2))
    auto stage = [&](int tid, std::size_t k0, std::size_t k1, int which, bool sanitizeV) {
        Partial& part = partial_[std::size_t(tid)];
        // Per batch: the stencils (A[j][e], e = node * D + axis, j = 0..5), |v_a| and 1 / h_a per
        // entry; then WENO5 over the entries; then L and the stage.
        constexpr std::size_t E = kBatch * D;
        alignas(64) double A[6 * E];
        alignas(64) double W[E], IH[E], R[E];
        for (std::size_t kb = k0; kb < k1; kb += kBatch) {
            const std::size_t m = std::min(kBatch, k1 - kb);
            for (std::size_t j = 0; j < m; ++j) {
                const std::size_t k = kb + j, p = nodes[k];
                Vec& v = V[k];
                if (sanitizeV) sanitize(v, part);
                const bool inside = IN[k] != 0;
                typename Grid<D>::IVec c(0);
                if (!inside) c = g.coord(p);
                for (int a = 0; a < D; ++a) {
                    const std::size_t e = j * D + std::size_t(a);
                    const double va = v[a];
                    // v_a > 0: u^- (dir -1), and -v_a u^- = -|v_a| weno5; v_a < 0: u^+ (dir +1),
                    // -v_a u^+ = -|v_a| weno5 too.
                    const int dir = va > 0.0 ? -1 : 1;
                    W[e] = std::abs(va);
                    IH[e] = ih[a];
                    gatherStencil(U, p, stride[a], c[a], g.n[a], dir, inside, A + e, E);
                }
            }
            const std::size_t me = m * D;
            for (std::size_t e = 0; e < me; ++e) {
                const double w = wenoOfStencil(A + e, E, IH[e]);
                const double prod = W[e] * w;
                R[e] = W[e] > 0.0 ? prod : 0.0;  // v_a = 0 contributes nothing
            }
            for (std::size_t j = 0; j < m; ++j) {
                const std::size_t k = kb + j, p = nodes[k];
                double L = -R[j * D];
                for (int a = 1; a < D; ++a) L -= R[j * D + std::size_t(a)];
                const double uc = U[p];
                if (which == 1) {
                    U0[k] = U[p];
                    NX[k] = float(uc + h * L);
                } else if (which == 2) {
                    NX[k] = float(0.75 * double(U0[k]) + 0.25 * (uc + h * L));
                } else {
                    NX[k] = float((1.0 / 3.0) * double(U0[k]) + (2.0 / 3.0) * (uc + h * L));
                }
            }
        }
    };

    // One fork-join for the whole step (threads cost more to start than a small band's stage):
    // thread 0, the caller, makes the velocity calls and the plan while the others wait at a
    // barrier, with u complete (every write of the previous stage done). An exception there
    // ends every thread at that barrier; it is rethrown after the join.
    SpinBarrier sync(threads);
    std::exception_ptr error;
    bool go = true;  // written by thread 0 before a barrier, read by all after it
    parallel::runThreads(threads, [&](int tid) {
        const std::size_t k0 = blockBegin(N, tid, threads), k1 = blockBegin(N, tid + 1, threads);
        auto serial = [&](auto&& f) {
            sync.arriveAndWait();
            if (tid == 0) {
                try {
                    if (!f()) go = false;
                } catch (...) {
                    error = std::current_exception();
                    go = false;
                }
            }
            sync.arriveAndWait();
            return go;
        };
        if (!serial([&] { callVelocity(0.0); return true; })) return;
        prepare(tid, k0, k1);
        if (!serial(plan)) return;
        for (int m = 0; m < n; ++m)
            for (int which = 1; which <= 3; ++which) {
                if (m > 0 || which > 1) {
                    const double s = which == 1 ? double(m) / n : which == 2 ? double(m + 1) / n : (m + 0.5) / n;
                    if (!serial([&] { callVelocity(s); return true; })) return;
                }
                stage(tid, k0, k1, which, m > 0 || which > 1);
                sync.arriveAndWait();
                for (std::size_t k = k0; k < k1; ++k) U[nodes[k]] = NX[k];
            }
    });
    if (error) std::rethrow_exception(error);
    for (int t = 0; t < threads; ++t) st.nonFinite += partial_[std::size_t(t)].nonFinite;
    st.ms = msSince(t0);
    return st;
}

template <int D>
AdvectionStats advect(Field<D>& u, const NarrowBand<D>& band, const BandVelocity<D>& velocity, double dt,
                      const AdvectionOptions& options) {
    Advector<D> advector(options);
    return advector.advect(u, band, velocity, dt);
}

template class Advector<2>;
template class Advector<3>;
template void buildNarrowBand<2>(const Field2&, const Field2*, double, NarrowBand<2>&, int);
template void buildNarrowBand<3>(const Field3&, const Field3*, double, NarrowBand<3>&, int);
template AdvectionStats advect<2>(Field2&, const NarrowBand<2>&, const BandVelocity<2>&, double, const AdvectionOptions&);
template AdvectionStats advect<3>(Field3&, const NarrowBand<3>&, const BandVelocity<3>&, double, const AdvectionOptions&);
template void weno5Derivatives<2>(const Field2&, const Grid2::IVec&, int, double&, double&);
template void weno5Derivatives<3>(const Field3&, const Grid3::IVec&, int, double&, double&);

}  // namespace vantage
