#include "engine/terrain_mesh.h"

#include "engine/error.h"
#include "engine/ray.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace vantage {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite(float v) { return std::isfinite(v); }

void push3(std::vector<float>& v, double a, double b, double c) {
    v.push_back(float(a));
    v.push_back(float(b));
    v.push_back(float(c));
}

struct Builder {
    const Heightfield& f;  // the (possibly decimated) field the mesh is built on
    int fullNx, fullNy, stride;
    double cx, cy;  // full-resolution cell size
    double exaggeration, threshold;
    TerrainMesh out;
    std::vector<double> normalSum;    // per vertex (tops only)
    std::vector<std::uint32_t> slot;  // per corner, 4 slots (cells around it), vertex id or kNone

    static constexpr std::uint32_t kNone = 0xffffffffu;

    double cornerX(int i) const { return double(std::min(i * stride, fullNx)) * cx; }
    double cornerY(int j) const { return double(fullNy - std::min(j * stride, fullNy)) * cy; }
    std::size_t corner(int i, int j) const { return std::size_t(i) + std::size_t(f.nx + 1) * std::size_t(j); }
    float height(int c, int r) const {
        if (c < 0 || r < 0 || c >= f.nx || r >= f.ny) return std::numeric_limits<float>::quiet_NaN();
        return f.z[f.index(c, r)];
    }
    glm::dvec3 pos(std::uint32_t v) const {
        const auto& p = out.mesh.positions;
        return {p[3 * std::size_t(v)], p[3 * std::size_t(v) + 1], p[3 * std::size_t(v) + 2]};
    }

    void buildCorners() {
        slot.assign(std::size_t(f.nx + 1) * std::size_t(f.ny + 1) * 4, kNone);
        for (int j = 0; j <= f.ny; ++j)
            for (int i = 0; i <= f.nx; ++i) {
                // Cells around corner (i, j): 0 (i-1, j-1), 1 (i, j-1), 2 (i-1, j), 3 (i, j).
                float h[4] = {height(i - 1, j - 1), height(i, j - 1), height(i - 1, j), height(i, j)};
                double value[4];
                std::uint32_t ids[4] = {kNone, kNone, kNone, kNone};
                const std::size_t base = corner(i, j) * 4;
                for (int k = 0; k < 4; ++k) {
                    if (!finite(h[k])) continue;
                    double sum = 0.0;
                    int count = 0;
                    for (int m = 0; m < 4; ++m)
                        if (finite(h[m]) && std::abs(double(h[m]) - double(h[k])) <= threshold) {
                            sum += h[m];
                            ++count;
                        }
                    value[k] = sum / count;
                    for (int m = 0; m < k; ++m)
                        if (ids[m] != kNone && value[m] == value[k]) {
                            ids[k] = ids[m];
                            break;
                        }
                    if (ids[k] == kNone) {
                        ids[k] = std::uint32_t(out.mesh.positions.size() / 3);
                        push3(out.mesh.positions, cornerX(i), cornerY(j), value[k] * exaggeration);
                    }
                    slot[base + std::size_t(k)] = ids[k];
                }
            }
        normalSum.assign(out.mesh.positions.size(), 0.0);
    }

