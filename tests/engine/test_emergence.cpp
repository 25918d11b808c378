// Emergence-time estimates (engine/emergence.h, paper §3.6, Figs. 18-19) against exact answers:
// a small body hidden behind a large one, the observer on a straight path. The exact emergence
// time is where the small body's angular interval seen from x_o(t) first leaves the large one's
// (the small body touches the shadow cone: the line from x_o(t) tangent to the large body is
// tangent to the small one), found by bisection on that exact condition to 1e-13. For circles
// and spheres the intervals are [theta_c - asin(r / d), theta_c + asin(r / d)] around the
// centre's direction; for a box, the min and max of its corners' directions (the bodies here lie
// in the plane z = 0 and the small ones behind the large one, so the angular test is exact).
#include "engine/emergence.h"

#include "tests/engine/input_error_of.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

using namespace vantage;
using vantage::testing::inputErrorOf;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Direction angles seen from x, measured from the reference direction `ref` (no wrap-around for
// the bodies here, all within a quarter turn of it).
double angleFrom(const glm::dvec2& x, const glm::dvec2& ref, const glm::dvec2& p) {
    const glm::dvec2 d = p - x;
    return std::atan2(ref.x * d.y - ref.y * d.x, glm::dot(ref, d));
}

struct Interval {
    double lo, hi;
};

Interval circleInterval(const glm::dvec2& x, const glm::dvec2& ref, const glm::dvec2& c, double r) {
    const double a = angleFrom(x, ref, c), b = std::asin(r / glm::length(c - x));
    return {a - b, a + b};
}

Interval boxInterval(const glm::dvec2& x, const glm::dvec2& ref, const glm::dvec2& lo, const glm::dvec2& hi) {
    Interval iv{kInf, -kInf};
    for (const glm::dvec2 c : {lo, hi, glm::dvec2(lo.x, hi.y), glm::dvec2(hi.x, lo.y)}) {
        const double a = angleFrom(x, ref, c);
        iv.lo = std::min(iv.lo, a);
        iv.hi = std::max(iv.hi, a);
    }
    return iv;
}

// The first t in (0, T] where the hidden body's interval leaves the occluder's (hiddenMargin(t) =
// min of the two gaps < 0), by a march of 10^4 steps and bisection; +inf if none.
double exactEmergence(const std::function<double(double)>& hiddenMargin, double T) {
    REQUIRE(hiddenMargin(0.0) > 0.0);
    const int n = 10000;
    double lo = 0.0;
    for (int i = 1; i <= n; ++i) {
        const double t = T * i / n;
        if (hiddenMargin(t) <= 0.0) {
            double hi = t;
            while (hi - lo > 1e-13) {
                const double mid = 0.5 * (lo + hi);
                (hiddenMargin(mid) <= 0.0 ? hi : lo) = mid;
            }
            return hi;
        }
        lo = t;
    }
    return kInf;
}

// The scene of Fig. 19: a large circle (R = 1 at the origin), the observer at (-4, 0) moving up
// at speed 1 (x_o(t) = (-4, t)); hidden bodies behind the circle, at x = 3.
const glm::dvec2 kBig(0.0, 0.0), kObs(-4.0, 0.0), kVel(0.0, 1.0);
constexpr double kR = 1.0;

glm::dvec2 obsAt(double t) { return kObs + t * kVel; }

double circleMargin(double t, const glm::dvec2& c, double r) {
    const glm::dvec2 x = obsAt(t), ref = kBig - x;
    const Interval big = circleInterval(x, ref, kBig, kR), s = circleInterval(x, ref, c, r);
    return std::min(big.hi - s.hi, s.lo - big.lo);
}

EmergenceOptions opts(double lookAhead) {
    EmergenceOptions o;
    o.lookAhead = lookAhead;
    return o;
}

}  // namespace

