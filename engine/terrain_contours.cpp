// Horizon and terminator lines of a heightfield (engine/terrain_contours.h; paper §3.1,
// Figs. 11-12).
//
// 1. The viewshed, with the shadow altitude a(p) = z_o + S(p) d + c(d) kept (the sweep's swept
//    slope S, un-clamped; engine/terrain.h): the margin m(p) = z(p) + h_t - a(p). Its sign is the
//    cell's state (the state decides where rounding would disagree); its magnitude places the
//    line between two cells. With the exact method the margin of every cell next to a cell of the
//    other state is taken from R3 (every crossing walked), so the lines are R3's.
// 2. Marching squares on the cell centres (squares with four valid corners): one vertex on every
//    grid edge whose two cells differ, at t = m_a / (m_a - m_b) from the visible cell a (linear
//    along the grid edge, as the R3 terrain), with z the terrain height there. Each square gives
//    oriented segments, from the edge where the walk around the square (p0 -> p1 -> p2 -> p3)
//    enters the visible side to the edge where it leaves it, so the visible side is always on the
//    right, (dy, -dx), of a segment; a saddle (two visible corners facing each other) is split by
//    the sign of the mean margin of its corners. Neighbouring squares agree on shared edges, so
//    every vertex has at most one segment in and one out: the segments chain into directed
//    polylines, open where they meet the raster's edge or nodata, closed otherwise.
// 3. Along a chain each segment is classified by n . r (n the unit normal to the visible side, r
//    the unit ray direction from the observer at the segment, both averaged over a window of
//    +-2 segments, so that a staircase along a ray is seen as the straight line it samples):
//      n . r < -kLateral  horizon    (m goes from >= 0 to < 0 outward along the ray)
//      otherwise          terminator (m goes from < 0 to >= 0, or the shadow's lateral edges
//                                     along a ray, where the shadow surface through the end of a
//                                     horizon cuts the terrain)
//    and the chain is cut into runs of one kind (a run of one segment between two runs of the
//    other kind takes their kind). A segment is never a horizon when one of its vertices has no
//    visible-to-hidden step outward along the ray within one cell (a visible cell and a hidden
//    8-neighbour farther from the observer, their midpoint within distance 1 of the vertex):
//    every horizon point is then on such a transition, as the definition asks.
// 4. Hidden horizons (option): g(p) = d slope / d r along the ray (central difference over one
//    cell, bilinear samples), slope = (z - c(d) - z_o)/d; the same marching squares on the sign
//    of g over squares whose four corners are hidden, keeping the segments where g goes from
//    >= 0 to < 0 outward (maxima of the elevation angle).
#include "engine/terrain_contours.h"

#include "engine/error.h"
#include "engine/format.h"
#include "engine/parallel.h"
#include "engine/terrain_sweep.h"
#include "engine/timing.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vantage {

namespace {

constexpr double kLateral = 0.2;  // |n . r| below this: a segment along the ray (see step 3)
constexpr int kWindow = 2;        // segments each side in the direction average

struct Vertex {
    glm::dvec2 p;
    double z = 0;
    int next = -1, prev = -1;
    // No step from a positive cell to a negative 8-neighbour outward along the ray within one cell
    // of the vertex (the step's midpoint within distance 1): the field does not fall below 0
    // outward along the ray here, so the vertex is on no horizon.
    bool inward = false;
};

// Grid edges of the square (c, r): E0 = H(c, r) p0 -> p1, E1 = V(c + 1, r) p1 -> p2,
// E2 = H(c, r + 1) p2 -> p3, E3 = V(c, r) p3 -> p0; corners p0 = (c, r), p1 = (c + 1, r),
// p2 = (c + 1, r + 1), p3 = (c, r + 1).
//
// side(i): 1 positive (visible / g >= 0), 0 negative, -1 not part of the field.
// value(i): the signed field (margin or g), >= 0 on the positive side (clamped by the caller).
// keep(c, r): whether square (c, r) is meshed at all.
class Marcher {
public:
    std::vector<Vertex> verts;

