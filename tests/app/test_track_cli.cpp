// `vantage track` end to end (the built binary): the JSON's shape (2D and 3D: one frame per
// trajectory line, velocities in the shapes of the points), a circle and an observer on a straight
// path (the advected horizons of the last frame against the closed-form tangent points, their
// velocities against the exact derivative, --recompute against the default within the drift
// tolerance), the emergence of a small circle behind a large one (the exact time, the re-seed it
// causes), --points against the exact visibility of each frame, and the error cases (exit 1,
// FILE:LINE or the option named, no file left behind).
#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

using vantage::testing::readText;
using vantage::testing::Result;
using vantage::testing::Sandbox;
using vantage::testing::writeText;
using Json = nlohmann::json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One circle (centre kC, radius kR) on [0, 1]^2, 129 nodes (h = 1/128); the observer goes from
// (0.1, 0.3) to (0.1, 0.7) in 60 frames, t = 0 .. 0.6 (speed 2/3 upward).
const glm::dvec2 kC(0.5, 0.5);
constexpr double kR = 0.2, kH = 1.0 / 128.0;
const char* kCircleScene = R"({"dimension": 2, "domain": {"min": [0, 0], "max": [1, 1]}, "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.5, 0.5], "radius": 0.2}], "observer": [0.1, 0.5]})";
constexpr int kFrames = 61;
glm::dvec2 circlePath(double t) { return {0.1, 0.3 + t / 0.6 * 0.4}; }

std::string straightPath(int frames, double t1, const std::function<glm::dvec2(double)>& at) {
    std::string s = "# t x y\n";
    for (int i = 0; i < frames; ++i) {
        const double t = t1 * i / (frames - 1);
        const glm::dvec2 p = at(t);
        char line[128];
        std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", t, p.x, p.y);
        s += line;
    }
    return s;
}

// The two points where the lines from o touch the circle (c, r).
std::vector<glm::dvec2> tangentPoints(const glm::dvec2& o, const glm::dvec2& c, double r) {
    const glm::dvec2 u = o - c;
    const double d2 = glm::dot(u, u), L = std::sqrt(d2 - r * r);
    const glm::dvec2 perp(-u.y, u.x), base = c + (r * r / d2) * u;
    return {base + (r * L / d2) * perp, base - (r * L / d2) * perp};
}

glm::dvec2 point2(const Json& p) { return {p[0].get<double>(), p[1].get<double>()}; }

// Every frame's visible polylines and velocities: one vector of `dim` numbers per point.
void checkFrameShape(const Json& f, int dim) {
    for (const char* key : {"t", "observer", "visible_horizons", "horizon_velocities", "visible_terminators",
                            "terminator_velocities", "reseeded", "drift_cells", "counts"})
        REQUIRE_MESSAGE(f.contains(key), key);
    REQUIRE(f["observer"].size() == std::size_t(dim));
    for (const auto& keys : {std::pair{"visible_horizons", "horizon_velocities"},
                             std::pair{"visible_terminators", "terminator_velocities"}}) {
        const char *pk = keys.first, *vk = keys.second;   // not a binding: clang 14 cannot CAPTURE one
        CAPTURE(pk);
        const Json &P = f[pk], &V = f[vk];
        REQUIRE(P.is_array());
        REQUIRE(V.size() == P.size());
        for (std::size_t i = 0; i < P.size(); ++i) {
            REQUIRE(P[i].is_array());
            REQUIRE(V[i].size() == P[i].size());
            CHECK(!P[i].empty());
            if (dim == 2) CHECK(P[i].size() == 1);
            for (std::size_t k = 0; k < P[i].size(); ++k) {
                REQUIRE(P[i][k].size() == std::size_t(dim));
                REQUIRE(V[i][k].size() == std::size_t(dim));
                for (int a = 0; a < dim; ++a) {
                    CHECK(P[i][k][a].is_number());
                    CHECK(V[i][k][a].is_number());
                }
            }
        }
    }
    CHECK(f["counts"]["visible_horizons"] == f["visible_horizons"].size());
    CHECK(f["counts"]["visible_terminators"] == f["visible_terminators"].size());
    CHECK(f["counts"]["horizons"].get<std::size_t>() >= f["visible_horizons"].size());
}

