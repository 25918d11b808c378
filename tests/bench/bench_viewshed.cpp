// Viewshed accuracy and speed against gdal_viewshed (in-process GDALViewshedGenerate) and the
// brute-force R3 line of sight, on the real DEMs of ../shared/data/dems.
//
//   build/bin/bench_viewshed [FILTER...] [--no-r3-big] [--repeat K] [--threads T] [--lines 1,2,3,4,6]
//
// For each case (a DEM, an observer cell, an observer height): the visible cell counts of gdal
// (GVM_Edge, the mode gdal_viewshed uses; GVOT_NORMAL; same observer, heights, curvature
// coefficient 0.85714 and no max distance), of our sweep and exact methods and of R3 (every valid
// cell checked by lineOfSightR3, the reference model of engine/terrain.h); the cells each method
// gets wrong against R3 (over the valid cells: gdal treats nodata as terrain and gives it a value,
// R3 has no target there); and the times (best of K; gdal reads from an in-memory copy of the
// DEM, so all three are compute only). FILTER words select cases whose name contains one of
// them. --no-r3-big skips R3 (and the wrong counts) on DEMs over 2 M cells. --lines: the sweep
// line counts (ViewshedOptions::sweepLines) run side by side, each case, same run: wrong cells and
// best-of-K compute per count, summed at the end. Also per case the streaming floor: one pass on
// the same threads that reads the DEM and writes one byte a cell (what the sweep must at least
// touch), best of K. And per line count the frozen kernel (terrain_sweep_reference.h, the sweep
// before issue 12's 1-line layout) timed in the same loop, its states compared byte for byte
// ("same" / "DIFFERENT"), and the ratio engine / reference.
//
//   build/bin/bench_viewshed --heights [FILTER...] [--repeat K] [--threads T]
//
// The lowest visible altitude instead (`viewshed --mode height`; issue 12, exact heights): per
// case, against R3's (the max crossing slope of every valid cell, terrain_sweep::
// maxCrossingSlopeR3), the mean |error|, the cells off by more than 1 cm and more than 1 m too
// low, of the default sweep, of gdal's DEM mode (GVOT_MIN_TARGET_HEIGHT_FROM_DEM, GVM_Edge) and of
// the exact method (cells off by more than float32 rounding: 4 units in the last place); the
// compute of the sweep and of the exact method with the altitude (best of K) and their ratio.
// A plain main that
// prints a table (not a Google Benchmark fixture: each case needs several different runs).
#include "engine/io/raster_io.h"
#include "engine/scratch_buffer.h"
#include "engine/terrain.h"
#include "engine/terrain_sweep.h"
#include "terrain_sweep_reference.h"

#include <gdal.h>
#include <gdal_alg.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <thread>
#include <vector>

using namespace vantage;

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Case {
    std::string name;
    std::string file;
    // Observer: georeferenced point (useXY) or a fractional position in the raster (the nearest
    // valid cell to it).
    bool useXY = false;
    double x = 0, y = 0;
    double fx = 0.5, fy = 0.5;
    double height = 2.0;
};

glm::ivec2 nearestValid(const Heightfield& f, double fx, double fy) {
    const int c0 = std::clamp(int(fx * f.nx), 0, f.nx - 1), r0 = std::clamp(int(fy * f.ny), 0, f.ny - 1);
    for (int rad = 0; rad < std::max(f.nx, f.ny); ++rad)
        for (int dr = -rad; dr <= rad; ++dr)
            for (int dc = -rad; dc <= rad; ++dc) {
                if (std::max(std::abs(dr), std::abs(dc)) != rad) continue;
                int c = c0 + dc, r = r0 + dr;
                if (c >= 0 && r >= 0 && c < f.nx && r < f.ny && f.valid(c, r)) return {c, r};
            }
    return {c0, r0};
}

