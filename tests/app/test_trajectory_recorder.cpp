// Tests of app/gui/trajectory_recorder.h (GL-free): recording with the frame clock (stationary
// runs kept as their two ends), playback at real time with a speed factor and looping (positions
// equal trajectoryPosition at the played time), save / load in the --trajectory format of each
// kind with errors that name the file and line, and the terrain accumulation against
// cumulativeViewshed (engine/terrain.h) and classifyCounts.
#include "app/gui/trajectory_recorder.h"

#include "engine/terrain.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

using namespace vantage;
using namespace vantage::gui;
using vantage::testing::TempDir;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::string slurp(const std::string& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

TEST_CASE("recorder: frames timed from the start, a still run kept as its two ends, nothing when idle") {
    TrajectoryRecorder r(TrajectoryKind::Scene2D);
    r.recordFrame(1.0, {0.1, 0.2, 0.0});  // idle: ignored
    CHECK(r.samples().empty());
    r.startRecording(10.0);
    CHECK(r.recording());
    r.recordFrame(10.0, {0.1, 0.1, 0.0});
    r.recordFrame(10.016, {0.2, 0.1, 0.0});
    r.recordFrame(10.016, {0.3, 0.1, 0.0});  // not later: ignored
    r.recordFrame(10.033, {0.3, 0.1, 0.0});
    r.recordFrame(10.050, {0.3, 0.1, 0.0});  // still: the run's end moves
    r.recordFrame(10.500, {0.3, 0.1, 0.0});
    r.recordFrame(10.516, {0.3, 0.2, 0.0});
    r.recordFrame(10.6, {0.3, 0.2, std::numeric_limits<double>::quiet_NaN()});  // not finite: ignored
    r.stopRecording();
    CHECK_FALSE(r.recording());
    r.recordFrame(11.0, {0.9, 0.9, 0.0});  // stopped: ignored
    const Trajectory<3>& s = r.samples();
    REQUIRE(s.size() == 5);
    CHECK(s[0].t == 0.0);
    CHECK(s[1].t == doctest::Approx(0.016));
    CHECK(s[2].t == doctest::Approx(0.033));
    CHECK(s[2].position == glm::dvec3(0.3, 0.1, 0.0));
    CHECK(s[3].t == doctest::Approx(0.5));  // the still run: 0.033 .. 0.5
    CHECK(s[3].position == glm::dvec3(0.3, 0.1, 0.0));
    CHECK(s[4].position == glm::dvec3(0.3, 0.2, 0.0));
    // The observer stands still between 0.033 and 0.5 when played back.
    CHECK(trajectoryPosition(s, 0.25) == glm::dvec3(0.3, 0.1, 0.0));
    CHECK(r.duration() == doctest::Approx(0.516));
    // A new recording starts over.
    r.startRecording(20.0);
    CHECK(r.samples().empty());
}

TEST_CASE("recorder playback: real time times the speed, positions by trajectoryPosition, end and loop") {
    TrajectoryRecorder r(TrajectoryKind::Scene3D);
    CHECK_FALSE(r.startPlayback(0.0));  // nothing to play
    CHECK_FALSE(r.playbackFrame(0.0).has_value());
    const Trajectory<3> tr{{0.0, {0, 0, 0}, 0}, {1.0, {1, 0, 0}, 0}, {3.0, {1, 2, 0}, 0}};
    r.setSamples(tr);
    r.speed = 2.0;
    REQUIRE(r.startPlayback(100.0));
    CHECK(r.playing());
    auto p = r.playbackFrame(100.0);
    REQUIRE(p);
    CHECK(*p == glm::dvec3(0, 0, 0));
    p = r.playbackFrame(100.25);  // t = 0.5
    CHECK(r.playbackTime() == doctest::Approx(0.5));
    CHECK(*p == trajectoryPosition(tr, 0.5));
    r.speed = 0.5;  // a change of speed keeps the time continuous
    p = r.playbackFrame(101.25);  // + 1 s * 0.5 -> t = 1.0
    CHECK(r.playbackTime() == doctest::Approx(1.0));
    CHECK(glm::length(*p - glm::dvec3(1, 0, 0)) < 1e-12);
    r.speed = 1.0;
    p = r.playbackFrame(102.25);  // t = 2
    CHECK(glm::length(*p - glm::dvec3(1, 1, 0)) < 1e-12);
    CHECK_FALSE(r.finished());
    p = r.playbackFrame(110.0);  // past the end: the last position, stopped
    CHECK(*p == glm::dvec3(1, 2, 0));
    CHECK(r.finished());
    CHECK_FALSE(r.playing());
    CHECK_FALSE(r.playbackFrame(111.0).has_value());

    // Looping: wraps around, counts laps.
    r.loop = true;
    r.speed = 1.0;
    REQUIRE(r.startPlayback(0.0));
    CHECK_FALSE(r.finished());
    p = r.playbackFrame(7.5);  // 7.5 s into a 3 s trajectory: 2 laps, t = 1.5
    CHECK(r.laps() == 2);
    CHECK(r.playbackTime() == doctest::Approx(1.5));
    CHECK(glm::length(*p - trajectoryPosition(tr, 1.5)) < 1e-12);
    CHECK(r.playing());
    r.stopPlayback();
    CHECK_FALSE(r.playing());
    // A single sample plays once at its position.
    r.setSamples({{5.0, {0.3, 0.3, 0.3}, 0}});
    REQUIRE(r.startPlayback(0.0));
    p = r.playbackFrame(1.0);
    CHECK(*p == glm::dvec3(0.3, 0.3, 0.3));
    CHECK(r.finished());
}

TEST_CASE("recorder save / load: each kind's format, round trip exact, errors shown and nothing changed") {
    TempDir tmp;
    const double third = 1.0 / 3.0;
    // 2D scene: "t x y".
    TrajectoryRecorder r2(TrajectoryKind::Scene2D);
    r2.setSamples({{0.0, {0.1, third, 0.0}, 0}, {0.5, {0.25, 0.75, 0.0}, 0}});
    REQUIRE(r2.save(tmp / "s2.txt"));
    CHECK(slurp(tmp / "s2.txt").rfind("# t x y\n", 0) == 0);
    CHECK(parseTrajectory<2>(slurp(tmp / "s2.txt"), "s2").size() == 2);  // the CLI's format
    TrajectoryRecorder b2(TrajectoryKind::Scene2D);
    REQUIRE(b2.load(tmp / "s2.txt"));
    REQUIRE(b2.samples().size() == 2);
    CHECK(b2.samples()[0].position == glm::dvec3(0.1, third, 0.0));
    CHECK(b2.samples()[1].t == 0.5);
    // 3D scene: "t x y z"; a 2D file is an error naming the line.
    TrajectoryRecorder r3(TrajectoryKind::Scene3D);
    r3.setSamples({{0.0, {0.1, 0.2, third}, 0}, {1.0 / 30.0, {0.2, 0.2, 0.3}, 0}});
    REQUIRE(r3.save(tmp / "s3.txt"));
    TrajectoryRecorder b3(TrajectoryKind::Scene3D);
    REQUIRE(b3.load(tmp / "s3.txt"));
    CHECK(b3.samples()[0].position == r3.samples()[0].position);
    CHECK(b3.samples()[1].t == r3.samples()[1].t);
    CHECK_FALSE(b3.load(tmp / "s2.txt"));
    CHECK(contains(b3.error(), tmp / "s2.txt" + ":2: expected \"t x y z\" (4 numbers), got 3 values"));
    CHECK(b3.samples().size() == 2);  // unchanged
    CHECK(b3.samples()[0].position == r3.samples()[0].position);
    // Terrain: "t X Y height"; lines without a height take the default.
    TrajectoryRecorder rt(TrajectoryKind::Terrain);
    rt.setSamples({{0.0, {512345.5, 4123456.25, 2.0}, 0}, {0.1, {512375.5, 4123456.25, 12.5}, 0}});
    REQUIRE(rt.save(tmp / "t.txt"));
    const auto onDisk = readTerrainTrajectory(tmp / "t.txt");  // what `viewshed --trajectory` reads
    REQUIRE(onDisk.size() == 2);
    CHECK(onDisk[1].height.value() == 12.5);
    {
        std::ofstream f(tmp / "t2.txt");
        f << "0 100 200\n1 110 200 5\n";
    }
    TrajectoryRecorder bt(TrajectoryKind::Terrain);
    REQUIRE(bt.load(tmp / "t2.txt", 7.0));
    CHECK(bt.samples()[0].position == glm::dvec3(100, 200, 7.0));
    CHECK(bt.samples()[1].position == glm::dvec3(110, 200, 5.0));
    // Errors: a missing file, a directory, a bad line, an empty trajectory, a missing directory.
    CHECK_FALSE(bt.load(tmp / "missing.txt"));
    CHECK(contains(bt.error(), "missing.txt: cannot open trajectory file"));
    CHECK_FALSE(bt.load(tmp.path.string()));
    CHECK(contains(bt.error(), "is a directory"));
    {
        std::ofstream f(tmp / "bad.txt");
        f << "0 1 2\n# c\n1 x 2\n";
    }
    CHECK_FALSE(bt.load(tmp / "bad.txt"));
    CHECK(contains(bt.error(), "bad.txt:3: expected a number, got \"x\""));
    CHECK(bt.samples().size() == 2);
    TrajectoryRecorder empty(TrajectoryKind::Scene2D);
    CHECK_FALSE(empty.save(tmp / "e.txt"));
    CHECK(contains(empty.error(), "no samples"));
    CHECK_FALSE(std::filesystem::exists(tmp / "e.txt"));
    CHECK_FALSE(rt.save(tmp / "no/dir/t.txt"));
    CHECK(contains(rt.error(), "no/dir/t.txt"));
    CHECK_FALSE(rt.save(""));
    // setKind drops the samples.
    rt.setKind(TrajectoryKind::Scene3D);
    CHECK(rt.samples().empty());
}

TEST_CASE("TerrainCumulative: counts equal cumulativeViewshed, classes equal classifyCounts, nodata has none") {
    Heightfield f;
    f.nx = 40;
    f.ny = 30;
    f.cellX = f.cellY = 10.0;
    f.z.resize(f.count());
    for (int r = 0; r < f.ny; ++r)
        for (int c = 0; c < f.nx; ++c)
            f.z[f.index(c, r)] = float(20.0 * std::sin(c * 0.3) * std::cos(r * 0.25) + (c == 20 ? 40.0 : 0.0));
    f.z[f.index(3, 4)] = std::numeric_limits<float>::quiet_NaN();
    ViewshedOptions o;
    o.curvatureCoefficient = 0.0;
    const std::vector<ObserverSpec> obs{{{5, 5}, 2.0}, {{12, 20}, 10.0}, {{30, 10}, 2.0}, {{35, 25}, 30.0}};
    TerrainCumulative acc;
    CHECK(acc.classes().empty());
    for (const ObserverSpec& s : obs) {
        ViewshedOptions so = o;
        so.observerHeight = s.height;
        acc.add(computeViewshed(f, s.cell, so));
    }
    CHECK(acc.samples() == obs.size());
    const std::vector<std::uint32_t> ref = cumulativeViewshed(f, obs, o);
    REQUIRE(acc.counts().size() == ref.size());
    CHECK(acc.counts() == ref);
    const std::vector<std::uint8_t> cls = acc.classes();
    const std::vector<TrajectoryClass> want = classifyCounts(ref, std::uint32_t(obs.size()));
    std::array<std::size_t, 3> n{0, 0, 0};
    for (std::size_t i = 0; i < cls.size(); ++i) {
        if (!(f.z[i] == f.z[i])) {
            CHECK(cls[i] == kNoClass);
            continue;
        }
        REQUIRE(cls[i] == std::uint8_t(want[i]));
        ++n[cls[i]];
    }
    CHECK(acc.classCounts() == n);
    CHECK(n[0] + n[1] + n[2] == f.count() - 1);
    CHECK(n[0] > 0);
    CHECK(n[1] > 0);
    CHECK(n[2] > 0);
    // Another raster size starts over.
    Heightfield g = f;
    g.nx = 20;
    g.z.resize(g.count(), 0.0f);
    acc.add(computeViewshed(g, {1, 1}, o));
    CHECK(acc.samples() == 1);
    CHECK(acc.nx() == 20);
}
