// Tests of engine/advection.h (level-set advection on a narrow band, paper §3.4): the WENO5
// one-sided derivatives (5th order on a smooth function, exact on a linear one, exact from the
// smooth side of a kink), the TVD RK3 stage times (a plane moved by a time-varying velocity lands
// where the integral of the velocity puts it), a circle translated and a sphere rotated (zero set
// against the exact one, the error falling as the grid is refined), refusal, the band's outside
// untouched, thread-count invariance, non-finite velocities, and the InputErrors.
#include "engine/advection.h"

#include "engine/error.h"
#include "input_error_of.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <vector>

using namespace vantage;
using vantage::testing::inputErrorOf;

namespace {

constexpr double kPi = 3.14159265358979323846;

template <int D>
Field<D> sampled(const Grid<D>& g, const std::function<double(typename Grid<D>::Vec)>& f) {
    Field<D> out(g);
    for (std::size_t i = 0; i < g.count(); ++i) out.values[i] = float(f(g.node(g.coord(i))));
    return out;
}

// A velocity the same at every node: v(s) for the step's fraction s.
template <int D>
BandVelocity<D> uniformVelocity(std::function<typename Grid<D>::Vec(double)> v) {
    return [v](double s, const NarrowBand<D>&, std::vector<typename Grid<D>::Vec>& out) {
        std::fill(out.begin(), out.end(), v(s));
    };
}

// A velocity given as a function of the node's position (steady).
template <int D>
BandVelocity<D> fieldVelocity(std::function<typename Grid<D>::Vec(typename Grid<D>::Vec)> v) {
    return [v](double, const NarrowBand<D>& band, std::vector<typename Grid<D>::Vec>& out) {
        for (std::size_t k = 0; k < band.size(); ++k) out[k] = v(band.grid.node(band.grid.coord(band.nodes[k])));
    };
}

// Observed order of convergence between successive refinements (h halves).
struct Orders {
    std::vector<double> errors, hs;
    void add(double e, double h) { errors.push_back(e), hs.push_back(h); }
    double order(std::size_t i) const { return std::log(errors[i - 1] / errors[i]) / std::log(hs[i - 1] / hs[i]); }
};

// Points of {u = 0} on the grid's edges (linear interpolation between nodes of opposite sign).
template <int D>
std::vector<typename Grid<D>::Vec> zeroCrossings(const Field<D>& u) {
    const Grid<D>& g = u.grid;
    std::vector<typename Grid<D>::Vec> pts;
    for (std::size_t p = 0; p < g.count(); ++p) {
        const auto c = g.coord(p);
        for (int a = 0; a < D; ++a) {
            if (c[a] + 1 >= g.n[a]) continue;
            const double u0 = u.values[p], u1 = u.values[p + std::size_t(g.stride(a))];
            if ((u0 < 0.0) == (u1 < 0.0)) continue;
            auto x = g.node(c);
            x[a] += g.spacing[a] * u0 / (u0 - u1);
            pts.push_back(x);
        }
    }
    return pts;
}

// Algebraic (Kasa) least-squares fit of a circle / sphere |x - c| = R to points: minimise
// sum (|x|^2 + b . x + f)^2, c = -b / 2, R^2 = |c|^2 - f. Solved by normal equations (D + 1
// unknowns, Gaussian elimination with partial pivoting).
template <int D>
void fitSphere(const std::vector<typename Grid<D>::Vec>& pts, typename Grid<D>::Vec& centre, double& radius) {
    constexpr int M = D + 1;
    double A[M][M + 1] = {};
    for (const auto& x : pts) {
        double row[M];
        for (int a = 0; a < D; ++a) row[a] = x[a];
        row[D] = 1.0;
        const double rhs = -glm::dot(x, x);
        for (int i = 0; i < M; ++i) {
            for (int j = 0; j < M; ++j) A[i][j] += row[i] * row[j];
            A[i][M] += row[i] * rhs;
        }
    }
    for (int col = 0; col < M; ++col) {
        int piv = col;
        for (int r = col + 1; r < M; ++r)
            if (std::abs(A[r][col]) > std::abs(A[piv][col])) piv = r;
        for (int j = 0; j <= M; ++j) std::swap(A[col][j], A[piv][j]);
        for (int r = 0; r < M; ++r) {
            if (r == col) continue;
            const double f = A[r][col] / A[col][col];
            for (int j = col; j <= M; ++j) A[r][j] -= f * A[col][j];
        }
    }
    double sol[M];
    for (int i = 0; i < M; ++i) sol[i] = A[i][M] / A[i][i];
    for (int a = 0; a < D; ++a) centre[a] = -0.5 * sol[a];
    radius = std::sqrt(glm::dot(centre, centre) - sol[D]);
}

bool bitwiseEqual(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// The band of all nodes whose WENO5 stencil lies inside the grid (c in [3, n - 4] on every axis).
template <int D>
NarrowBand<D> interiorBand(const Grid<D>& g) {
    NarrowBand<D> band;
    band.grid = g;
    for (std::size_t p = 0; p < g.count(); ++p) {
        const auto c = g.coord(p);
        bool inside = true;
        for (int a = 0; a < D; ++a) inside = inside && c[a] >= 3 && c[a] <= g.n[a] - 4;
        if (inside) band.nodes.push_back(std::uint32_t(p));
    }
    return band;
}

}  // namespace

TEST_CASE("weno5Derivatives: 5th order on a smooth function, along every axis") {
    // u = sin(k x_a + 0.3): the one-sided derivatives at the nodes of the middle of the axis
    // (x_a in [0.25, 0.75], away from the faces) against k cos(k x_a + 0.3). Float samples: k is
    // large enough that the truncation error stays far above the rounding (~1e-7 / h).
    const double k = 10.0;
    for (int axis = 0; axis < 3; ++axis) {
        Orders orders;
        for (int n : {17, 33, 65}) {
            glm::ivec3 nodes(7);
            nodes[axis] = n;
            const Grid3 g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), nodes);
            const Field3 u = sampled<3>(g, [&](glm::dvec3 x) { return std::sin(k * x[axis] + 0.3); });
            double worst = 0.0;
            for (int i = 0; i < n; ++i) {
                const double x = g.spacing[axis] * i;
                if (x < 0.25 || x > 0.75) continue;
                glm::ivec3 c(3);
                c[axis] = i;
                double minus = 0, plus = 0;
                weno5Derivatives<3>(u, c, axis, minus, plus);
                const double exact = k * std::cos(k * x + 0.3);
                worst = std::max({worst, std::abs(minus - exact), std::abs(plus - exact)});
            }
            orders.add(worst / k, g.spacing[axis]);
        }
        for (std::size_t i = 1; i < orders.errors.size(); ++i) {
            MESSAGE("axis " << axis << ", h = " << orders.hs[i] << ": relative error " << orders.errors[i]
                            << ", observed order " << orders.order(i));
            CHECK(orders.order(i) >= 4.0);
        }
    }
}