// R3 visibility of every valid cell (1 visible, 0 hidden, 2 nodata), threaded over rows.
std::vector<std::uint8_t> bruteForceR3(const Heightfield& f, glm::ivec2 o, double zo, double cc) {
    std::vector<std::uint8_t> vis(f.count(), 2);
    std::atomic<int> nextRow{0};
    unsigned hc = std::thread::hardware_concurrency();
    const int T = hc == 0 ? 1 : int(hc);
    auto work = [&] {
        for (int r; (r = nextRow.fetch_add(1)) < f.ny;)
            for (int c = 0; c < f.nx; ++c)
                if (f.valid(c, r)) vis[f.index(c, r)] = lineOfSightR3(f, o, zo, {c, r}, 0.0, cc) ? 1 : 0;
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < T; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    return vis;
}

struct GdalResult {
    std::vector<std::uint8_t> vis;  // 255 / 0 per cell
    double ms = 0;
    bool ok = false;
};

GdalResult gdalViewshed(GDALDatasetH memDs, double ox, double oy, double oz, double cc, int repeat) {
    GdalResult g;
    GDALRasterBandH band = GDALGetRasterBand(memDs, 1);
    const int nx = GDALGetRasterXSize(memDs), ny = GDALGetRasterYSize(memDs);
    if (nx <= 0 || ny <= 0) return g;
    const std::size_t n = std::size_t(nx) * std::size_t(ny);
    g.ms = 1e300;
    for (int k = 0; k < repeat; ++k) {
        auto t0 = Clock::now();
        GDALDatasetH out = GDALViewshedGenerate(band, "MEM", "", nullptr, ox, oy, oz, 0.0, 255.0, 0.0, 0.0, -1.0, cc,
                                                GVM_Edge, 0.0, nullptr, nullptr, GVOT_NORMAL, nullptr);
        g.ms = std::min(g.ms, msSince(t0));
        if (!out) return g;
        if (k + 1 == repeat) {
            if (GDALGetRasterXSize(out) != nx || GDALGetRasterYSize(out) != ny) {
                std::fprintf(stderr, "gdal output is %d x %d, expected %d x %d\n", GDALGetRasterXSize(out),
                             GDALGetRasterYSize(out), nx, ny);
                GDALClose(out);
                return g;
            }
            std::vector<std::uint8_t> buf(n, 0);
            if (GDALRasterIO(GDALGetRasterBand(out, 1), GF_Read, 0, 0, nx, ny, buf.data(), nx, ny, GDT_Byte, 0, 0) !=
                CE_None) {
                GDALClose(out);
                return g;
            }
            g.vis = std::move(buf);
        }
        GDALClose(out);
    }
    g.ok = true;
    return g;
}

// gdal's DEM mode (the lowest visible altitude), Float64 per cell; empty on failure.
std::vector<double> gdalDemMode(GDALDatasetH memDs, double ox, double oy, double oz, double cc, double& ms) {
    GDALRasterBandH band = GDALGetRasterBand(memDs, 1);
    const int nx = GDALGetRasterXSize(memDs), ny = GDALGetRasterYSize(memDs);
    auto t0 = Clock::now();
    GDALDatasetH out = GDALViewshedGenerate(band, "MEM", "", nullptr, ox, oy, oz, 0.0, 255.0, 0.0, 0.0, -1.0, cc,
                                            GVM_Edge, 0.0, nullptr, nullptr, GVOT_MIN_TARGET_HEIGHT_FROM_DEM, nullptr);
    ms = msSince(t0);
    std::vector<double> v;
    if (!out) return v;
    if (GDALGetRasterXSize(out) == nx && GDALGetRasterYSize(out) == ny) {
        v.assign(std::size_t(nx) * std::size_t(ny), 0.0);
        if (GDALRasterIO(GDALGetRasterBand(out, 1), GF_Read, 0, 0, nx, ny, v.data(), nx, ny, GDT_Float64, 0, 0) !=
            CE_None)
            v.clear();
    }
    GDALClose(out);
    return v;
}

// R3's lowest visible altitude of every valid cell (NaN on nodata), threaded over rows.
std::vector<double> r3Heights(const Heightfield& f, glm::ivec2 o, double zo, double cc) {
    std::vector<double> alt(f.count(), std::numeric_limits<double>::quiet_NaN());
    const double ccd = cc / terrain_sweep::kEarthDiameter;
    std::atomic<int> nextRow{0};
    unsigned hc = std::thread::hardware_concurrency();
    const int T = hc == 0 ? 1 : int(hc);
    auto work = [&] {
        for (int r; (r = nextRow.fetch_add(1)) < f.ny;)
            for (int c = 0; c < f.nx; ++c) {
                if (!f.valid(c, r)) continue;
                const double dx = (c - o.x) * f.cellX, dy = (r - o.y) * f.cellY;
                const double d2 = dx * dx + dy * dy, d = std::sqrt(d2);
                const double zc = f.z[f.index(c, r)];
                const double s = terrain_sweep::maxCrossingSlopeR3(f, o, zo, {c, r}, ccd);
                alt[f.index(c, r)] = std::isfinite(s) ? std::max(zc, zo + s * d + ccd * d2) : zc;
            }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < T; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    return alt;
}

struct HeightError {
    double mean = 0;
    long long off1cm = 0, low1m = 0, offUlp = 0;
};

template <class Get>
HeightError heightError(const Heightfield& f, const std::vector<double>& ref, Get get) {
    HeightError e;
    double sum = 0;
    long long n = 0;
    for (std::size_t i = 0; i < f.count(); ++i) {
        if (f.z[i] != f.z[i]) continue;
        const double a = get(i), r = ref[i], d = a - r;
        sum += std::abs(d);
        ++n;
        e.off1cm += std::abs(d) > 0.01;
        e.low1m += d < -1.0;
        e.offUlp += !(std::abs(d) <= 4.0 * std::ldexp(1.0, std::ilogb(std::max(1.0, std::abs(r))) - 23));
    }
    e.mean = n ? sum / double(n) : 0.0;
    return e;
}

int runHeights(const std::vector<Case>& cases, const std::vector<std::string>& filters, const std::string& dir,
               double cc, int repeat, int threads) {
    std::printf("bench_viewshed --heights: lowest visible altitude against R3, %d engine threads (0: all), best of %d, "
                "gdal %s\n",
                threads, repeat, GDALVersionInfo("RELEASE_NAME"));
    std::printf("%-20s %9s | %9s %9s %9s | %8s %8s %8s | %8s %8s | %9s %9s %6s %9s\n", "case", "valid", "mean:swp",
                "gdal", "exact", ">1cm:swp", "gdal", "exact", "<-1m:swp", "gdal", "ms:sweep", "exact", "x", "checks");
    double sumSweep = 0, sumExact = 0;
    long long wrongExactTotal = 0;
    int nCases = 0, gdalBetter = 0;
    for (const Case& cs : cases) {
        if (!filters.empty() &&
            std::none_of(filters.begin(), filters.end(), [&](const std::string& fl) { return cs.name.find(fl) != std::string::npos; }))
            continue;
        const std::string path = dir + "/" + cs.file;
        Dem dem = readDem(path);
        const Heightfield& f = dem.field;
        glm::ivec2 o = cs.useXY ? cellOf(dem.info, f.nx, f.ny, cs.x, cs.y) : nearestValid(f, cs.fx, cs.fy);
        std::size_t valid = 0;
        for (float z : f.z) valid += z == z;
        const double zo = double(f.z[f.index(o.x, o.y)]) + cs.height;

        GDALDatasetH src = GDALOpen(path.c_str(), GA_ReadOnly);
        GDALDatasetH mem = GDALCreateCopy(GDALGetDriverByName("MEM"), "", src, FALSE, nullptr, nullptr, nullptr);
        GDALClose(src);
        glm::dvec2 p = cs.useXY ? glm::dvec2(cs.x, cs.y) : cellCentre(dem.info, o.x, o.y);
        double gdalMs = 0;
        const std::vector<double> g = gdalDemMode(mem, p.x, p.y, cs.height, cc, gdalMs);
        GDALClose(mem);

        ViewshedOptions vo;
        vo.observerHeight = cs.height;
        vo.curvatureCoefficient = cc;
        vo.threads = threads;
        vo.lowestVisible = true;
        vo.sweepLines = defaultSweepLines(true);  // as `viewshed --mode height`
        vo.exactHeights = true;  // (the exact run: R3's altitude on every cell)
        Viewshed sweep, exact;
        double sweepMs = 1e300, exactMs = 1e300, exactRecheckMs = 0;
        for (int k = 0; k < repeat; ++k) {
            vo.method = ViewshedMethod::Sweep;
            auto t0 = Clock::now();
            sweep = computeViewshed(f, o, vo);
            sweepMs = std::min(sweepMs, msSince(t0));
            vo.method = ViewshedMethod::Exact;
            t0 = Clock::now();
            exact = computeViewshed(f, o, vo);
            const double ms = msSince(t0);
            if (ms < exactMs) {
                exactMs = ms;
                exactRecheckMs = exact.recheckMs;  // (the best run's split)
            }
        }
        const std::vector<double> ref = r3Heights(f, o, zo, cc);
        const HeightError es = heightError(f, ref, [&](std::size_t i) { return double(sweep.lowestVisible[i]); });
        const HeightError ee = heightError(f, ref, [&](std::size_t i) { return double(exact.lowestVisible[i]); });
        HeightError eg, egc;
        if (!g.empty()) {
            eg = heightError(f, ref, [&](std::size_t i) { return g[i]; });
            // The same with the curvature drop added back (gdal's frame, if it writes the
            // curvature-lowered altitude; R3's and ours are the DEM's frame).
            const double ccd = cc / terrain_sweep::kEarthDiameter;
            egc = heightError(f, ref, [&](std::size_t i) {
                const double dx = (int(i % std::size_t(f.nx)) - o.x) * f.cellX, dy = (int(i / std::size_t(f.nx)) - o.y) * f.cellY;
                return g[i] + ccd * (dx * dx + dy * dy);
            });
        }
        std::printf("%-20s %9zu | %9.3f %9s %9.3g | %8lld %8s %8lld | %8lld %8s | %9.2f %9.2f %6.1f %9zu\n",
                    cs.name.c_str(), valid, es.mean, g.empty() ? "-" : std::to_string(eg.mean).substr(0, 9).c_str(),
                    ee.mean, es.off1cm, g.empty() ? "-" : std::to_string(eg.off1cm).c_str(), ee.offUlp, es.low1m,
                    g.empty() ? "-" : std::to_string(eg.low1m).c_str(), sweepMs, exactMs, exactMs / sweepMs,
                    exact.exactChecks);
        std::printf("  exact: bracket sweep %.2f ms + re-check %.2f ms\n", exactMs - exactRecheckMs, exactRecheckMs);
        if (!g.empty())
            std::printf("  gdal with the curvature drop added back: mean %.3f, > 1 cm %lld, < -1 m %lld\n", egc.mean,
                        egc.off1cm, egc.low1m);
        sumSweep += sweepMs;
        sumExact += exactMs;
        wrongExactTotal += ee.offUlp;
        ++nCases;
        gdalBetter += !g.empty() && eg.mean < es.mean;
    }
    std::printf("exact: %lld cells off R3 by more than float32 rounding (4 ulp), %d cases; compute summed: sweep %.2f "
                "ms, exact %.2f ms (%.1f x); cases where gdal's DEM mode has the lower mean error: %d of %d\n",
                wrongExactTotal, nCases, sumSweep, sumExact, sumSweep > 0 ? sumExact / sumSweep : 0.0, gdalBetter,
                nCases);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> filters;
    bool r3Big = true, heights = false;
    int repeat = 3;
    int threads = 0;  // engine threads (0: all)
    std::vector<int> lineCounts = {1, 2, 3, 4, 6};
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--no-r3-big") r3Big = false;
        else if (a == "--heights") heights = true;
        else if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
        else if (a == "--threads" && i + 1 < argc) threads = std::max(0, std::atoi(argv[++i]));
        else if (a == "--lines" && i + 1 < argc) {
            lineCounts.clear();
            for (const char* p = argv[++i]; *p;) {
                char* end = nullptr;
                const long v = std::strtol(p, &end, 10);
                if (end == p) break;
                if (v >= 1 && v <= 64) lineCounts.push_back(int(v));
                p = *end == ',' ? end + 1 : end;
            }
        }
        else if (a.rfind("--benchmark", 0) == 0) continue;  // tolerate Google Benchmark flags
        else filters.push_back(a);
    }
    const std::string dir = std::string(VANTAGE_SHARED_DIR) + "/data/dems";
    if (!std::filesystem::exists(dir + "/n43_utm17.tif")) {
        std::printf("bench_viewshed: skipped: %s not found (the shared DEMs are not part of a fresh clone)\n",
                    dir.c_str());
        return 0;
    }
    const double cc = 0.85714;
    std::vector<Case> cases = {
        {"n43 gdal-test oz100", "n43_utm17.tif", true, 621528, 4817617, 0, 0, 100},
        {"n43 oz2", "n43_utm17.tif", false, 0, 0, 0.3, 0.6, 2},
        {"bigtujunga oz2", "srtm_bigtujunga30m_utm11.tif", false, 0, 0, 0.5, 0.5, 2},
        {"bigtujunga oz50", "srtm_bigtujunga30m_utm11.tif", false, 0, 0, 0.2, 0.7, 50},
        {"kilauea oz2", "Kilauea_utm.tif", false, 0, 0, 0.5, 0.4, 2},
        {"kilauea oz30", "Kilauea_utm.tif", false, 0, 0, 0.7, 0.6, 30},
        {"N55W003 utm oz10", "N55W003_utm30n_90m.tif", false, 0, 0, 0.5, 0.5, 10},
        {"N42E001 oz2", "N42E001_filled_utm31n_90m.tif", false, 0, 0, 0.5, 0.5, 2},
        {"N42E001 oz100", "N42E001_filled_utm31n_90m.tif", false, 0, 0, 0.3, 0.3, 100},
        {"dsm city oz2", "dsm.tif", false, 0, 0, 0.5, 0.5, 2},
        {"dsm city oz10", "dsm.tif", false, 0, 0, 0.25, 0.75, 10},
        {"dsm city oz1.7", "dsm.tif", false, 0, 0, 0.8, 0.2, 1.7},
        {"volcano oz2", "r_volcano_northup_10m.tif", false, 0, 0, 0.5, 0.5, 2},
        {"N48W125 oz2", "N48W125_south_utm10n_30m.tif", true, 388485, 5345295, 0, 0, 2},
        {"N48W125 oz20", "N48W125_south_utm10n_30m.tif", false, 0, 0, 0.3, 0.6, 20},
    };

    GDALAllRegister();
    if (heights) return runHeights(cases, filters, dir, cc, repeat, threads);
    unsigned hc = std::thread::hardware_concurrency();
    std::printf("bench_viewshed: %u hardware threads, engine threads %d (0: all); times are best of %d; cc %.5f; "
                "gdal %s (GVM_Edge)\n",
                hc, threads, repeat, cc, GDALVersionInfo("RELEASE_NAME"));
    std::printf("%-22s %9s | %8s %8s %8s %8s | %7s %7s %7s | %9s %8s %8s %9s | %7s\n", "case", "valid", "vis:gdal",
                "sweep", "exact", "R3", "wrong:g", "sweep", "exact", "ms:gdal", "sweep", "exact", "R3", "checks");
    long long totalWrong[3] = {0, 0, 0};
    int casesSweepBeatsGdal = 0, casesWithR3 = 0;
    const std::size_t nL = lineCounts.size();
    std::vector<long long> wrongPerL(nL, 0);
    std::vector<double> msPerL(nL, 0.0), msPerLBig(nL, 0.0), msRefPerL(nL, 0.0), msRefPerLBig(nL, 0.0);
    std::vector<bool> allSameL(nL, true);
    std::vector<int> beatsGdalPerL(nL, 0);
    double gdalMsTotal = 0, gdalMsBig = 0, exactMsTotal = 0, exactMsBig = 0, sweepMsTotal = 0, sweepMsBig = 0,
           floorMsBig = 0;
    const int defaultLines = defaultSweepLines(false);  // (the states alone, as `viewshed --mode visibility`)
    for (const Case& cs : cases) {
        if (!filters.empty() &&
            std::none_of(filters.begin(), filters.end(), [&](const std::string& f) { return cs.name.find(f) != std::string::npos; }))
            continue;
        const std::string path = dir + "/" + cs.file;
        Dem dem = readDem(path);
        const Heightfield& f = dem.field;
        glm::ivec2 o = cs.useXY ? cellOf(dem.info, f.nx, f.ny, cs.x, cs.y) : nearestValid(f, cs.fx, cs.fy);
        std::size_t valid = 0;
        for (float z : f.z) valid += z == z;
        const double zo = double(f.z[f.index(o.x, o.y)]) + cs.height;

        // gdal on an in-memory copy of the file (its compute only), observer at the cell centre
        // (or the case's point: same cell).
        GDALDatasetH src = GDALOpen(path.c_str(), GA_ReadOnly);
        GDALDatasetH mem = GDALCreateCopy(GDALGetDriverByName("MEM"), "", src, FALSE, nullptr, nullptr, nullptr);
        GDALClose(src);
        glm::dvec2 p = cs.useXY ? glm::dvec2(cs.x, cs.y) : cellCentre(dem.info, o.x, o.y);
        GdalResult g = gdalViewshed(mem, p.x, p.y, cs.height, cc, repeat);
        GDALClose(mem);

        ViewshedOptions vo;
        vo.observerHeight = cs.height;
        vo.curvatureCoefficient = cc;
        vo.threads = threads;
        vo.lowestVisible = false;  // visibility alone, as `vantage viewshed` in its default mode (and gdal)
        vo.sweepLines = defaultLines;  // and its default line count
        Viewshed sweep, exact;
        double sweepMs = 1e300, exactMs = 1e300, exactRecheckMs = 0;
        for (int k = 0; k < repeat; ++k) {
            vo.method = ViewshedMethod::Sweep;
            auto t0 = Clock::now();
            sweep = computeViewshed(f, o, vo);
            sweepMs = std::min(sweepMs, msSince(t0));
            vo.method = ViewshedMethod::Exact;
            t0 = Clock::now();
            exact = computeViewshed(f, o, vo);
            const double ms = msSince(t0);
            if (ms < exactMs) {
                exactMs = ms;
                exactRecheckMs = exact.recheckMs;  // (the best run's split)
            }
        }
        // The sweep per line count (ViewshedOptions::sweepLines), interleaved per repeat so that
        // a burst of load on the shared machine hits every count alike.
        std::vector<Viewshed> sweepL(nL);
        std::vector<double> sweepLMs(nL, 1e300), refLMs(nL, 1e300);
        std::vector<bool> sameL(nL, true);
        {
            ViewshedSolver solver;  // as a repeated caller: scratch kept between solves
            ref::Solver refSolver;  // the frozen kernel, likewise
            Viewshed refOut;
            for (int k = 0; k < repeat; ++k)
                for (std::size_t l = 0; l < nL; ++l) {
                    ViewshedOptions vl = vo;
                    vl.method = ViewshedMethod::Sweep;
                    vl.sweepLines = lineCounts[l];
                    auto t0 = Clock::now();
                    solver.solve(f, o, vl, sweepL[l]);
                    sweepLMs[l] = std::min(sweepLMs[l], msSince(t0));
                    t0 = Clock::now();
                    refSolver.solve(f, o, vl, refOut);
                    refLMs[l] = std::min(refLMs[l], msSince(t0));
                    sameL[l] = sameL[l] && refOut.visibleCount == sweepL[l].visibleCount &&
                               std::memcmp(refOut.state.data(), sweepL[l].state.data(), f.count()) == 0;
                }
        }
        // Streaming floor: read every height, write one byte a cell, on the engine's threads.
        double floorMs = 1e300;
        {
            const int T = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
            SweepVector<std::uint8_t> bytes(f.count());  // reused, as the solver reuses its output
            for (int k = 0; k < repeat; ++k) {
                auto t0 = Clock::now();
                std::vector<std::thread> pool;
                auto part = [&](int id) {
                    const std::size_t b = f.count() * std::size_t(id) / std::size_t(T);
                    const std::size_t e = f.count() * std::size_t(id + 1) / std::size_t(T);
                    for (std::size_t i = b; i < e; ++i) bytes[i] = std::uint8_t(f.z[i] > 100.0f);
                };
                for (int id = 1; id < T; ++id) pool.emplace_back(part, id);
                part(0);
                for (auto& th : pool) th.join();
                floorMs = std::min(floorMs, msSince(t0));
            }
        }

        const bool doR3 = r3Big || f.count() <= 2000000;
        std::vector<std::uint8_t> r3;
        double r3Ms = 0;
        if (doR3) {
            auto t0 = Clock::now();
            r3 = bruteForceR3(f, o, zo, cc);
            r3Ms = msSince(t0);
        }
        std::size_t visG = 0, visR3 = 0;
        long long wrongG = 0, wrongS = 0, wrongE = 0;
        std::vector<long long> wrongL(nL, 0);
        // Where the wrong cells are: [method][0] false visible, [1] false hidden, [2] on the
        // observer's row or column, [3] next to a nodata cell (8-neighbourhood).
        long long where[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
        auto nearNoData = [&](int c, int r) {
            for (int dr = -1; dr <= 1; ++dr)
                for (int dc = -1; dc <= 1; ++dc) {
                    int cc2 = c + dc, rr = r + dr;
                    if (cc2 >= 0 && rr >= 0 && cc2 < f.nx && rr < f.ny && !f.valid(cc2, rr)) return true;
                }
            return false;
        };
        for (std::size_t i = 0; i < f.count(); ++i) {
            if (f.z[i] != f.z[i]) continue;
            const bool gv = g.ok && g.vis[i] == 255;
            visG += gv;
            if (!doR3) continue;
            const bool rv = r3[i] == 1;
            const bool sv = sweep.state[i] == CellState::Visible;
            visR3 += rv;
            wrongG += gv != rv;
            wrongS += sv != rv;
            wrongE += (exact.state[i] == CellState::Visible) != rv;
            for (std::size_t l = 0; l < nL; ++l) wrongL[l] += (sweepL[l].state[i] == CellState::Visible) != rv;
            const int c = int(i % std::size_t(f.nx)), r = int(i / std::size_t(f.nx));
            const bool m[2] = {gv, sv};
            for (int k = 0; k < 2; ++k) {
                if (m[k] == rv) continue;
                where[k][m[k] ? 0 : 1]++;
                if (c == o.x || r == o.y) where[k][2]++;
                if (nearNoData(c, r)) where[k][3]++;
            }
        }
        if (doR3) {
            totalWrong[0] += wrongG;
            totalWrong[1] += wrongS;
            totalWrong[2] += wrongE;
            casesSweepBeatsGdal += wrongS < wrongG;
            for (std::size_t l = 0; l < nL; ++l) {
                wrongPerL[l] += wrongL[l];
                beatsGdalPerL[l] += wrongL[l] < wrongG;
            }
            ++casesWithR3;
        }
        const bool big = cs.name.find("N48W125") != std::string::npos;
        gdalMsTotal += g.ms;
        exactMsTotal += exactMs;
        sweepMsTotal += sweepMs;
        for (std::size_t l = 0; l < nL; ++l) {
            msPerL[l] += sweepLMs[l];
            msRefPerL[l] += refLMs[l];
            allSameL[l] = allSameL[l] && sameL[l];
        }
        if (big) {
            gdalMsBig += g.ms;
            exactMsBig += exactMs;
            sweepMsBig += sweepMs;
            floorMsBig += floorMs;
            for (std::size_t l = 0; l < nL; ++l) {
                msPerLBig[l] += sweepLMs[l];
                msRefPerLBig[l] += refLMs[l];
            }
        }
        char r3Vis[32], wg[32], ws[32], we[32], r3t[32];
        if (doR3) {
            std::snprintf(r3Vis, sizeof r3Vis, "%zu", visR3);
            std::snprintf(wg, sizeof wg, "%lld", wrongG);
            std::snprintf(ws, sizeof ws, "%lld", wrongS);
            std::snprintf(we, sizeof we, "%lld", wrongE);
            std::snprintf(r3t, sizeof r3t, "%.0f", r3Ms);
        } else {
            for (char* s : {r3Vis, wg, ws, we, r3t}) std::strcpy(s, "-");
        }
        std::printf("%-22s %9zu | %8zu %8zu %8zu %8s | %7s %7s %7s | %9.2f %8.2f %8.2f %9s | %7zu\n", cs.name.c_str(),
                    valid, visG, sweep.visibleCount, exact.visibleCount, r3Vis, wg, ws, we, g.ms, sweepMs, exactMs, r3t,
                    exact.exactChecks);
        if (!g.ok) std::printf("  (gdal failed: %s)\n", CPLGetLastErrorMsg());
        std::printf("  exact: bracket sweep %.2f ms + re-check %.2f ms (%zu cells); x default sweep %.2f\n",
                    exactMs - exactRecheckMs, exactRecheckMs, exact.exactChecks, exactMs / sweepMs);
        if (doR3)
            std::printf("  wrong cells: gdal %lld false visible, %lld false hidden (%lld on the observer's row/column, "
                        "%lld next to nodata); sweep %lld / %lld (%lld, %lld)\n",
                        where[0][0], where[0][1], where[0][2], where[0][3], where[1][0], where[1][1], where[1][2],
                        where[1][3]);
        std::printf("  sweep lines");
        for (std::size_t l = 0; l < nL; ++l) std::printf(" %d: wrong %s%lld, %.2f ms;", lineCounts[l], doR3 ? "" : "(no R3) ",
                                                        wrongL[l], sweepLMs[l]);
        std::printf(" streaming floor %.2f ms\n", floorMs);
        std::printf("  frozen kernel (terrain_sweep_reference.h)");
        for (std::size_t l = 0; l < nL; ++l)
            std::printf(" %d: %.2f ms, engine/ref %.2f, %s;", lineCounts[l], refLMs[l], sweepLMs[l] / refLMs[l],
                        sameL[l] ? "same" : "DIFFERENT");
        std::printf("\n");
        if (cs.name.rfind("n43 gdal-test", 0) == 0)
            std::printf("  n43 (GDAL's autotest: -ox 621528 -oy 4817617 -oz 100): gdal here %zu visible of %zu valid "
                        "cells (%zu of %zu counting nodata as terrain; GDAL's expectation: 6579 of 14420); observer cell (%d, %d)\n",
                        visG, valid,
                        std::size_t(std::count(g.vis.begin(), g.vis.end(), std::uint8_t(255))), f.count(), o.x, o.y);
    }
    std::printf("total wrong cells vs R3: gdal %lld, sweep (default, %d lines) %lld, exact %lld\n", totalWrong[0],
                defaultLines, totalWrong[1], totalWrong[2]);
    std::printf("cases where the default sweep has fewer wrong cells than gdal: %d of %d\n", casesSweepBeatsGdal,
                casesWithR3);
    std::printf("compute ms summed over the cases (N48W125 cases alone): gdal %.2f (%.2f), default sweep %.2f (%.2f), "
                "exact %.2f (%.2f), streaming floor on N48W125 %.2f\n",
                gdalMsTotal, gdalMsBig, sweepMsTotal, sweepMsBig, exactMsTotal, exactMsBig, floorMsBig);
    std::printf("%6s %12s %10s %14s %12s %14s | %12s %12s %12s %12s %9s\n", "lines", "wrong vs R3", "<gdal in",
                "ms all cases", "x 1 line", "ms N48W125", "ref ms all", "engine/ref", "ref N48W125", "engine/ref",
                "states");
    double ms1 = 0, ms1Big = 0;
    for (std::size_t l = 0; l < nL; ++l)
        if (lineCounts[l] == 1) ms1 = msPerL[l], ms1Big = msPerLBig[l];
    for (std::size_t l = 0; l < nL; ++l)
        std::printf("%6d %12lld %7d/%-2d %14.2f %12.2f %14.2f | %12.2f %12.2f %12.2f %12.2f %9s\n", lineCounts[l],
                    wrongPerL[l], beatsGdalPerL[l], casesWithR3, msPerL[l], ms1 > 0 ? msPerL[l] / ms1 : 0.0,
                    msPerLBig[l], msRefPerL[l], msRefPerL[l] > 0 ? msPerL[l] / msRefPerL[l] : 0.0, msRefPerLBig[l],
                    msRefPerLBig[l] > 0 ? msPerLBig[l] / msRefPerLBig[l] : 0.0, allSameL[l] ? "same" : "DIFFERENT");
    if (ms1Big > 0) {
        std::printf("N48W125 compute / 1 line:");
        for (std::size_t l = 0; l < nL; ++l) std::printf(" %d: %.2f", lineCounts[l], msPerLBig[l] / ms1Big);
        double ref1Big = 0;
        for (std::size_t l = 0; l < nL; ++l)
            if (lineCounts[l] == 1) ref1Big = msRefPerLBig[l];
        if (ref1Big > 0) {
            std::printf("; frozen kernel:");
            for (std::size_t l = 0; l < nL; ++l) std::printf(" %d: %.2f", lineCounts[l], msRefPerLBig[l] / ref1Big);
        }
        std::printf("\n");
    }
    return 0;
}
