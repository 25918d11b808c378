// `mpirun -np 2 vantage viewshed DEM --observers F` (app/cli/mpi_ranks.h; built with VANTAGE_MPI
// only): on localhost, 2 ranks give the single process's output byte for byte (the shipped
// assets DEM always, a ../shared DEM when present), the stats name the ranks and the split, and
// bad input fails on every rank (non-zero exit, one message, no output) without hanging, also
// when only one of the ranks meets the bad file. Every mpirun is under `timeout 120`, so a hang
// is a failure (exit 124), never a stuck CI job.
#include "engine/io/raster_io.h"

#include "tests/command_run.h"
#include "tests/temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

using vantage::testing::TempDir;

using vantage::testing::q;
using vantage::testing::slurp;
using Run = vantage::testing::CommandRun;
Run shell(const TempDir& tmp, const std::string& cmd) { return vantage::testing::runShell(tmp, cmd); }

// The launcher for N ranks on this machine: bounded by `timeout`; the isolated launcher (one
// node, no ssh needed inside a container); root allowed when the tests run as root; no CMA single
// copy (refused by some container seccomp profiles).
//
// Under the sanitizer build (scripts/test exports ASAN_OPTIONS), the ranks run without leak
// detection: Open MPI keeps about 3300 allocations (116 KB) alive past MPI_Finalize, in frames
// LeakSanitizer cannot symbolise ("<unknown module>"), so no suppression can name them. ASan's
// other checks and UBSan stay on; the commands' own code runs with leak detection in the
// single-process runs here and in test_viewshed_cli.
std::string mpirunPrefix() {
    const char* asan = std::getenv("ASAN_OPTIONS");
    const std::string asanOptions = (asan && *asan ? std::string(asan) + ":" : std::string()) + "detect_leaks=0";
    std::string cmd = "env OMPI_MCA_plm=isolated OMPI_MCA_btl_vader_single_copy_mechanism=none "
                      "OMPI_MCA_rmaps_base_oversubscribe=1 " +
                      q("ASAN_OPTIONS=" + asanOptions) + " timeout 120 " + q(VANTAGE_MPIEXEC) + " --oversubscribe";
    if (::geteuid() == 0) cmd += " --allow-run-as-root";
    return cmd;
}
std::string mpirun(int ranks) { return mpirunPrefix() + " -np " + std::to_string(ranks) + " "; }

std::string vantageBin() { return q(VANTAGE_BINARY) + " "; }

int countOf(const std::string& text, const std::string& what) {
    int n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// `n` observers on a regular grid inside [x0, x1] x [y0, y1] (georeferenced), heights varying.
void writeObservers(const std::string& path, int n, double x0, double x1, double y0, double y1) {
    std::ofstream f(path);
    f << "# observers for the MPI test\n";
    const int side = 1 + int(std::sqrt(double(n)));
    for (int k = 0; k < n; ++k) {
        const double u = (k % side + 0.5) / side, v = (k / side + 0.5) / side;
        f.precision(17);
        f << x0 + u * (x1 - x0) << " " << y0 + v * (y1 - y0);
        if (k % 3 == 1) f << " " << 5 + k;  // some with their own height
        f << "\n";
    }
}

// One process and 2 ranks on the same DEM and observers: the same bytes, the split in the stats.
void checkSplitMatches(const TempDir& tmp, const std::string& dem, const std::string& observers, int count,
                       const std::string& extra) {
    const std::string one = tmp / "one.tif", two = tmp / "two.tif";
    const std::string oneStats = tmp / "one.json", twoStats = tmp / "two.json";
    const std::string args = "viewshed " + q(dem) + " --observers " + q(observers) + extra;
    Run a = shell(tmp, vantageBin() + args + " --out " + q(one) + " --stats " + q(oneStats));
    REQUIRE_MESSAGE(a.rc == 0, a.err);
    Run b = shell(tmp, mpirun(2) + vantageBin() + args + " --out " + q(two) + " --stats " + q(twoStats));
    REQUIRE_MESSAGE(b.rc == 0, b.err);
    const std::string bytesOne = slurp(one), bytesTwo = slurp(two);
    CHECK(!bytesOne.empty());
    CHECK(bytesOne.size() == bytesTwo.size());
    CHECK_MESSAGE(bytesOne == bytesTwo, "2 ranks wrote other bytes than one process");

    const nlohmann::json s1 = nlohmann::json::parse(slurp(oneStats));
    const nlohmann::json s2 = nlohmann::json::parse(slurp(twoStats));
    CHECK(s1["ranks"] == 1);
    CHECK(s1["observers_per_rank"] == nlohmann::json::array({count}));
    CHECK(s2["ranks"] == 2);
    CHECK(s2["observers_per_rank"] == nlohmann::json::array({(count + 1) / 2, count / 2}));
    CHECK(s2["peak_rss_mb_per_rank"].size() == 2);
    CHECK(s2["compute_ms_per_rank"].size() == 2);
    CHECK(s1["observers"] == count);
    CHECK(s2["observers"] == count);
    CHECK(s1["visible_cells"] == s2["visible_cells"]);
    CHECK(s1["max_count"] == s2["max_count"]);
    // rank 0 alone prints (one summary, not two)
    CHECK(countOf(b.out, "wrote ") == 1);
    CHECK(b.out.find("ranks      2 (MPI)") != std::string::npos);
}

}  // namespace