// The first t in (0, T] where the small circle (c, r) leaves the angular interval of the large
// one (cb, R) seen from x(t) (it touches the shadow cone; both behind each other as here), by
// a march and bisection to 1e-13; +inf if none.
double exactEmergence(const std::function<glm::dvec2(double)>& x, const glm::dvec2& cb, double R,
                      const glm::dvec2& c, double r, double T) {
    auto margin = [&](double t) {
        const glm::dvec2 o = x(t), a = cb - o, b = c - o;
        const double alpha = std::acos(std::clamp(glm::dot(a, b) / (glm::length(a) * glm::length(b)), -1.0, 1.0));
        return std::asin(R / glm::length(a)) - alpha - std::asin(r / glm::length(b));
    };
    REQUIRE(margin(0.0) > 0.0);
    double lo = 0.0;
    for (int i = 1; i <= 10000; ++i) {
        const double t = T * i / 10000;
        if (margin(t) <= 0.0) {
            double hi = t;
            while (hi - lo > 1e-13) {
                const double mid = 0.5 * (lo + hi);
                (margin(mid) <= 0.0 ? hi : lo) = mid;
            }
            return hi;
        }
        lo = t;
    }
    return kInf;
}

std::vector<std::string> linesOf(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
}

// An error run: exit 1, the message names `what`, no file other than the inputs left behind.
void checkError(const Sandbox& box, const std::string& args, const std::string& what,
                const std::vector<std::string>& inputs) {
    CAPTURE(args);
    const Result r = box.run(args);
    CHECK(r.code == 1);
    CHECK(r.out.empty());
    CHECK_MESSAGE(r.err.find(what) != std::string::npos, r.err);
    std::vector<std::string> expected = inputs;
    std::sort(expected.begin(), expected.end());
    CHECK(box.files() == expected);
}

}  // namespace

TEST_CASE("track: JSON shape, one frame per trajectory line (2D)") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    // Comments and blank lines are no frames.
    std::string traj = straightPath(5, 0.2, circlePath);
    traj.insert(traj.find('\n') + 1, "\n   # a comment\n");
    writeText(box / "traj.txt", traj);
    const Result r = box.run("track circle.json --trajectory traj.txt --out out.json --drift-check-every 2");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(r.err.empty());
    CHECK(r.out.find("wrote        out.json") != std::string::npos);
    const Json j = Json::parse(readText(box / "out.json"));
    for (const char* key : {"command", "scene", "dimension", "mode", "method", "trajectory", "resolution", "h",
                            "decimals", "emergence", "reinitializations", "reseeds", "drift", "frames", "timings_ms"})
        CHECK_MESSAGE(j.contains(key), key);
    CHECK(j["command"] == "track");
    CHECK(j["mode"] == "advect");
    CHECK(j["dimension"] == 2);
    REQUIRE(j["frames"].size() == 5);
    for (std::size_t i = 0; i < 5; ++i) {
        const Json& f = j["frames"][i];
        checkFrameShape(f, 2);
        CHECK(f["t"].get<double>() == doctest::Approx(0.05 * double(i)));
        CHECK(f["line"] == int(i) + 4);  // after the comment header, a blank line and a comment
        CHECK(f["visible_horizons"].size() == 2);
        // The drift is measured every second frame (the start is the static answer itself).
        CHECK(f["drift_cells"]["horizons"].is_number() == (i == 2 || i == 4));
    }
    CHECK(j["drift_check_every"] == 2);
    CHECK(j["frames"][0]["reseeded"] == true);  // the start is the static solve
    REQUIRE(j["reseeds"].size() >= 1);
    CHECK(j["reseeds"][0]["cause"] == "start");
    CHECK(j["reinitializations"] == j["reseeds"].size() - 1);
    CHECK(j["emergence"].empty());  // one body: nothing hidden
    CHECK(j["drift"]["max_horizon_cells"].is_number());
}

