// Tests of engine/trajectory.h: the trajectory file format (parse errors name FILE:LINE and what
// was expected; blank and '#' lines skipped; write/read round trip exact; atomic write), the
// position and velocity along a trajectory, and cumulative visibility (paper Fig. 13) against
// the per-sample visibility: the classes from the accumulated min/max psi equal the classes from
// the per-sample signs, and where no sample is near its shadow boundary they equal the classes
// of the exact visibility.
#include "engine/trajectory.h"

#include "engine/error.h"
#include "engine/level_set.h"
#include "engine/visibility.h"
#include "input_error_of.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <unistd.h>

using namespace vantage;
using vantage::testing::inputErrorOf;

namespace {

std::string parseError2(const std::string& text, const std::string& name = "walk.txt") {
    return inputErrorOf([&] { parseTrajectory<2>(text, name); }).what();
}
std::string parseError3(const std::string& text) {
    return inputErrorOf([&] { parseTrajectory<3>(text, "walk.txt"); }).what();
}
std::string parseErrorTerrain(const std::string& text) {
    return inputErrorOf([&] { parseTerrainTrajectory(text, "path.txt"); }).what();
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A fresh directory for files, removed at the end.
struct TempDir {
    std::filesystem::path path;
    TempDir() {
        path = std::filesystem::temp_directory_path() /
               ("vantage_test_trajectory_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
        std::filesystem::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    static int& counter() {
        static int c = 0;
        return c;
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
    std::size_t entries() const {
        std::size_t n = 0;
        for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(path)) ++n;
        return n;
    }
};

void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}
std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

Occluders<2> circlesScene() {
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{0.55, 0.5}, 0.15});
    occ.primitives.push_back(Ball<2>{{0.3, 0.8}, 0.07});
    occ.primitives.push_back(Box<2>{{0.25, 0.15}, {0.4, 0.3}});
    return occ;
}

TrajectoryClass classOfSigns(bool anyVisible, bool allVisible) {
    return allVisible ? TrajectoryClass::VisibleAlways
                      : (anyVisible ? TrajectoryClass::VisibleSometimes : TrajectoryClass::HiddenAlways);
}

}  // namespace

TEST_CASE("trajectory parse: samples, blank and # lines skipped, commas and tabs, line numbers kept") {
    const std::string text =
        "# t x y\n"
        "\n"
        "0 0.1 0.2\n"
        "   # an indented comment\n"
        "0.5\t0.3,0.4\r\n"
        "  \t \n"
        "+1.25 , -0.5 1e-1\n";
    const Trajectory<2> tr = parseTrajectory<2>(text, "walk.txt");
    REQUIRE(tr.size() == 3);
    CHECK(tr[0].t == 0.0);
    CHECK(tr[0].position == glm::dvec2(0.1, 0.2));
    CHECK(tr[0].line == 3);
    CHECK(tr[1].t == 0.5);
    CHECK(tr[1].position == glm::dvec2(0.3, 0.4));
    CHECK(tr[1].line == 5);
    CHECK(tr[2].t == 1.25);
    CHECK(tr[2].position == glm::dvec2(-0.5, 0.1));
    CHECK(tr[2].line == 7);
    // No final newline; 3D.
    const Trajectory<3> t3 = parseTrajectory<3>("1 2 3 4", "w");
    REQUIRE(t3.size() == 1);
    CHECK(t3[0].position == glm::dvec3(2, 3, 4));
    CHECK(t3[0].line == 1);
}

