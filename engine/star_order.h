// The star-shaped updating order of App. A.2, shared by the sweeps that propagate a quantity along
// the rays from the observer (psi: engine/visibility.cpp; the generator field P of §3.5:
// engine/tracking.cpp). See the top of engine/visibility.cpp for why it is an upwind order:
// regions with the same number of far axes are independent, a region needs only regions with
// fewer far axes, and inside a region far axes run outward with the near axes innermost.
#pragma once

#include <algorithm>
#include <vector>

namespace vantage::star {

// One axis of the star-shaped ordering: the near pair (c, c+1) and the outward far ranges.
struct AxisSplit {
    int c = 0;  // observer in [c, c+1]
    int n = 0;
    // Far nodes on side s (+1 / -1): first index and count, walking outward with step s.
    int farFirst(int s) const { return s > 0 ? c + 2 : c - 1; }
    int farCount(int s) const { return s > 0 ? std::max(0, n - (c + 2)) : std::max(0, c); }
};

// A region: per axis, 0 = near pair, +1 / -1 = far side.
template <int D>
struct Region {
    int side[D];
    int farAxes() const {
        int f = 0;
        for (int a = 0; a < D; ++a) f += side[a] != 0;
        return f;
    }
};

template <int D>
std::vector<Region<D>> allRegions() {
    std::vector<Region<D>> out;
    int total = 1;
    for (int a = 0; a < D; ++a) total *= 3;
    for (int code = 0; code < total; ++code) {
        Region<D> r;
        int c = code;
        for (int a = 0; a < D; ++a) {
            r.side[a] = (c % 3) - 1;
            c /= 3;
        }
        out.push_back(r);
    }
    return out;
}

// Calls fn(const int* c) for every node of region r inside the box lo..hi (node indices,
// inclusive) in an upwind order: far axes outward, near axes over {c, c+1} innermost (a node may
// read the other near node one far level back, so both near values of a far level are done before
// the next level), x fastest among the far axes. A node of the box may read upwind nodes outside
// it (the caller gives those a value meaning "none"). forEachInRegion: the whole grid.
template <int D, class F>
void forEachInRegionBox(const AxisSplit* ax, const Region<D>& r, const int* lo, const int* hi, F&& fn) {
    int nearLo[D], nearHi[D];
    for (int a = 0; a < D; ++a) {
        nearLo[a] = std::max(ax[a].c, lo[a]);
        nearHi[a] = std::min(ax[a].c + 1, hi[a]);
    }
    // Each axis' range cut to the box, walked outward as above.
    int first[D], count[D], step[D];
    for (int a = 0; a < D; ++a) {
        if (r.side[a] == 0) {
            if (nearLo[a] > nearHi[a]) return;
            first[a] = nearLo[a];
            count[a] = nearHi[a] - nearLo[a] + 1;
            step[a] = 1;
        } else if (r.side[a] > 0) {
            const int f0 = std::max(ax[a].farFirst(1), lo[a]), f1 = std::min(ax[a].n - 1, hi[a]);
            first[a] = f0;
            count[a] = std::max(0, f1 - f0 + 1);
            step[a] = 1;
        } else {
            const int f0 = std::min(ax[a].farFirst(-1), hi[a]), f1 = std::max(0, lo[a]);
            first[a] = f0;
            count[a] = std::max(0, f0 - f1 + 1);
            step[a] = -1;
        }
        if (count[a] == 0) return;
    }
    int order[D], no = 0;
    for (int a = 0; a < D; ++a)
        if (r.side[a] == 0) order[no++] = a;
    for (int a = 0; a < D; ++a)
        if (r.side[a] != 0) order[no++] = a;
    int t[D] = {};
    int c[D];
    while (true) {
        for (int a = 0; a < D; ++a) c[a] = first[a] + step[a] * t[a];
        fn(static_cast<const int*>(c));
        int q = 0;
        while (q < D && ++t[order[q]] == count[order[q]]) t[order[q++]] = 0;
        if (q == D) break;
    }
}

template <int D, class F>
void forEachInRegion(const AxisSplit* ax, const Region<D>& r, F&& fn) {
    int lo[D], hi[D];
    for (int a = 0; a < D; ++a) {
        lo[a] = 0;
        hi[a] = ax[a].n - 1;
    }
    forEachInRegionBox<D>(ax, r, lo, hi, fn);
}

}  // namespace vantage::star