TEST_CASE("track: JSON shape of a 3D scene (curves, velocities per point)") {
    Sandbox box;
    writeText(box / "sphere.json",
              R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [1, 1, 1]}, "resolution": 41,
  "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.2}], "observer": [0.1, 0.5, 0.5]})");
    writeText(box / "traj.txt", "0 0.1 0.45 0.5\n0.05 0.1 0.5 0.5\n0.1 0.1 0.55 0.5\n");
    const Result r = box.run("track sphere.json --trajectory traj.txt --out out.json");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const Json j = Json::parse(readText(box / "out.json"));
    CHECK(j["dimension"] == 3);
    REQUIRE(j["frames"].size() == 3);
    for (const Json& f : j["frames"]) {
        checkFrameShape(f, 3);
        CHECK(f["visible_horizons"].size() >= 1);
    }
    // The horizon circle of the last frame: every point on the sphere.
    for (const Json& line : j["frames"][2]["visible_horizons"])
        for (const Json& p : line) {
            const glm::dvec3 q(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
            CHECK(std::abs(glm::length(q - glm::dvec3(0.5)) - 0.2) < 0.5 / 40.0);
        }
}

TEST_CASE("track: a circle, a straight path: advected horizons on the tangent points, --recompute agrees") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    writeText(box / "traj.txt", straightPath(kFrames, 0.6, circlePath));
    // The drift measured at every frame (the static answer each time).
    const Result r = box.run("track circle.json --trajectory traj.txt --out adv.json --drift-check-every 1");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const Result rr = box.run("track circle.json --trajectory traj.txt --out rec.json --recompute");
    REQUIRE_MESSAGE(rr.code == 0, rr.err);
    const Json a = Json::parse(readText(box / "adv.json")), s = Json::parse(readText(box / "rec.json"));
    REQUIRE(a["frames"].size() == std::size_t(kFrames));
    REQUIRE(s["frames"].size() == std::size_t(kFrames));
    CHECK(s["mode"] == "recompute");
    CHECK(s["reinitializations"] == 0);

    // The last frame: both tangent points within 1 h, velocities within 5 % of the exact
    // derivative of the closed-form points (central difference in t).
    const Json& last = a["frames"][kFrames - 1];
    REQUIRE(last["visible_horizons"].size() == 2);
    const double t = 0.6, dt = 1e-6;
    const auto exact = tangentPoints(circlePath(t), kC, kR);
    const auto before = tangentPoints(circlePath(t - dt), kC, kR), after = tangentPoints(circlePath(t + dt), kC, kR);
    double worst = 0.0, worstV = 0.0;
    for (int k = 0; k < 2; ++k) {
        std::size_t best = 0;
        double d = kInf;
        for (std::size_t i = 0; i < 2; ++i) {
            const double di = glm::length(point2(last["visible_horizons"][i][0]) - exact[std::size_t(k)]);
            if (di < d) d = di, best = i;
        }
        const glm::dvec2 vExact = (after[std::size_t(k)] - before[std::size_t(k)]) / (2.0 * dt);
        const glm::dvec2 v = point2(last["horizon_velocities"][best][0]);
        worst = std::max(worst, d / kH);
        worstV = std::max(worstV, glm::length(v - vExact) / glm::length(vExact));
        CHECK(d < kH);
        CHECK(glm::length(v - vExact) < 0.05 * glm::length(vExact));
    }
    MESSAGE("last of 61 advected frames: tangent points within ", worst, " h, velocities within ", 100.0 * worstV, " %");

    // --recompute against the advection, every frame: within the drift tolerance (1.5 cells).
    const double tol = a["drift_tolerance_cells"].get<double>() * kH;
    double maxDist = 0.0;
    for (int i = 0; i < kFrames; ++i) {
        const Json &fa = a["frames"][i], &fs = s["frames"][i];
        REQUIRE(fa["visible_horizons"].size() == fs["visible_horizons"].size());
        for (const Json& pa : fa["visible_horizons"]) {
            double d = kInf;
            for (const Json& ps : fs["visible_horizons"]) d = std::min(d, glm::length(point2(pa[0]) - point2(ps[0])));
            maxDist = std::max(maxDist, d);
        }
    }
    MESSAGE("advected vs recomputed horizons: max ", maxDist / kH, " cells");
    CHECK(maxDist <= tol);
    // The drift the tracker measured is that distance (the same static answer), up to rounding.
    CHECK(a["drift"]["max_horizon_cells"].get<double>() == doctest::Approx(maxDist / kH).epsilon(0.05));
}