TEST_CASE("weno5Derivatives: exact on a linear function wherever the one-sided stencil is inside the grid") {
    // Dyadic spacing and coefficients: the float samples are exact, so the differences are too.
    const Grid3 g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), {17, 9, 17});
    const glm::dvec3 slope(0.375, -1.25, 0.5);
    const Field3 u = sampled<3>(g, [&](glm::dvec3 x) { return glm::dot(slope, x) + 0.125; });
    int checked = 0;
    for (std::size_t p = 0; p < g.count(); ++p) {
        const glm::ivec3 c = g.coord(p);
        for (int a = 0; a < 3; ++a) {
            double minus = 0, plus = 0;
            weno5Derivatives<3>(u, c, a, minus, plus);
            // u^- reads nodes c-3 .. c+2, u^+ reads c-2 .. c+3.
            if (c[a] >= 3 && c[a] <= g.n[a] - 3) {
                CHECK(std::abs(minus - slope[a]) <= 1e-12);
                ++checked;
            }
            if (c[a] >= 2 && c[a] <= g.n[a] - 4) {
                CHECK(std::abs(plus - slope[a]) <= 1e-12);
                ++checked;
            }
        }
    }
    CHECK(checked > 1000);
}

TEST_CASE("weno5Derivatives: at a kink the side away from it is exact for a piecewise linear u") {
    // u = sL (x - xk) left of xk, sR (x - xk) right of it, xk between two nodes; dyadic values.
    // At a node left of the kink u^- has an ENO stencil (nodes c-3 .. c) entirely on the left, and
    // the weights pick it (the others see the kink): u^- = sL up to the weights' 1e-12; right
    // of it u^+ = sR likewise.
    const Grid2 g = Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {33, 5});
    const double xk = 0.5 + 1.0 / 128.0, sL = 0.75, sR = -2.5;
    const Field2 u = sampled<2>(g, [&](glm::dvec2 x) { return x.x < xk ? sL * (x.x - xk) : sR * (x.x - xk); });
    int left = 0, right = 0;
    for (int i = 3; i <= g.n[0] - 4; ++i) {
        double minus = 0, plus = 0;
        weno5Derivatives<2>(u, {i, 2}, 0, minus, plus);
        const double x = g.spacing[0] * i;
        if (x < xk) {
            CHECK(std::abs(minus - sL) <= 1e-9);
            ++left;
        } else {
            CHECK(std::abs(plus - sR) <= 1e-9);
            ++right;
        }
        // The derivative from the other side of a node next to the kink is not the slope of either
        // side: the kink is seen (no false exactness claims).
    }
    CHECK(left >= 10);
    CHECK(right >= 10);
    // Next to the kink the other side's derivative lies between the slopes (non-oscillatory).
    double minus = 0, plus = 0;
    weno5Derivatives<2>(u, {16, 2}, 0, minus, plus);  // x = 0.5 < xk
    CHECK(plus <= sL + 1e-12);
    CHECK(plus >= sR - 1e-12);
}