TEST_CASE("mpi viewshed --observers: 2 ranks == 1 process byte for byte (assets DEM)") {
    TempDir tmp;
    const std::string dem = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";
    REQUIRE(fs::exists(dem));
    // 512 x 512 cells of 20 m from (0, 0) to (10240, 10240); 7 observers: split 4 + 3.
    writeObservers(tmp / "obs.txt", 7, 500, 9700, 500, 9700);
    checkSplitMatches(tmp, dem, tmp / "obs.txt", 7, " --threads 1");
}

TEST_CASE("mpi viewshed --observers: 2 ranks == 1 process byte for byte (shared DEM)") {
    const std::string dem = std::string(VANTAGE_SHARED_DIR) + "/data/dems/N48W125_south_utm10n_30m.tif";
    if (!fs::exists(dem)) {
        MESSAGE("skipped: " << dem << " is not present");
        return;
    }
    TempDir tmp;
    // 2512 x 1903 cells of 30 m, origin (350790, 5373840); 5 observers inland (3 + 2), 20 km range.
    writeObservers(tmp / "obs.txt", 5, 400000, 420000, 5330000, 5350000);
    checkSplitMatches(tmp, dem, tmp / "obs.txt", 5, " --max-distance 20000");
}

TEST_CASE("mpi viewshed --trajectory: 2 ranks == 1 process byte for byte") {
    TempDir tmp;
    const std::string dem = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";
    {
        std::ofstream f(tmp / "traj.txt");
        for (int k = 0; k < 5; ++k) f << k << " " << 1000 + 1500 * k << " " << 2000 + 1000 * k << "\n";
    }
    const std::string args = "viewshed " + q(dem) + " --trajectory " + q(tmp / "traj.txt") + " --threads 1";
    Run a = shell(tmp, vantageBin() + args + " --out " + q(tmp / "one.tif") + " --stats " + q(tmp / "one.json"));
    REQUIRE_MESSAGE(a.rc == 0, a.err);
    Run b = shell(tmp, mpirun(2) + vantageBin() + args + " --out " + q(tmp / "two.tif") + " --stats " + q(tmp / "two.json"));
    REQUIRE_MESSAGE(b.rc == 0, b.err);
    CHECK(slurp(tmp / "one.tif") == slurp(tmp / "two.tif"));
    const nlohmann::json s2 = nlohmann::json::parse(slurp(tmp / "two.json"));
    const nlohmann::json s1 = nlohmann::json::parse(slurp(tmp / "one.json"));
    CHECK(s2["observers_per_rank"] == nlohmann::json::array({3, 2}));
    CHECK(s1["visible_always_cells"] == s2["visible_always_cells"]);
}