TEST_CASE("track: a small circle behind a large one: its emergence time and the re-seed") {
    Sandbox box;
    writeText(box / "two.json",
              R"({"dimension": 2, "domain": {"min": [0, 0], "max": [1, 1]}, "resolution": 129,
  "occluders": [{"type": "circle", "center": [0.4, 0.5], "radius": 0.15},
                {"type": "circle", "center": [0.75, 0.5], "radius": 0.04}], "observer": [0.1, 0.5]})");
    auto path = [](double t) { return glm::dvec2(0.1, 0.5 + 0.3 * t); };
    writeText(box / "up.txt", straightPath(41, 1.0, path));
    const Result r = box.run("track two.json --trajectory up.txt --out out.json");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const Json j = Json::parse(readText(box / "out.json"));
    const double exact = exactEmergence(path, {0.4, 0.5}, 0.15, {0.75, 0.5}, 0.04, 1.0);
    REQUIRE(j["emergence"].size() == 1);  // the large circle is visible
    const Json& e = j["emergence"][0];
    CHECK(e["occluder"] == 1);
    CHECK(e["clearance"].get<double>() < 0.0);
    REQUIRE(e["time"].is_number());
    REQUIRE(e["first_order_time"].is_number());
    const double err = std::abs(e["time"].get<double>() - exact) / exact;
    const double errFirst = std::abs(e["first_order_time"].get<double>() - exact) / exact;
    MESSAGE("emergence: exact t = ", exact, ", time error ", err, ", first_order_time error ", errFirst);
    CHECK(err < 0.01);
    // The first frame at or after the predicted time re-seeds, cause "emergence".
    const double te = e["time"].get<double>();
    int frame = -1;
    for (const Json& f : j["frames"])
        if (f["t"].get<double>() >= te) {
            frame = f["frame"].get<int>();
            break;
        }
    REQUIRE(frame > 0);
    CHECK(j["frames"][frame]["reseeded"] == true);
    CHECK(j["frames"][frame]["cause"] == "emergence");
    bool listed = false;
    for (const Json& rs : j["reseeds"]) listed |= rs["cause"] == "emergence" && rs["frame"] == frame;
    CHECK(listed);
    CHECK(j["reinitializations"].get<int>() >= 1);
    // At the start only the large circle's two horizons are visible; at the end a horizon of the
    // small circle too (the one on the side the shadow left), and the terminator where the large
    // circle's shadow edge crosses it.
    CHECK(j["frames"][0]["visible_horizons"].size() == 2);
    CHECK(j["frames"][0]["visible_terminators"].empty());
    auto onSmall = [&](const Json& list) {
        std::size_t n = 0;
        for (const Json& p : list) n += std::abs(glm::length(point2(p[0]) - glm::dvec2(0.75, 0.5)) - 0.04) < kH;
        return n;
    };
    CHECK(onSmall(j["frames"][40]["visible_horizons"]) >= 1);
    CHECK(onSmall(j["frames"][40]["visible_terminators"]) >= 1);
}

