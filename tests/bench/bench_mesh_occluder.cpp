// The build cost of phi for a mesh occluder (engine/mesh_occluder.h): a generated city of about
// 100 k triangles on a 192^3 grid (the target: under 2 s on 2 cores).
//
//   build/bin/bench_mesh_occluder [--n N] [--threads T] [--repeat K] [--lots L] [--open] [--obj FILE] [--check K]
//
// The city: L x L lots on [0.05, 0.95]^2 (default L = 46), each with one building, a box of random
// footprint (50-85 % of the lot) and height (0.02 .. 0.4, most low), standing at z = 0.04, its
// faces split into 2 x 2 quads (48 triangles a building: 101,568 triangles for L = 46), in the
// unit cube gridded with N^3 nodes (default 192). Prints the BVH build, the three steps of
// meshLevelSet (band, sweep, sign; best of K runs, default 3), their total and the peak RSS of the
// process. --open leaves out the floors (an open mesh, as most downloaded city models: 40 triangles
// a building; the sign step closes it by fans over the floor outlines). --obj writes the city as
// an OBJ file (for the viewer or a scene file) and exits. --check K: the sign at K random nodes
// against the brute-force winding number (exit 1 on a mismatch).
// A plain main that prints a table (not a Google Benchmark fixture).
#include "engine/mesh_occluder.h"
#include "engine/timing.h"

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

using namespace vantage;

namespace {

struct City {
    std::vector<glm::dvec3> v;
    std::vector<std::array<std::uint32_t, 3>> t;
};

// A box with each face split into s x s quads, outward triangles.
void addBox(City& c, const glm::dvec3& lo, const glm::dvec3& hi, int s, bool floor) {
    // Face: a corner and two edge vectors whose cross product points outward.
    auto face = [&](const glm::dvec3& o, const glm::dvec3& u, const glm::dvec3& w) {
        const std::uint32_t base = std::uint32_t(c.v.size());
        for (int b = 0; b <= s; ++b)
            for (int a = 0; a <= s; ++a) c.v.push_back(o + (double(a) / s) * u + (double(b) / s) * w);
        for (int b = 0; b < s; ++b)
            for (int a = 0; a < s; ++a) {
                const std::uint32_t p = base + std::uint32_t(b * (s + 1) + a);
                const std::uint32_t q = p + 1, r = p + std::uint32_t(s + 1), t = r + 1;
                c.t.push_back({p, q, t});
                c.t.push_back({p, t, r});
            }
    };
    const glm::dvec3 d = hi - lo, X(d.x, 0, 0), Y(0, d.y, 0), Z(0, 0, d.z);
    if (floor) face(lo, Y, X);       // bottom (-z)
    face(lo + Z, X, Y);              // top (+z)
    face(lo, X, Z);                  // y = lo (-y)
    face(lo + Y, Z, X);              // y = hi (+y)
    face(lo, Z, Y);                  // x = lo (-x)
    face(lo + X, Y, Z);              // x = hi (+x)
}

City makeCity(int lots, bool open) {
    City c;
    std::mt19937 rng(2026);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double lot = 0.9 / lots;
    for (int j = 0; j < lots; ++j)
        for (int i = 0; i < lots; ++i) {
            const double fx = 0.5 + 0.35 * u(rng), fy = 0.5 + 0.35 * u(rng);
            const double hgt = 0.02 + 0.38 * std::pow(u(rng), 3.0);
            const glm::dvec3 lo(0.05 + (i + 0.5 * (1 - fx)) * lot, 0.05 + (j + 0.5 * (1 - fy)) * lot, 0.04);
            addBox(c, lo, lo + glm::dvec3(fx * lot, fy * lot, hgt), 2, !open);
        }
    return c;
}

long peakRssKiB() {
    rusage r{};
    getrusage(RUSAGE_SELF, &r);
    return r.ru_maxrss;
}

}  // namespace

