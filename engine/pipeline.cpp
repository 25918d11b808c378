#include "engine/pipeline.h"

#include "engine/bending_rays.h"

#include "engine/error.h"
#include "engine/level_set.h"
#include "engine/timing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace vantage {

namespace {

using Clock = SteadyClock;

template <int D>
void copyField(const Field<D>& src, Field<D>& dst) {
    dst.grid = src.grid;
    dst.values.assign(src.values.begin(), src.values.end());  // reuses dst's capacity
}

template <int D>
void clearField(Field<D>& f) {
    f.grid = Grid<D>{};
    f.values.clear();
}

// The parts of the polylines where keep >= keepMin (sampled at their points): each line is cut
// where it leaves that region (a closed loop cut open stays open).
Polylines keepWhere(const Polylines& lines, const Field2& keep, float keepMin) {
    Polylines out;
    for (const auto& line : lines.lines) {
        std::vector<glm::dvec2> run;
        for (const glm::dvec2& p : line) {
            if (keep.sample(p) >= keepMin) {
                run.push_back(p);
                continue;
            }
            if (run.size() >= 2) out.lines.push_back(std::move(run));
            run.clear();
        }
        if (run.size() >= 2) out.lines.push_back(std::move(run));
    }
    return out;
}

ContourOptions contourOptions(const SweepOptions& sweep, const FrameRequest& r) {
    ContourOptions o;
    o.sweep = sweep;
    o.terminators = true;
    o.orthogonalizeCells = r.orthogonalizeCells;
    return o;
}

bool sameOptions(const ContourOptions& a, const ContourOptions& b) {
    return a.sweep.method == b.sweep.method && a.sweep.threads == b.sweep.threads && a.terminators == b.terminators &&
           a.orthogonalizeCells == b.orthogonalizeCells && a.visibleToleranceCells == b.visibleToleranceCells;
}

// §3.1 by the frame's ContourSolver (options set only when they change); its first sweep is the
// frame's psi. timings: solveMs that sweep, horizonsMs the rest of the solver's wall time (hbar,
// phi~, the sweep of phi~ beside the first, the extraction).
template <int D>
const ContoursOf<D>& solveContours(ContourSolver<D>& cs, const ContourOptions& co, const Field<D>& phi,
                                   const typename Grid<D>::Vec& observer, const MeshBuffers* surface,
                                   FrameTimings& timings) {
    if (!sameOptions(cs.options(), co)) cs.setOptions(co);
    const ContoursOf<D>& c = cs.solve(phi, observer, surface);
    const ContourTimings& ct = cs.timings();
    timings.solveMs = ct.solveMs;
    timings.horizonsMs = ct.totalMs() - ct.solveMs;
    return c;
}

// The tracker's options for a request: its own (FrameRequest::track) with the sweep, the
// pseudo-time and the threads of the request.
TrackOptions trackOptions(const SweepOptions& sweep, const FrameRequest& r) {
    TrackOptions o = r.track;
    o.contours.sweep = sweep;
    o.contours.orthogonalizeCells = r.orthogonalizeCells;
    o.advection.threads = r.threads;
    return o;
}

bool sameOptions(const TrackOptions& a, const TrackOptions& b) {
    return sameOptions(a.contours, b.contours) && a.advection.cfl == b.advection.cfl &&
           a.advection.maxSubsteps == b.advection.maxSubsteps && a.advection.threads == b.advection.threads &&
           a.bandCells == b.bandCells && a.tubeCells == b.tubeCells && a.flatRadiusCells == b.flatRadiusCells &&
           a.maxSpeedRatio == b.maxSpeedRatio && a.visibleOnly == b.visibleOnly && a.rDotNMin == b.rDotNMin &&
           a.driftToleranceCells == b.driftToleranceCells && a.driftCheckEvery == b.driftCheckEvery &&
           a.advectTerminators == b.advectTerminators && a.autoStatic == b.autoStatic;
}

// The visible contours' distance from the static ones' in cells (contourDistance over the
// horizons and the terminators; +inf when one side has curves the other lacks). Visible only:
// the tracker may track only those (TrackOptions::visibleOnly).
template <class C>
double driftCells(C a, C b, double h) {
    keepVisible(a);
    keepVisible(b);
    return std::max(contourDistance(a.horizons, b.horizons), contourDistance(a.terminators, b.terminators)) / h;
}

// A frame without advection: none of its results.
void clearAdvection(FrameResult& out) {
    out.advected = false;
    out.velocities2 = {};
    out.velocities3 = {};
    out.track = {};
    out.reseedCause.clear();
    out.reseedCount = 0;
    out.haveLastReseed = false;
    out.lastReseed = {};
    out.lastReseedCause.clear();
    out.haveStatic = false;
    out.staticContours2 = {};
    out.staticContours3 = {};
    out.staticDriftCells = -1.0;
}

}  // namespace

