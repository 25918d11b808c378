// `vantage viewshed DEM --trajectory FILE` end to end (the built binary): the cumulative viewshed
// of a moving observer (paper Fig. 13 on a terrain). Its counts equal `--observers` with the same
// positions and heights cell for cell, and equal the sum of the single-observer viewsheds of the
// samples; on a synthetic wall DEM and on the real n43 DEM (skipped without ../shared). Error
// cases: a message naming FILE:LINE, non-zero exit, no output file.
#include "engine/io/raster_io.h"

#include "tests/command_run.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

using namespace vantage;
namespace fs = std::filesystem;
using vantage::testing::TempDir;

namespace {

using vantage::testing::q;
using vantage::testing::slurp;
using Run = vantage::testing::CommandRun;
Run viewshed(const TempDir& tmp, const std::string& args) { return vantage::testing::runViewshed(tmp, args); }

// The wall scene of test_viewshed_cli: 41 x 21 cells of 1 m, ground 0, a 10 m wall on column 15,
// one nodata cell; cell (c, r) centred at (1000 + c + 0.5, 2000 - r - 0.5).
constexpr int kNx = 41, kNy = 21, kWallCol = 15;
constexpr double kX0 = 1000.0, kY0 = 2000.0;

void writeWallDem(const std::string& path) {
    RasterInfo info;
    const double gt[6] = {kX0, 1.0, 0.0, kY0, 0.0, -1.0};
    std::copy(gt, gt + 6, info.geoTransform);
    std::vector<float> z(std::size_t(kNx) * kNy, 0.0f);
    for (int r = 0; r < kNy; ++r) z[std::size_t(r) * kNx + kWallCol] = 10.0f;
    z[std::size_t(3) * kNx + 2] = std::numeric_limits<float>::quiet_NaN();
    writeRaster(path, info, kNx, kNy, z, -9999.0);
}

struct Sample {
    double t, x, y;
    double height;  // < 0: none (the command's --observer-height)
};

std::string num(double v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    return s.str();
}

void writeTrajectory(const std::string& path, const std::vector<Sample>& samples) {
    std::ofstream f(path);
    f << "# t x y [height]\n";
    for (const Sample& s : samples) {
        f << num(s.t) << " " << num(s.x) << "\t" << num(s.y);
        if (s.height >= 0) f << " " << num(s.height);
        f << "\n";
    }
}
void writeObservers(const std::string& path, const std::vector<Sample>& samples) {
    std::ofstream f(path);
    for (const Sample& s : samples) {
        f << num(s.x) << " " << num(s.y);
        if (s.height >= 0) f << " " << num(s.height);
        f << "\n";
    }
}

// The trajectory's counts against --observers (identical raster values) and against the sum of
// each sample's own viewshed (one --observer run per sample, with the sample's height or
// `height`, the --observer-height of the cumulative runs). Returns the trajectory's stats.
nlohmann::json checkAgainstObservers(const TempDir& tmp, const std::string& dem, const std::vector<Sample>& samples,
                                     const std::string& common, double height) {
    const std::string options = common + " --observer-height " + num(height);
    writeTrajectory(tmp / "traj.txt", samples);
    writeObservers(tmp / "obs.txt", samples);
    const std::string tOut = tmp / "traj.tif", oOut = tmp / "obs.tif", stats = tmp / "traj.json";
    Run r = viewshed(tmp, q(dem) + " --trajectory " + q(tmp / "traj.txt") + options + " --out " + q(tOut) +
                              " --stats " + q(stats));
    REQUIRE(r.rc == 0);
    CHECK(r.out.find("trajectory " + std::to_string(samples.size()) + " samples") != std::string::npos);
    Run ro = viewshed(tmp, q(dem) + " --observers " + q(tmp / "obs.txt") + options + " --out " + q(oOut));
    REQUIRE(ro.rc == 0);
    const Dem t = readDem(tOut), o = readDem(oOut);
    REQUIRE(t.field.nx == o.field.nx);
    REQUIRE(t.field.ny == o.field.ny);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < t.field.z.size(); ++i) differ += t.field.z[i] != o.field.z[i];
    CHECK(differ == 0);
    CHECK(t.info.geoTransform[0] == o.info.geoTransform[0]);
    CHECK(t.info.geoTransform[3] == o.info.geoTransform[3]);