    void buildTops() {
        auto& idx = out.mesh.indices;
        for (int r = 0; r < f.ny; ++r)
            for (int c = 0; c < f.nx; ++c) {
                if (!finite(height(c, r))) continue;
                // A = north-west corner, B = north-east, C = south-west, D = south-east.
                const std::uint32_t a = slot[corner(c, r) * 4 + 3], b = slot[corner(c + 1, r) * 4 + 2];
                const std::uint32_t cc = slot[corner(c, r + 1) * 4 + 1], d = slot[corner(c + 1, r + 1) * 4 + 0];
                // Counter-clockwise seen from above: C, D, B and C, B, A.
                for (std::uint32_t v : {cc, d, b, cc, b, a}) idx.push_back(v);
                const glm::dvec3 n = glm::cross(pos(b) - pos(cc), pos(a) - pos(d));  // twice the area
                for (std::uint32_t v : {a, b, cc, d})
                    for (int e = 0; e < 3; ++e) normalSum[3 * std::size_t(v) + std::size_t(e)] += n[e];
                out.topTriangles += 2;
            }
        auto& nrm = out.mesh.normals;
        nrm.resize(out.mesh.positions.size());
        for (std::size_t v = 0; v + 2 < normalSum.size(); v += 3) {
            glm::dvec3 n(normalSum[v], normalSum[v + 1], normalSum[v + 2]);
            double len = glm::length(n);
            n = len > 0.0 ? n / len : glm::dvec3(0.0, 0.0, 1.0);
            nrm[v] = float(n.x);
            nrm[v + 1] = float(n.y);
            nrm[v + 2] = float(n.z);
        }
    }

    // A wall between the ends (a0 -> b0) on one side and (a1 -> b1) on the other; `normal` points
    // from side 0 to side 1 when side 0 is higher.
    void wall(std::uint32_t a0, std::uint32_t b0, std::uint32_t a1, std::uint32_t b1, glm::dvec3 dir) {
        if (a0 == kNone || b0 == kNone || a1 == kNone || b1 == kNone) return;
        if (a0 == a1 && b0 == b1) return;
        const glm::dvec3 pa0 = pos(a0), pb0 = pos(b0), pa1 = pos(a1), pb1 = pos(b1);
        const double side0 = pa0.z + pb0.z, side1 = pa1.z + pb1.z;
        if (side0 == side1 && pa0.z == pa1.z) return;
        const glm::dvec3 n = side0 >= side1 ? dir : -dir;  // toward the lower side
        const std::uint32_t first = std::uint32_t(out.mesh.positions.size() / 3);
        for (const glm::dvec3& p : {pa0, pb0, pb1, pa1}) {
            push3(out.mesh.positions, p.x, p.y, p.z);
            push3(out.mesh.normals, n.x, n.y, n.z);
        }
        // Two triangles (first, +1, +2) and (first, +2, +3), wound counter-clockwise around n.
        const glm::dvec3 g = glm::cross(pb0 - pa0, pb1 - pa0) + glm::cross(pb1 - pa0, pa1 - pa0);
        auto& idx = out.mesh.indices;
        if (glm::dot(g, n) >= 0.0) {
            for (std::uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) idx.push_back(first + k);
        } else {
            for (std::uint32_t k : {0u, 2u, 1u, 0u, 3u, 2u}) idx.push_back(first + k);
        }
        out.wallTriangles += 2;
    }

    void buildWalls() {
        for (int r = 0; r < f.ny; ++r)
            for (int c = 0; c < f.nx; ++c) {
                if (!finite(height(c, r))) continue;
                if (c + 1 < f.nx && finite(height(c + 1, r))) {
                    // East edge of (c, r), x = corner c + 1, from its north end to its south end.
                    const std::size_t n0 = corner(c + 1, r) * 4, s0 = corner(c + 1, r + 1) * 4;
                    wall(slot[n0 + 2], slot[s0 + 0], slot[n0 + 3], slot[s0 + 1], {1.0, 0.0, 0.0});
                }
                if (r + 1 < f.ny && finite(height(c, r + 1))) {
                    // South edge of (c, r), y = corner row r + 1, from its west end to its east end.
                    const std::size_t w0 = corner(c, r + 1) * 4, e0 = corner(c + 1, r + 1) * 4;
                    wall(slot[w0 + 1], slot[e0 + 0], slot[w0 + 3], slot[e0 + 2], {0.0, -1.0, 0.0});
                }
            }
    }
};

}  // namespace

double defaultWallThreshold(const Heightfield& field, int stride) {
    return std::max(2.0, 2.5 * std::max(1, stride) * std::min(field.cellX, field.cellY));
}