// ------------------------------------------------------------------------------ scene model

SceneModel buildSceneModel(const Scene& scene) {
    const auto t0 = Clock::now();
    SceneModel m;
    m.scene = scene;
    m.dimension = scene.dimension;
    if (scene.dimension == 2) {
        // §2: the occluders as the level set phi (< 0 inside), sampled on the node grid.
        m.phi2 = sampleLevelSet(scene.grid<2>(), scene.occluders<2>());
        m.occluderOutline = marchingSquares(m.phi2, 0.0f);
    } else if (scene.dimension == 3) {
        m.phi3 = sampleLevelSet(scene.grid<3>(), scene.occluders<3>());
        m.occluderMesh = marchingCubes(m.phi3, 0.0f);  // normals toward phi > 0 (free space)
        m.displayStride = displayStrideFor(m.phi3.grid);
        if (m.displayStride > 1) {
            Field3 coarse;
            subsampleField(m.phi3, m.displayStride, coarse);
            m.coarseOccluderMesh = marchingCubes(coarse, 0.0f);
        }
    } else {
        throw InputError(scene.source + ": dimension: expected 2 or 3, got " +
                         std::to_string(scene.dimension));
    }
    m.buildMs = msSince(t0);
    return m;
}

MeshBuffers shadowBoundaryMesh(const Field3& psi, const Field3& phi) {
    const float keepMin = kShadowPhiMinCells * float(phi.grid.minSpacing());
    MeshBuffers out = marchingCubesMasked(psi, phi, keepMin);
    clipMesh(out, phi, keepMin);
    return out;
}

// ------------------------------------------------------------------------------ display subgrid

int displayStrideFor(const Grid3& g) {
    for (int s = 1;; ++s) {
        std::size_t n = 1;
        for (int a = 0; a < 3; ++a) n *= std::size_t((g.n[a] - 1) / s + 1);
        if (n <= kDisplayMeshMaxNodes || s >= std::max({g.n[0], g.n[1], g.n[2]})) return s;
    }
}

void subsampleField(const Field3& src, int s, Field3& dst) {
    const Grid3& g = src.grid;
    Grid3 c;
    c.origin = g.origin;
    c.spacing = g.spacing * double(s);
    for (int a = 0; a < 3; ++a) c.n[a] = (g.n[a] - 1) / s + 1;
    dst.grid = c;
    dst.values.resize(c.count());
    for (int k = 0; k < c.n[2]; ++k)
        for (int j = 0; j < c.n[1]; ++j) {
            const float* row = &src.values[g.index(0, j * s, k * s)];
            float* out = &dst.values[c.index(0, j, k)];
            for (int i = 0; i < c.n[0]; ++i) out[i] = row[std::size_t(i) * std::size_t(s)];
        }
}

// ------------------------------------------------------------------------------ frame pipeline