    // The sum of the samples' single viewsheds (visible 1, else 0).
    std::vector<double> sum(t.field.z.size(), 0.0);
    for (std::size_t k = 0; k < samples.size(); ++k) {
        const Sample& s = samples[k];
        const std::string one = q(dem) + " --observer=" + num(s.x) + "," + num(s.y) + common +
                                " --observer-height " + num(s.height >= 0 ? s.height : height) +
                                " --visible-value 1 --invisible-value 0 --out " + q(tmp / "one.tif");
        REQUIRE(viewshed(tmp, one).rc == 0);
        const Dem v = readDem(tmp / "one.tif");
        for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += v.field.z[i];
    }
    std::size_t wrongSum = 0;
    for (std::size_t i = 0; i < sum.size(); ++i) wrongSum += double(t.field.z[i]) != sum[i];
    CHECK(wrongSum == 0);

    nlohmann::json js = nlohmann::json::parse(slurp(stats));
    CHECK(js["mode"] == "cumulative");
    CHECK(js["observers"] == samples.size());
    CHECK(js["trajectory"]["samples"] == samples.size());
    CHECK(js["trajectory"]["t_start"] == samples.front().t);
    CHECK(js["trajectory"]["t_end"] == samples.back().t);
    // The classes: valid cells seen by every sample / by some.
    const Dem d = readDem(dem);
    std::size_t always = 0, sometimes = 0, never = 0;
    for (std::size_t i = 0; i < sum.size(); ++i) {
        if (!(d.field.z[i] == d.field.z[i])) continue;
        if (sum[i] == double(samples.size())) ++always;
        else if (sum[i] > 0) ++sometimes;
        else ++never;
    }
    CHECK(js["visible_always_cells"] == always);
    CHECK(js["visible_sometimes_cells"] == sometimes);
    CHECK(js["valid_cells"].get<std::size_t>() - js["visible_cells"].get<std::size_t>() == never);
    MESSAGE(dem << ": " << samples.size() << " samples: visible always " << always << ", sometimes " << sometimes
                << ", hidden always " << never << " valid cells");
    return js;
}

}  // namespace

TEST_CASE("viewshed --trajectory: the wall DEM, a walk across the wall, equals --observers and the per-sample sum") {
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    // Walking east along row 10, crossing the wall (the sample on the wall column sees both
    // sides), two samples with their own height.
    std::vector<Sample> samples;
    for (int k = 0; k < 7; ++k)
        samples.push_back({0.5 * k, kX0 + 5.5 + 4.0 * k, kY0 - 10.5, k == 2 ? 12.0 : (k == 5 ? 0.5 : -1.0)});
    const nlohmann::json js = checkAgainstObservers(tmp, tmp / "wall.tif", samples, " --curvature-coefficient 0", 2.0);
    // The wall is seen by every sample; cells behind it on both sides by some only.
    CHECK(js["visible_always_cells"].get<int>() >= kNy);
    CHECK(js["visible_sometimes_cells"].get<int>() > 0);
    // Sample 2 is 12 m high, above the 10 m wall: it sees everything, so nothing is hidden always.
    CHECK(js["visible_cells"] == js["valid_cells"]);
}

TEST_CASE("viewshed --trajectory: the real n43 DEM, equals --observers and the per-sample sum") {
    const std::string dem = std::string(VANTAGE_SHARED_DIR) + "/data/dems/n43_utm17.tif";
    if (!fs::exists(dem)) {
        MESSAGE("skipped: " << dem << " not found (the shared DEMs are not part of a fresh clone)");
        return;
    }
    TempDir tmp;
    // A straight flight across the DEM (103 x 140 cells of 810 m from (579835, 4874288)), 12
    // samples, 30 m above the ground, every third sample at 200 m.
    std::vector<Sample> samples;
    for (int k = 0; k < 12; ++k)
        samples.push_back({k * 2.0, 600000.0 + 5000.0 * k, 4850000.0 - 4000.0 * k, k % 3 == 0 ? 200.0 : -1.0});
    const nlohmann::json js = checkAgainstObservers(tmp, dem, samples, "", 30.0);
    CHECK(js["visible_always_cells"].get<int>() > 0);
    CHECK(js["visible_sometimes_cells"].get<int>() > 0);
    CHECK(js["visible_cells"].get<int>() < js["valid_cells"].get<int>());  // some cells hidden for all time
}