TEST_CASE("advect: a plane moved by v(t) = a + b t lands at a dt + b dt^2 / 2 (RK3 stage times)") {
    // u = n . x - c is linear, so the WENO5 derivatives are exact where the stencils stay off the
    // grid's faces (there the constant extension bends u) and the semi-discrete equation is
    // u_t = -n . v(t): TVD RK3 with the velocity at each stage's own time (0, 1, 1/2 of each
    // sub-step) is Simpson's rule on it, exact for v linear in t. Stage times off by a fraction of
    // a sub-step would miss by O(b dt^2 / n). The band is the whole grid; a stage carries the
    // faces' error at most 3 nodes inward, so after n sub-steps (3 n stages) the nodes more than
    // 9 n from every face are exact.
    const Grid3 g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(64));
    const glm::dvec3 normal = glm::normalize(glm::dvec3(0.6, -0.3, 0.74)), a(0.5, -0.2, 0.6), b(8.0, -3.0, 10.0);
    const double c = glm::dot(normal, glm::dvec3(0.5)), dt = 0.025;
    Field3 u = sampled<3>(g, [&](glm::dvec3 x) { return glm::dot(normal, x) - c; });
    const Field3 before = u;
    NarrowBand<3> band;
    band.grid = g;
    for (std::size_t p = 0; p < g.count(); ++p) band.nodes.push_back(std::uint32_t(p));
    std::vector<double> times;
    const BandVelocity<3> vel = [&](double s, const NarrowBand<3>&, std::vector<glm::dvec3>& v) {
        times.push_back(s);
        std::fill(v.begin(), v.end(), a + b * (s * dt));
    };
    AdvectionOptions options;
    options.cfl = 1.0;
    const AdvectionStats st = advect<3>(u, band, vel, dt, options);
    REQUIRE(st.ok);
    const double rate = (std::abs(a.x) + std::abs(a.y) + std::abs(a.z)) / g.spacing.x;
    CHECK(st.maxRate == doctest::Approx(rate));
    // The smallest n with dt / n * rate <= cfl.
    const int n = st.substeps;
    CHECK(n >= 3);
    CHECK(dt / n * rate <= options.cfl);
    CHECK(dt / (n - 1) * rate > options.cfl);
    CHECK(st.velocityCalls == 3 * n);
    REQUIRE(int(times.size()) == 3 * n);
    for (int m = 0; m < n; ++m) {
        CHECK(times[std::size_t(3 * m)] == doctest::Approx(double(m) / n));
        CHECK(times[std::size_t(3 * m + 1)] == doctest::Approx(double(m + 1) / n));
        CHECK(times[std::size_t(3 * m + 2)] == doctest::Approx((m + 0.5) / n));
    }
    const double shift = glm::dot(normal, a * dt + b * (0.5 * dt * dt));
    const double withoutB = glm::dot(normal, a * dt);
    REQUIRE(std::abs(shift - withoutB) > 0.1 * std::abs(shift));  // the dt^2 term matters
    const int reach = 9 * n;
    REQUIRE(g.n.x - 1 - 2 * reach >= 4);
    double worst = 0.0;
    std::size_t checked = 0;
    for (std::size_t p = 0; p < g.count(); ++p) {
        const glm::ivec3 q = g.coord(p);
        if (glm::any(glm::lessThan(q, glm::ivec3(reach))) || glm::any(glm::greaterThan(q, g.n - 1 - reach))) continue;
        worst = std::max(worst, std::abs((double(before.values[p]) - u.values[p]) - shift));
        ++checked;
    }
    MESSAGE("plane shift " << shift << " (" << n << " sub-steps), worst error at " << checked << " nodes " << worst
                           << " (relative " << worst / std::abs(shift) << ")");
    CHECK(checked > 0);
    CHECK(worst <= 1e-5 * std::abs(shift));
}