TEST_CASE("mpi viewshed: bad input fails on every rank, non-zero, one message, no output") {
    TempDir tmp;
    const std::string dem = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";
    fs::create_directory(tmp / "good");
    fs::create_directory(tmp / "bad");
    writeObservers(tmp / "good/obs.txt", 4, 500, 9700, 500, 9700);
    {
        std::ofstream f(tmp / "bad/obs.txt");
        f << "1000 2000\n3000 abc\n";
        std::ofstream o(tmp / "outside.txt");
        o << "1000 2000\n\n-50000 2000\n";
        std::ofstream g(tmp / "garbage.tif");
        g << "not a raster\n";
    }
    const std::string out = tmp / "out.tif", stats = tmp / "out.json";
    const std::string outArgs = " --out " + q(out) + " --stats " + q(stats);
    struct Case {
        std::string name, command, expect;
    };
    const std::string n2 = mpirun(2) + vantageBin() + "viewshed ";
    // MPMD: one rank per working directory, the relative obs.txt good for one, bad for the other.
    const auto split = [&](const std::string& dir0, const std::string& dir1) {
        const std::string one = "-np 1 --wdir " + q(tmp / dir0) + " " + vantageBin() + "viewshed " + q(dem) +
                                " --observers obs.txt" + outArgs;
        const std::string two = "-np 1 --wdir " + q(tmp / dir1) + " " + vantageBin() + "viewshed " + q(dem) +
                                " --observers obs.txt" + outArgs;
        return mpirunPrefix() + " " + one + " : " + two;
    };
    const std::vector<Case> cases = {
        {"bad observer line, both ranks", n2 + q(dem) + " --observers " + q(tmp / "bad/obs.txt") + outArgs, "obs.txt:2"},
        {"missing observers file", n2 + q(dem) + " --observers " + q(tmp / "none.txt") + outArgs, "none.txt"},
        {"garbage DEM", n2 + q(tmp / "garbage.tif") + " --observers " + q(tmp / "good/obs.txt") + outArgs, "garbage.tif"},
        {"observer outside the DEM", n2 + q(dem) + " --observers " + q(tmp / "outside.txt") + outArgs, "outside.txt:3"},
        {"bad option", n2 + q(dem) + " --observers " + q(tmp / "good/obs.txt") + " --max-distance -5" + outArgs,
         "--max-distance"},
        {"bad file on rank 1 only", split("good", "bad"), "rank 1: obs.txt:2"},
        {"bad file on rank 0 only", split("bad", "good"), "obs.txt:2"},
        {"quadrants: observer outside", n2 + q(dem) + " --observer-cell 9999,10" + outArgs, "outside the raster"},
        {"quadrants: --mode height", n2 + q(dem) + " --observer-cell 10,10 --mode height" + outArgs,
         "for --mode visibility only"},
        {"quadrants: --method exact", n2 + q(dem) + " --observer-cell 10,10 --method exact" + outArgs,
         "for --method sweep only"},
        {"quadrants: not a GeoTIFF", n2 + q(tmp / "garbage.tif") + " --observer-cell 10,10" + outArgs, "garbage.tif"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.name);
        CAPTURE(c.command);
        Run r = shell(tmp, c.command);
        CHECK(r.rc != 0);
        CHECK(r.rc != 124);  // not the timeout: the ranks agreed instead of hanging
        CHECK(r.err.find(c.expect) != std::string::npos);
        CHECK(countOf(r.err, "vantage: error: ") == 1);  // rank 0 alone prints it
        CHECK(!fs::exists(out));
        CHECK(!fs::exists(stats));
        // nothing left behind (temporary files of an atomic write included)
        for (const auto& e : fs::directory_iterator(tmp.path)) {
            const std::string name = e.path().filename().string();
            CHECK_MESSAGE(name.find("out.tif") == std::string::npos, name);
            CHECK_MESSAGE(name.find("out.json") == std::string::npos, name);
        }
    }

    // The other commands are refused across ranks (each rank would do everything).
    Run r = shell(tmp, mpirun(2) + vantageBin() + "solve --out " + q(tmp / "psi.vtk"));
    CHECK(r.rc != 0);
    CHECK(r.rc != 124);
    CHECK(r.err.find("only `vantage viewshed") != std::string::npos);
    CHECK(!fs::exists(tmp / "psi.vtk"));
}

