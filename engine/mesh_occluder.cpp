// Triangle-mesh occluders (see mesh_occluder.h): the BVH, exact point-triangle distances, the
// hierarchical generalised winding number, segment queries, and the grid level set.
#include "engine/mesh_occluder.h"

#include "engine/error.h"
#include "engine/parallel.h"
#include "engine/timing.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <utility>

namespace vantage {

using V3 = glm::dvec3;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kLeafSize = 4;
// Far-field criterion of the winding number: a cluster is summed by its dipole when the query is
// farther than kBeta times the cluster's radius from its centre (Barill et al. 2018 use 2).
constexpr double kBeta = 2.0;

struct BvhNode {
    V3 lo{kInf}, hi{-kInf};  // box of the triangles
    V3 centre{0.0};          // area-weighted centroid
    V3 areaNormal{0.0};      // sum of the triangles' area vectors (1/2 (b - a) x (c - a))
    double radius = 0.0;     // max distance from centre to the box's corners
    std::uint32_t first = 0, count = 0;  // leaf: triangles [first, first + count)
    std::uint32_t right = 0;             // inner node: right child (the left one is this + 1)
    // The node's boundary: edges of its triangles whose directed uses do not cancel (corners
    // welded by position), MeshData::bedges[edgeFirst, + edgeCount); kNoEdges when there are more
    // than the node's triangles or kMaxFanEdges (descending is then cheaper).
    std::uint32_t edgeFirst = 0, edgeCount = 0;
};

constexpr std::uint32_t kNoEdges = 0xffffffffu;
// Longest boundary summed as a fan: a longer one costs more than descending, where far parts are
// summed by their dipoles.
constexpr std::uint32_t kMaxFanEdges = 24;

// A boundary edge a -> b (welded corner indices) used `net` more times than b -> a.
struct BoundaryEdge {
    std::uint32_t a = 0, b = 0;
    std::int32_t net = 0;
};

// Distance from p to the box [lo, hi] (0 inside).
double boxDistance2(const V3& p, const V3& lo, const V3& hi) {
    V3 d = glm::max(glm::max(lo - p, p - hi), V3(0.0));
    return glm::dot(d, d);
}

// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, §5.1.5).
V3 closestOnTriangle(const V3& p, const V3& a, const V3& b, const V3& c) {
    const V3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) return a;
    const V3 bp = p - b;
    const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
    const V3 cp = p - c;
    const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
        return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    const double den = 1.0 / (va + vb + vc);
    return a + ab * (vb * den) + ac * (vc * den);
}

double pointTriangleDistance2(const V3& p, const std::array<V3, 3>& t) {
    const V3 q = closestOnTriangle(p, t[0], t[1], t[2]);
    return glm::dot(q - p, q - p);
}

// Signed solid angle of triangle t seen from q (Van Oosterom & Strackee 1983): positive when q is
// behind the triangle (on the side its normal (b - a) x (c - a) points away from).
double solidAngle(const V3& q, const std::array<V3, 3>& t) {
    const V3 a = t[0] - q, b = t[1] - q, c = t[2] - q;
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    const double num = glm::dot(a, glm::cross(b, c));
    const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(a, c) * lb + glm::dot(b, c) * la;
    return 2.0 * std::atan2(num, den);
}