TEST_CASE("advect: a circle translated over several steps converges to the exact zero set") {
    // u = |x - c0| - R, v constant; 8 steps, the band rebuilt before each. The displacement (0.28,
    // 18 cells at the finest grid) stays inside the band's margin with bandCells = 24 (see
    // advection.h: nodes that never were in the band keep their initial values; with a margin
    // just short of the displacement the error at N = 129 stops falling at ~1e-6, what the
    // stale nodes at the band's edge feed back through the stencils).
    const glm::dvec2 c0(-0.1, 0.05), v(0.8, 0.4);
    const double R = 0.3, T = 0.25, bandCells = 24.0;
    const int steps = 8;
    const glm::dvec2 c1 = c0 + v * T;
    Orders orders;
    for (int n : {33, 65, 129}) {
        const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {n, n});
        const double h = g.spacing.x;
        Field2 u = sampled<2>(g, [&](glm::dvec2 x) { return glm::length(x - c0) - R; });
        NarrowBand<2> band;
        Advector<2> advector;
        int substeps = 0;
        for (int s = 0; s < steps; ++s) {
            buildNarrowBand<2>(u, nullptr, bandCells, band);
            const AdvectionStats st = advector.advect(u, band, uniformVelocity<2>([&](double) { return v; }), T / steps);
            REQUIRE(st.ok);
            substeps += st.substeps;
        }
        // The field near the interface against the exact distance to the moved circle.
        double worst = 0.0;
        for (std::size_t p = 0; p < g.count(); ++p) {
            const double exact = glm::length(g.node(g.coord(p)) - c1) - R;
            if (std::abs(exact) <= 1.5 * h) worst = std::max(worst, std::abs(u.values[p] - exact));
        }
        glm::dvec2 centre;
        double radius = 0;
        fitSphere<2>(zeroCrossings<2>(u), centre, radius);
        const double centreErr = glm::length(centre - c1), radiusErr = std::abs(radius - R);
        MESSAGE("N = " << n << " (" << substeps << " sub-steps, last band " << band.size() << " nodes): field error "
                       << worst / h << " h, centre " << centreErr / h << " h, radius " << radiusErr / h << " h");
        CHECK(centreErr <= 0.01 * h);
        CHECK(radiusErr <= 0.02 * h);
        CHECK(worst <= 0.01 * h);
        orders.add(worst, h);
    }
    for (std::size_t i = 1; i < orders.errors.size(); ++i) {
        MESSAGE("observed order of the field error near the interface: " << orders.order(i));
        CHECK(orders.order(i) >= 4.0);
    }
}