TEST_CASE("mpi viewshed --observer: the quadrants on 2, 3, 4 ranks == 1 process") {
    TempDir tmp;
    const std::string assets = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";
    const std::string shared = std::string(VANTAGE_SHARED_DIR) + "/data/dems/N48W125_south_utm10n_30m.tif";
    struct Dem {
        std::string path, observer;
    };
    std::vector<Dem> dems = {{assets, " --observer-cell 200,300"}};  // off centre: quadrants of 4 sizes
    if (fs::exists(shared)) dems.push_back({shared, " --observer 390000,5340000 --max-distance 40000"});
    else MESSAGE("shared DEM skipped: " << shared << " is not present");
    for (const Dem& d : dems) {
        CAPTURE(d.path);
        const std::string args = "viewshed " + q(d.path) + d.observer + " --visible-value 200 --out-of-range-value 7";
        // The files' bytes, in both formats: the ASCII grid is written in memory by both; the
        // GeoTIFF is streamed by the single process (strips as their rows finish) and written
        // whole by rank 0, and its strips have their places in row order either way
        // (geotiff::StripWriter). The rasters are compared too, for a readable failure.
        Run a = shell(tmp, vantageBin() + args + " --out " + q(tmp / "one.asc"));
        REQUIRE_MESSAGE(a.rc == 0, a.err);
        Run at = shell(tmp, vantageBin() + args + " --out " + q(tmp / "one.tif") + " --stats " + q(tmp / "one.json"));
        REQUIRE_MESSAGE(at.rc == 0, at.err);
        const vantage::Dem one = vantage::readDem(tmp / "one.tif");
        const nlohmann::json s1 = nlohmann::json::parse(slurp(tmp / "one.json"));
        for (int n : {2, 3, 4}) {
            CAPTURE(n);
            Run b = shell(tmp, mpirun(n) + vantageBin() + args + " --out " + q(tmp / "n.asc"));
            REQUIRE_MESSAGE(b.rc == 0, b.err);
            CHECK(slurp(tmp / "one.asc") == slurp(tmp / "n.asc"));
            Run bt = shell(tmp, mpirun(n) + vantageBin() + args + " --out " + q(tmp / "n.tif") + " --stats " +
                                    q(tmp / "n.json"));
            REQUIRE_MESSAGE(bt.rc == 0, bt.err);
            const vantage::Dem many = vantage::readDem(tmp / "n.tif");
            CHECK(many.field.nx == one.field.nx);
            CHECK(many.field.ny == one.field.ny);
            CHECK(many.info.hasNoData == one.info.hasNoData);
            CHECK(many.info.noData == one.info.noData);
            CHECK(std::equal(std::begin(one.info.geoTransform), std::end(one.info.geoTransform),
                             std::begin(many.info.geoTransform)));
            REQUIRE(many.field.z.size() == one.field.z.size());
            std::size_t differ = 0;
            for (std::size_t i = 0; i < one.field.z.size(); ++i)
                differ += !(one.field.z[i] == many.field.z[i] || (one.field.z[i] != one.field.z[i] && many.field.z[i] != many.field.z[i]));
            CHECK(differ == 0);
            CHECK_MESSAGE(slurp(tmp / "one.tif") == slurp(tmp / "n.tif"), "the .tif of " << n << " ranks has other bytes");
            const nlohmann::json sn = nlohmann::json::parse(slurp(tmp / "n.json"));
            CHECK(sn["ranks"] == n);
            CHECK(sn["quadrants_per_rank"].size() == std::size_t(n));
            CHECK(sn["peak_rss_mb_per_rank"].size() == std::size_t(n));
            for (const char* k : {"visible_cells", "invisible_cells", "out_of_range_cells", "valid_cells", "observer"})
                CHECK_MESSAGE(sn[k] == s1[k], k);
            CHECK(countOf(bt.out, "wrote ") == 1);
        }
    }
}

TEST_CASE("mpi build: without mpirun the binary is a plain process") {
    TempDir tmp;
    const std::string dem = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";
    // A launcher's variables absent (as ctest runs it): no MPI_Init, so no orted or PMIx needed.
    Run r = shell(tmp, "env -u OMPI_COMM_WORLD_SIZE -u PMI_SIZE -u PMIX_RANK " + vantageBin() + "viewshed " + q(dem) +
                           " --observer-cell 100,100 --out " + q(tmp / "v.tif"));
    REQUIRE_MESSAGE(r.rc == 0, r.err);
    CHECK(fs::exists(tmp / "v.tif"));
    CHECK(r.out.find("ranks") == std::string::npos);
}