TEST_CASE("trajectory parse errors name FILE:LINE, what was expected and the text") {
    // Wrong count of numbers.
    std::string e = parseError2("0 0 0\n1 0.5\n");
    CHECK(contains(e, "walk.txt:2: "));
    CHECK(contains(e, "expected \"t x y\" (3 numbers)"));
    CHECK(contains(e, "got 2 values"));
    CHECK(contains(e, "\"1 0.5\""));
    e = parseError3("0 1 2\n");
    CHECK(contains(e, "walk.txt:1: "));
    CHECK(contains(e, "expected \"t x y z\" (4 numbers), got 3 values"));
    e = parseError2("# c\n0 1 2 3\n");
    CHECK(contains(e, "walk.txt:2: expected \"t x y\" (3 numbers), got 4 values"));
    // Not a number.
    e = parseError2("0 0 0\n\n1 abc 2\n");
    CHECK(contains(e, "walk.txt:3: expected a number, got \"abc\""));
    CHECK(contains(e, "in \"1 abc 2\""));
    CHECK(contains(parseError2("0 1x 2\n"), "walk.txt:1: expected a number, got \"1x\""));
    CHECK(contains(parseError2("0 +-1 2\n"), "walk.txt:1: expected a number, got \"+-1\""));
    // NaN and infinities.
    CHECK(contains(parseError2("0 nan 2\n"), "walk.txt:1: expected a finite number, got \"nan\""));
    CHECK(contains(parseError2("0 0 0\n1 2 -inf\n"), "walk.txt:2: expected a finite number, got \"-inf\""));
    CHECK(contains(parseError2("0 1e999 2\n"), "walk.txt:1: expected a finite number, got \"1e999\""));
    // A tiny number is a number.
    CHECK(parseTrajectory<2>("0 1e-320 2\n", "w")[0].position.x >= 0.0);
    // Time not increasing (equal, then smaller).
    e = parseError2("0 0 0\n# c\n0 1 1\n");
    CHECK(contains(e, "walk.txt:3: expected a time greater than 0 (line 1), got \"0\""));
    e = parseError2("0 0 0\n2 0 0\n1.5 0 0\n");
    CHECK(contains(e, "walk.txt:3: expected a time greater than 2 (line 2), got \"1.5\""));
    // Empty: no lines, only comments and blanks.
    CHECK(parseError2("") == "walk.txt: no samples (expected lines \"t x y\")");
    CHECK(parseError2("# only\n\n   \n") == "walk.txt: no samples (expected lines \"t x y\")");
    CHECK(contains(parseError3(""), "no samples (expected lines \"t x y z\")"));
}

TEST_CASE("terrain trajectory parse: t x y [height], errors name FILE:LINE") {
    const auto tr = parseTerrainTrajectory("0 100 200\n1 110 205 7.5\n", "path.txt");
    REQUIRE(tr.size() == 2);
    CHECK(tr[0].x == 100.0);
    CHECK(tr[0].y == 200.0);
    CHECK_FALSE(tr[0].height.has_value());
    CHECK(tr[1].height.value() == 7.5);
    CHECK(tr[1].line == 2);
    CHECK(contains(parseErrorTerrain("0 1\n"), "path.txt:1: expected \"t x y [height]\" (3 or 4 numbers), got 2 values"));
    CHECK(contains(parseErrorTerrain("0 1 2 3 4\n"), "path.txt:1: expected \"t x y [height]\" (3 or 4 numbers), got 5 values"));
    CHECK(contains(parseErrorTerrain("0 1 2 h\n"), "path.txt:1: expected a number, got \"h\""));
    CHECK(contains(parseErrorTerrain("0 1 2\n0 1 2\n"), "path.txt:2: expected a time greater than 0 (line 1)"));
    CHECK(parseErrorTerrain("\n#\n") == "path.txt: no samples (expected lines \"t x y [height]\")");
}

TEST_CASE("trajectory files: missing file, directory, read as parsed") {
    TempDir dir;
    const std::string missing = dir.file("nope.txt");
    std::string e = inputErrorOf([&] { readTrajectory<2>(missing); }).what();
    CHECK(contains(e, missing + ": cannot open trajectory file: "));
    CHECK(contains(e, "No such file"));
    e = inputErrorOf([&] { readTrajectory<3>(dir.path.string()); }).what();
    CHECK(e == dir.path.string() + ": cannot open trajectory file: is a directory");
    e = inputErrorOf([&] { readTerrainTrajectory(dir.path.string()); }).what();
    CHECK(e == dir.path.string() + ": cannot open trajectory file: is a directory");
    const std::string f = dir.file("w.txt");
    writeText(f, "0 1 2\n1 3\n");
    CHECK(contains(inputErrorOf([&] { readTrajectory<2>(f); }).what(), f + ":2: expected \"t x y\""));
    writeText(f, "0 1 2\n1 3 4\n");
    CHECK(readTrajectory<2>(f).size() == 2);
}