int terrainStrideFor(const Heightfield& field, std::size_t maxCells) {
    maxCells = std::max<std::size_t>(maxCells, 1);
    for (int s = 1;; ++s) {
        std::size_t cells = std::size_t((field.nx + s - 1) / s) * std::size_t((field.ny + s - 1) / s);
        if (cells <= maxCells) return s;
    }
}

Heightfield decimateHeightfield(const Heightfield& field, int stride) {
    if (stride <= 1) return field;
    Heightfield d;
    d.nx = (field.nx + stride - 1) / stride;
    d.ny = (field.ny + stride - 1) / stride;
    d.cellX = field.cellX * stride;
    d.cellY = field.cellY * stride;
    d.z.assign(d.count(), std::numeric_limits<float>::quiet_NaN());
    for (int R = 0; R < d.ny; ++R)
        for (int C = 0; C < d.nx; ++C) {
            double sum = 0.0;
            int count = 0;
            for (int r = R * stride; r < std::min((R + 1) * stride, field.ny); ++r)
                for (int c = C * stride; c < std::min((C + 1) * stride, field.nx); ++c) {
                    float v = field.z[field.index(c, r)];
                    if (finite(v)) {
                        sum += v;
                        ++count;
                    }
                }
            if (count > 0) d.z[d.index(C, R)] = float(sum / count);
        }
    return d;
}

TerrainMesh buildTerrainMesh(const Heightfield& field, const TerrainMeshOptions& o) {
    if (field.nx < 1 || field.ny < 1 || field.z.size() != field.count())
        throw InputError("terrain mesh: the heightfield has no cells");
    if (o.stride < 1) throw InputError("terrain mesh: the stride must be at least 1");
    if (!(o.exaggeration > 0.0) || !std::isfinite(o.exaggeration))
        throw InputError("terrain mesh: the vertical exaggeration must be a positive number");
    const Heightfield decimated = o.stride > 1 ? decimateHeightfield(field, o.stride) : Heightfield{};
    const Heightfield& f = o.stride > 1 ? decimated : field;
    Builder b{f, field.nx, field.ny, o.stride, field.cellX, field.cellY, o.exaggeration,
              o.wallThreshold >= 0.0 ? o.wallThreshold : defaultWallThreshold(field, o.stride), {}, {}, {}};
    b.out.stride = o.stride;
    b.out.wallThreshold = b.threshold;
    b.buildCorners();
    b.buildTops();
    b.buildWalls();
    return std::move(b.out);
}

glm::dvec2 heightRange(const Heightfield& field) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (float v : field.z)
        if (finite(v)) {
            lo = std::min(lo, double(v));
            hi = std::max(hi, double(v));
        }
    if (lo > hi) return {kNaN, kNaN};
    return {lo, hi};
}

double suggestedExaggeration(const Heightfield& field) {
    const glm::dvec2 r = heightRange(field);
    const double relief = r.y - r.x;
    const double extent = std::max(field.nx * field.cellX, field.ny * field.cellY);
    if (!(relief > 0.0) || !(extent > 0.0) || relief >= 0.03 * extent) return 1.0;
    const double want = 0.06 * extent / relief;
    double best = 1.0;
    for (double m = 1.0; m <= 100.0; m *= 10.0)
        for (double v : {1.0, 2.0, 3.0, 5.0})
            if (std::abs(std::log(v * m / want)) < std::abs(std::log(best / want))) best = v * m;
    return std::min(best, 50.0);
}

glm::dvec3 cellCentreWorld(const Heightfield& field, glm::ivec2 cell, double exaggeration) {
    double z = kNaN;
    if (cell.x >= 0 && cell.y >= 0 && cell.x < field.nx && cell.y < field.ny) z = field.z[field.index(cell.x, cell.y)];
    return {(cell.x + 0.5) * field.cellX, (field.ny - cell.y - 0.5) * field.cellY, z * exaggeration};
}