TEST_CASE("advect: with the band rebuilt as the front moves, the stale nodes off it stay harmless for bandCells cells") {
    // advection.h's note on the band's margin: a circle of radius 0.4 on 129^2 over [-1, 1]^2,
    // bandCells 5, the band rebuilt every half cell of motion. Nodes that enter the band ahead
    // of the front carry their initial values; within 5 cells of motion the zero set stays
    // within a small fraction of h, and the error grows beyond (measured, reported).
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {129, 129});
    const double h = g.spacing.x, R = 0.4;
    const glm::dvec2 c0(-0.3, 0.0), v(1.0, 0.0);
    auto zeroSetError = [&](double cells) {
        Field2 u = sampled<2>(g, [&](glm::dvec2 x) { return glm::length(x - c0) - R; });
        NarrowBand<2> band;
        Advector<2> advector;
        const int steps = int(2 * cells);
        for (int s = 0; s < steps; ++s) {
            buildNarrowBand<2>(u, nullptr, 5.0, band);
            REQUIRE(advector.advect(u, band, uniformVelocity<2>([&](double) { return v; }), cells * h / steps).ok);
        }
        const glm::dvec2 c1 = c0 + v * (cells * h);
        double worst = 0.0;
        for (std::size_t p = 0; p < g.count(); ++p) {
            const double exact = glm::length(g.node(g.coord(p)) - c1) - R;
            if (std::abs(exact) <= 1.5 * h) worst = std::max(worst, std::abs(u.values[p] - exact));
        }
        return worst / h;
    };
    const double e5 = zeroSetError(5.0), e10 = zeroSetError(10.0), e20 = zeroSetError(20.0);
    MESSAGE("zero set error after 5 / 10 / 20 cells of motion: " << e5 << " h / " << e10 << " h / " << e20 << " h");
    CHECK(e5 <= 0.05);
}

TEST_CASE("advect: a sphere in a rigid rotation keeps its radius and volume and its centre turns") {
    // Rotation about the z axis, omega = 1, a quarter turn; the sphere's centre off the axis by
    // 0.12 (a displacement of 4 cells, inside the band's margin: see advection.h).
    const Grid3 g = Grid3::fromDomain(glm::dvec3(-1.0), glm::dvec3(1.0), glm::ivec3(49));
    const double h = g.spacing.x, R = 0.3, T = kPi / 2.0, bandCells = 8.0;
    const glm::dvec3 c0(0.12, 0.0, 0.05), c1(0.0, 0.12, 0.05);
    Field3 u = sampled<3>(g, [&](glm::dvec3 x) { return glm::length(x - c0) - R; });
    // Volume of {u < 0} by a smoothed Heaviside (width 1.5 h) summed over the nodes.
    auto volume = [&](const Field3& f) {
        const double eps = 1.5 * h;
        double vol = 0.0;
        for (float x : f.values) {
            const double s = -double(x);
            vol += s > eps ? 1.0 : s < -eps ? 0.0 : 0.5 * (1.0 + s / eps + std::sin(kPi * s / eps) / kPi);
        }
        return vol * h * h * h;
    };
    const Field3 exact1 = sampled<3>(g, [&](glm::dvec3 x) { return glm::length(x - c1) - R; });
    const BandVelocity<3> rot = fieldVelocity<3>([](glm::dvec3 x) { return glm::dvec3(-x.y, x.x, 0.0); });
    NarrowBand<3> band;
    Advector<3> advector;
    const int steps = 16;
    int substeps = 0;
    for (int s = 0; s < steps; ++s) {
        buildNarrowBand<3>(u, nullptr, bandCells, band);
        const AdvectionStats st = advector.advect(u, band, rot, T / steps);
        REQUIRE(st.ok);
        substeps += st.substeps;
    }
    glm::dvec3 centre;
    double radius = 0;
    fitSphere<3>(zeroCrossings<3>(u), centre, radius);
    glm::dvec3 centreExact;
    double radiusExact = 0;
    fitSphere<3>(zeroCrossings<3>(exact1), centreExact, radiusExact);  // the same estimator on the exact field
    const double volChange = volume(u) / volume(exact1) - 1.0;
    MESSAGE("sphere after a quarter turn (" << substeps << " sub-steps, band " << band.size() << " nodes): centre error "
                                            << glm::length(centre - c1) / h << " h, radius error " << (radius - R) / h
                                            << " h (the fit on the exact field: " << (radiusExact - R) / h
                                            << " h), volume change " << volChange);
    CHECK(glm::length(centre - c1) <= 0.05 * h);
    CHECK(std::abs(radius - R) <= 0.05 * h);
    CHECK(std::abs(volChange) <= 1e-3);
}