TEST_CASE("viewshed --trajectory errors: FILE:LINE, non-zero exit, no output") {
    TempDir tmp;
    writeWallDem(tmp / "wall.tif");
    const std::string inside = num(kX0 + 5.5) + " " + num(kY0 - 10.5);
    auto write = [&](const std::string& name, const std::string& text) {
        std::ofstream f(tmp / name);
        f << text;
    };
    write("outside.txt", "# t x y\n0 " + inside + "\n1 " + inside + "\n\n2 5000 5000\n");
    write("nodata.txt", "0 " + inside + "\n0.5 " + num(kX0 + 2.5) + " " + num(kY0 - 3.5) + "\n");
    write("count.txt", "0 " + inside + "\n1 1005.5\n");
    write("toomany.txt", "0 " + inside + " 2 7\n");
    write("nan.txt", "0 " + inside + "\n1 " + inside + " nan\n");
    write("word.txt", "0 " + inside + "\n1 east " + num(kY0 - 10.5) + "\n");
    write("time.txt", "0 " + inside + "\n1 " + inside + "\n1 " + inside + "\n");
    write("empty.txt", "# nothing\n\n");
    fs::create_directory(tmp / "adir");
    const std::string dem = q(tmp / "wall.tif") + " ";
    const std::string outArg = " --out " + q(tmp / "out.tif") + " --stats " + q(tmp / "out.json");
    struct Case {
        std::string args, expect;
    };
    const std::string t = " --trajectory ";
    const std::vector<Case> cases = {
        {dem + t + q(tmp / "outside.txt"), "outside.txt:5: "},
        {dem + t + q(tmp / "outside.txt"), "outside the raster"},
        {dem + t + q(tmp / "nodata.txt"), "nodata.txt:2: "},
        {dem + t + q(tmp / "count.txt"), "count.txt:2: expected \"t x y [height]\" (3 or 4 numbers), got 2 values"},
        {dem + t + q(tmp / "toomany.txt"), "toomany.txt:1: expected \"t x y [height]\""},
        {dem + t + q(tmp / "nan.txt"), "nan.txt:2: expected a finite number, got \"nan\""},
        {dem + t + q(tmp / "word.txt"), "word.txt:2: expected a number, got \"east\""},
        {dem + t + q(tmp / "time.txt"), "time.txt:3: expected a time greater than 1 (line 2)"},
        {dem + t + q(tmp / "empty.txt"), "empty.txt: no samples"},
        {dem + t + q(tmp / "missing.txt"), "missing.txt: cannot open trajectory file"},
        {dem + t + q(tmp / "adir"), "adir: cannot open trajectory file: is a directory"},
        {dem + t + q(tmp / "count.txt") + " --mode psi", "--trajectory (cumulative viewshed) writes observer counts"},
        {q(tmp / "missing.tif") + t + q(tmp / "nodata.txt"), "missing.tif"},
    };
    const std::set<std::string> before = tmp.files();
    for (const Case& c : cases) {
        CAPTURE(c.args);
        Run r = viewshed(tmp, c.args + outArg);
        CHECK(r.rc == 1);
        CHECK(r.err.find("vantage: error: ") != std::string::npos);
        CHECK(r.err.find(c.expect) != std::string::npos);
        CHECK(r.out.empty());
        CHECK(tmp.files() == before);
    }
    // More than one observer source: a usage error (CLI11, exit 2), nothing written.
    for (const std::string other : {" --observer 1005.5,1989.5", " --observer-cell 5,10", " --observers obs.txt"}) {
        CAPTURE(other);
        Run r = viewshed(tmp, dem + t + q(tmp / "nodata.txt") + other + outArg);
        CHECK(r.rc == 2);
        CHECK(r.err.find("--trajectory") != std::string::npos);
        CHECK(tmp.files() == before);
    }
    // The message for none lists --trajectory.
    Run r = viewshed(tmp, dem + outArg);
    CHECK(r.rc == 1);
    CHECK(r.err.find("--trajectory FILE") != std::string::npos);
    CHECK(tmp.files() == before);
}