// Squared distance between segments [p1, q1] and [p2, q2] (Ericson §5.1.9).
double segmentSegmentDistance2(const V3& p1, const V3& q1, const V3& p2, const V3& q2) {
    const V3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
    const double a = glm::dot(d1, d1), e = glm::dot(d2, d2), f = glm::dot(d2, r);
    double s = 0.0, t = 0.0;
    if (a <= 1e-300 && e <= 1e-300) return glm::dot(r, r);
    if (a <= 1e-300) {
        t = std::clamp(f / e, 0.0, 1.0);
    } else {
        const double c = glm::dot(d1, r);
        if (e <= 1e-300) {
            s = std::clamp(-c / a, 0.0, 1.0);
        } else {
            const double b = glm::dot(d1, d2), den = a * e - b * b;
            s = den > 0.0 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0.0) {
                t = 0.0;
                s = std::clamp(-c / a, 0.0, 1.0);
            } else if (t > 1.0) {
                t = 1.0;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    const V3 x = p1 + d1 * s - (p2 + d2 * t);
    return glm::dot(x, x);
}

// Parameter in [0, 1] where segment a + s (b - a) crosses triangle t (Moeller-Trumbore), or < 0.
double segmentTriangleCrossing(const V3& a, const V3& dir, const std::array<V3, 3>& t) {
    const V3 e1 = t[1] - t[0], e2 = t[2] - t[0];
    const V3 pv = glm::cross(dir, e2);
    const double det = glm::dot(e1, pv);
    if (det == 0.0) return -1.0;
    const double inv = 1.0 / det;
    const V3 tv = a - t[0];
    const double u = glm::dot(tv, pv) * inv;
    if (u < 0.0 || u > 1.0) return -1.0;
    const V3 qv = glm::cross(tv, e1);
    const double v = glm::dot(dir, qv) * inv;
    if (v < 0.0 || u + v > 1.0) return -1.0;
    const double s = glm::dot(e2, qv) * inv;
    return (s >= 0.0 && s <= 1.0) ? s : -1.0;
}

// Whether the segment a + s dir, s in [0, 1], meets the box (slab test).
bool segmentHitsBox(const V3& a, const V3& dir, const V3& lo, const V3& hi) {
    double s0 = 0.0, s1 = 1.0;
    for (int k = 0; k < 3; ++k) {
        if (dir[k] == 0.0) {
            if (a[k] < lo[k] || a[k] > hi[k]) return false;
            continue;
        }
        double t0 = (lo[k] - a[k]) / dir[k], t1 = (hi[k] - a[k]) / dir[k];
        if (t0 > t1) std::swap(t0, t1);
        s0 = std::max(s0, t0);
        s1 = std::min(s1, t1);
        if (s0 > s1) return false;
    }
    return true;
}

}  // namespace

struct MeshData {
    std::vector<std::array<V3, 3>> tris;  // in BVH order
    std::vector<BvhNode> nodes;           // nodes[0]: the root
    bool closed = false;                  // every directed edge matched by its reverse
    std::vector<std::array<V3, 2>> boundary;  // the unmatched edges (empty when closed)
    std::vector<V3> welded;                   // distinct corner positions
    std::vector<BoundaryEdge> bedges;         // the nodes' boundaries (BvhNode::edgeFirst)
    // Open meshes: the closure F, a fan over every connected piece of the boundary from the mean
    // of its corners, oriented so that the mesh and F together form closed surfaces (every
    // directed edge matched by its reverse); null when closed. Its own BVH, for w_F.
    std::shared_ptr<const MeshData> closure;

    // Boundaries of every node, bottom-up (sorted (min, max) keys with their net count of
    // min -> max uses; a parent sums its children's and drops the zeros).
    using EdgeList = std::vector<std::pair<std::uint64_t, std::int32_t>>;
    EdgeList nodeBoundary(std::uint32_t id, const std::vector<std::uint32_t>& corner) {
        EdgeList out;
        BvhNode& n = nodes[id];
        if (n.count > 0) {
            for (std::uint32_t t = n.first; t < n.first + n.count; ++t)
                for (int e = 0; e < 3; ++e) {
                    const std::uint64_t a = corner[3 * t + e], b = corner[3 * t + (e + 1) % 3];
                    out.emplace_back(std::min(a, b) << 32 | std::max(a, b), a < b ? 1 : -1);
                }
            std::sort(out.begin(), out.end());
            EdgeList merged;
            for (const auto& e : out) {
                if (!merged.empty() && merged.back().first == e.first) merged.back().second += e.second;
                else merged.push_back(e);
            }
            out.clear();
            for (const auto& e : merged)
                if (e.second != 0) out.push_back(e);
        } else {
            const EdgeList l = nodeBoundary(id + 1, corner), r = nodeBoundary(n.right, corner);
            std::size_t i = 0, j = 0;
            while (i < l.size() || j < r.size()) {
                if (j == r.size() || (i < l.size() && l[i].first < r[j].first)) out.push_back(l[i++]);
                else if (i == l.size() || r[j].first < l[i].first) out.push_back(r[j++]);
                else {
                    const std::int32_t sum = l[i].second + r[j].second;
                    if (sum != 0) out.emplace_back(l[i].first, sum);
                    ++i, ++j;
                }
            }
        }
        BvhNode& node = nodes[id];
        node.edgeFirst = std::uint32_t(bedges.size());
        node.edgeCount = std::uint32_t(out.size());
        for (const auto& [key, net] : out)
            bedges.push_back({std::uint32_t(key >> 32), std::uint32_t(key & 0xffffffffu), net});
        return out;
    }

    // withClosure: also build the closure of an open mesh (not for the closure itself).
    void buildBoundaries(bool withClosure = true) {
        std::vector<V3> pts;
        pts.reserve(3 * tris.size());
        for (const auto& t : tris) pts.insert(pts.end(), t.begin(), t.end());
        auto less = [](const V3& a, const V3& b) {
            return a.x != b.x ? a.x < b.x : (a.y != b.y ? a.y < b.y : a.z < b.z);
        };
        welded = pts;
        std::sort(welded.begin(), welded.end(), less);
        welded.erase(std::unique(welded.begin(), welded.end()), welded.end());
        std::vector<std::uint32_t> corner(pts.size());
        for (std::size_t i = 0; i < pts.size(); ++i)
            corner[i] = std::uint32_t(std::lower_bound(welded.begin(), welded.end(), pts[i], less) - welded.begin());
        const EdgeList root = nodeBoundary(0, corner);
        for (const auto& [key, net] : root) boundary.push_back({welded[key >> 32], welded[key & 0xffffffffu]});
        closed = root.empty();
        // Nodes whose boundary is too long to be summed as a fan: descend instead.
        triangleCounts(0);
        if (!closed && withClosure) buildClosure(root);
    }

    // The closure F of an open mesh (see `closure`). The boundary is a 1-cycle (at every corner
    // as many boundary edges come in as go out, counted with their net multiplicity), and so is
    // each of its connected pieces: a fan (c, b, a) over every unmatched edge a -> b of a piece,
    // from any apex c, cancels the piece and adds only edges through c, which cancel among
    // themselves. The apex is the mean of the piece's corners (F stays local: a hole's fan spans the
    // hole); it is moved off a degenerate position (apex on an edge's line) by a small generic
    // offset. F's corners are the welded positions, bit-equal to the mesh's, so that the crossing
    // counts of meshLevelSet see one closed surface.
    void buildClosure(const EdgeList& root) {
        std::vector<std::uint32_t> parent(welded.size());
        for (std::uint32_t i = 0; i < parent.size(); ++i) parent[i] = i;
        auto find = [&](std::uint32_t x) {
            while (parent[x] != x) x = parent[x] = parent[parent[x]];
            return x;
        };
        for (const auto& [key, net] : root) {
            const std::uint32_t a = find(std::uint32_t(key >> 32)), b = find(std::uint32_t(key & 0xffffffffu));
            if (a != b) parent[a] = b;
        }
        std::vector<V3> sum(welded.size(), V3(0.0)), lo(welded.size(), V3(kInf)), hi(welded.size(), V3(-kInf));
        std::vector<std::uint32_t> count(welded.size(), 0);
        std::vector<std::uint8_t> seen(welded.size(), 0);
        for (const auto& [key, net] : root)
            for (const std::uint32_t v : {std::uint32_t(key >> 32), std::uint32_t(key & 0xffffffffu)}) {
                if (seen[v]) continue;
                seen[v] = 1;
                const std::uint32_t r = find(v);
                sum[r] += welded[v];
                lo[r] = glm::min(lo[r], welded[v]);
                hi[r] = glm::max(hi[r], welded[v]);
                ++count[r];
            }
        std::vector<V3> apex(welded.size(), V3(0.0));
        for (std::uint32_t r = 0; r < welded.size(); ++r)
            if (count[r] > 0) apex[r] = sum[r] / double(count[r]);
        auto degenerate = [](const V3& c, const V3& a, const V3& b) {
            const V3 n = glm::cross(b - c, a - c);
            const double l2 = glm::dot(b - a, b - a);
            return glm::dot(n, n) <= 1e-18 * l2 * l2;
        };
        // Generic offsets (irrational ratios) of a piece's apex, in units of its box diagonal.
        const V3 kShift[3] = {V3(0.0), V3(0.0213, 0.0134, 0.0371), V3(-0.0297, 0.0418, -0.0113)};
        std::vector<std::uint8_t> shift(welded.size(), 0);
        for (int attempt = 0; attempt < 3; ++attempt) {
            bool any = false;
            std::vector<std::uint8_t> bad(welded.size(), 0);
            for (const auto& [key, net] : root) {
                const std::uint32_t a = std::uint32_t(key >> 32), b = std::uint32_t(key & 0xffffffffu), r = find(a);
                if (degenerate(apex[r], welded[a], welded[b])) bad[r] = 1, any = true;
            }
            if (!any || attempt == 2) break;
            for (std::uint32_t r = 0; r < welded.size(); ++r)
                if (bad[r]) {
                    const V3 base = sum[r] / double(count[r]);
                    apex[r] = base + glm::length(hi[r] - lo[r]) * kShift[++shift[r] % 3];
                }
        }
        auto fan = std::make_shared<MeshData>();
        for (const auto& [key, net] : root) {
            std::uint32_t a = std::uint32_t(key >> 32), b = std::uint32_t(key & 0xffffffffu);
            if (net < 0) std::swap(a, b);  // the mesh uses a -> b |net| times more than b -> a
            const V3 c = apex[find(a)];
            if (degenerate(c, welded[a], welded[b])) continue;  // zero area: no surface
            for (std::int32_t k = 0; k < std::abs(net); ++k) fan->tris.push_back({c, welded[b], welded[a]});
        }
        if (fan->tris.empty()) return;
        std::vector<V3> centroids(fan->tris.size());
        for (std::size_t t = 0; t < fan->tris.size(); ++t)
            centroids[t] = (fan->tris[t][0] + fan->tris[t][1] + fan->tris[t][2]) / 3.0;
        fan->nodes.reserve(2 * fan->tris.size() / kLeafSize + 2);
        fan->build(0, std::uint32_t(fan->tris.size()), centroids);
        fan->buildBoundaries(false);
        closure = std::move(fan);
    }

    // Marks the nodes whose boundary is too long (kNoEdges); returns the node's triangle count.
    std::uint32_t triangleCounts(std::uint32_t id) {
        BvhNode& n = nodes[id];
        const std::uint32_t c = n.count > 0 ? n.count : triangleCounts(id + 1) + triangleCounts(nodes[id].right);
        BvhNode& m = nodes[id];
        if (m.edgeCount > std::min<std::uint32_t>(c, kMaxFanEdges)) m.edgeCount = kNoEdges;
        return c;
    }

    std::uint32_t build(std::uint32_t first, std::uint32_t count, std::vector<V3>& centroids) {
        const std::uint32_t id = std::uint32_t(nodes.size());
        nodes.emplace_back();
        {
            BvhNode& n = nodes[id];
            double area = 0.0;
            V3 weighted(0.0);
            for (std::uint32_t t = first; t < first + count; ++t) {
                for (const V3& p : tris[t]) {
                    n.lo = glm::min(n.lo, p);
                    n.hi = glm::max(n.hi, p);
                }
                const V3 av = 0.5 * glm::cross(tris[t][1] - tris[t][0], tris[t][2] - tris[t][0]);
                const double A = glm::length(av);
                n.areaNormal += av;
                area += A;
                weighted += A * centroids[t];
            }
            n.centre = area > 0.0 ? weighted / area : 0.5 * (n.lo + n.hi);
            for (int c = 0; c < 8; ++c) {
                const V3 corner((c & 1) ? n.hi.x : n.lo.x, (c & 2) ? n.hi.y : n.lo.y, (c & 4) ? n.hi.z : n.lo.z);
                n.radius = std::max(n.radius, glm::length(corner - n.centre));
            }
            if (count <= std::uint32_t(kLeafSize)) {
                n.first = first;
                n.count = count;
                return id;
            }
        }
        // Median split of the centroids along the longest axis of their box.
        V3 clo(kInf), chi(-kInf);
        for (std::uint32_t t = first; t < first + count; ++t) {
            clo = glm::min(clo, centroids[t]);
            chi = glm::max(chi, centroids[t]);
        }
        const V3 ext = chi - clo;
        const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
        const std::uint32_t mid = first + count / 2;
        std::vector<std::uint32_t> order(count);
        for (std::uint32_t k = 0; k < count; ++k) order[k] = first + k;
        std::nth_element(order.begin(), order.begin() + (mid - first), order.end(),
                         [&](std::uint32_t x, std::uint32_t y) { return centroids[x][axis] < centroids[y][axis]; });
        std::vector<std::array<V3, 3>> t2(count);
        std::vector<V3> c2(count);
        for (std::uint32_t k = 0; k < count; ++k) {
            t2[k] = tris[order[k]];
            c2[k] = centroids[order[k]];
        }
        std::copy(t2.begin(), t2.end(), tris.begin() + first);
        std::copy(c2.begin(), c2.end(), centroids.begin() + first);
        build(first, mid - first, centroids);
        const std::uint32_t right = build(mid, first + count - mid, centroids);
        nodes[id].right = right;
        return id;
    }

    double distance2(const V3& p) const {
        double best = kInf;
        std::uint32_t stack[128];
        int sp = 0;
        stack[sp++] = 0;
        while (sp > 0) {
            const BvhNode& n = nodes[stack[--sp]];
            if (boxDistance2(p, n.lo, n.hi) >= best) continue;
            if (n.count > 0) {
                for (std::uint32_t t = n.first; t < n.first + n.count; ++t)
                    best = std::min(best, pointTriangleDistance2(p, tris[t]));
                continue;
            }
            const std::uint32_t l = std::uint32_t(&n - nodes.data()) + 1, r = n.right;
            const double dl = boxDistance2(p, nodes[l].lo, nodes[l].hi), dr = boxDistance2(p, nodes[r].lo, nodes[r].hi);
            // Nearer child last (popped first).
            if (dl < dr) {
                if (dr < best) stack[sp++] = r;
                if (dl < best) stack[sp++] = l;
            } else {
                if (dl < best) stack[sp++] = l;
                if (dr < best) stack[sp++] = r;
            }
        }
        return best;
    }

    double winding(const V3& q) const {
        double omega = 0.0;
        std::uint32_t stack[128];
        int sp = 0;
        stack[sp++] = 0;
        while (sp > 0) {
            const std::uint32_t id = stack[--sp];
            const BvhNode& n = nodes[id];
            const bool outside = q.x < n.lo.x || q.y < n.lo.y || q.z < n.lo.z || q.x > n.hi.x || q.y > n.hi.y ||
                                 q.z > n.hi.z;
            // Outside the box of a cluster with no boundary (closed surfaces): w = 0 exactly.
            if (outside && n.edgeCount == 0) continue;
            const V3 d = n.centre - q;
            const double r2 = glm::dot(d, d);
            if (r2 > kBeta * kBeta * n.radius * n.radius) {
                // Dipole term: the solid angle of an area element dA with normal n at p is
                // n.(p - q) dA / |p - q|^3.
                omega += glm::dot(n.areaNormal, d) / (r2 * std::sqrt(r2));
                continue;
            }
            if (outside && n.edgeCount != kNoEdges) {
                // Jacobson et al. 2013, §3.3: the cluster S and the fan P from a point c of its box
                // over its boundary (reversed) form closed surfaces inside the box, whose winding
                // number at q outside the box is 0, so w_S(q) = -w_P(q) = sum_e net_e Omega(c, a, b).
                const V3 c = 0.5 * (n.lo + n.hi);
                for (std::uint32_t e = n.edgeFirst; e < n.edgeFirst + n.edgeCount; ++e) {
                    const BoundaryEdge& be = bedges[e];
                    omega += be.net * solidAngle(q, {c, welded[be.a], welded[be.b]});
                }
                continue;
            }
            if (n.count > 0) {
                for (std::uint32_t t = n.first; t < n.first + n.count; ++t) omega += solidAngle(q, tris[t]);
                continue;
            }
            stack[sp++] = id + 1;
            stack[sp++] = n.right;
        }
        return omega / (4.0 * std::numbers::pi);
    }

    // Parameters of the crossings of segment [a, a + dir] with the triangles.
    void crossings(const V3& a, const V3& dir, std::vector<double>& out) const {
        std::uint32_t stack[128];
        int sp = 0;
        stack[sp++] = 0;
        while (sp > 0) {
            const std::uint32_t id = stack[--sp];
            const BvhNode& n = nodes[id];
            if (!segmentHitsBox(a, dir, n.lo, n.hi)) continue;
            if (n.count > 0) {
                for (std::uint32_t t = n.first; t < n.first + n.count; ++t) {
                    const double s = segmentTriangleCrossing(a, dir, tris[t]);
                    if (s >= 0.0) out.push_back(s);
                }
                continue;
            }
            stack[sp++] = id + 1;
            stack[sp++] = n.right;
        }
    }

    // Squared distance from segment [a, b] to the triangles, for a segment that crosses none: the
    // nearest pair then has an end point of the segment or a point of a triangle's edge.
    double segmentDistance2(const V3& a, const V3& b) const {
        double best = kInf;
        const V3 slo = glm::min(a, b), shi = glm::max(a, b);
        const V3 mid = 0.5 * (a + b);
        const double halfLen = 0.5 * glm::length(b - a);
        auto lowerBound2 = [&](const BvhNode& n) {
            // Two lower bounds of the box-segment distance: box to the segment's box, and the
            // centre's distance to the box minus the half length.
            const V3 gap = glm::max(glm::max(n.lo - shi, slo - n.hi), V3(0.0));
            double lb = glm::length(gap);
            lb = std::max(lb, std::sqrt(boxDistance2(mid, n.lo, n.hi)) - halfLen);
            return lb > 0.0 ? lb * lb : 0.0;
        };
        std::uint32_t stack[128];
        int sp = 0;
        stack[sp++] = 0;
        while (sp > 0) {
            const BvhNode& n = nodes[stack[--sp]];
            if (lowerBound2(n) >= best) continue;
            if (n.count > 0) {
                for (std::uint32_t t = n.first; t < n.first + n.count; ++t) {
                    const auto& tr = tris[t];
                    best = std::min({best, pointTriangleDistance2(a, tr), pointTriangleDistance2(b, tr)});
                    for (int e = 0; e < 3; ++e)
                        best = std::min(best, segmentSegmentDistance2(a, b, tr[e], tr[(e + 1) % 3]));
                }
                continue;
            }
            stack[sp++] = std::uint32_t(&n - nodes.data()) + 1;
            stack[sp++] = n.right;
        }
        return best;
    }
};

// ---- MeshOccluder ------------------------------------------------------------------------------

MeshOccluder MeshOccluder::fromTriangles(const std::vector<V3>& vertices,
                                         const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                         const std::string& name) {
    for (std::size_t i = 0; i < vertices.size(); ++i)
        for (int a = 0; a < 3; ++a)
            if (!std::isfinite(vertices[i][a]))
                throw InputError(name + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
    auto data = std::make_shared<MeshData>();
    data->tris.reserve(triangles.size());
    double volume6 = 0.0;  // 6 x signed volume (divergence theorem)
    for (std::size_t t = 0; t < triangles.size(); ++t) {
        std::array<V3, 3> tr;
        for (int k = 0; k < 3; ++k) {
            if (triangles[t][k] >= vertices.size())
                throw InputError(name + ": triangle " + std::to_string(t) + " refers to vertex " +
                                 std::to_string(triangles[t][k]) + " of " + std::to_string(vertices.size()));
            tr[k] = vertices[triangles[t][k]];
        }
        const V3 n = glm::cross(tr[1] - tr[0], tr[2] - tr[0]);
        if (!(glm::dot(n, n) > 0.0)) continue;  // zero area: no surface
        volume6 += glm::dot(tr[0], glm::cross(tr[1], tr[2]));
        data->tris.push_back(tr);
    }
    if (data->tris.empty())
        throw InputError(name + ": the mesh has no triangles (of nonzero area)");
    if (data->tris.size() >= (std::size_t(1) << 31))
        throw InputError(name + ": more than 2^31 triangles");
    // Inward-facing meshes (negative volume) are flipped, so that w = +1 inside either way.
    if (volume6 < 0.0)
        for (auto& tr : data->tris) std::swap(tr[1], tr[2]);
    std::vector<V3> centroids(data->tris.size());
    for (std::size_t t = 0; t < data->tris.size(); ++t)
        centroids[t] = (data->tris[t][0] + data->tris[t][1] + data->tris[t][2]) / 3.0;
    data->nodes.reserve(2 * data->tris.size() / kLeafSize + 2);
    data->build(0, std::uint32_t(data->tris.size()), centroids);
    data->buildBoundaries();
    MeshOccluder m;
    m.data = std::move(data);
    return m;
}

std::size_t MeshOccluder::triangleCount() const { return data->tris.size(); }
bool MeshOccluder::closed() const { return data->closed; }
glm::dvec3 MeshOccluder::boundsMin() const { return data->nodes[0].lo; }
glm::dvec3 MeshOccluder::boundsMax() const { return data->nodes[0].hi; }
std::array<glm::dvec3, 3> MeshOccluder::triangle(std::size_t t) const { return data->tris.at(t); }

double MeshOccluder::unsignedDistance(const V3& p) const { return std::sqrt(data->distance2(p)); }
double MeshOccluder::windingNumber(const V3& p) const { return data->winding(p); }

double MeshOccluder::phi(const V3& p) const {
    const double d = unsignedDistance(p);
    if (d == 0.0) return 0.0;
    return windingNumber(p) >= 0.5 ? -d : d;
}

double MeshOccluder::minOnSegment(const V3& a, const V3& b) const {
    std::vector<double> ts;
    const V3 dir = b - a;
    data->crossings(a, dir, ts);
    if (ts.empty()) {
        if (windingNumber(a) < 0.5) return std::sqrt(data->segmentDistance2(a, b));
        return std::min(phi(a), phi(b));
    }
    std::sort(ts.begin(), ts.end());
    double m = std::min(phi(a), phi(b));
    double prev = 0.0;
    ts.push_back(1.0);
    for (double t : ts) {
        if (t > prev) m = std::min(m, phi(a + (0.5 * (prev + t)) * dir));
        prev = t;
    }
    return std::min(m, 0.0);
}

// ---- the grid level set ------------------------------------------------------------------------

namespace {

constexpr std::uint8_t kFixed = 1, kActive = 4;

// Closest-point sweeping beyond the band: every node carries the surface point its distance is
// measured to (cp, exact in the band), and the Gauss-Seidel sweeps in the 8 orderings of Zhao
// (2005) let each free node take the nearest of its six neighbours' points, d = |p - cp(q)|
// (a vector distance transform, Danielsson 1980, on the sweeping schedule). Unlike the Godunov
// update of |grad d| = 1, whose first-order error grows with the distance from corners (about
// 1.4 h at 24 cells from a box's corner), the distances stay distances to true surface points:
// upper bounds of the exact distance, equal to it except where the nearest point of a node is no
// neighbour's (a small fraction of h). Locking as in engine/redistance.cpp: a node is re-evaluated
// only after a neighbour changed. Returns the iterations run (each 8 sweeps).
int sweepClosestPoints(Field<3>& f, std::vector<glm::vec3>& cp, std::vector<std::uint8_t>& flags) {
    const Grid<3>& g = f.grid;
    const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
    const std::ptrdiff_t sy = nx, sz = std::ptrdiff_t(nx) * ny;
    float* d = f.values.data();
    std::uint8_t* fl = flags.data();
    constexpr float kInfF = std::numeric_limits<float>::infinity();
    int it = 0;
    for (; it < 32; ++it) {
        bool changed = false;
        for (int m = 0; m < 8; ++m) {
            const int gray = m ^ (m >> 1);
            const int di = (gray & 1) ? -1 : 1, dj = (gray & 2) ? -1 : 1, dk = (gray & 4) ? -1 : 1;
            for (int kk = 0; kk < nz; ++kk) {
                const int k = dk > 0 ? kk : nz - 1 - kk;
                const double z = g.origin.z + k * g.spacing.z;
                for (int jj = 0; jj < ny; ++jj) {
                    const int j = dj > 0 ? jj : ny - 1 - jj;
                    const double y = g.origin.y + j * g.spacing.y;
                    const std::size_t base = std::size_t(k) * sz + std::size_t(j) * sy;
                    for (int ii = 0; ii < nx; ++ii) {
                        const int i = di > 0 ? ii : nx - 1 - ii;
                        const std::size_t idx = base + std::size_t(i);
                        if ((fl[idx] & (kActive | kFixed)) != kActive) continue;
                        fl[idx] &= std::uint8_t(~kActive);
                        const glm::dvec3 p(g.origin.x + i * g.spacing.x, y, z);
                        float best = d[idx];
                        std::size_t from = idx;
                        auto consider = [&](std::size_t q) {
                            if (!(d[q] < kInfF)) return;  // no point yet
                            const glm::dvec3 c(cp[q]);
                            const float dq = float(glm::length(p - c));
                            if (dq < best) {
                                best = dq;
                                from = q;
                            }
                        };
                        // All six neighbours (so that the locking is exact: a node is only
                        // re-evaluated when one of them changed).
                        if (i > 0) consider(idx - 1);
                        if (i < nx - 1) consider(idx + 1);
                        if (j > 0) consider(idx - sy);
                        if (j < ny - 1) consider(idx + sy);
                        if (k > 0) consider(idx - sz);
                        if (k < nz - 1) consider(idx + sz);
                        if (from == idx) continue;
                        d[idx] = best;
                        cp[idx] = cp[from];
                        changed = true;
                        if (i > 0) fl[idx - 1] |= kActive;
                        if (i < nx - 1) fl[idx + 1] |= kActive;
                        if (j > 0) fl[idx - sy] |= kActive;
                        if (j < ny - 1) fl[idx + sy] |= kActive;
                        if (k > 0) fl[idx - sz] |= kActive;
                        if (k < nz - 1) fl[idx + sz] |= kActive;
                    }
                }
            }
        }
        if (!changed) return it + 1;
    }
    return it;
}

// The generic nudge of every point of the sign step (in cells per axis): irrational ratios, so no
// node or grid line of a grid aligned with the mesh lies exactly on a triangle.
constexpr double kNudge[3] = {0.7548776662466927e-6, 0.5698402909980532e-6, 0.3247179572447460e-6};

// Signed crossings of the grid lines parallel to axis a with the triangles: lines at u index
// lu * su and v index lv * sv (u = a + 1, v = a + 2 mod 3), jumps[(lu * nLv + lv) * n_a + k]
// += the change of w from node k - 1 to node k (crossing between them, or at node k).
// The triangles of every list in `meshes` are counted (the mesh and its closure).
std::vector<std::int16_t> lineCrossings(const Grid<3>& g, std::initializer_list<const MeshData*> meshes, int a,
                                        int su, int sv, int& nLu, int& nLv) {
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    nLu = (g.n[u] - 1) / su + 1;
    nLv = (g.n[v] - 1) / sv + 1;
    const int na = g.n[a];
    std::vector<std::int16_t> jumps(std::size_t(nLu) * std::size_t(nLv) * std::size_t(na), 0);
    const double ou = g.origin[u] + kNudge[u] * g.spacing[u], ov = g.origin[v] + kNudge[v] * g.spacing[v];
    const double oa = g.origin[a] + kNudge[a] * g.spacing[a];
    const double hu = g.spacing[u] * su, hv = g.spacing[v] * sv, ha = g.spacing[a];
    for (const MeshData* m : meshes) {
        if (!m) continue;
        for (const auto& t : m->tris) {
            const double pu[3] = {t[0][u], t[1][u], t[2][u]}, pv[3] = {t[0][v], t[1][v], t[2][v]};
            const double A2 = (pu[1] - pu[0]) * (pv[2] - pv[0]) - (pv[1] - pv[0]) * (pu[2] - pu[0]);
            if (A2 == 0.0) continue;  // parallel to the lines
            const int lu0 = std::max(0, int(std::ceil((std::min({pu[0], pu[1], pu[2]}) - ou) / hu)));
            const int lu1 = std::min(nLu - 1, int(std::floor((std::max({pu[0], pu[1], pu[2]}) - ou) / hu)));
            const int lv0 = std::max(0, int(std::ceil((std::min({pv[0], pv[1], pv[2]}) - ov) / hv)));
            const int lv1 = std::min(nLv - 1, int(std::floor((std::max({pv[0], pv[1], pv[2]}) - ov) / hv)));
            const std::int16_t jump = A2 > 0.0 ? -1 : 1;  // n_a = A2 > 0: leaving the inside going +a
            for (int lu = lu0; lu <= lu1; ++lu) {
                const double qu = ou + lu * hu;
                for (int lv = lv0; lv <= lv1; ++lv) {
                    const double qv = ov + lv * hv;
                    // Edge functions evaluated from the edge's lexicographically first end, so that
                    // the two triangles sharing an edge get exactly opposite values: a line through
                    // an edge or a vertex crosses exactly one triangle of a closed fan.
                    auto edge = [&](int p, int q) {
                        const bool flip = pu[q] < pu[p] || (pu[q] == pu[p] && pv[q] < pv[p]);
                        const int a0 = flip ? q : p, a1 = flip ? p : q;
                        const double e = (pu[a1] - pu[a0]) * (qv - pv[a0]) - (pv[a1] - pv[a0]) * (qu - pu[a0]);
                        return flip ? -e : e;
                    };
                    const double e0 = edge(0, 1), e1 = edge(1, 2), e2 = edge(2, 0);
                    const bool inside = A2 > 0.0 ? (e0 > 0.0 && e1 > 0.0 && e2 > 0.0) : (e0 < 0.0 && e1 < 0.0 && e2 < 0.0);
                    if (!inside) continue;
                    const double c = (e1 * t[0][a] + e2 * t[1][a] + e0 * t[2][a]) / A2;
                    const double kc = std::ceil((c - oa) / ha);
                    if (kc < 1.0 || kc > double(na - 1)) continue;  // before node 0 or after the last: no difference
                    jumps[(std::size_t(lu) * nLv + lv) * na + std::size_t(kc)] += jump;
                }
            }
        }
    }
    return jumps;
}

}  // namespace

Field<3> meshLevelSet(const Grid<3>& grid, const MeshOccluder& mesh, int threads, MeshLevelSetStats* stats) {
    const MeshData& m = *mesh.data;
    const int nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
    const std::size_t N = grid.count();
    const double hmax = std::max({grid.spacing.x, grid.spacing.y, grid.spacing.z});
    const double R = kMeshExactBand * hmax;
    const int T = std::max(1, std::min(parallel::resolveThreads(threads), nz));
    MeshLevelSetStats st;

    // 1. Exact distances in the band: each thread owns a range of z layers.
    auto t0 = SteadyClock::now();
    Field<3> f(grid);
    std::fill(f.values.begin(), f.values.end(), std::numeric_limits<float>::infinity());
    std::vector<glm::vec3> cp(N);  // the surface point each distance is measured to
    parallel::runThreads(T, [&](int tid) {
        const int kLo = nz * tid / T, kHi = nz * (tid + 1) / T;
        for (const auto& t : m.tris) {
            const V3 lo = glm::min(glm::min(t[0], t[1]), t[2]) - R, hi = glm::max(glm::max(t[0], t[1]), t[2]) + R;
            int r0[3], r1[3];
            for (int a = 0; a < 3; ++a) {
                r0[a] = int(std::max(0.0, std::ceil((lo[a] - grid.origin[a]) / grid.spacing[a])));
                r1[a] = int(std::min(double(grid.n[a] - 1), std::floor((hi[a] - grid.origin[a]) / grid.spacing[a])));
            }
            r0[2] = std::max(r0[2], kLo);
            r1[2] = std::min(r1[2], kHi - 1);
            if (r0[0] > r1[0] || r0[1] > r1[1] || r0[2] > r1[2]) continue;
            const V3 n = glm::normalize(glm::cross(t[1] - t[0], t[2] - t[0]));
            for (int k = r0[2]; k <= r1[2]; ++k)
                for (int j = r0[1]; j <= r1[1]; ++j) {
                    // The plane distance is linear along the row: only the nodes within R of the
                    // plane can be within R of the triangle.
                    const V3 p0 = grid.node({0, j, k});
                    const double pd0 = glm::dot(n, p0 - t[0]), slope = n.x * grid.spacing.x;
                    int i0 = r0[0], i1 = r1[0];
                    if (std::abs(slope) > 1e-300) {
                        double x0 = (-R - pd0) / slope, x1 = (R - pd0) / slope;
                        if (x0 > x1) std::swap(x0, x1);
                        i0 = std::max(i0, int(std::max(-1.0, std::ceil(x0))));
                        i1 = std::min(i1, int(std::min(double(nx), std::floor(x1))));
                    } else if (std::abs(pd0) > R) {
                        continue;
                    }
                    const std::size_t row = grid.index(0, j, k);
                    for (int i = i0; i <= i1; ++i) {
                        const V3 p(p0.x + i * grid.spacing.x, p0.y, p0.z);
                        const V3 c = closestOnTriangle(p, t[0], t[1], t[2]);
                        const float dd = float(glm::length(c - p));
                        const std::size_t idx = row + std::size_t(i);
                        if (dd < f[idx]) {
                            f[idx] = dd;
                            cp[idx] = glm::vec3(c);
                        }
                    }
                }
        }
    });
    std::vector<std::uint8_t> flags(N, kActive);
    for (std::size_t idx = 0; idx < N; ++idx)
        if (f[idx] <= R) {
            flags[idx] = kFixed;
            ++st.bandNodes;
        }
    st.bandMs = msSince(t0);

    // 2. Fast sweeping beyond the band.
    t0 = SteadyClock::now();
    if (st.bandNodes > 0) {
        st.sweepIterations = sweepClosestPoints(f, cp, flags);
    } else {
        // No node near the mesh: the distance from each node by the BVH (exact, a small grid or a
        // mesh outside the domain).
        parallel::runThreads(T, [&](int tid) {
            for (std::size_t idx = N * tid / T; idx < N * (tid + 1) / T; ++idx)
                f[idx] = float(mesh.unsignedDistance(grid.node(grid.coord(idx))));
        });
    }
    flags = {};
    cp = {};
    st.sweepMs = msSince(t0);

    // 3. Sign. The winding number of closed surfaces is an integer off them and jumps by exactly
    // -+1 through a triangle: it is evaluated at a coarse lattice of anchors and carried along the
    // grid lines (x, then y, then z), adding the signed crossings. An open mesh M is closed by its
    // fans F (MeshData::closure): w_M = W - w_F, W the integer winding number of M + F (carried
    // exactly like a closed mesh's) and w_F the fans' own, smooth away from F (it jumps through F
    // and winds around the boundary edges, which lie on F): interpolated trilinearly from a lattice
    // every kMeshFanStride nodes, and evaluated node by node (F's BVH: few, small triangles) in the
    // lattice cells within one cell of a fan triangle and wherever the interpolated w_M is within
    // kMeshFanDoubt of 1/2.
    t0 = SteadyClock::now();
    const MeshData* fan = m.closure.get();  // null: closed (or a boundary of zero area)
    constexpr int s = kMeshAnchorStride;
    st.anchorStride = s;
    st.closureTriangles = fan ? fan->tris.size() : 0;
    const int cx = (nx - 1) / s + 1, cy = (ny - 1) / s + 1, cz = (nz - 1) / s + 1;
    auto anchorOf = [](int i, int c) { return std::min((i + s / 2) / s, c - 1); };
    const V3 nudge(kNudge[0] * grid.spacing.x, kNudge[1] * grid.spacing.y, kNudge[2] * grid.spacing.z);
    const std::size_t nAnchors = std::size_t(cx) * cy * cz;
    st.anchorNodes = nAnchors;
    std::vector<float> wAnchor(nAnchors);
    parallel::runThreads(T, [&](int tid) {
        for (std::size_t q = nAnchors * tid / T; q < nAnchors * (tid + 1) / T; ++q) {
            const int I = int(q % cx), J = int((q / cx) % cy), K = int(q / (std::size_t(cx) * cy));
            const V3 p = grid.node({I * s, J * s, K * s}) + nudge;
            // M + F is closed: its w is an integer, here summed hierarchically (error < 1e-2).
            wAnchor[q] = fan ? float(std::round(m.winding(p) + fan->winding(p))) : float(m.winding(p));
        }
    });

    // The fans' lattice: points L = 0 .. fl[a] - 1 at node min(L fs, n - 1) on each axis; cell C
    // spans the points C and C + 1.
    const int fs = kMeshFanStride;
    int fl[3], fc[3];
    for (int a = 0; a < 3; ++a) {
        fl[a] = (grid.n[a] - 2 + fs) / fs + 1;
        fc[a] = std::max(1, fl[a] - 1);
    }
    auto latNode = [&](int L, int a) { return std::min(L * fs, grid.n[a] - 1); };
    auto cellOf = [&](int i, int a) { return std::min(i / fs, fc[a] - 1); };
    std::vector<std::uint8_t> nearFan;
    std::vector<float> wLat;
    if (fan) {
        nearFan.assign(std::size_t(fc[0]) * fc[1] * fc[2], 0);
        for (const auto& t : fan->tris) {
            const V3 lo = glm::min(glm::min(t[0], t[1]), t[2]), hi = glm::max(glm::max(t[0], t[1]), t[2]);
            int c0[3], c1[3];
            bool off = false;
            for (int a = 0; a < 3; ++a) {
                // The cells [C fs, (C + 1) fs] (in nodes) that meet the box grown by one cell.
                const double x0 = (lo[a] - grid.origin[a]) / grid.spacing[a] - fs;
                const double x1 = (hi[a] - grid.origin[a]) / grid.spacing[a] + fs;
                if (x1 < 0.0 || x0 > grid.n[a] - 1) off = true;
                c0[a] = int(std::clamp(std::floor(x0 / fs), 0.0, double(fc[a] - 1)));
                c1[a] = int(std::clamp(std::floor(x1 / fs), 0.0, double(fc[a] - 1)));
            }
            if (off) continue;
            for (int C = c0[2]; C <= c1[2]; ++C)
                for (int B = c0[1]; B <= c1[1]; ++B)
                    for (int A = c0[0]; A <= c1[0]; ++A) nearFan[(std::size_t(C) * fc[1] + B) * fc[0] + A] = 1;
        }
        // w_F at the corners of the cells away from the fans.
        const std::size_t nLat = std::size_t(fl[0]) * fl[1] * fl[2];
        std::vector<std::uint8_t> need(nLat, 0);
        for (int C = 0; C < fc[2]; ++C)
            for (int B = 0; B < fc[1]; ++B)
                for (int A = 0; A < fc[0]; ++A) {
                    if (nearFan[(std::size_t(C) * fc[1] + B) * fc[0] + A]) continue;
                    for (int c = 0; c < 8; ++c) {
                        const int La = std::min(A + (c & 1), fl[0] - 1), Lb = std::min(B + ((c >> 1) & 1), fl[1] - 1);
                        const int Lc = std::min(C + ((c >> 2) & 1), fl[2] - 1);
                        need[(std::size_t(Lc) * fl[1] + Lb) * fl[0] + La] = 1;
                    }
                }
        std::vector<std::size_t> todo;
        for (std::size_t q = 0; q < need.size(); ++q)
            if (need[q]) todo.push_back(q);
        st.fanLatticeNodes = todo.size();
        wLat.assign(need.size(), 0.0f);
        parallel::runThreads(T, [&](int tid) {
            for (std::size_t u = todo.size() * tid / T; u < todo.size() * (tid + 1) / T; ++u) {
                const std::size_t q = todo[u];
                const int La = int(q % fl[0]), Lb = int((q / fl[0]) % fl[1]), Lc = int(q / (std::size_t(fl[0]) * fl[1]));
                wLat[q] = float(fan->winding(grid.node({latNode(La, 0), latNode(Lb, 1), latNode(Lc, 2)}) + nudge));
            }
        });
    }
    // Cell and interpolation weight of node i on axis a.
    auto cellWeight = [&](int i, int a, int& C) {
        C = cellOf(i, a);
        const int n0 = latNode(C, a), n1 = latNode(std::min(C + 1, fl[a] - 1), a);
        return n1 > n0 ? float(i - n0) / float(n1 - n0) : 0.0f;
    };

    int nLu = 0, nLv = 0;
    // Along x on the anchor rows (y and z on the anchor lattice).
    std::vector<float> wA(std::size_t(nx) * cy * cz);
    {
        const auto jx = lineCrossings(grid, {&m, fan}, 0, s, s, nLu, nLv);  // lines (J, K)
        std::vector<int> P(nx);
        for (int K = 0; K < cz; ++K)
            for (int J = 0; J < cy; ++J) {
                const std::int16_t* jl = &jx[(std::size_t(J) * nLv + K) * nx];
                P[0] = 0;
                for (int i = 1; i < nx; ++i) P[i] = P[i - 1] + jl[i];
                for (int i = 0; i < nx; ++i) {
                    const int I = anchorOf(i, cx);
                    wA[(std::size_t(K) * cy + J) * nx + i] =
                        wAnchor[(std::size_t(K) * cy + J) * cx + I] + float(P[i] - P[I * s]);
                }
            }
    }
    // Along y on the anchor layers.
    std::vector<float> wB(std::size_t(nx) * ny * cz);
    {
        const auto jy = lineCrossings(grid, {&m, fan}, 1, s, 1, nLu, nLv);  // lines (K, i)
        std::vector<int> P(ny);
        for (int K = 0; K < cz; ++K)
            for (int i = 0; i < nx; ++i) {
                const std::int16_t* jl = &jy[(std::size_t(K) * nLv + i) * ny];
                P[0] = 0;
                for (int j = 1; j < ny; ++j) P[j] = P[j - 1] + jl[j];
                for (int j = 0; j < ny; ++j) {
                    const int J = anchorOf(j, cy);
                    wB[(std::size_t(K) * ny + j) * nx + i] =
                        wA[(std::size_t(K) * cy + J) * nx + i] + float(P[j] - P[J * s]);
                }
            }
    }
    wA = {};
    // Along z: every node.
    std::size_t inside = 0;
    {
        const auto jz = lineCrossings(grid, {&m, fan}, 2, 1, 1, nLu, nLv);  // lines (i, j)
        std::vector<int> cellZ(nz);
        std::vector<float> tZ(nz);
        for (int k = 0; k < nz; ++k) tZ[k] = cellWeight(k, 2, cellZ[k]);
        std::vector<std::size_t> insideOf(std::size_t(T), 0), exactOf(std::size_t(T), 0);
        parallel::runThreads(T, [&](int tid) {
            std::vector<int> P(nz);
            std::size_t in = 0, exact = 0;
            for (int i = nx * tid / T; i < nx * (tid + 1) / T; ++i)
                for (int j = 0; j < ny; ++j) {
                    const std::int16_t* jl = &jz[(std::size_t(i) * ny + j) * nz];
                    P[0] = 0;
                    for (int k = 1; k < nz; ++k) P[k] = P[k - 1] + jl[k];
                    int ci = 0, cj = 0;
                    const float ti = fan ? cellWeight(i, 0, ci) : 0.0f, tj = fan ? cellWeight(j, 1, cj) : 0.0f;
                    const int li1 = std::min(ci + 1, fl[0] - 1), lj1 = std::min(cj + 1, fl[1] - 1);
                    for (int k = 0; k < nz; ++k) {
                        const int K = anchorOf(k, cz);
                        float w = wB[(std::size_t(K) * ny + j) * nx + i] + float(P[k] - P[K * s]);
                        if (fan) {
                            const int ck = cellZ[k];
                            bool byNode = nearFan[(std::size_t(ck) * fc[1] + cj) * fc[0] + ci] != 0;
                            float wf = 0.0f;
                            if (!byNode) {
                                const int lk1 = std::min(ck + 1, fl[2] - 1);
                                auto at = [&](int a, int b, int c) {
                                    return wLat[(std::size_t(c) * fl[1] + b) * fl[0] + a];
                                };
                                const float tk = tZ[k];
                                const float x00 = at(ci, cj, ck) + ti * (at(li1, cj, ck) - at(ci, cj, ck));
                                const float x10 = at(ci, lj1, ck) + ti * (at(li1, lj1, ck) - at(ci, lj1, ck));
                                const float x01 = at(ci, cj, lk1) + ti * (at(li1, cj, lk1) - at(ci, cj, lk1));
                                const float x11 = at(ci, lj1, lk1) + ti * (at(li1, lj1, lk1) - at(ci, lj1, lk1));
                                const float y0 = x00 + tj * (x10 - x00), y1 = x01 + tj * (x11 - x01);
                                wf = y0 + tk * (y1 - y0);
                                byNode = std::abs(w - wf - 0.5f) < float(kMeshFanDoubt);
                            }
                            if (byNode) {
                                wf = float(fan->winding(grid.node({i, j, k}) + nudge));
                                ++exact;
                            }
                            w -= wf;
                        }
                        if (w >= 0.5f) {
                            float& v = f[grid.index(i, j, k)];
                            v = -v;
                            ++in;
                        }
                    }
                }
            insideOf[std::size_t(tid)] = in;
            exactOf[std::size_t(tid)] = exact;
        });
        for (std::size_t c : insideOf) inside += c;
        for (std::size_t c : exactOf) st.exactNodes += c;
    }
    st.insideNodes = inside;
    st.signMs = msSince(t0);

    // Encloses nothing: no inside node, or none of the deepest ones really inside (an open sheet,
    // where the carried w can cross 1/2 next to the triangles).
    const std::string name = mesh.source.file.empty() ? std::string("mesh") : mesh.source.file;
    bool enclosing = false;
    if (inside > 0) {
        constexpr std::size_t kProbe = 8;
        std::vector<std::pair<float, std::size_t>> deepest;  // (phi, idx), the most negative
        for (std::size_t idx = 0; idx < N; ++idx) {
            if (!(f[idx] < 0.0f)) continue;
            if (deepest.size() < kProbe) {
                deepest.emplace_back(f[idx], idx);
                std::push_heap(deepest.begin(), deepest.end());
            } else if (f[idx] < deepest.front().first) {
                std::pop_heap(deepest.begin(), deepest.end());
                deepest.back() = {f[idx], idx};
                std::push_heap(deepest.begin(), deepest.end());
            }
        }
        for (const auto& [v, idx] : deepest)
            if (m.winding(grid.node(grid.coord(idx)) + nudge) >= 0.5) enclosing = true;
    }
    if (!enclosing)
        throw InputError(name + ": the mesh encloses nothing on this grid (no node has a generalised winding "
                                "number >= 1/2): it is an open surface or a single sheet, lies outside the "
                                "domain, or is thinner than a grid cell");
    if (stats) *stats = st;
    return f;
}

}  // namespace vantage
