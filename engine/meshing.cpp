#include "engine/meshing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <limits>
#include <stdexcept>
#include <string>

namespace vantage {

namespace {

constexpr std::uint32_t kInvalid = std::numeric_limits<std::uint32_t>::max();
// Crossing points are kept at least this fraction of an edge away from its nodes, so a node value
// equal (or nearly equal) to iso never collapses several vertices onto one point.
constexpr double kEdgeEps = 1e-3;

// The six tetrahedra of a cell, all around the main diagonal corner 0 -> corner 7 (corner bit 0:
// +x, bit 1: +y, bit 2: +z). Tet p of axis permutation (a, b, c) is 0, e_a, e_a + e_b, 7; its
// orientation det(e_a, e_b, e_c) is the permutation's sign. Every cell face is cut by the
// diagonal through its corner of smallest bitmask, the same from both cells sharing it, so the
// decomposition is conforming and the piecewise linear iso-surface is closed.
struct Tet {
    std::array<int, 4> corner;
    bool positive;
};
constexpr std::array<Tet, 6> kTets = {{
    {{0, 1, 3, 7}, true},   // (x, y, z)
    {{0, 2, 6, 7}, true},   // (y, z, x)
    {{0, 4, 5, 7}, true},   // (z, x, y)
    {{0, 1, 5, 7}, false},  // (x, z, y)
    {{0, 2, 3, 7}, false},  // (y, x, z)
    {{0, 4, 6, 7}, false},  // (z, y, x)
}};
// Tet edges (vertex pairs i < j).
constexpr std::array<std::array<int, 2>, 6> kTetEdges = {{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}};

// Marching tetrahedra for a positively oriented tet: per case (bit i: vertex i inside, f < iso),
// the triangles as tet-edge ids, wound counter-clockwise seen from outside (f >= iso). Generated
// by orienting each triangle against the inside -> outside direction; complementary cases are
// exact reversals.
struct TetCase {
    int count;
    std::array<std::array<int, 3>, 2> tri;
};
constexpr std::array<TetCase, 16> kTetCases = {{
    {0, {{{0, 0, 0}, {0, 0, 0}}}},  // inside: none
    {1, {{{0, 1, 2}, {0, 0, 0}}}},  // 0
    {1, {{{0, 4, 3}, {0, 0, 0}}}},  // 1
    {2, {{{1, 2, 4}, {1, 4, 3}}}},  // 0 1
    {1, {{{1, 3, 5}, {0, 0, 0}}}},  // 2
    {2, {{{0, 5, 2}, {0, 3, 5}}}},  // 0 2
    {2, {{{0, 4, 5}, {0, 5, 1}}}},  // 1 2
    {1, {{{2, 4, 5}, {0, 0, 0}}}},  // 0 1 2
    {1, {{{2, 5, 4}, {0, 0, 0}}}},  // 3
    {2, {{{0, 1, 5}, {0, 5, 4}}}},  // 0 3
    {2, {{{0, 5, 3}, {0, 2, 5}}}},  // 1 3
    {1, {{{1, 5, 3}, {0, 0, 0}}}},  // 0 1 3
    {2, {{{1, 3, 4}, {1, 4, 2}}}},  // 2 3
    {1, {{{0, 3, 4}, {0, 0, 0}}}},  // 0 2 3
    {1, {{{0, 2, 1}, {0, 0, 0}}}},  // 1 2 3
    {0, {{{0, 0, 0}, {0, 0, 0}}}},  // all inside
}};

// Per tet and tet edge: the owning cell corner (the endpoint with the smaller bitmask, a subset
// of the other) and the edge's step mask (the other endpoint minus the owner, 1..7).
struct EdgeRef {
    std::uint8_t owner, mask;
};
constexpr std::array<std::array<EdgeRef, 6>, 6> makeEdgeRefs() {
    std::array<std::array<EdgeRef, 6>, 6> r{};
    for (int t = 0; t < 6; ++t)
        for (int e = 0; e < 6; ++e) {
            int u = kTets[t].corner[kTetEdges[e][0]], w = kTets[t].corner[kTetEdges[e][1]];
            r[t][e] = {std::uint8_t(u), std::uint8_t(w ^ u)};
        }
    return r;
}
constexpr auto kEdgeRefs = makeEdgeRefs();

}  // namespace

// ------------------------------------------------------------------------------ marching cubes

void MarchingCubes::run(const Field3& f, float iso, MeshBuffers& out, const Field3* keep,
                        float keepMin) {
    out.clear();
    const Grid3& g = f.grid;
    if (f.values.size() != g.count())
        throw std::invalid_argument("marchingCubes: field has " + std::to_string(f.values.size()) +
                                    " values for a grid of " + std::to_string(g.count()) + " nodes");
    if (keep && (keep->grid.n != g.n || keep->values.size() != g.count()))
        throw std::invalid_argument("marchingCubesMasked: mask field is on a different grid");
    const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
    if (nx < 2 || ny < 2 || nz < 2) return;

    const std::size_t layer = std::size_t(nx) * std::size_t(ny);
    const std::ptrdiff_t sy = g.stride(1), sz = g.stride(2);
    // Slots: 7 per node of a layer, one per step mask 1..7 (x, y, xy, z, xz, yz, xyz).
    layerA_.assign(layer * 7, kInvalid);
    layerB_.assign(layer * 7, kInvalid);
    inside_.resize(2 * layer);
    std::uint32_t* slotsLo = layerA_.data();  // node layer k
    std::uint32_t* slotsHi = layerB_.data();  // node layer k + 1
    // A slot is valid iff it holds an index >= the threshold of its layer: entries left over
    // from layer k - 1 (the array is reused for layer k + 1) all predate the threshold.
    std::uint32_t thrLo = 0, thrHi = 0;
    std::uint8_t* inLo = inside_.data();
    std::uint8_t* inHi = inside_.data() + layer;

    const float* fv = f.values.data();
    const float* kv = keep ? keep->values.data() : nullptr;
    // Per node layer: inside flags, and per row a summary (1: all inside, 2: all outside, 3:
    // mixed) so that rows of cells with no sign change are skipped without a cell scan.
    rowState_.resize(2 * std::size_t(ny));
    std::uint8_t* rowLo = rowState_.data();
    std::uint8_t* rowHi = rowState_.data() + ny;
    auto classify = [&](std::uint8_t* dst, std::uint8_t* rows, int k) {
        const float* src = fv + std::size_t(k) * layer;
        for (int j = 0; j < ny; ++j) {
            const std::size_t r0 = std::size_t(j) * std::size_t(nx);
            // Two simple loops (compare, then count) so that both vectorise.
            // (Locals, not captures: stores through uint8_t* may alias anything.)
            const float* __restrict s = src + r0;
            std::uint8_t* __restrict d = dst + r0;
            const int n = nx;
            const float level = iso;
            for (int i = 0; i < n; ++i) d[i] = s[i] < level ? 1 : 0;
            int count = 0;
            for (int i = 0; i < n; ++i) count += d[i];
            rows[j] = count == n ? 1 : count == 0 ? 2 : 3;
        }
    };

    const double hx = g.spacing[0], hy = g.spacing[1], hz = g.spacing[2];
    const double ihx = 1.0 / hx, ihy = 1.0 / hy, ihz = 1.0 / hz;
    // Gradient of f at node (i, j, k) (linear index p): central differences, one-sided on the
    // domain boundary.
    auto gradient = [&](std::size_t p, int i, int j, int k) {
        auto d = [&](int c, int n, std::ptrdiff_t s, double ih) {
            const std::size_t lo = c > 0 ? p - std::size_t(s) : p;
            const std::size_t hi = c < n - 1 ? p + std::size_t(s) : p;
            const double scale = (c > 0 && c < n - 1) ? 0.5 * ih : ih;
            return (double(fv[hi]) - double(fv[lo])) * scale;
        };
        return glm::dvec3(d(i, nx, 1, ihx), d(j, ny, sy, ihy), d(k, nz, sz, ihz));
    };

    // One vertex on the cut edge from node (i, j, k) along step mask m.
    auto makeVertex = [&](int i, int j, int k, int m) -> std::uint32_t {
        const int mx = m & 1, my = (m >> 1) & 1, mz = (m >> 2) & 1;
        const std::size_t p = g.index(i, j, k);
        const std::size_t q = p + std::size_t(mx + my * sy + mz * sz);
        const double fp = fv[p], fq = fv[q];
        double t = (double(iso) - fp) / (fq - fp);
        if (!(t >= kEdgeEps)) t = kEdgeEps;  // also catches NaN (infinite values)
        if (t > 1.0 - kEdgeEps) t = 1.0 - kEdgeEps;
        const glm::dvec3 step(mx * hx, my * hy, mz * hz);
        const glm::dvec3 pos = g.origin + glm::dvec3(i * hx, j * hy, k * hz) + t * step;
        glm::dvec3 n = (1.0 - t) * gradient(p, i, j, k) + t * gradient(q, i + mx, j + my, k + mz);
        double len = glm::length(n);
        if (!(len > 0.0) || !std::isfinite(len)) {
            n = (fq > fp ? 1.0 : -1.0) * step;  // toward f > iso along the edge
            len = glm::length(n);
        }
        n /= len;
        const std::size_t b = out.positions.size();
        out.positions.resize(b + 3);
        out.normals.resize(b + 3);
        float* P = out.positions.data() + b;
        float* N = out.normals.data() + b;
        P[0] = float(pos.x), P[1] = float(pos.y), P[2] = float(pos.z);
        N[0] = float(n.x), N[1] = float(n.y), N[2] = float(n.z);
        return std::uint32_t(b / 3);
    };

    classify(inLo, rowLo, 0);
    for (int k = 0; k + 1 < nz; ++k) {
        classify(inHi, rowHi, k + 1);
        for (int j = 0; j + 1 < ny; ++j) {
            const unsigned rs = rowLo[j] | rowLo[j + 1] | rowHi[j] | rowHi[j + 1];
            if (rs != 3) continue;  // all four rows uniformly inside or uniformly outside
            const std::size_t row = std::size_t(j) * std::size_t(nx);
            const std::uint8_t* a0 = inLo + row;
            const std::uint8_t* a1 = inLo + row + nx;
            const std::uint8_t* b0 = inHi + row;
            const std::uint8_t* b1 = inHi + row + nx;
            for (int i = 0; i + 1 < nx; ++i) {
                const unsigned code = unsigned(a0[i]) | unsigned(a0[i + 1]) << 1 |
                                      unsigned(a1[i]) << 2 | unsigned(a1[i + 1]) << 3 |
                                      unsigned(b0[i]) << 4 | unsigned(b0[i + 1]) << 5 |
                                      unsigned(b1[i]) << 6 | unsigned(b1[i + 1]) << 7;
                if (code == 0 || code == 255) continue;
                const std::size_t base = std::size_t(k) * layer + row + std::size_t(i);
                if (kv) {
                    bool kept = false;
                    for (int c = 0; c < 8 && !kept; ++c) {
                        std::size_t p = base + std::size_t((c & 1) + ((c >> 1) & 1) * sy +
                                                           ((c >> 2) & 1) * sz);
                        kept = kv[p] >= keepMin;
                    }
                    if (!kept) continue;
                }
                const std::size_t local = row + std::size_t(i);
                auto vertex = [&](EdgeRef e) -> std::uint32_t {
                    const int u = e.owner;
                    const bool hi = (u & 4) != 0;
                    const std::size_t node = local + std::size_t(u & 1) + ((u & 2) ? std::size_t(nx) : 0);
                    std::uint32_t& slot = (hi ? slotsHi : slotsLo)[node * 7 + (e.mask - 1)];
                    if (slot != kInvalid && slot >= (hi ? thrHi : thrLo)) return slot;
                    slot = makeVertex(i + (u & 1), j + ((u >> 1) & 1), k + ((u >> 2) & 1), e.mask);
                    return slot;
                };
                for (int t = 0; t < 6; ++t) {
                    const Tet& tet = kTets[std::size_t(t)];
                    unsigned tc = 0;
                    for (int v = 0; v < 4; ++v) tc |= ((code >> tet.corner[std::size_t(v)]) & 1u) << v;
                    const TetCase& cs = kTetCases[tc];
                    for (int r = 0; r < cs.count; ++r) {
                        const auto& tri = cs.tri[std::size_t(r)];
                        std::uint32_t v0 = vertex(kEdgeRefs[std::size_t(t)][std::size_t(tri[0])]);
                        std::uint32_t v1 = vertex(kEdgeRefs[std::size_t(t)][std::size_t(tri[1])]);
                        std::uint32_t v2 = vertex(kEdgeRefs[std::size_t(t)][std::size_t(tri[2])]);
                        if (!tet.positive) std::swap(v1, v2);
                        // Drop triangles of exactly zero area (collinear float positions).
                        const float* P = out.positions.data();
                        const glm::vec3 p0(P[3 * v0], P[3 * v0 + 1], P[3 * v0 + 2]);
                        const glm::vec3 p1(P[3 * v1], P[3 * v1 + 1], P[3 * v1 + 2]);
                        const glm::vec3 p2(P[3 * v2], P[3 * v2 + 1], P[3 * v2 + 2]);
                        const glm::vec3 c = glm::cross(p1 - p0, p2 - p0);
                        if (c.x == 0.0f && c.y == 0.0f && c.z == 0.0f) continue;
                        out.indices.insert(out.indices.end(), {v0, v1, v2});
                    }
                }
            }
        }
        // Layer k + 1 becomes the low layer; the old low array is reused for layer k + 2, whose
        // vertices are all created from now on.
        std::swap(slotsLo, slotsHi);
        std::swap(inLo, inHi);
        std::swap(rowLo, rowHi);
        thrLo = thrHi;
        thrHi = std::uint32_t(out.positions.size() / 3);
    }
}

MeshBuffers marchingCubes(const Field3& f, float iso) {
    MeshBuffers out;
    MarchingCubes().run(f, iso, out);
    return out;
}

MeshBuffers marchingCubesMasked(const Field3& f, const Field3& keep, float keepMin, float iso) {
    MeshBuffers out;
    MarchingCubes().run(f, iso, out, &keep, keepMin);
    return out;
}

void clipMesh(MeshBuffers& mesh, const Field3& keep, float keepMin) {
    if (keep.values.empty()) throw std::invalid_argument("clipMesh: empty keep field");
    const std::size_t nv = mesh.vertexCount();
    std::vector<float> k(nv);
    bool allIn = true;
    for (std::size_t v = 0; v < nv; ++v) {
        const glm::dvec3 p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
        k[v] = float(keep.sample(p) - double(keepMin));
        allIn &= k[v] >= 0.0f;
    }
    if (allIn) return;

    // Triangles rewritten in place (most are kept whole, with their vertices); cut vertices are
    // appended to the vertex arrays, one per cut edge; then the vertices no triangle uses are
    // removed.
    std::unordered_map<std::uint64_t, std::uint32_t> cuts;  // edge (a < b) -> new vertex
    auto cutVertex = [&](std::uint32_t a, std::uint32_t b) {
        if (a > b) std::swap(a, b);
        auto [it, fresh] = cuts.try_emplace(std::uint64_t(a) << 32 | b, std::uint32_t(mesh.vertexCount()));
        if (fresh) {
            const float t = std::clamp(k[a] / (k[a] - k[b]), 0.0f, 1.0f);
            glm::vec3 p, n;
            for (int c = 0; c < 3; ++c) {
                const float* P = mesh.positions.data();
                const float* N = mesh.normals.data();
                p[c] = P[3 * a + c] + t * (P[3 * b + c] - P[3 * a + c]);
                n[c] = N[3 * a + c] + t * (N[3 * b + c] - N[3 * a + c]);
            }
            const float len = glm::length(n);
            if (len > 0.0f) n /= len;
            mesh.positions.insert(mesh.positions.end(), {p.x, p.y, p.z});
            mesh.normals.insert(mesh.normals.end(), {n.x, n.y, n.z});
        }
        return it->second;
    };
    std::vector<std::uint32_t> idx;
    idx.reserve(mesh.indices.size());
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const std::uint32_t v[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
        const bool in[3] = {k[v[0]] >= 0.0f, k[v[1]] >= 0.0f, k[v[2]] >= 0.0f};
        const int count = int(in[0]) + int(in[1]) + int(in[2]);
        if (count == 0) continue;
        if (count == 3) {
            idx.insert(idx.end(), {v[0], v[1], v[2]});
            continue;
        }
        // Rotate so that v[r] is the odd one out (the lone inside vertex, or the lone outside one),
        // keeping the cyclic order (and with it the winding).
        int r = 0;
        for (int i = 0; i < 3; ++i)
            if (in[i] == (count == 1)) r = i;
        const std::uint32_t a = v[r], b = v[(r + 1) % 3], c = v[(r + 2) % 3];
        if (count == 1) {  // a inside: the corner triangle at a
            const std::uint32_t ab = cutVertex(a, b), ac = cutVertex(a, c);
            idx.insert(idx.end(), {a, ab, ac});
        } else {  // a outside: the quad b, c, cut(c, a), cut(a, b)
            const std::uint32_t ca = cutVertex(c, a), ab = cutVertex(a, b);
            idx.insert(idx.end(), {b, c, ca, b, ca, ab});
        }
    }
    // Compact: drop the unused vertices (those below keepMin, and any no kept triangle uses).
    const std::size_t total = mesh.vertexCount();
    std::vector<std::uint32_t> remap(total, UINT32_MAX);
    for (std::uint32_t i : idx) remap[i] = 0;
    std::uint32_t next = 0;
    for (std::size_t v = 0; v < total; ++v) {
        if (remap[v] == UINT32_MAX) continue;
        if (next != v)
            for (int c = 0; c < 3; ++c) {
                mesh.positions[3 * next + std::uint32_t(c)] = mesh.positions[3 * v + std::size_t(c)];
                mesh.normals[3 * next + std::uint32_t(c)] = mesh.normals[3 * v + std::size_t(c)];
            }
        remap[v] = next++;
    }
    mesh.positions.resize(3 * std::size_t(next));
    mesh.normals.resize(3 * std::size_t(next));
    for (std::uint32_t& i : idx) i = remap[i];
    mesh.indices = std::move(idx);
}

TriMesh toOpenMesh(const MeshBuffers& m) {
    TriMesh mesh;
    const std::size_t nv = m.vertexCount();
    std::vector<TriMesh::VertexHandle> vh(nv);
    const bool hasNormals = m.normals.size() == m.positions.size();
    for (std::size_t v = 0; v < nv; ++v) {
        vh[v] = mesh.add_vertex(TriMesh::Point(m.positions[3 * v], m.positions[3 * v + 1],
                                               m.positions[3 * v + 2]));
        if (hasNormals)
            mesh.set_normal(vh[v], TriMesh::Normal(m.normals[3 * v], m.normals[3 * v + 1],
                                                   m.normals[3 * v + 2]));
    }
    for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        std::uint32_t a = m.indices[t], b = m.indices[t + 1], c = m.indices[t + 2];
        if (a >= nv || b >= nv || c >= nv) continue;
        mesh.add_face(vh[a], vh[b], vh[c]);  // invalid handle (skipped) if non-manifold
    }
    mesh.update_face_normals();
    return mesh;
}