std::optional<glm::ivec2> cellAtWorld(const Heightfield& field, glm::dvec2 xy) {
    const double c = std::floor(xy.x / field.cellX), r = std::floor(double(field.ny) - xy.y / field.cellY);
    if (!(c >= 0.0 && r >= 0.0 && c < field.nx && r < field.ny)) return std::nullopt;
    return glm::ivec2(int(c), int(r));
}

std::optional<HeightfieldHit> intersectHeightfield(const Heightfield& field, const Ray& ray, double exaggeration,
                                                   const glm::dvec2* knownRange) {
    if (field.nx < 1 || field.ny < 1) return std::nullopt;
    const double W = field.nx * field.cellX, H = field.ny * field.cellY;
    // Clip to the raster's footprint (slabs in x and y; z unbounded).
    const double inf = std::numeric_limits<double>::infinity();
    const auto span = clipRayToBox(ray, glm::dvec3(0.0, 0.0, -inf), glm::dvec3(W, H, inf));
    if (!span) return std::nullopt;
    double t0 = span->x, t1 = span->y;
    const glm::dvec2 range = knownRange ? *knownRange : heightRange(field);
    if (!std::isfinite(range.y)) return std::nullopt;
    const double top = range.y * exaggeration;

    // Cell (in column / "row from the south" units) of the point at t0 (nudged inside).
    const glm::dvec3 p0 = ray.origin + t0 * ray.dir;
    const double gx = std::clamp(p0.x / field.cellX, 0.0, double(field.nx) - 1e-9);
    const double gy = std::clamp(p0.y / field.cellY, 0.0, double(field.ny) - 1e-9);
    int ix = std::min(int(gx), field.nx - 1), iy = std::min(int(gy), field.ny - 1);  // iy from the south
    const int stepX = ray.dir.x > 0 ? 1 : -1, stepY = ray.dir.y > 0 ? 1 : -1;
    auto nextT = [&](int i, int step, double cell, double o, double d) {
        if (std::abs(d) < 1e-300) return inf;
        double boundary = (step > 0 ? (i + 1) : i) * cell;
        return (boundary - o) / d;
    };
    double tx = nextT(ix, stepX, field.cellX, ray.origin.x, ray.dir.x);
    double ty = nextT(iy, stepY, field.cellY, ray.origin.y, ray.dir.y);
    const double dtx = std::abs(ray.dir.x) < 1e-300 ? inf : field.cellX / std::abs(ray.dir.x);
    const double dty = std::abs(ray.dir.y) < 1e-300 ? inf : field.cellY / std::abs(ray.dir.y);
    double t = t0;
    for (int it = 0; it < field.nx + field.ny + 4; ++it) {
        const double tExit = std::min({tx, ty, t1});
        const int row = field.ny - 1 - iy;
        const float h = field.z[field.index(ix, row)];
        if (finite(h)) {
            const double cz = double(h) * exaggeration;
            const double zEnter = ray.origin.z + t * ray.dir.z;
            double tHit = -1.0;
            if (zEnter <= cz) tHit = t;  // the side of the column (or already below its top)
            else if (ray.dir.z < 0.0) {
                double tt = (cz - ray.origin.z) / ray.dir.z;
                if (tt <= tExit) tHit = tt;  // the top
            }
            if (tHit >= 0.0) {
                HeightfieldHit hit;
                hit.t = tHit;
                hit.point = ray.origin + tHit * ray.dir;
                hit.cell = {ix, row};
                return hit;
            }
        }
        if (tExit >= t1) break;
        if (ray.dir.z > 0.0 && ray.origin.z + tExit * ray.dir.z > top) break;  // above everything, rising
        t = tExit;
        if (tx <= ty) {
            ix += stepX;
            tx += dtx;
        } else {
            iy += stepY;
            ty += dty;
        }
        if (ix < 0 || iy < 0 || ix >= field.nx || iy >= field.ny) break;
    }
    return std::nullopt;
}

}  // namespace vantage