    // Whether some positive cell a and negative 8-neighbour b, b - a pointing away from the
    // observer, have their midpoint within one cell of p.
    template <class Side>
    static bool outwardStepNear(int nx, int ny, glm::dvec2 obs, const Side& side, glm::dvec2 p) {
        const glm::dvec2 ray = p - obs;
        const int c0 = int(std::floor(p.x)) - 1, r0 = int(std::floor(p.y)) - 1;
        for (int r = std::max(r0, 0); r <= std::min(r0 + 3, ny - 1); ++r)
            for (int c = std::max(c0, 0); c <= std::min(c0 + 3, nx - 1); ++c) {
                if (side(std::size_t(c) + std::size_t(nx) * std::size_t(r)) != 1) continue;
                for (int dr = -1; dr <= 1; ++dr)
                    for (int dc = -1; dc <= 1; ++dc) {
                        const int c2 = c + dc, r2 = r + dr;
                        if ((dc == 0 && dr == 0) || c2 < 0 || r2 < 0 || c2 >= nx || r2 >= ny) continue;
                        if (dc * ray.x + dr * ray.y <= 0) continue;
                        const glm::dvec2 mid(c + 0.5 * dc, r + 0.5 * dr);
                        if (glm::length(mid - p) > 1.0) continue;
                        if (side(std::size_t(c2) + std::size_t(nx) * std::size_t(r2)) == 0) return true;
                    }
            }
        return false;
    }

    template <class Side, class Value, class Height>
    void run(int nx, int ny, glm::dvec2 obs, const Side& side, const Value& value, const Height& height) {
        verts.clear();
        hA_.assign(std::size_t(std::max(nx, 1)), -1);
        hB_.assign(std::size_t(std::max(nx, 1)), -1);
        v_.assign(std::size_t(std::max(nx, 1)), -1);
        std::vector<int>* hTop = &hA_;
        std::vector<int>* hBot = &hB_;
        // Vertex on the edge between cells i (at ci) and j (at cj).
        auto makeVertex = [&](std::size_t i, glm::ivec2 ci, std::size_t j, glm::ivec2 cj) {
            // From the positive cell a toward the negative cell b.
            const bool iPos = side(i) == 1;
            const std::size_t a = iPos ? i : j, b = iPos ? j : i;
            const glm::ivec2 ca = iPos ? ci : cj, cb = iPos ? cj : ci;
            const double ma = std::max(0.0, value(a));
            const double mb = std::min(0.0, value(b));
            double t = ma / (ma - mb);
            if (!(t >= 0.0 && t <= 1.0)) t = 0.5;  // 0/0 or inf/inf
            Vertex v;
            v.p = glm::dvec2(ca) + t * glm::dvec2(cb - ca);
            v.z = (1.0 - t) * height(a) + t * height(b);
            v.inward = !outwardStepNear(nx, ny, obs, side, v.p);
            verts.push_back(v);
            return int(verts.size()) - 1;
        };
        for (int r = 0; r + 1 < ny; ++r) {
            std::fill(hBot->begin(), hBot->end(), -1);
            std::fill(v_.begin(), v_.end(), -1);
            const std::size_t row0 = std::size_t(r) * std::size_t(nx), row1 = row0 + std::size_t(nx);
            for (int c = 0; c + 1 < nx; ++c) {
                const std::size_t i0 = row0 + std::size_t(c), i1 = i0 + 1, i2 = row1 + std::size_t(c) + 1,
                                  i3 = row1 + std::size_t(c);
                const int s0 = side(i0), s1 = side(i1), s2 = side(i2), s3 = side(i3);
                if (s0 < 0 || s1 < 0 || s2 < 0 || s3 < 0) continue;
                const int code = s0 | (s1 << 1) | (s2 << 2) | (s3 << 3);
                if (code == 0 || code == 15) continue;
                const int s[4] = {s0, s1, s2, s3};
                const std::size_t idx[4] = {i0, i1, i2, i3};
                const glm::ivec2 cc[4] = {{c, r}, {c + 1, r}, {c + 1, r + 1}, {c, r + 1}};
                auto edgeVertex = [&](int e) {
                    int* slot = nullptr;
                    switch (e) {
                        case 0: slot = &(*hTop)[std::size_t(c)]; break;
                        case 1: slot = &v_[std::size_t(c) + 1]; break;
                        case 2: slot = &(*hBot)[std::size_t(c)]; break;
                        default: slot = &v_[std::size_t(c)]; break;
                    }
                    if (*slot < 0) {
                        const int a = e, b = (e + 1) & 3;
                        *slot = makeVertex(idx[a], cc[a], idx[b], cc[b]);
                    }
                    return *slot;
                };
                auto link = [&](int eIn, int eOut) {
                    const int u = edgeVertex(eIn), w = edgeVertex(eOut);
                    verts[std::size_t(u)].next = w;
                    verts[std::size_t(w)].prev = u;
                };
                if (code == 5 || code == 10) {  // saddle
                    double mean = 0;
                    for (int k = 0; k < 4; ++k) mean += value(idx[k]);
                    const bool centrePositive = mean >= 0;
                    for (int e = 0; e < 4; ++e) {
                        if (!(s[e] == 0 && s[(e + 1) & 3] == 1)) continue;  // entering edges
                        link(e, centrePositive ? (e + 3) & 3 : (e + 1) & 3);
                    }
                } else {
                    int eIn = -1, eOut = -1;
                    for (int e = 0; e < 4; ++e) {
                        const int a = s[e], b = s[(e + 1) & 3];
                        if (a == 0 && b == 1) eIn = e;
                        if (a == 1 && b == 0) eOut = e;
                    }
                    link(eIn, eOut);
                }
            }
            std::swap(hTop, hBot);
        }
    }