TEST_CASE("emergence: a small circle behind a large one, the exact time (Fig. 19)") {
    const glm::dvec2 c(3.0, 0.0);
    const double r = 0.3;
    Occluders<2> occ;
    occ.primitives = {Ball<2>{kBig, kR}, Ball<2>{c, r}};
    const double exact = exactEmergence([&](double t) { return circleMargin(t, c, r); }, 5.0);
    REQUIRE(std::isfinite(exact));

    const auto e = estimateEmergence<2>(occ, kObs, kVel, 0.0, opts(5.0));
    REQUIRE(e.size() == 1);  // the large circle is visible: not listed
    CHECK(e[0].occluder == 1);
    CHECK(e[0].clearance < 0.0);
    CHECK(e[0].clearance == doctest::Approx(emergenceClearance<2>(occ, 1, kObs)).epsilon(1e-12));
    const double errTime = std::abs(e[0].time - exact) / exact;
    const double errFirst = std::abs(e[0].firstOrderTime - exact) / exact;
    MESSAGE("2D circle behind circle: exact t = ", exact, ", time = ", e[0].time, " (relative error ", errTime,
            "), firstOrderTime = ", e[0].firstOrderTime, " (relative error ", errFirst, ")");
    CHECK(errTime < 1e-3);
    CHECK(std::isfinite(e[0].firstOrderTime));
    CHECK(e[0].firstOrderTime > 0.0);
    // The sample that emerges first lies on the small circle, on the side the shadow leaves.
    CHECK(glm::length(e[0].point - c) == doctest::Approx(r).epsilon(1e-12));
    CHECK(e[0].point.y > c.y);

    // A time offset moves both estimates with it.
    const auto e5 = estimateEmergence<2>(occ, kObs, kVel, 5.0, opts(5.0));
    REQUIRE(e5.size() == 1);
    CHECK(e5[0].time == doctest::Approx(e[0].time + 5.0).epsilon(1e-9));
    CHECK(e5[0].firstOrderTime == doctest::Approx(e[0].firstOrderTime + 5.0).epsilon(1e-6));

    // More samples, closer: the estimate converges to the exact time.
    EmergenceOptions fine = opts(5.0);
    fine.samplesPerOccluder = 4096;
    const auto ef = estimateEmergence<2>(occ, kObs, kVel, 0.0, fine);
    REQUIRE(ef.size() == 1);
    MESSAGE("  with 4096 samples: time = ", ef[0].time, " (relative error ", std::abs(ef[0].time - exact) / exact, ")");
    CHECK(std::abs(ef[0].time - exact) <= std::abs(e[0].time - exact) + 1e-9);
}

TEST_CASE("emergence: the clearance grows up to the emergence time and changes sign there") {
    const glm::dvec2 c(3.0, 0.0);
    const double r = 0.3;
    Occluders<2> occ;
    occ.primitives = {Ball<2>{kBig, kR}, Ball<2>{c, r}};
    const double exact = exactEmergence([&](double t) { return circleMargin(t, c, r); }, 5.0);
    double prev = -kInf;
    const int n = 100;
    for (int i = 0; i <= n; ++i) {
        const double t = exact * (1.0 - 1e-3) * i / n;
        const double g = emergenceClearance<2>(occ, 1, obsAt(t));
        CAPTURE(t);
        CHECK(g < 0.0);
        CHECK(g > prev);
        prev = g;
    }
    CHECK(emergenceClearance<2>(occ, 1, obsAt(exact * 1.01)) > 0.0);
    // The large circle itself sees nothing in its way.
    CHECK(emergenceClearance<2>(occ, 0, obsAt(0.0)) > 0.0);
}

TEST_CASE("emergence: a sphere behind a sphere (3D)") {
    // The 2D scene in the plane z = 0: circular shadow cones, so the same angular condition and
    // the same exact time.
    const glm::dvec2 c(3.0, 0.0);
    const double r = 0.3;
    Occluders<3> occ;
    occ.primitives = {Ball<3>{glm::dvec3(kBig, 0.0), kR}, Ball<3>{glm::dvec3(c, 0.0), r}};
    const double exact = exactEmergence([&](double t) { return circleMargin(t, c, r); }, 5.0);
    for (int samples : {512, 4096}) {
        EmergenceOptions o = opts(5.0);
        o.samplesPerOccluder = samples;
        const auto e = estimateEmergence<3>(occ, glm::dvec3(kObs, 0.0), glm::dvec3(kVel, 0.0), 0.0, o);
        REQUIRE(e.size() == 1);
        CHECK(e[0].occluder == 1);
        const double errTime = std::abs(e[0].time - exact) / exact;
        const double errFirst = std::abs(e[0].firstOrderTime - exact) / exact;
        MESSAGE("3D sphere behind sphere, ", samples, " samples: exact t = ", exact, ", time = ", e[0].time,
                " (relative error ", errTime, "), firstOrderTime = ", e[0].firstOrderTime, " (relative error ",
                errFirst, ")");
        CHECK(errTime < 0.01);
        CHECK(e[0].time >= exact * (1.0 - 1e-6));  // a sample is never visible before the body is
        CHECK(std::isfinite(e[0].firstOrderTime));
    }
}