TEST_CASE("trajectory write/read round trip is exact, atomic, bad trajectories refused") {
    TempDir dir;
    Trajectory<3> tr;
    const double third = 1.0 / 3.0;
    for (int k = 0; k < 50; ++k) {
        TrajectorySample<3> s;
        s.t = k * 0.1 + third * 1e-3;
        s.position = {std::sin(k * 0.7) * 1e-7, std::cos(k * 1.3) * 123456.789, -third * k};
        tr.push_back(s);
    }
    const std::string text = formatTrajectory<3>(tr);
    CHECK(text.rfind("# t x y z\n", 0) == 0);
    const std::string f = dir.file("out.txt");
    writeTrajectory<3>(tr, f);
    CHECK(readText(f) == text);
    const Trajectory<3> back = readTrajectory<3>(f);
    REQUIRE(back.size() == tr.size());
    for (std::size_t k = 0; k < tr.size(); ++k) {
        CHECK(back[k].t == tr[k].t);  // bit-exact (%.17g)
        CHECK(back[k].position == tr[k].position);
        CHECK(back[k].line == int(k) + 2);  // after the comment line
    }
    // 2D and terrain.
    Trajectory<2> t2{{0.0, {0.1, 0.2}, 0}, {0.7, {third, -third}, 0}};
    const Trajectory<2> b2 = parseTrajectory<2>(formatTrajectory<2>(t2), "x");
    CHECK(b2[1].position == t2[1].position);
    std::vector<TerrainTrajectorySample> tt{{0.0, 512345.25, 4123456.125, std::nullopt, 0},
                                            {0.04, 512346.0 + third, 4123457.0, 1.7, 0}};
    const std::string tf = dir.file("terrain.txt");
    writeTerrainTrajectory(tt, tf);
    const auto tb = readTerrainTrajectory(tf);
    REQUIRE(tb.size() == 2);
    CHECK(tb[0].x == tt[0].x);
    CHECK(tb[0].y == tt[0].y);
    CHECK_FALSE(tb[0].height.has_value());
    CHECK(tb[1].x == tt[1].x);
    CHECK(tb[1].height.value() == 1.7);

    // Refused, and nothing written (the old file kept whole, no temp file left).
    const std::size_t before = dir.entries();
    Trajectory<3> bad = tr;
    bad[10].t = bad[9].t;
    InputError err = inputErrorOf([&] { writeTrajectory<3>(bad, f); });
    CHECK(err.field == "trajectory");
    CHECK(contains(err.what(), "sample 10: time"));
    CHECK(contains(err.what(), "not greater than"));
    bad = tr;
    bad[3].position.y = std::numeric_limits<double>::quiet_NaN();
    CHECK(contains(inputErrorOf([&] { writeTrajectory<3>(bad, f); }).what(), "sample 3 has a number that is not finite"));
    CHECK(contains(inputErrorOf([&] { writeTrajectory<3>({}, f); }).what(), "no samples"));
    CHECK(readText(f) == text);
    CHECK(dir.entries() == before);
    // A directory that does not exist: InputError naming the file.
    const std::string nodir = dir.file("no/such/dir/t.txt");
    CHECK(contains(inputErrorOf([&] { writeTrajectory<3>(tr, nodir); }).what(), nodir));
    CHECK_FALSE(std::filesystem::exists(nodir));
}