TEST_CASE("advect: refusal leaves u bitwise unchanged, nodes off the band never change, threads agree") {
    const Grid3 g = Grid3::fromDomain(glm::dvec3(-1.0), glm::dvec3(1.0), glm::ivec3(41));
    const Field3 start = sampled<3>(g, [&](glm::dvec3 x) { return glm::length(x - glm::dvec3(0.1, -0.05, 0.0)) - 0.5; });
    NarrowBand<3> band;
    buildNarrowBand<3>(start, nullptr, 5.0, band, 1);
    REQUIRE(band.size() >= 3 * 4096);  // 3 threads run (blocks of at least 4096 nodes)
    const BandVelocity<3> swirl =
        fieldVelocity<3>([](glm::dvec3 x) { return glm::dvec3(-x.y + 0.3, x.x, 0.5 * std::sin(3.0 * x.x)); });

    SUBCASE("more than maxSubsteps: refused, u unchanged") {
        Field3 u = start;
        AdvectionOptions opt;
        opt.maxSubsteps = 2;
        const AdvectionStats st = advect<3>(u, band, swirl, 0.2, opt);
        CHECK_FALSE(st.ok);
        CHECK(st.substeps > 2);
        CHECK(st.velocityCalls == 1);
        CHECK(bitwiseEqual(u.values, start.values));
        // The same step with room enough runs and changes the band.
        opt.maxSubsteps = st.substeps;
        const AdvectionStats ok = advect<3>(u, band, swirl, 0.2, opt);
        CHECK(ok.ok);
        CHECK(ok.substeps == st.substeps);
        CHECK_FALSE(bitwiseEqual(u.values, start.values));
    }
    SUBCASE("nodes off the band keep their values, bitwise") {
        Field3 u = start;
        const AdvectionStats st = advect<3>(u, band, swirl, 0.05);
        REQUIRE(st.ok);
        std::vector<char> inBand(g.count(), 0);
        for (std::uint32_t p : band.nodes) inBand[p] = 1;
        std::size_t changedOff = 0, changedIn = 0;
        for (std::size_t p = 0; p < g.count(); ++p) {
            const bool same = std::memcmp(&u.values[p], &start.values[p], sizeof(float)) == 0;
            if (inBand[p]) changedIn += same ? 0 : 1;
            else changedOff += same ? 0 : 1;
        }
        CHECK(changedOff == 0);
        CHECK(changedIn > band.size() / 2);
    }
    SUBCASE("1, 2 and 3 threads give the same bits") {
        std::vector<Field3> results;
        for (int threads : {1, 2, 3}) {
            Field3 u = start;
            AdvectionOptions opt;
            opt.threads = threads;
            Advector<3> advector(opt);
            for (int s = 0; s < 2; ++s) REQUIRE(advector.advect(u, band, swirl, 0.05).ok);
            results.push_back(u);
        }
        CHECK(bitwiseEqual(results[0].values, results[1].values));
        CHECK(bitwiseEqual(results[0].values, results[2].values));
        NarrowBand<3> b1, b2;
        buildNarrowBand<3>(results[0], nullptr, 5.0, b1, 1);
        buildNarrowBand<3>(results[0], nullptr, 5.0, b2, 2);
        CHECK(b1.nodes == b2.nodes);
    }
    SUBCASE("an exception from the velocity callback reaches the caller, and the advector still works") {
        Field3 u = start;
        AdvectionOptions opt;
        opt.threads = 2;
        Advector<3> advector(opt);
        int calls = 0;
        const BandVelocity<3> throwing = [&](double s, const NarrowBand<3>& b, std::vector<glm::dvec3>& v) {
            if (++calls == 3) throw std::runtime_error("velocity failed");
            swirl(s, b, v);
        };
        CHECK_THROWS_AS(advector.advect(u, band, throwing, 0.05), std::runtime_error);
        CHECK(calls == 3);
        Field3 a = start, b = start;
        CHECK(advector.advect(a, band, swirl, 0.05).ok);
        CHECK(advect<3>(b, band, swirl, 0.05, opt).ok);
        CHECK(bitwiseEqual(a.values, b.values));
    }
    SUBCASE("non-finite velocity components count as 0") {
        // (nan, vy, inf) must advance exactly as (0, vy, 0).
        Field3 u1 = start, u2 = start;
        const BandVelocity<3> bad = uniformVelocity<3>([](double s) {
            return glm::dvec3(std::nan(""), 0.3 + s, std::numeric_limits<double>::infinity());
        });
        const BandVelocity<3> good = uniformVelocity<3>([](double s) { return glm::dvec3(0.0, 0.3 + s, 0.0); });
        const AdvectionStats a = advect<3>(u1, band, bad, 0.1), b = advect<3>(u2, band, good, 0.1);
        REQUIRE(a.ok);
        CHECK(a.substeps == b.substeps);
        CHECK(a.maxRate == b.maxRate);
        CHECK(a.nonFinite == 2 * band.size() * std::size_t(a.velocityCalls));
        CHECK(b.nonFinite == 0);
        CHECK(bitwiseEqual(u1.values, u2.values));
    }
    SUBCASE("an empty band, a zero velocity and dt = 0 do nothing") {
        Field3 u = start;
        NarrowBand<3> empty;
        empty.grid = g;
        const AdvectionStats e = advect<3>(u, empty, swirl, 0.1);
        CHECK(e.ok);
        CHECK(e.substeps == 0);
        CHECK(e.velocityCalls == 0);
        const AdvectionStats z = advect<3>(u, band, uniformVelocity<3>([](double) { return glm::dvec3(0.0); }), 0.1);
        CHECK(z.substeps == 0);
        CHECK(z.velocityCalls == 1);
        const AdvectionStats d = advect<3>(u, band, swirl, 0.0);
        CHECK(d.substeps == 0);
        CHECK(d.maxRate > 0.0);
        CHECK(bitwiseEqual(u.values, start.values));
    }
}