TEST_CASE("emergence: several hidden bodies, each with its own time, visible ones not listed") {
    // Placed so that none of them is in the way of another's first visible ray.
    const glm::dvec2 c1(3.0, 0.0), c2(1.8, -0.5), sqLo(4.5, -1.6), sqHi(4.8, -1.3);
    const double r1 = 0.3, r2 = 0.2;
    Occluders<2> occ;
    occ.primitives = {Ball<2>{kBig, kR},
                      Ball<2>{glm::dvec2(0.0, 3.0), 0.3},  // visible from (-4, 0)
                      Ball<2>{c1, r1}, Ball<2>{c2, r2},
                      Box<2>{sqLo, sqHi}};
    auto boxMargin = [&](double t) {
        const glm::dvec2 x = obsAt(t), ref = kBig - x;
        const Interval big = circleInterval(x, ref, kBig, kR), s = boxInterval(x, ref, sqLo, sqHi);
        return std::min(big.hi - s.hi, s.lo - big.lo);
    };
    const double exact[] = {exactEmergence([&](double t) { return circleMargin(t, c1, r1); }, 5.0),
                            exactEmergence([&](double t) { return circleMargin(t, c2, r2); }, 5.0),
                            exactEmergence(boxMargin, 5.0)};
    // Three different times.
    CHECK(std::abs(exact[1] - exact[0]) > 0.05 * exact[0]);
    CHECK(std::abs(exact[2] - exact[0]) > 0.05 * exact[0]);
    CHECK(std::abs(exact[2] - exact[1]) > 0.05 * exact[1]);

    for (int threads : {1, 3}) {
        EmergenceOptions o = opts(5.0);
        o.threads = threads;
        const auto e = estimateEmergence<2>(occ, kObs, kVel, 0.0, o);
        REQUIRE(e.size() == 3);
        for (int i = 0; i < 3; ++i) {
            CAPTURE(i);
            CHECK(e[std::size_t(i)].occluder == i + 2);
            const double err = std::abs(e[std::size_t(i)].time - exact[i]) / exact[i];
            const double errFirst = std::abs(e[std::size_t(i)].firstOrderTime - exact[i]) / exact[i];
            if (threads == 1)
                MESSAGE("body ", i + 2, ": exact t = ", exact[i], ", time error ", err, ", firstOrderTime = ",
                        e[std::size_t(i)].firstOrderTime, " (error ", errFirst, ")");
            CHECK(err < 1e-3);
        }
    }
}

TEST_CASE("emergence: a large box hides a circle (the box's exact segment minima)") {
    const glm::dvec2 lo(-1.0, -1.0), hi(1.0, 1.0), c(3.0, 0.0);
    const double r = 0.3;
    Occluders<2> occ;
    occ.primitives = {Box<2>{lo, hi}, Ball<2>{c, r}};
    auto margin = [&](double t) {
        const glm::dvec2 x = obsAt(t), ref = glm::dvec2(0.0) - x;
        const Interval big = boxInterval(x, ref, lo, hi), s = circleInterval(x, ref, c, r);
        return std::min(big.hi - s.hi, s.lo - big.lo);
    };
    const double exact = exactEmergence(margin, 10.0);
    REQUIRE(std::isfinite(exact));
    const auto e = estimateEmergence<2>(occ, kObs, kVel, 0.0, opts(10.0));
    REQUIRE(e.size() == 1);
    const double err = std::abs(e[0].time - exact) / exact;
    MESSAGE("circle behind a box: exact t = ", exact, ", time error ", err, ", firstOrderTime = ",
            e[0].firstOrderTime, " (error ", std::abs(e[0].firstOrderTime - exact) / exact, ")");
    CHECK(err < 1e-3);
}