struct FramePipeline::Impl {
    VisibilitySolver<2> solver2;  // buffers reused between frames
    VisibilitySolver<3> solver3;
    BendingRaySolver<2> bend2;    // scenes with bent rays (its curves cached between frames)
    BendingRaySolver<3> bend3;
    template <int D>
    BendingRaySolver<D>& bent(const RayField& field) {
        BendingRaySolver<D>& b = [this]() -> BendingRaySolver<D>& {
            if constexpr (D == 2) return bend2;
            else return bend3;
        }();
        if (!(b.field() == field)) b.setField(field);
        return b;
    }
    MultiObserverSolver<2> multi2;  // FrameRequest::otherObservers
    MultiObserverSolver<3> multi3;
    std::vector<glm::dvec2> observers2;
    std::vector<glm::dvec3> observers3;
    ContourSolver<2> contours2;   // §3.1: hbar, phi~, psi~, the horizons and terminators
    ContourSolver<3> contours3;
    MarchingCubes mesher;         // edge -> vertex scratch reused between frames
    // The display subgrid: phi subsampled once per (phi, stride), psi every frame.
    int coarseStride = 0;
    const float* coarseOf = nullptr;
    Field3 phiCoarse, psiCoarse;

    // phi on every `stride`-th node, subsampled again only when phi or the stride changed.
    const Field3& coarsePhi(const Field3& phi, int stride) {
        if (coarseStride != stride || coarseOf != phi.values.data() || phiCoarse.grid.origin != phi.grid.origin ||
            phiCoarse.grid.spacing != phi.grid.spacing * double(stride)) {
            subsampleField(phi, stride, phiCoarse);
            coarseStride = stride;
            coarseOf = phi.values.data();
        }
        return phiCoarse;
    }

    // Meshes {psi = 0} in free space on every `stride`-th node (see kShadowPhiMinCells).
    void meshShadowBoundary(const Field3& psi, const Field3& phi, int stride, MeshBuffers& out) {
        const Field3* f = &psi;
        const Field3* keep = &phi;
        if (stride > 1) {
            keep = &coarsePhi(phi, stride);
            subsampleField(psi, stride, psiCoarse);
            f = &psiCoarse;
        }
        const float keepMin = kShadowPhiMinCells * float(f->grid.minSpacing());
        mesher.run(*f, 0.0f, out, keep, keepMin);
        clipMesh(out, *keep, keepMin);  // a smooth edge at phi = 1 h, not the cells' staircase
    }

    // {psi~ = 0} (shadowSurfaceTilde) on every `stride`-th node.
    Field3 psiTildeCoarse, phiTildeCoarse;
    MeshBuffers meshShadowTilde(const Field3& psiTilde, const Field3& phiTilde, const Field3& phi, int stride) {
        if (stride <= 1) return shadowSurfaceTilde(psiTilde, phiTilde, phi);
        const Field3& phiC = coarsePhi(phi, stride);
        subsampleField(psiTilde, stride, psiTildeCoarse);
        subsampleField(phiTilde, stride, phiTildeCoarse);
        return shadowSurfaceTilde(psiTildeCoarse, phiTildeCoarse, phiC);
    }

    // ---- advection (FrameRequest::advect) ----
    ContourTracker<2> tracker2;
    ContourTracker<3> tracker3;
    // The tracker's state is this frame's predecessor only while `tracking`: the previous frame
    // was advected, of this dimension, on this phi (its address and grid).
    bool tracking = false;
    int trackDimension = 0;
    const float* trackPhi = nullptr;
    glm::dvec3 trackOrigin{0.0}, trackSpacing{0.0};
    glm::ivec3 trackNodes{0};
    std::vector<int> jumpFrames;  // the tracker's frames re-seeded for a jump (cause Request)
    Field2 phiTilde2;             // max(phi, -hbar) of the advected hbar ({psi~ = 0}'s mask)
    Field3 phiTilde3;

    template <int D>
    ContourTracker<D>& tracker() {
        if constexpr (D == 2) return tracker2;
        else return tracker3;
    }
    template <int D>
    ContourSolver<D>& contourSolver() {
        if constexpr (D == 2) return contours2;
        else return contours3;
    }
    template <int D>
    bool samePhi(const Field<D>& phi) const {
        for (int a = 0; a < D; ++a)
            if (trackOrigin[a] != phi.grid.origin[a] || trackSpacing[a] != phi.grid.spacing[a] ||
                trackNodes[a] != phi.grid.n[a])
                return false;
        return trackDimension == D && trackPhi == phi.values.data();
    }
    template <int D>
    void rememberPhi(const Field<D>& phi) {
        trackDimension = D;
        trackPhi = phi.values.data();
        for (int a = 0; a < D; ++a) {
            trackOrigin[a] = phi.grid.origin[a];
            trackSpacing[a] = phi.grid.spacing[a];
            trackNodes[a] = phi.grid.n[a];
        }
    }