// ------------------------------------------------------------------------------ marching squares

Polylines marchingSquares(const Field2& f, float iso) {
    Polylines result;
    const Grid2& g = f.grid;
    const int nx = g.n[0], ny = g.n[1];
    if (nx < 2 || ny < 2 || f.values.size() != g.count()) return result;
    const float* fv = f.values.data();

    // Crossing points, one per cut edge: edge id 2 * node (+x edge) or 2 * node + 1 (+y edge).
    std::vector<std::int32_t> pointOf(2 * g.count(), -1);
    std::vector<glm::dvec2> pts;
    std::vector<std::int32_t> next;  // directed segments: inside (f < iso) on the left
    std::vector<std::uint8_t> hasPrev;

    auto point = [&](int i, int j, int axis) -> std::int32_t {
        const std::size_t p = g.index(i, j);
        std::int32_t& slot = pointOf[2 * p + std::size_t(axis)];
        if (slot >= 0) return slot;
        const std::size_t q = p + std::size_t(g.stride(axis));
        double t = (double(iso) - fv[p]) / (double(fv[q]) - fv[p]);
        if (!(t >= kEdgeEps)) t = kEdgeEps;
        if (t > 1.0 - kEdgeEps) t = 1.0 - kEdgeEps;
        glm::dvec2 pos = g.node({i, j});
        pos[axis] += t * g.spacing[axis];
        slot = std::int32_t(pts.size());
        pts.push_back(pos);
        next.push_back(-1);
        hasPrev.push_back(0);
        return slot;
    };

    for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            // Corners counter-clockwise: 0 (i,j), 1 (i+1,j), 2 (i+1,j+1), 3 (i,j+1).
            const float c[4] = {fv[g.index(i, j)], fv[g.index(i + 1, j)], fv[g.index(i + 1, j + 1)],
                                fv[g.index(i, j + 1)]};
            bool in[4];
            int count = 0;
            for (int a = 0; a < 4; ++a) count += (in[a] = c[a] < iso);
            if (count == 0 || count == 4) continue;
            // Cell edge e joins corner e and e + 1 (counter-clockwise).
            auto edgePoint = [&](int e) {
                switch (e) {
                    case 0: return point(i, j, 0);
                    case 1: return point(i + 1, j, 1);
                    case 2: return point(i, j + 1, 0);
                    default: return point(i, j, 1);
                }
            };
            auto link = [&](int from, int to) {
                std::int32_t a = edgePoint(from), b = edgePoint(to);
                next[std::size_t(a)] = b;
                hasPrev[std::size_t(b)] = 1;
            };
            const bool saddle = count == 2 && in[0] == in[2];
            // Going counter-clockwise, edge e is a "leave" (inside -> outside) or an "enter"; the
            // contour runs from a leave to an enter, keeping the inside on its left.
            if (!saddle) {
                int leave = -1, enter = -1;
                for (int e = 0; e < 4; ++e) {
                    if (in[e] && !in[(e + 1) % 4]) leave = e;
                    if (!in[e] && in[(e + 1) % 4]) enter = e;
                }
                link(leave, enter);
            } else {
                // Saddle: the cell-centre value (mean of the corners) decides whether the inside
                // corners connect through the cell (leave -> next enter) or not (-> previous enter).
                const double centre = 0.25 * (double(c[0]) + c[1] + c[2] + c[3]);
                const bool centreInside = centre < double(iso);
                for (int e = 0; e < 4; ++e)
                    if (in[e] && !in[(e + 1) % 4]) link(e, centreInside ? (e + 1) % 4 : (e + 3) % 4);
            }
        }

    // Chain the segments: open lines start where nothing leads in (domain boundary), the rest
    // are closed loops.
    std::vector<std::uint8_t> used(pts.size(), 0);
    auto walk = [&](std::int32_t start) {
        std::vector<glm::dvec2> line;
        std::int32_t v = start;
        while (v >= 0 && !used[std::size_t(v)]) {
            used[std::size_t(v)] = 1;
            line.push_back(pts[std::size_t(v)]);
            v = next[std::size_t(v)];
        }
        if (v == start) line.push_back(pts[std::size_t(start)]);  // closed
        if (line.size() >= 2) result.lines.push_back(std::move(line));
    };
    for (std::size_t v = 0; v < pts.size(); ++v)
        if (!hasPrev[v] && !used[v]) walk(std::int32_t(v));
    for (std::size_t v = 0; v < pts.size(); ++v)
        if (!used[v]) walk(std::int32_t(v));
    return result;
}

bool isClosed(const std::vector<glm::dvec2>& line) {
    return line.size() >= 4 && line.front() == line.back();
}

}  // namespace vantage
