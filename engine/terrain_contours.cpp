// Horizon and terminator lines of a heightfield (engine/terrain_contours.h; paper §3.1,
// Figs. 11-12).
//
// 1. The viewshed, with the shadow altitude a(p) = z_o + S(p) d + c(d) kept (the sweep's swept
//    slope S, un-clamped; engine/terrain.h): the margin m(p) = z(p) + h_t - a(p). Its sign is the
//    cell's state (the state decides where rounding would disagree); its magnitude places the
//    line between two cells. With the exact method the margin of every corner of a square the
//    lines cross (step 2) is taken from R3 (every crossing walked), so the lines are R3's.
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
#include <cstring>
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

class Marcher {
public:
    std::vector<Vertex> verts;

    // Whether some positive cell a and negative 8-neighbour b, b - a pointing away from the
    // observer, have their midpoint within one cell of p.
    static bool outwardStepNear(int nx, int ny, glm::dvec2 obs, const std::uint8_t* side, glm::dvec2 p) {
        const glm::dvec2 ray = p - obs;
        const int c0 = int(std::floor(p.x)) - 1, r0 = int(std::floor(p.y)) - 1;
        for (int r = std::max(r0, 0); r <= std::min(r0 + 3, ny - 1); ++r)
            for (int c = std::max(c0, 0); c <= std::min(c0 + 3, nx - 1); ++c) {
                if (side[std::size_t(c) + std::size_t(nx) * std::size_t(r)] != 1) continue;
                for (int dr = -1; dr <= 1; ++dr)
                    for (int dc = -1; dc <= 1; ++dc) {
                        const int c2 = c + dc, r2 = r + dr;
                        if ((dc == 0 && dr == 0) || c2 < 0 || r2 < 0 || c2 >= nx || r2 >= ny) continue;
                        if (dc * ray.x + dr * ray.y <= 0) continue;
                        const glm::dvec2 mid(c + 0.5 * dc, r + 0.5 * dr);
                        if (glm::length(mid - p) > 1.0) continue;
                        if (side[std::size_t(c2) + std::size_t(nx) * std::size_t(r2)] == 0) return true;
                    }
            }
        return false;
    }

    // side: per cell 0 (negative), 1 (positive), anything else: not part of the field (the
    // squares touching it are not meshed). Phase 1, scan(): the squares with both signs, on
    // `threads` threads (row bands; runs of 7 uniform squares skipped 8 bytes at a time).
    // Phase 2, build(): their vertices and segments in row-major order; value(i): the signed
    // field at cell i (>= 0 on the positive side; clamped here), read on the corners of those
    // squares only; height(i): the terrain height.
    void scan(int nx, int ny, const std::uint8_t* side, int threads) {
        const int T = std::max(1, std::min(threads, ny / 64 + 1));
        active_.resize(std::size_t(T));
        parallel::runThreads(T, [&](int tid) {
            std::vector<std::size_t>& act = active_[std::size_t(tid)];
            act.clear();
            const int r0 = (ny - 1) * tid / T, r1 = (ny - 1) * (tid + 1) / T;
            for (int r = r0; r < r1; ++r) {
                const std::uint8_t* a = side + std::size_t(r) * std::size_t(nx);
                const std::uint8_t* b = a + nx;
                int c = 0;
                while (c + 1 < nx) {
                    if (c + 8 < nx) {  // squares c .. c + 6 read bytes c .. c + 7 of both rows
                        std::uint64_t wa, wb;
                        std::memcpy(&wa, a + c, 8);
                        std::memcpy(&wb, b + c, 8);
                        if (wa == wb && wa == 0x0101010101010101ull * a[c]) {
                            c += 7;
                            continue;
                        }
                    }
                    const int s0 = a[c], s1 = a[c + 1], s2 = b[c + 1], s3 = b[c];
                    if ((s0 | s1 | s2 | s3) <= 1) {
                        const int code = s0 | (s1 << 1) | (s2 << 2) | (s3 << 3);
                        if (code != 0 && code != 15) act.push_back(std::size_t(r) * std::size_t(nx) + std::size_t(c));
                    }
                    ++c;
                }
            }
        });
    }

    // The corner cells of the squares scan() found (each once, ascending).
    void activeCorners(int nx, std::vector<std::size_t>& out) const {
        out.clear();
        for (const auto& act : active_)
            for (const std::size_t sq : act)
                for (const std::size_t i : {sq, sq + 1, sq + std::size_t(nx), sq + std::size_t(nx) + 1}) out.push_back(i);
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
    }