    // §3.2-3.6: the frame's contours by the tracker, started or advanced (see pipeline.h), and
    // everything FrameResult reports of it but {psi~ = 0}. Throws InputError for a bad observer
    // before anything changes (checkObserver).
    template <int D>
    void advect(const Field<D>& phi, const typename Grid<D>::Vec& observer, const MeshBuffers* surface,
                const FrameRequest& request, const SweepOptions& sweep, FrameResult& out, FrameTimings& timings);
};

template <int D>
void FramePipeline::Impl::advect(const Field<D>& phi, const typename Grid<D>::Vec& observer, const MeshBuffers* surface,
                                 const FrameRequest& request, const SweepOptions& sweep, FrameResult& out,
                                 FrameTimings& timings) {
    checkObserver<D>(phi, observer);  // before the tracker is touched (a jump's re-seed request)
    ContourTracker<D>& tr = tracker<D>();
    const TrackOptions to = trackOptions(sweep, request);
    const double h = phi.grid.minSpacing();
    const bool restart = !tracking || !samePhi(phi) || !sameOptions(tr.options(), to) || !(request.time > tr.time());
    bool jumped = false;
    const auto t0 = Clock::now();
    if (restart) {
        tracking = false;
        jumpFrames.clear();
        if (!sameOptions(tr.options(), to)) tr.setOptions(to);
        tr.start(phi, observer, request.time, surface);
        rememberPhi(phi);
        tracking = true;
    } else {
        jumped = request.jumpCells > 0.0 && glm::length(observer - tr.observer()) > request.jumpCells * h;
        if (jumped) {
            tr.requestReseed(ReseedCause::Request);
            jumpFrames.push_back(tr.frame() + 1);
        } else if (request.reseedEmergence) {
            tr.requestReseed(ReseedCause::Emergence);
        }
        tr.advance(observer, request.time);
    }
    const double trackerMs = msSince(t0);

    TrackStats st = tr.stats();
    if (restart) {  // the start's own record
        st.frame = tr.frame();
        st.t = request.time;
        st.reseeded = true;
        st.cause = ReseedCause::Start;
    }
    timings.solveMs = st.psiMs;
    timings.advectMs = restart ? 0.0 : st.advectMs + st.generatorMs;
    timings.horizonsMs = std::max(0.0, trackerMs - timings.solveMs - timings.advectMs);

    auto causeName = [this](const Reseed& r) {
        if (r.cause == ReseedCause::Request &&
            std::find(jumpFrames.begin(), jumpFrames.end(), r.frame) != jumpFrames.end())
            return std::string("jump");
        return std::string(reseedCauseName(r.cause));
    };
    out.advected = true;
    out.track = st;
    out.reseedCause = st.reseeded ? causeName(Reseed{st.frame, st.t, st.cause, 0.0}) : std::string();
    const std::vector<Reseed>& rs = tr.reseeds();
    out.reseedCount = rs.empty() ? 0 : int(rs.size()) - 1;
    out.haveLastReseed = rs.size() >= 2;
    out.lastReseed = out.haveLastReseed ? rs.back() : Reseed{};
    out.lastReseedCause = out.haveLastReseed ? causeName(rs.back()) : std::string();

    const ContoursOf<D>& c = tr.contours();
    out.haveStatic = false;
    out.staticDriftCells = -1.0;
    out.staticContours2 = {};
    out.staticContours3 = {};
    if constexpr (D == 2) {
        out.contours2 = c;
        out.velocities2 = tr.velocities();
        out.velocities3 = {};
    } else {
        out.contours3 = c;
        out.velocities3 = tr.velocities();
        out.velocities2 = {};
    }
    if (request.staticOverlay) {
        // The static answer at the same observer, for comparison: ContourSolver::solve as the
        // frames without advection compute it.
        ContourSolver<D>& cs = contourSolver<D>();
        if (!sameOptions(cs.options(), to.contours)) cs.setOptions(to.contours);
        const auto ts = Clock::now();
        const ContoursOf<D>& sc = cs.solve(phi, observer, surface);
        timings.staticMs = msSince(ts);
        out.haveStatic = true;
        out.staticDriftCells = driftCells(c, sc, h);
        if constexpr (D == 2) out.staticContours2 = sc;
        else out.staticContours3 = sc;
    }
}