TEST_CASE("buildNarrowBand: the nodes within bandCells of the zero set, inside the phi tube") {
    // A distance function (|grad u| ~ 1): the band is {|u| <= w} up to the slope's error.
    const Grid2 g = Grid2::fromDomain({-1.0, -1.0}, {1.0, 1.0}, {101, 81});
    const double h = g.minSpacing(), cells = 4.0, w = cells * h;
    const Field2 u = sampled<2>(g, [](glm::dvec2 x) { return glm::length(x - glm::dvec2(0.2, 0.1)) - 0.45; });
    NarrowBand<2> band;
    buildNarrowBand<2>(u, nullptr, cells, band);
    CHECK(band.grid.n == g.n);
    CHECK(std::is_sorted(band.nodes.begin(), band.nodes.end()));
    CHECK(std::adjacent_find(band.nodes.begin(), band.nodes.end()) == band.nodes.end());
    std::vector<char> in(g.count(), 0);
    for (std::uint32_t p : band.nodes) in[p] = 1;
    for (std::size_t p = 0; p < g.count(); ++p) {
        const double a = std::abs(u.values[p]);
        if (a <= 0.95 * w) CHECK(in[p]);
        if (a > 1.05 * w) CHECK_FALSE(in[p]);
    }
    // With a tube: the band is inside {|phi| <= w}, and equal to the band without the tube there.
    const Field2 phi = sampled<2>(g, [](glm::dvec2 x) { return x.y - 0.1; });
    NarrowBand<2> tubed;
    buildNarrowBand<2>(u, &phi, cells, tubed, 2);
    CHECK_FALSE(tubed.nodes.empty());
    std::vector<std::uint32_t> expected;
    for (std::uint32_t p : band.nodes)
        if (std::abs(phi.values[p]) <= w) expected.push_back(p);
    CHECK(tubed.nodes == expected);
    // A zero gradient: only the nodes where u = 0.
    NarrowBand<2> flat;
    buildNarrowBand<2>(Field2(g, 0.0f), nullptr, cells, flat);
    CHECK(flat.size() == g.count());
    buildNarrowBand<2>(Field2(g, 1.0f), nullptr, cells, flat);
    CHECK(flat.size() == 0);
}