TEST_CASE("trajectoryPosition / trajectoryVelocity: linear between samples, ends outside") {
    const Trajectory<2> tr{{1.0, {0.0, 0.0}, 0}, {2.0, {1.0, 2.0}, 0}, {4.0, {1.0, 6.0}, 0}};
    CHECK(trajectoryPosition(tr, 0.0) == glm::dvec2(0.0, 0.0));  // before: first
    CHECK(trajectoryPosition(tr, 1.0) == glm::dvec2(0.0, 0.0));
    CHECK(trajectoryPosition(tr, 1.5) == glm::dvec2(0.5, 1.0));
    CHECK(trajectoryPosition(tr, 2.0) == glm::dvec2(1.0, 2.0));
    CHECK(trajectoryPosition(tr, 3.0) == glm::dvec2(1.0, 4.0));
    CHECK(trajectoryPosition(tr, 4.0) == glm::dvec2(1.0, 6.0));
    CHECK(trajectoryPosition(tr, 9.0) == glm::dvec2(1.0, 6.0));  // after: last
    // Continuity at a sample: just before and after approach the sample.
    const glm::dvec2 before = trajectoryPosition(tr, 2.0 - 1e-9), after = trajectoryPosition(tr, 2.0 + 1e-9);
    CHECK(glm::length(before - glm::dvec2(1.0, 2.0)) < 1e-8);
    CHECK(glm::length(after - glm::dvec2(1.0, 2.0)) < 1e-8);
    // Velocities: per segment; at a sample time, the segment starting there; the last at the end.
    CHECK(trajectoryVelocity(tr, 0.0) == glm::dvec2(1.0, 2.0));
    CHECK(trajectoryVelocity(tr, 1.0) == glm::dvec2(1.0, 2.0));
    CHECK(trajectoryVelocity(tr, 1.7) == glm::dvec2(1.0, 2.0));
    CHECK(trajectoryVelocity(tr, 2.0) == glm::dvec2(0.0, 2.0));
    CHECK(trajectoryVelocity(tr, 3.9) == glm::dvec2(0.0, 2.0));
    CHECK(trajectoryVelocity(tr, 4.0) == glm::dvec2(0.0, 2.0));
    CHECK(trajectoryVelocity(tr, 10.0) == glm::dvec2(0.0, 2.0));
    // The velocity is the derivative of the position inside a segment.
    const double dt = 1e-6;
    const glm::dvec2 fd = (trajectoryPosition(tr, 3.2 + dt) - trajectoryPosition(tr, 3.2 - dt)) / (2 * dt);
    CHECK(glm::length(fd - trajectoryVelocity(tr, 3.2)) < 1e-6);
    // One sample: there always, at rest.
    const Trajectory<3> one{{5.0, {1.0, 2.0, 3.0}, 0}};
    CHECK(trajectoryPosition(one, -1.0) == glm::dvec3(1, 2, 3));
    CHECK(trajectoryPosition(one, 7.0) == glm::dvec3(1, 2, 3));
    CHECK(trajectoryVelocity(one, 5.0) == glm::dvec3(0.0));
    // Empty: InputError.
    CHECK(inputErrorOf([] { trajectoryPosition(Trajectory<2>{}, 0.0); }).field == "trajectory");
    CHECK(inputErrorOf([] { trajectoryVelocity(Trajectory<3>{}, 0.0); }).field == "trajectory");
}

TEST_CASE("classifyTrajectory, names, classifyCounts") {
    CHECK(classifyTrajectory(0.0, 1.0) == TrajectoryClass::VisibleAlways);
    CHECK(classifyTrajectory(-0.1, 0.0) == TrajectoryClass::VisibleSometimes);
    CHECK(classifyTrajectory(-0.2, -0.1) == TrajectoryClass::HiddenAlways);
    CHECK(trajectoryClassName(TrajectoryClass::HiddenAlways) == "hidden_always");
    CHECK(trajectoryClassName(TrajectoryClass::VisibleSometimes) == "visible_sometimes");
    CHECK(trajectoryClassName(TrajectoryClass::VisibleAlways) == "visible_always");
    const auto c = classifyCounts({0, 1, 4, 5, 3}, 5);
    REQUIRE(c.size() == 5);
    CHECK(c[0] == TrajectoryClass::HiddenAlways);
    CHECK(c[1] == TrajectoryClass::VisibleSometimes);
    CHECK(c[2] == TrajectoryClass::VisibleSometimes);
    CHECK(c[3] == TrajectoryClass::VisibleAlways);
    CHECK(c[4] == TrajectoryClass::VisibleSometimes);
    const auto one = classifyCounts({0, 1}, 1);
    CHECK(one[0] == TrajectoryClass::HiddenAlways);
    CHECK(one[1] == TrajectoryClass::VisibleAlways);
}