FramePipeline::FramePipeline() : impl_(std::make_unique<Impl>()) {}
FramePipeline::~FramePipeline() = default;
FramePipeline::FramePipeline(FramePipeline&&) noexcept = default;
FramePipeline& FramePipeline::operator=(FramePipeline&&) noexcept = default;

FrameResult FramePipeline::run(const SceneModel& model, const glm::dvec3& observer,
                               const FrameRequest& request) {
    FrameResult out;
    run(model, observer, request, out);
    return out;
}

void FramePipeline::run(const SceneModel& model, const glm::dvec3& observer,
                        const FrameRequest& request, FrameResult& out) {
    // Validate everything that can throw before `out` is touched.
    if (model.dimension != 2 && model.dimension != 3)
        throw InputError("frame: scene dimension must be 2 or 3, got " + std::to_string(model.dimension));
    if (request.method == VisibilityMethod::Exact)
        throw InputError("frame: method exact needs the continuous level set; use sweep or pde");
    if (request.shadowStride < 0)
        throw InputError("frame: shadow stride must be >= 0 (0: the display stride), got " +
                         std::to_string(request.shadowStride));
    const SweepOptions options{request.method, request.threads};
    // Bent rays (scene key "rays", §2.2 eq. 2.8 with a general r(x)): psi by the bending-ray sweep
    // (engine/bending_rays.h) whatever the method; the contours and their dynamics (§3) are those
    // of straight rays, so they are off.
    const bool bent = !model.scene.rays.straight();
    const bool contours = request.contours && !bent;
    if (contours) checkOptions(contourOptions(options, request));
    const bool advect = contours && request.advect;
    if (bent && !request.otherObservers.empty())
        throw InputError("observers", "observers",
                         "several observers follow straight rays; the scene bends them (rays: " +
                             std::string(rayFieldTypeName(model.scene.rays.type)) + ")");
    if (advect) {
        checkOptions(trackOptions(options, request));
        if (!std::isfinite(request.time)) throw InputError("frame: time must be finite", "time");
        if (!std::isfinite(request.jumpCells))
            throw InputError("frame: jumpCells must be finite (<= 0: never)", "jumpCells");
    }
    // The other observers, checked like the frame's own (which the solve checks) before any work.
    for (std::size_t k = 0; k < request.otherObservers.size(); ++k) {
        const std::string which =
            "observer " + std::to_string(k + 2) + " of " + std::to_string(request.otherObservers.size() + 1);
        try {
            if (model.dimension == 2) checkObserver<2>(model.phi2, glm::dvec2(request.otherObservers[k]));
            else checkObserver<3>(model.phi3, request.otherObservers[k]);
        } catch (const InputError& e) {
            throw InputError("observers", which, e.what());
        }
    }
    FrameTimings timings;
    out.haveContours = contours;

    if (model.dimension == 2) {
        VisibilitySolver<2>& solver = impl_->solver2;
        if (solver.options().method != options.method || solver.options().threads != options.threads)
            solver.setOptions(options);
        // 1. §2.1-2.2: psi(x) = min of phi on the segment [x_o, x] (eq. 2.2), by Algorithm 2.1
        //    (§2.1: psi = min(psi(x'), phi), eq. 2.3) or Algorithm 2.4 (§2.2: upwind grad psi . r = 0,
        //    eq. 2.4-2.5). Throws InputError for an observer outside the grid or inside an occluder.
        //    With contours, ContourSolver makes that sweep itself (its psi()), then hbar (eq.
        //    3.1), phi~ = max(phi, -hbar) and its sweep psi~, and the points (§3.1).
        auto t0 = Clock::now();
        const Field2* psiOut = nullptr;
        if (advect) {
            // §3.2-3.6: the tracker's psi is the frame's (its one sweep of phi); the contours,
            // their velocities and {psi~ = 0} from its advected hbar and psi~.
            impl_->advect<2>(model.phi2, glm::dvec2(observer), nullptr, request, options, out, timings);
            const ContourTracker<2>& tr = impl_->tracker2;
            psiOut = &tr.psi();
            if (request.shadowTilde && !tr.psiTilde().values.empty()) {
                t0 = Clock::now();
                impl_->phiTilde2 = carvedLevelSet(model.phi2, tr.hbar());
                const float keepMin = kShadowPhiMinCells * float(model.phi2.grid.minSpacing());
                out.shadowTildeLines = keepWhere(marchingSquares(tr.psiTilde(), 0.0f), impl_->phiTilde2, keepMin);
                timings.horizonsMs += msSince(t0);
            } else {
                out.shadowTildeLines.lines.clear();
            }
        } else if (contours) {
            ContourSolver<2>& cs = impl_->contours2;
            out.contours2 = solveContours(cs, contourOptions(options, request), model.phi2, glm::dvec2(observer),
                                          nullptr, timings);
            psiOut = &cs.psi();
            if (request.shadowTilde) {
                t0 = Clock::now();
                const float keepMin = kShadowPhiMinCells * float(model.phi2.grid.minSpacing());
                out.shadowTildeLines = keepWhere(marchingSquares(cs.psiTilde(), 0.0f), cs.phiTilde(), keepMin);
                timings.horizonsMs += msSince(t0);
            } else {
                out.shadowTildeLines.lines.clear();
            }
        } else {
            psiOut = bent ? &impl_->bent<2>(model.scene.rays).solve(model.phi2, glm::dvec2(observer))
                          : &solver.solve(model.phi2, glm::dvec2(observer));
            timings.solveMs = msSince(t0);
            out.contours2 = {};
            out.shadowTildeLines.lines.clear();
        }
        const Field2& psi = *psiOut;

        // 2. Extraction: the visibility boundary {psi = 0} (occluder outlines on the lit side
        //    plus the shadow boundaries behind them).
        t0 = Clock::now();
        out.visibleContours = marchingSquares(psi, 0.0f);
        timings.contoursMs = msSince(t0);

        copyField(psi, out.psi2);
        clearField(out.psi3);
        // 4. Several observers: the frame's psi counted, one sweep per other observer.
        clearField(out.seenCount3);
        if (!request.otherObservers.empty()) {
            t0 = Clock::now();
            impl_->observers2.assign(1, glm::dvec2(observer));
            for (const auto& o : request.otherObservers) impl_->observers2.push_back(glm::dvec2(o));
            if (impl_->multi2.options().method != options.method || impl_->multi2.options().threads != options.threads)
                impl_->multi2.setOptions(options);
            copyField(impl_->multi2.solve(model.phi2, impl_->observers2, &psi), out.seenCount2);
            out.multi = impl_->multi2.stats();
            timings.observersMs = msSince(t0);
        } else {
            clearField(out.seenCount2);
        }
        out.shadowBoundary.clear();
        out.contours3 = {};
        out.shadowTilde.clear();
        out.hiddenFraction = hiddenFraction(psi);
        out.observer = glm::dvec3(observer.x, observer.y, 0.0);
    } else {
        VisibilitySolver<3>& solver = impl_->solver3;
        if (solver.options().method != options.method || solver.options().threads != options.threads)
            solver.setOptions(options);
        // 1. §2.1-2.2 in 3D: eq. 2.2 by Algorithm 2.1 (bilinear interpolation on the upwind face,
        //    App. A.1) or Algorithm 2.4. Throws InputError for a bad observer.
        //    With contours, by ContourSolver (its first sweep), as in 2D; the surface {phi = 0}
        //    the curves are traced on is the model's occluder mesh (meshed once per scene).
        auto t0 = Clock::now();
        const Field3* psiOut = nullptr;
        if (advect) {
            // As in 2D; the curves on the model's occluder mesh.
            impl_->advect<3>(model.phi3, observer, &model.occluderMesh, request, options, out, timings);
            const ContourTracker<3>& tr = impl_->tracker3;
            psiOut = &tr.psi();
            if (request.shadowTilde && !tr.psiTilde().values.empty()) {
                t0 = Clock::now();
                impl_->phiTilde3 = carvedLevelSet(model.phi3, tr.hbar());
                const int stride = request.shadowStride > 0 ? request.shadowStride : model.displayStride;
                out.shadowTilde = impl_->meshShadowTilde(tr.psiTilde(), impl_->phiTilde3, model.phi3, std::max(stride, 1));
                timings.horizonsMs += msSince(t0);
            } else {
                out.shadowTilde.clear();
            }
        } else if (contours) {
            ContourSolver<3>& cs = impl_->contours3;
            out.contours3 = solveContours(cs, contourOptions(options, request), model.phi3, observer,
                                          &model.occluderMesh, timings);
            psiOut = &cs.psi();
            if (request.shadowTilde) {
                t0 = Clock::now();
                const int stride = request.shadowStride > 0 ? request.shadowStride : model.displayStride;
                out.shadowTilde = impl_->meshShadowTilde(cs.psiTilde(), cs.phiTilde(), model.phi3, std::max(stride, 1));
                timings.horizonsMs += msSince(t0);
            } else {
                out.shadowTilde.clear();
            }
        } else {
            psiOut = bent ? &impl_->bent<3>(model.scene.rays).solve(model.phi3, observer) : &solver.solve(model.phi3, observer);
            timings.solveMs = msSince(t0);
            out.contours3 = {};
            out.shadowTilde.clear();
        }
        const Field3& psi = *psiOut;

        // 2. Extraction. The shadow boundary: {psi = 0} where phi > 0, i.e. the boundary of
        //    the shadow volume {psi < 0, phi > 0} in free space (the lit occluder surface, where
        //    psi = phi = 0, is masked out: see kShadowPhiMinCells), on the display subgrid.
        t0 = Clock::now();
        if (request.shadowBoundary) {
            const int stride = request.shadowStride > 0 ? request.shadowStride : model.displayStride;
            impl_->meshShadowBoundary(psi, model.phi3, std::max(stride, 1), out.shadowBoundary);
        } else {
            out.shadowBoundary.clear();
        }
        timings.meshingMs = msSince(t0);

        copyField(psi, out.psi3);
        clearField(out.psi2);
        // 4. Several observers, as in 2D.
        clearField(out.seenCount2);
        if (!request.otherObservers.empty()) {
            t0 = Clock::now();
            impl_->observers3.assign(1, observer);
            impl_->observers3.insert(impl_->observers3.end(), request.otherObservers.begin(),
                                     request.otherObservers.end());
            if (impl_->multi3.options().method != options.method || impl_->multi3.options().threads != options.threads)
                impl_->multi3.setOptions(options);
            copyField(impl_->multi3.solve(model.phi3, impl_->observers3, &psi), out.seenCount3);
            out.multi = impl_->multi3.stats();
            timings.observersMs = msSince(t0);
        } else {
            clearField(out.seenCount3);
        }
        out.visibleContours.lines.clear();
        out.contours2 = {};
        out.shadowTildeLines.lines.clear();
        out.hiddenFraction = hiddenFraction(psi);
        out.observer = observer;
    }
    if (!advect) {
        impl_->tracking = false;  // the next advected frame starts the tracker again
        clearAdvection(out);
    }
    out.observers = 1 + int(request.otherObservers.size());
    if (request.otherObservers.empty()) out.multi = {};
    out.dimension = model.dimension;
    out.timings = timings;
}

}  // namespace vantage