TEST_CASE("emergence: a body that never emerges gets +inf") {
    const glm::dvec2 c(3.0, 0.0);
    Occluders<2> occ;
    occ.primitives = {Ball<2>{kBig, kR}, Ball<2>{c, 0.3}};
    // Toward the large circle along the axis: the shadow cone widens, the clearance falls.
    {
        const auto e = estimateEmergence<2>(occ, kObs, glm::dvec2(1.0, 0.0), 0.0, opts(2.0));
        REQUIRE(e.size() == 1);
        CHECK(e[0].time == kInf);
        CHECK(e[0].firstOrderTime == kInf);
    }
    // Away along the axis: the small circle stays in the shadow for ever (asin(0.3 / (7 + s)) <
    // asin(1 / (4 + s))), though its clearance creeps up (toward 0.3 - 1): the march says +inf,
    // while the linearisation predicts a finite time (its known flaw: reported, not hidden).
    {
        const auto e = estimateEmergence<2>(occ, kObs, glm::dvec2(-1.0, 0.0), 0.0, opts(100.0));
        REQUIRE(e.size() == 1);
        CHECK(e[0].time == kInf);
        MESSAGE("moving away: firstOrderTime = ", e[0].firstOrderTime, " (never emerges)");
        CHECK(e[0].firstOrderTime > 0.0);
    }
    // A standing observer: nothing changes.
    {
        const auto e = estimateEmergence<2>(occ, kObs, glm::dvec2(0.0), 0.0, opts(1.0));
        REQUIRE(e.size() == 1);
        CHECK(e[0].time == kInf);
        CHECK(e[0].firstOrderTime == kInf);
    }
    // Emerging after the look-ahead: +inf too.
    {
        const double exact = exactEmergence([&](double t) { return circleMargin(t, c, 0.3); }, 5.0);
        const auto e = estimateEmergence<2>(occ, kObs, kVel, 0.0, opts(0.9 * exact));
        REQUIRE(e.size() == 1);
        CHECK(e[0].time == kInf);
    }
    // A body inside another one stays hidden.
    Occluders<2> nested;
    nested.primitives = {Ball<2>{kBig, kR}, Ball<2>{glm::dvec2(0.2, 0.0), 0.3}};
    const auto e = estimateEmergence<2>(nested, kObs, kVel, 0.0, opts(5.0));
    REQUIRE(e.size() == 1);
    CHECK(e[0].occluder == 1);
    CHECK(e[0].time == kInf);
}

TEST_CASE("emergence: nothing hidden, nothing listed") {
    Occluders<2> occ;
    CHECK(estimateEmergence<2>(occ, kObs, kVel, 0.0, opts(1.0)).empty());
    occ.primitives = {Ball<2>{kBig, kR}, Ball<2>{glm::dvec2(0.0, 3.0), 0.3}};
    CHECK(estimateEmergence<2>(occ, kObs, kVel, 0.0, opts(1.0)).empty());
}