TEST_CASE("CumulativeVisibility against per-sample visibility: circles, observer on a line (Fig. 13)") {
    const int N = 129;
    const Grid2 g = Grid2::fromDomain({0, 0}, {1, 1}, {N, N});
    const double h = g.minSpacing();
    const Occluders<2> occ = circlesScene();
    const Field2 phi = sampleLevelSet(g, occ);
    // The observer walks down the left side past the circles: 24 samples at 1/30 s.
    Trajectory<2> tr;
    for (int k = 0; k < 24; ++k) tr.push_back({k / 30.0, {0.1 + 0.0031 * k, 0.9 - 0.031 * k}, 0});
    const std::vector<glm::dvec2> points{{0.9, 0.5}, {0.8, 0.95}, {0.05, 0.05}, {0.7137, 0.2113}};

    CumulativeVisibility<2> cv;
    cv.reset(g, points);
    CHECK(cv.samples() == 0);
    CHECK(cv.classCounts() == std::array<std::size_t, 3>{0, 0, 0});
    VisibilitySolver<2> solver(SweepOptions{VisibilityMethod::Sweep, 2});
    std::vector<Field2> sweeps, exacts;
    for (const auto& s : tr) {
        const glm::dvec2 o = trajectoryPosition(tr, s.t);
        sweeps.push_back(solver.solve(phi, o));
        exacts.push_back(exactVisibility(g, occ, o, 2));
        cv.add(sweeps.back());
    }
    CHECK(cv.samples() == int(tr.size()));

    const Field2 classes = cv.classes();
    std::size_t checkedAgainstExact = 0;
    std::array<std::size_t, 3> perClass{0, 0, 0};
    std::size_t mismatchesNear = 0;
    for (std::size_t i = 0; i < g.count(); ++i) {
        bool any = false, all = true, anyExact = false, allExact = true, far = true;
        float lo = std::numeric_limits<float>::infinity(), hi = -lo;
        std::uint32_t count = 0;
        for (std::size_t k = 0; k < tr.size(); ++k) {
            const float v = sweeps[k][i];
            any = any || v >= 0.0f;
            all = all && v >= 0.0f;
            count += v >= 0.0f;
            lo = std::min(lo, v);
            hi = std::max(hi, v);
            anyExact = anyExact || exacts[k][i] >= 0.0f;
            allExact = allExact && exacts[k][i] >= 0.0f;
            far = far && std::abs(exacts[k][i]) > 2.0 * h;
        }
        REQUIRE(cv.psiMin()[i] == lo);
        REQUIRE(cv.psiMax()[i] == hi);
        REQUIRE(cv.visibleCount()[i] == count);
        const TrajectoryClass c = classifyTrajectory(cv.psiMin()[i], cv.psiMax()[i]);
        REQUIRE(c == classOfSigns(any, all));
        REQUIRE(classes[i] == float(int(c)));
        ++perClass[std::size_t(c)];
        if (far) {
            ++checkedAgainstExact;
            if (c != classOfSigns(anyExact, allExact)) ++mismatchesNear;
        }
    }
    CHECK(mismatchesNear == 0);
    MESSAGE("nodes " << g.count() << ": hidden always " << perClass[0] << ", visible sometimes " << perClass[1]
                     << ", visible always " << perClass[2] << "; " << checkedAgainstExact
                     << " nodes with every |psi_exact| > 2h agree with the exact classes");
    CHECK(checkedAgainstExact > g.count() / 4);  // not vacuous: 6502 of 16641 at N = 129
    CHECK(cv.classCounts() == perClass);
    CHECK(perClass[0] + perClass[1] + perClass[2] == g.count());
    // All three classes occur (the occluders' insides are hidden always; the far corner behind
    // the big circle is seen from some positions only; the open top right is always seen).
    CHECK(perClass[0] > 0);
    CHECK(perClass[1] > 0);
    CHECK(perClass[2] > 0);

    // Points: min / max of the sampled psi over the samples.
    REQUIRE(cv.points().size() == points.size());
    for (std::size_t p = 0; p < points.size(); ++p) {
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (const Field2& s : sweeps) {
            lo = std::min(lo, s.sample(points[p]));
            hi = std::max(hi, s.sample(points[p]));
        }
        CHECK(cv.pointMin()[p] == lo);
        CHECK(cv.pointMax()[p] == hi);
    }

    // Fed the exact psi, the classes are exactly the exact per-sample classes everywhere.
    CumulativeVisibility<2> ce;
    ce.reset(g);
    for (const Field2& e : exacts) ce.add(e);
    const Field2 ec = ce.classes();
    for (std::size_t i = 0; i < g.count(); ++i) {
        bool any = false, all = true;
        for (const Field2& e : exacts) {
            any = any || e[i] >= 0.0f;
            all = all && e[i] >= 0.0f;
        }
        REQUIRE(ec[i] == float(int(classOfSigns(any, all))));
    }

    // reset() starts over.
    cv.reset(g);
    CHECK(cv.samples() == 0);
    cv.add(sweeps.front());
    CHECK(cv.samples() == 1);
    const auto one = cv.classCounts();
    CHECK(one[1] == 0);  // one sample: nothing is "sometimes"
    CHECK(one[0] + one[2] == g.count());
}