    template <class Value, class Height>
    void build(int nx, int ny, glm::dvec2 obs, const std::uint8_t* side, const Value& value, const Height& height) {
        verts.clear();
        for (auto* buf : {&hA_, &hB_, &v_}) buf->assign(std::size_t(std::max(nx, 1)), -1);
        touchedTop_.clear();
        touchedBot_.clear();
        touchedV_.clear();
        std::vector<int>* hTop = &hA_;
        std::vector<int>* hBot = &hB_;
        auto reset = [](std::vector<int>& buf, std::vector<int>& touched) {
            for (int c : touched) buf[std::size_t(c)] = -1;
            touched.clear();
        };
        // Vertex on the edge between cells i (at ci) and j (at cj).
        auto makeVertex = [&](std::size_t i, glm::ivec2 ci, std::size_t j, glm::ivec2 cj) {
            // From the positive cell a toward the negative cell b.
            const bool iPos = side[i] == 1;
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
        int row = -2;
        for (const auto& act : active_)
            for (const std::size_t sq : act) {
                const int r = int(sq / std::size_t(nx)), c = int(sq % std::size_t(nx));
                if (r != row) {
                    if (r == row + 1) {  // the bottom edges of the last row are this row's top edges
                        std::swap(hTop, hBot);
                        std::swap(touchedTop_, touchedBot_);
                        reset(*hBot, touchedBot_);
                    } else {
                        reset(*hTop, touchedTop_);
                        reset(*hBot, touchedBot_);
                    }
                    reset(v_, touchedV_);
                    row = r;
                }
                const std::size_t i0 = sq, i1 = i0 + 1, i3 = i0 + std::size_t(nx), i2 = i3 + 1;
                const int s[4] = {side[i0], side[i1], side[i2], side[i3]};
                const std::size_t idx[4] = {i0, i1, i2, i3};
                const glm::ivec2 cc[4] = {{c, r}, {c + 1, r}, {c + 1, r + 1}, {c, r + 1}};
                auto edgeVertex = [&](int e) {
                    int* slot = nullptr;
                    std::vector<int>* touched = nullptr;
                    int col = c;
                    switch (e) {
                        case 0: slot = &(*hTop)[std::size_t(c)], touched = &touchedTop_; break;
                        case 1: col = c + 1, slot = &v_[std::size_t(col)], touched = &touchedV_; break;
                        case 2: slot = &(*hBot)[std::size_t(c)], touched = &touchedBot_; break;
                        default: slot = &v_[std::size_t(c)], touched = &touchedV_; break;
                    }
                    if (*slot < 0) {
                        const int a = e, b = (e + 1) & 3;
                        *slot = makeVertex(idx[a], cc[a], idx[b], cc[b]);
                        touched->push_back(col);
                    }
                    return *slot;
                };
                auto link = [&](int eIn, int eOut) {
                    const int u = edgeVertex(eIn), w = edgeVertex(eOut);
                    verts[std::size_t(u)].next = w;
                    verts[std::size_t(w)].prev = u;
                };
                const int code = s[0] | (s[1] << 1) | (s[2] << 2) | (s[3] << 3);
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
    std::vector<std::vector<std::size_t>> active_;  // per thread: squares with both signs
    std::vector<int> hA_, hB_, v_;                  // edge -> vertex: top and bottom row, verticals
    std::vector<int> touchedTop_, touchedBot_, touchedV_;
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
    std::vector<std::uint8_t> gSide;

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

    const glm::dvec2 o(obs);
    // The state is the margin's sign: Invisible = 0, Visible = 1, the others (2, 3) no field.
    static_assert(std::uint8_t(CellState::Invisible) == 0 && std::uint8_t(CellState::Visible) == 1);
    const auto* side = reinterpret_cast<const std::uint8_t*>(st);
    auto margin = [&](std::size_t i) {
        const double m = double(Z[i]) + ht - double(shadow[i]);
        return st[i] == CellState::Visible ? std::max(m, 0.0) : std::min(m, -0.0);
    };
    auto height = [&](std::size_t i) { return double(Z[i]); };
    marcher.scan(nx, ny, side, T);
    // Exact: the margin from R3 (every crossing walked) on the corners of the squares the lines
    // cross, the only cells whose margin they read.
    if (vo.method == ViewshedMethod::Exact) {
        marcher.activeCorners(nx, boundary);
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
    marcher.build(nx, ny, o, side, margin, height);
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
        gSide.assign(N, 2);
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
                    const float g = float(a - b);
                    slopeDeriv[i] = g;
                    gSide[i] = g != g ? 2 : (g >= 0 ? 1 : 0);
                }
        });
        auto gValue = [&](std::size_t i) { return double(slopeDeriv[i]); };
        marcher.scan(nx, ny, gSide.data(), T);
        marcher.build(nx, ny, o, gSide.data(), gValue, height);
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