int main(int argc, char** argv) {
    int n = 192, threads = 2, repeat = 3, lots = 46, check = 0;
    std::string obj;
    bool open = false;
    for (int a = 1; a < argc; ++a) {
        auto next = [&]() -> const char* {
            if (a + 1 >= argc) {
                std::fprintf(stderr, "%s needs a value\n", argv[a]);
                std::exit(2);
            }
            return argv[++a];
        };
        if (!std::strcmp(argv[a], "--n")) n = std::atoi(next());
        else if (!std::strcmp(argv[a], "--threads")) threads = std::atoi(next());
        else if (!std::strcmp(argv[a], "--repeat")) repeat = std::max(1, std::atoi(next()));
        else if (!std::strcmp(argv[a], "--lots")) lots = std::max(1, std::atoi(next()));
        else if (!std::strcmp(argv[a], "--obj")) obj = next();
        else if (!std::strcmp(argv[a], "--check")) check = std::max(0, std::atoi(next()));
        else if (!std::strcmp(argv[a], "--open")) open = true;
        else {
            std::fprintf(stderr, "usage: %s [--n N] [--threads T] [--repeat K] [--lots L] [--open] [--obj FILE] [--check K]\n", argv[0]);
            return 2;
        }
    }
    const City city = makeCity(lots, open);
    if (!obj.empty()) {  // (the floors are left out with --open)
        std::ofstream f(obj);
        f << "# bench_mesh_occluder city: " << lots << " x " << lots << " buildings, " << city.t.size()
          << " triangles\n";
        char line[128];
        for (const auto& p : city.v) {
            std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
            f << line;
        }
        for (const auto& t : city.t) f << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
        std::printf("wrote %s (%zu triangles)\n", obj.c_str(), city.t.size());
        return f ? 0 : 1;
    }
    auto t0 = SteadyClock::now();
    const MeshOccluder mesh = MeshOccluder::fromTriangles(city.v, city.t, "city");
    const double bvhMs = msSince(t0);
    const Grid<3> grid = Grid<3>::fromDomain(glm::dvec3(0.0), glm::dvec3(1.0), glm::ivec3(n));
    MeshLevelSetStats best;
    double bestTotal = 1e300;
    Field<3> phi;  // the last run's, kept for --check only (peak RSS)
    for (int r = 0; r < repeat; ++r) {
        MeshLevelSetStats st;
        t0 = SteadyClock::now();
        Field<3> run = meshLevelSet(grid, mesh, threads, &st);
        if (check > 0 && r == repeat - 1) phi = std::move(run);
        const double total = msSince(t0);
        if (total < bestTotal) {
            bestTotal = total;
            best = st;
        }
    }
    std::printf("city: %d x %d buildings, %zu triangles (%s); grid %d^3 (%zu nodes), %d threads, best of %d\n",
                lots, lots, mesh.triangleCount(), mesh.closed() ? "closed" : "open: no floors", n, grid.count(),
                threads, repeat);
    std::printf("  BVH build       %8.1f ms\n", bvhMs);
    std::printf("  band (exact)    %8.1f ms  (%zu nodes within %.0f cells)\n", best.bandMs, best.bandNodes,
                kMeshExactBand);
    std::printf("  sweep (beyond)  %8.1f ms  (%d iterations)\n", best.sweepMs, best.sweepIterations);
    std::printf("  sign (winding)  %8.1f ms  (%zu anchors, every %d nodes; %zu inside nodes)\n", best.signMs,
                best.anchorNodes, best.anchorStride, best.insideNodes);
    if (best.closureTriangles > 0)
        std::printf("                            (open: %zu fan triangles close it; their w on %zu lattice nodes, every %d,\n"
                    "                             and node by node at %zu nodes)\n",
                    best.closureTriangles, best.fanLatticeNodes, kMeshFanStride, best.exactNodes);
    std::printf("  meshLevelSet    %8.1f ms total (target < 2000 ms)\n", bestTotal);
    std::printf("  peak RSS        %8.1f MiB\n", peakRssKiB() / 1024.0);
    if (check > 0) {
        // The sign at K random nodes of the city's box grown by 4 cells, farther than h/2 from the
        // triangles, against the direct sum of all solid angles (nodes with |w - 1/2| < 0.01, the
        // hierarchical sums' error, are not counted).
        std::mt19937_64 rng(99);
        glm::ivec3 lo, hi;
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::max(0, int(std::floor(mesh.boundsMin()[a] / grid.spacing[a])) - 4);
            hi[a] = std::min(n - 1, int(std::ceil(mesh.boundsMax()[a] / grid.spacing[a])) + 4);
        }
        std::uniform_int_distribution<int> px(lo.x, hi.x), py(lo.y, hi.y), pz(lo.z, hi.z);
        int checked = 0, wrong = 0, near = 0;
        while (checked + near < check) {
            const glm::ivec3 at(px(rng), py(rng), pz(rng));
            const std::size_t i = grid.index(at.x, at.y, at.z);
            const glm::dvec3 p = grid.node(at);
            if (mesh.unsignedDistance(p) < 0.5 * grid.spacing.x) continue;
            double omega = 0.0;
            for (std::size_t k = 0; k < mesh.triangleCount(); ++k) {
                const auto tr = mesh.triangle(k);
                const glm::dvec3 a = tr[0] - p, b = tr[1] - p, c = tr[2] - p;
                const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
                omega += 2.0 * std::atan2(glm::dot(a, glm::cross(b, c)), la * lb * lc + glm::dot(a, b) * lc +
                                                                             glm::dot(a, c) * lb + glm::dot(b, c) * la);
            }
            const double w = omega / (4.0 * 3.14159265358979323846);
            if (std::abs(w - 0.5) < 0.01) {
                ++near;
                continue;
            }
            ++checked;
            wrong += (phi[i] < 0.0f) != (w >= 0.5);
        }
        std::printf("  sign check      %d random nodes of the city's box (> h/2 from the surface) against the direct winding number: "
                    "%d wrong (%d with |w - 1/2| < 0.01 not counted)\n", checked, wrong, near);
        if (wrong > 0) return 1;
    }
    return 0;
}