    // Directed chains: open ones from their first vertex, then the loops (closed: the first
    // vertex index repeated at the end).
    void chains(std::vector<std::vector<int>>& out) {
        out.clear();
        seen_.assign(verts.size(), 0);
        auto walk = [&](int start) {
            std::vector<int> ch;
            int v = start;
            while (v >= 0 && !seen_[std::size_t(v)]) {
                seen_[std::size_t(v)] = 1;
                ch.push_back(v);
                v = verts[std::size_t(v)].next;
            }
            if (v == start) ch.push_back(start);
            if (ch.size() >= 2) out.push_back(std::move(ch));
        };
        for (std::size_t v = 0; v < verts.size(); ++v)
            if (verts[v].prev < 0) walk(int(v));
        for (std::size_t v = 0; v < verts.size(); ++v)
            if (!seen_[v]) walk(int(v));
    }

private:
    std::vector<int> hA_, hB_, v_;
    std::vector<std::uint8_t> seen_;
};

// Per segment of a chain, n . r (n the unit normal toward the positive side, r the unit ray
// direction), both averaged over +-kWindow segments.
void segmentCosines(const std::vector<Vertex>& verts, const std::vector<int>& ch, glm::dvec2 obs,
                    std::vector<double>& cosines) {
    const bool closed = ch.size() >= 3 && ch.front() == ch.back();
    const int nSeg = int(ch.size()) - 1;
    cosines.resize(std::size_t(nSeg));
    auto at = [&](int k) {  // vertex k of the chain, wrapped on loops, clamped on open chains
        if (closed) {
            k %= nSeg;
            if (k < 0) k += nSeg;
        } else {
            k = std::clamp(k, 0, nSeg);
        }
        return verts[std::size_t(ch[std::size_t(k)])].p;
    };
    for (int i = 0; i < nSeg; ++i) {
        const glm::dvec2 d = at(i + 1 + kWindow) - at(i - kWindow);
        const glm::dvec2 n(d.y, -d.x);  // right of the direction: the positive side
        const glm::dvec2 mid = 0.5 * (at(i) + at(i + 1));
        const glm::dvec2 ray = mid - obs;
        const double ln = glm::length(n), lr = glm::length(ray);
        cosines[std::size_t(i)] = ln > 0 && lr > 0 ? glm::dot(n, ray) / (ln * lr) : 0.0;
    }
}

double polylineLength(const std::vector<glm::dvec3>& pts) {
    double len = 0;
    for (std::size_t k = 1; k < pts.size(); ++k) len += glm::length(glm::dvec2(pts[k]) - glm::dvec2(pts[k - 1]));
    return len;
}

// Cuts chains into runs of one kind per segment (kind[i] for segment i: 0 horizon, 1 terminator,
// -1 dropped) and appends them to `out` as TerrainLines. A horizon segment with an `inward`
// vertex becomes notHorizon.
void emitRuns(const std::vector<Vertex>& verts, const std::vector<int>& ch, std::vector<int>& kind, int notHorizon,
              bool visible, double minLength, std::vector<TerrainLine>& out) {
    const int nSeg = int(kind.size());
    const bool closed = ch.size() >= 3 && ch.front() == ch.back();
    // A lone segment between two runs of the other kind takes their kind.
    for (int i = 0; i < nSeg; ++i) {
        const int p = i > 0 ? kind[std::size_t(i - 1)] : (closed ? kind[std::size_t(nSeg - 1)] : -2);
        const int n = i + 1 < nSeg ? kind[std::size_t(i + 1)] : (closed ? kind[0] : -2);
        if (kind[std::size_t(i)] >= 0 && p >= 0 && p == n && p != kind[std::size_t(i)]) kind[std::size_t(i)] = p;
    }
    // No horizon through a vertex where the field rises back to >= 0 outward along the ray: such
    // segments become `notHorizon` (terminator, or dropped).
    for (int i = 0; i < nSeg; ++i)
        if (kind[std::size_t(i)] == 0 && (verts[std::size_t(ch[std::size_t(i)])].inward ||
                                          verts[std::size_t(ch[std::size_t(i + 1)])].inward))
            kind[std::size_t(i)] = notHorizon;
    auto push = [&](int k, int from, int to, bool isClosed) {  // segments from .. to - 1 (indices mod nSeg)
        TerrainLine line;
        line.kind = k == 0 ? TerrainLineKind::Horizon : TerrainLineKind::Terminator;
        line.visible = visible;
        line.closed = isClosed;
        for (int s = from; s <= to; ++s) {
            const Vertex& v = verts[std::size_t(ch[std::size_t(closed ? s % nSeg : s)])];
            line.points.emplace_back(v.p.x, v.p.y, v.z);
        }
        if (line.points.size() >= 2 && polylineLength(line.points) >= minLength) out.push_back(std::move(line));
    };
    // Start of the walk: on a loop, at a change of kind (if any), so runs do not wrap.
    int start = 0;
    if (closed) {
        start = -1;
        for (int i = 0; i < nSeg; ++i)
            if (kind[std::size_t(i)] != kind[std::size_t((i + nSeg - 1) % nSeg)]) {
                start = i;
                break;
            }
        if (start < 0) {  // one kind all round
            if (kind[0] >= 0) push(kind[0], 0, nSeg, true);
            return;
        }
    }
    int runStart = start;
    for (int s = start + 1; s <= start + nSeg; ++s) {
        const int prevKind = kind[std::size_t((s - 1) % nSeg)];
        const bool end = s == start + nSeg || kind[std::size_t(s % nSeg)] != prevKind;
        if (!end) continue;
        if (prevKind >= 0) push(prevKind, runStart, s, false);
        runStart = s;
    }
}

}  // namespace