TEST_CASE("track --points: psi_min psi_max over the trajectory against the exact visibility per frame") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    writeText(box / "traj.txt", straightPath(kFrames, 0.6, circlePath));
    // Visible from every frame, hidden from every frame (straight behind), seen from some frames
    // only, inside the circle; a comment and a blank line are no points.
    const std::vector<glm::dvec2> pts = {{0.05, 0.5}, {0.9, 0.5}, {0.9, 0.2}, {0.5, 0.5}};
    writeText(box / "pts.txt", "# x y\n0.05 0.5\n\n0.9 0.5\n0.9, 0.2\n0.5 0.5\n");
    const Result r = box.run("track circle.json --trajectory traj.txt --out out.json --points pts.txt");
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto lines = linesOf(r.out);
    REQUIRE(lines.size() == pts.size());  // stdout: the points only
    for (std::size_t k = 0; k < pts.size(); ++k) {
        CAPTURE(k);
        std::istringstream in(lines[k]);
        double lo = 0, hi = 0;
        REQUIRE(static_cast<bool>(in >> lo >> hi));
        CHECK(lo <= hi);
        // Exact: visible from x iff the segment misses the disc (distance from the centre > r).
        bool always = true, some = false;
        for (int i = 0; i < kFrames; ++i) {
            const glm::dvec2 o = circlePath(0.6 * i / (kFrames - 1)), d = pts[k] - o;
            const double s = std::clamp(glm::dot(kC - o, d) / glm::dot(d, d), 0.0, 1.0);
            const bool visible = glm::length(o + s * d - kC) > kR;
            always &= visible;
            some |= visible;
        }
        CHECK((lo >= 0.0) == always);
        CHECK((hi >= 0.0) == some);
    }
    // The classes of the four: always, never, sometimes, never.
    CHECK(std::stod(linesOf(r.out)[0]) >= 0.0);
    // The same from stdin.
    const Result rs = box.run("track circle.json --trajectory traj.txt --out out.json --points -",
                              readText(box / "pts.txt"));
    REQUIRE(rs.code == 0);
    CHECK(rs.out == r.out);
}

TEST_CASE("track: errors name FILE:LINE or the option, exit 1, no file left") {
    Sandbox box;
    writeText(box / "circle.json", kCircleScene);
    writeText(box / "bad.txt", "0 0.1 0.3\n0.1 0.1 0.35\n0.2 0.1\n0.3 0.1 0.45\n");
    writeText(box / "inside.txt", "0 0.1 0.3\n0.1 0.1 0.35\n# a comment\n0.2 0.5 0.5\n");
    writeText(box / "back.txt", "0 0.1 0.3\n0.1 0.1 0.35\n0.1 0.1 0.4\n");
    writeText(box / "outside.txt", "0 0.1 0.3\n0.1 1.5 0.35\n");
    writeText(box / "ok.txt", "0 0.1 0.3\n0.1 0.1 0.35\n");
    writeText(box / "pts.txt", "0.2 0.2\n2 0.5\n");
    const std::vector<std::string> inputs = {"bad.txt", "back.txt", "circle.json", "inside.txt", "ok.txt",
                                             "outside.txt", "pts.txt"};
    const std::string base = "track circle.json --out out.json --trajectory ";
    checkError(box, base + "bad.txt", "bad.txt:3:", inputs);
    checkError(box, base + "inside.txt", "inside.txt:4: observer", inputs);
    checkError(box, base + "inside.txt", "inside an occluder", inputs);
    checkError(box, base + "back.txt", "back.txt:3:", inputs);
    checkError(box, base + "outside.txt", "outside.txt:2: observer", inputs);
    checkError(box, base + "missing.txt", "missing.txt", inputs);
    checkError(box, base + "ok.txt --points pts.txt", "pts.txt:2: point", inputs);
    checkError(box, base + "ok.txt --method exact", "--method", inputs);
    checkError(box, base + "ok.txt --drift-check-every 1.5", "--drift-check-every", inputs);
    checkError(box, base + "ok.txt --drift-check-every -1", "--drift-check-every", inputs);
    checkError(box, base + "ok.txt --drift-tolerance -1", "--drift-tolerance", inputs);
    checkError(box, base + "ok.txt --visible-tolerance -1", "--visible-tolerance", inputs);
    checkError(box, "track circle.json --out out.txt --trajectory ok.txt", "--out", inputs);
    checkError(box, "track circle.json --out nodir/out.json --trajectory ok.txt", "--out", inputs);
    checkError(box, "track dem.tif --out out.json --trajectory ok.txt", "raster", inputs);
    // A 3-number line in a 2D scene.
    writeText(box / "three.txt", "0 0.1 0.3 0.5\n");
    std::vector<std::string> more = inputs;
    more.push_back("three.txt");
    checkError(box, base + "three.txt", "three.txt:1:", more);
    // --observer is no option here (the trajectory's): a usage error.
    const Result u = box.run(base + "ok.txt --observer 0.1,0.5");
    CHECK(u.code == 2);
    CHECK(box.files() == [&] {
        std::sort(more.begin(), more.end());
        return more;
    }());
}