TEST_CASE("buildNarrowBand: agrees with the definition on a field that is not a distance, faces included") {
    // u = 2 |x|^2 - y - 0.3 (|grad u| far from 1), the tube phi = z: a node must be in the band
    // when |u| <= w |grad u| with a margin of 1e-9 relative, out when it fails by that margin
    // (grad u by the central differences of the float samples, one-sided at the faces).
    const Grid3 g = Grid3::fromDomain(glm::dvec3(-1.0), glm::dvec3(1.0), {23, 19, 21});
    const Field3 u = sampled<3>(g, [](glm::dvec3 x) { return 2.0 * glm::dot(x, x) - x.y - 0.3; });
    const Field3 phi = sampled<3>(g, [](glm::dvec3 x) { return x.z; });
    const double cells = 2.5, w = cells * g.minSpacing();
    for (const Field3* tube : {static_cast<const Field3*>(nullptr), &phi}) {
        NarrowBand<3> band;
        buildNarrowBand<3>(u, tube, cells, band, 2);
        std::vector<char> in(g.count(), 0);
        for (std::uint32_t p : band.nodes) in[p] = 1;
        std::size_t inside = 0, outside = 0;
        for (std::size_t p = 0; p < g.count(); ++p) {
            const glm::ivec3 c = g.coord(p);
            double len2 = 0.0;
            for (int a = 0; a < 3; ++a) {
                glm::ivec3 lo = c, hi = c;
                lo[a] = std::max(c[a] - 1, 0);
                hi[a] = std::min(c[a] + 1, g.n[a] - 1);
                const double d = (double(u.at(hi)) - double(u.at(lo))) / ((hi[a] - lo[a]) * g.spacing[a]);
                len2 += d * d;
            }
            const double lhs = std::abs(double(u.values[p])), rhs = w * std::sqrt(len2);
            const bool tubeOk = !tube || std::abs(double(phi.values[p])) <= w;
            if (tubeOk && lhs <= rhs * (1.0 - 1e-9)) {
                CHECK(in[p]);
                ++inside;
            } else if (!tubeOk || lhs > rhs * (1.0 + 1e-9)) {
                CHECK_FALSE(in[p]);
                ++outside;
            }
        }
        CHECK(inside > 100);
        CHECK(outside > 100);
    }
}

TEST_CASE("advection: InputErrors name the field") {
    const Grid2 g = Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {16, 16});
    Field2 u(g, 1.0f);
    NarrowBand<2> band;
    buildNarrowBand<2>(Field2(g, 0.0f), nullptr, 2.0, band);
    const BandVelocity<2> v = uniformVelocity<2>([](double) { return glm::dvec2(1.0, 0.0); });
    auto withOptions = [&](AdvectionOptions o) { return [&, o] { advect<2>(u, band, v, 0.1, o); }; };
    for (double cfl : {0.0, -0.5, 1.5, std::nan("")}) {
        AdvectionOptions o;
        o.cfl = cfl;
        CHECK(inputErrorOf(withOptions(o)).field == "cfl");
        CHECK(inputErrorOf([&] { checkOptions(o); }).field == "cfl");
    }
    AdvectionOptions o;
    o.cfl = 1.0;
    CHECK_NOTHROW(checkOptions(o));
    o.maxSubsteps = 0;
    CHECK(inputErrorOf(withOptions(o)).field == "maxSubsteps");
    o = {};
    o.threads = -1;
    CHECK(inputErrorOf(withOptions(o)).field == "threads");
    CHECK(inputErrorOf([&] { Advector<2> a(o); }).field == "threads");
    for (double dt : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()})
        CHECK(inputErrorOf([&] { advect<2>(u, band, v, dt); }).field == "dt");
    // u on another grid than the band.
    Field2 other(Grid2::fromDomain({0.0, 0.0}, {1.0, 1.0}, {17, 16}), 1.0f);
    CHECK(inputErrorOf([&] { advect<2>(other, band, v, 0.1); }).field == "u");
    NarrowBand<2> outside = band;
    outside.nodes.push_back(std::uint32_t(g.count()));
    CHECK(inputErrorOf([&] { advect<2>(u, outside, v, 0.1); }).field == "u");
    // A velocity callback that resizes v.
    const BandVelocity<2> shrink = [](double, const NarrowBand<2>&, std::vector<glm::dvec2>& out) { out.pop_back(); };
    CHECK(inputErrorOf([&] { advect<2>(u, band, shrink, 0.1); }).field == "velocity");
    // buildNarrowBand: bandCells, phi on another grid.
    for (double cells : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()})
        CHECK(inputErrorOf([&] { buildNarrowBand<2>(u, nullptr, cells, band); }).field == "bandCells");
    CHECK(inputErrorOf([&] { buildNarrowBand<2>(u, &other, 2.0, band); }).field == "phi");
}