void checkOptions(const TerrainContourOptions& options) {
    checkOptions(options.viewshed);
    if (!std::isfinite(options.minLengthCells) || options.minLengthCells < 0)
        throw InputError("minLengthCells", "minimum line length",
                         "expected 0 (keep all) or a positive length in cells, got " +
                             formatNumber(options.minLengthCells));
}

struct TerrainContourSolver::Impl {
    ViewshedSolver viewshed;
    Marcher marcher;
    std::vector<std::vector<int>> chains;
    std::vector<double> cosines;
    std::vector<int> kind;
    std::vector<std::size_t> boundary;
    std::vector<float> slopeDeriv;

    void solve(const Heightfield& dem, glm::ivec2 obs, const TerrainContourOptions& options, TerrainContours& out);
};

TerrainContourSolver::TerrainContourSolver() : impl_(std::make_unique<Impl>()) {}
TerrainContourSolver::~TerrainContourSolver() = default;
TerrainContourSolver::TerrainContourSolver(TerrainContourSolver&&) noexcept = default;
TerrainContourSolver& TerrainContourSolver::operator=(TerrainContourSolver&&) noexcept = default;

void TerrainContourSolver::solve(const Heightfield& dem, glm::ivec2 observerCell, const TerrainContourOptions& options,
                                 TerrainContours& out) {
    impl_->solve(dem, observerCell, options, out);
}