TEST_CASE("CumulativeVisibility 3D: a sphere and an observer on a line, wrong grid refused") {
    const Grid3 g = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(33));
    Occluders<3> occ;
    occ.primitives.push_back(Ball<3>{{0.5, 0.5, 0.5}, 0.2});
    CumulativeVisibility<3> cv;
    cv.reset(g, {{0.95, 0.7, 0.5}});
    std::vector<Field3> exacts;
    for (int k = 0; k < 5; ++k) {
        exacts.push_back(exactVisibility(g, occ, glm::dvec3(0.05, 0.1 + 0.2 * k, 0.5), 2));
        cv.add(exacts.back());
    }
    const auto counts = cv.classCounts();
    CHECK(counts[0] + counts[1] + counts[2] == g.count());
    // The sphere's centre is hidden always; the observer's corner is visible always; the point
    // (0.95, 0.7, 0.5) behind the sphere is hidden from the middle position (its segment passes
    // 0.098 from the centre) and seen from the last (0.293 from the centre, radius 0.2).
    CHECK(cv.classes().at({16, 16, 16}) == float(int(TrajectoryClass::HiddenAlways)));
    CHECK(cv.classes().at({0, 0, 16}) == float(int(TrajectoryClass::VisibleAlways)));
    CHECK(cv.pointMin()[0] < 0.0);
    CHECK(cv.pointMax()[0] >= 0.0);
    CHECK(classifyTrajectory(cv.pointMin()[0], cv.pointMax()[0]) == TrajectoryClass::VisibleSometimes);
    // A psi on another grid is refused; so is add() before reset().
    const Grid3 other = Grid3::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(17));
    InputError e = inputErrorOf([&] { cv.add(Field3(other)); });
    CHECK(e.field == "psi");
    CumulativeVisibility<3> fresh;
    CHECK(inputErrorOf([&] { fresh.add(exacts[0]); }).field == "psi");
    CHECK(cv.samples() == 5);  // the refused adds changed nothing
}