TEST_CASE("emergence: input errors name the input") {
    Occluders<2> occ;
    occ.primitives = {Ball<2>{kBig, kR}, Ball<2>{glm::dvec2(3.0, 0.0), 0.3}};
    auto field = [&](EmergenceOptions o, glm::dvec2 x = kObs, glm::dvec2 v = kVel, double t0 = 0.0) {
        return inputErrorOf([&] { estimateEmergence<2>(occ, x, v, t0, o); }).field;
    };
    EmergenceOptions o = opts(1.0);
    CHECK(field(opts(0.0)) == "lookAhead");
    CHECK(field(opts(-1.0)) == "lookAhead");
    CHECK(field(opts(kInf)) == "lookAhead");
    EmergenceOptions bad = o;
    bad.steps = 0;
    CHECK(field(bad) == "steps");
    bad = o;
    bad.timeTolerance = 0.0;
    CHECK(field(bad) == "timeTolerance");
    bad.timeTolerance = 1.0;
    CHECK(field(bad) == "timeTolerance");
    bad = o;
    bad.samplesPerOccluder = 3;
    CHECK(field(bad) == "samplesPerOccluder");
    bad = o;
    bad.threads = -1;
    CHECK(field(bad) == "threads");
    CHECK(field(o, glm::dvec2(-0.5, 0.0)) == "observer");  // inside the large circle
    CHECK(field(o, glm::dvec2(std::nan(""), 0.0)) == "observer");
    CHECK(field(o, kObs, glm::dvec2(kInf, 0.0)) == "velocity");
    CHECK(field(o, kObs, kVel, std::nan("")) == "t0");
    CHECK(inputErrorOf([&] { emergenceClearance<2>(occ, 2, kObs); }).field == "k");
    CHECK(inputErrorOf([&] { emergenceClearance<2>(occ, 1, kObs, 2); }).field == "samplesPerOccluder");
    const InputError inside = inputErrorOf([&] { estimateEmergence<2>(occ, glm::dvec2(-0.5, 0.0), kVel, 0.0, o); });
    CHECK(std::string(inside.what()).find("inside an occluder") != std::string::npos);
}

TEST_CASE("emergence: a sphere behind a terrain ridge, the observer rising (heightfields occlude, never listed)") {
    // A ridge uniform in y: heights 0, and 2 on the columns x = 4 and 5 (bilinear between the
    // cell centres: ramps on [3, 4] and [5, 6], a flat top on [4, 5]). The observer at (0, 1, 0.5)
    // rises at speed 1; above the ridge the rays over it graze its far top edge E = (5, 2) (in
    // the plane y = 1 of the sphere's centre), and the sphere (centre (8, 1, 0.5), r 0.4) emerges
    // when the line from the observer through E touches it from above.
    auto hf = std::make_shared<Heightfield>();
    hf->nx = 11;
    hf->ny = 3;
    hf->z.assign(hf->count(), 0.0f);
    for (int row = 0; row < 3; ++row) hf->z[hf->index(4, row)] = hf->z[hf->index(5, row)] = 2.0f;
    HeightfieldOccluder ridge;
    ridge.field = hf;
    Occluders<3> occ;
    const glm::dvec3 c(8.0, 1.0, 0.5);
    const double r = 0.4;
    occ.primitives = {Ball<3>{c, r}};
    occ.heightfields = {ridge};
    const glm::dvec3 x0(0.0, 1.0, 0.5), v(0.0, 0.0, 1.0);
    auto margin = [&](double t) {
        // Signed distance from the centre to the line from x_o(t) through E (positive below it),
        // minus r: > 0 while the sphere is under the shadow line (hidden). Valid above the ridge.
        const glm::dvec2 o(0.0, 0.5 + t), e(5.0, 2.0), q(c.x, c.z), d = glm::normalize(e - o);
        const double below = d.x * (q.y - o.y) - d.y * (q.x - o.x);  // cross(d, q - o): > 0 above the line
        return -below - r;
    };
    const double exact = exactEmergence(margin, 10.0);
    REQUIRE(std::isfinite(exact));
    REQUIRE(exact > 1.5);  // the observer is above the ridge (z > 2) then
    EmergenceOptions o = opts(10.0);
    o.samplesPerOccluder = 4096;
    const auto e = estimateEmergence<3>(occ, x0, v, 0.0, o);
    REQUIRE(e.size() == 1);  // the sphere; the ridge is no discrete body
    CHECK(e[0].occluder == 0);
    const double err = std::abs(e[0].time - exact) / exact;
    MESSAGE("sphere behind a terrain ridge: exact t = ", exact, ", time = ", e[0].time, " (relative error ", err,
            "), firstOrderTime = ", e[0].firstOrderTime);
    CHECK(err < 0.01);
    CHECK(e[0].time >= exact * (1.0 - 1e-6));
    // An observer under the terrain is refused.
    CHECK(inputErrorOf([&] { estimateEmergence<3>(occ, glm::dvec3(4.5, 1.0, 1.0), v, 0.0, o); }).field == "observer");
}