void TerrainContourSolver::Impl::solve(const Heightfield& dem, glm::ivec2 obs, const TerrainContourOptions& options,
                                       TerrainContours& out) {
    checkOptions(options);
    ViewshedOptions vo = options.viewshed;
    vo.shadowAltitude = true;
    auto t0 = SteadyClock::now();
    viewshed.solve(dem, obs, vo, out.viewshed);
    out.viewshedMs = msSince(t0);
    t0 = SteadyClock::now();
    out.lines.clear();

    Viewshed& v = out.viewshed;
    const int nx = dem.nx, ny = dem.ny;
    const std::size_t N = dem.count();
    const CellState* st = v.state.data();
    float* shadow = v.shadowAltitude.data();
    const float* Z = dem.z.data();
    const double ht = vo.targetHeight, zo = v.observerAltitude;
    const double ccOverD = vo.curvatureCoefficient / terrain_sweep::kEarthDiameter;
    const int T = parallel::resolveThreads(vo.threads);

    // Exact: the margin from R3 on every cell with a 4-neighbour of the other state.
    if (vo.method == ViewshedMethod::Exact) {
        boundary.clear();
        auto isVis = [&](std::size_t i) { return st[i] == CellState::Visible; };
        auto isField = [&](std::size_t i) { return st[i] == CellState::Visible || st[i] == CellState::Invisible; };
        for (int r = 0; r < ny; ++r)
            for (int c = 0; c < nx; ++c) {
                const std::size_t i = dem.index(c, r);
                if (!isField(i)) continue;
                const bool vi = isVis(i);
                bool b = false;
                if (c > 0 && isField(i - 1) && isVis(i - 1) != vi) b = true;
                else if (c + 1 < nx && isField(i + 1) && isVis(i + 1) != vi) b = true;
                else if (r > 0 && isField(i - std::size_t(nx)) && isVis(i - std::size_t(nx)) != vi) b = true;
                else if (r + 1 < ny && isField(i + std::size_t(nx)) && isVis(i + std::size_t(nx)) != vi) b = true;
                if (b) boundary.push_back(i);
            }
        parallel::runThreads(T, [&](int tid) {
            const std::size_t k0 = boundary.size() * std::size_t(tid) / std::size_t(T);
            const std::size_t k1 = boundary.size() * std::size_t(tid + 1) / std::size_t(T);
            for (std::size_t k = k0; k < k1; ++k) {
                const std::size_t i = boundary[k];
                const glm::ivec2 t(int(i % std::size_t(nx)), int(i / std::size_t(nx)));
                const double dx = (t.x - obs.x) * dem.cellX, dy = (t.y - obs.y) * dem.cellY;
                const double d2 = dx * dx + dy * dy, d = std::sqrt(d2);
                const double s = terrain_sweep::maxCrossingSlopeR3(dem, obs, zo, t, ccOverD);
                shadow[i] = std::isfinite(s) ? float(zo + s * d + ccOverD * d2) : -std::numeric_limits<float>::infinity();
            }
        });
    }

    const glm::dvec2 o(obs);
    auto side = [&](std::size_t i) {
        const CellState s = st[i];
        return s == CellState::Visible ? 1 : (s == CellState::Invisible ? 0 : -1);
    };
    auto margin = [&](std::size_t i) {
        const double m = double(Z[i]) + ht - double(shadow[i]);
        return st[i] == CellState::Visible ? std::max(m, 0.0) : std::min(m, -0.0);
    };
    auto height = [&](std::size_t i) { return double(Z[i]); };
    marcher.run(nx, ny, o, side, margin, height);
    marcher.chains(chains);
    for (const auto& ch : chains) {
        segmentCosines(marcher.verts, ch, o, cosines);
        kind.resize(cosines.size());
        for (std::size_t k = 0; k < cosines.size(); ++k) kind[k] = cosines[k] < -kLateral ? 0 : 1;
        emitRuns(marcher.verts, ch, kind, 1, true, options.minLengthCells, out.lines);
    }

    if (options.hiddenHorizons) {
        // g = d slope / d r at the hidden cells (NaN elsewhere), slope = (z - c(d) - z_o) / d.
        slopeDeriv.assign(N, std::numeric_limits<float>::quiet_NaN());
        auto slopeAt = [&](double x, double y) {  // bilinear in the square of cell centres; NaN outside / nodata
            if (!(x >= 0 && y >= 0 && x <= nx - 1 && y <= ny - 1)) return std::numeric_limits<double>::quiet_NaN();
            const int x0 = std::min(int(x), std::max(nx - 2, 0)), y0 = std::min(int(y), std::max(ny - 2, 0));
            const int x1 = std::min(x0 + 1, nx - 1), y1 = std::min(y0 + 1, ny - 1);
            const double wx = x - x0, wy = y - y0;
            const double z = (1 - wy) * ((1 - wx) * Z[dem.index(x0, y0)] + wx * Z[dem.index(x1, y0)]) +
                             wy * ((1 - wx) * Z[dem.index(x0, y1)] + wx * Z[dem.index(x1, y1)]);
            const double ddx = (x - obs.x) * dem.cellX, ddy = (y - obs.y) * dem.cellY;
            const double d2 = ddx * ddx + ddy * ddy;
            return (z - ccOverD * d2 - zo) / std::sqrt(d2);
        };
        parallel::runThreads(T, [&](int tid) {
            for (int r = tid; r < ny; r += T)
                for (int c = 0; c < nx; ++c) {
                    const std::size_t i = dem.index(c, r);
                    if (st[i] != CellState::Invisible) continue;
                    const glm::dvec2 dir = glm::dvec2(c, r) - o;
                    const double len = glm::length(dir);
                    if (len < 2) continue;
                    const glm::dvec2 u = dir / len;
                    const double a = slopeAt(c + u.x, r + u.y), b = slopeAt(c - u.x, r - u.y);
                    slopeDeriv[i] = float(a - b);
                }
        });
        auto gSide = [&](std::size_t i) {
            const float g = slopeDeriv[i];
            return g != g ? -1 : (g >= 0 ? 1 : 0);
        };
        auto gValue = [&](std::size_t i) { return double(slopeDeriv[i]); };
        marcher.run(nx, ny, o, gSide, gValue, height);
        marcher.chains(chains);
        for (const auto& ch : chains) {
            segmentCosines(marcher.verts, ch, o, cosines);
            kind.resize(cosines.size());
            for (std::size_t k = 0; k < cosines.size(); ++k) kind[k] = cosines[k] < -kLateral ? 0 : -1;
            emitRuns(marcher.verts, ch, kind, -1, false, options.minLengthCells, out.lines);
        }
    }
    out.extractMs = msSince(t0);
}

TerrainContours computeTerrainContours(const Heightfield& dem, glm::ivec2 observerCell,
                                       const TerrainContourOptions& options) {
    TerrainContourSolver solver;
    TerrainContours out;
    solver.solve(dem, observerCell, options, out);
    return out;
}

}  // namespace vantage
