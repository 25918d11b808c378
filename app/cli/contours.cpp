#include "app/cli/contours.h"

#include "app/cli/contour_json.h"
#include "app/cli/gui_options.h"  // isScenePath: the one rule for scene vs raster
#include "engine/contours.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/raster_io.h"
#include "engine/level_set.h"
#include "engine/meshing.h"
#include "engine/parallel.h"
#include "engine/pipeline.h"  // shadowBoundaryMesh
#include "engine/terrain_contours.h"

#include <CLI/CLI.hpp>
#include <OpenMesh/Core/System/omstream.hh>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <ostream>
#include <vector>

namespace vantage::cli {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

bool samePath(const std::string& a, const std::string& b) {
    return fs::path(a).lexically_normal() == fs::path(b).lexically_normal();
}

// Removes files already written by this run when a later write fails (each write is atomic on
// its own; this keeps the set of outputs all-or-nothing).
struct WrittenFiles {
    std::vector<std::string> paths;
    bool keep = false;
    ~WrittenFiles() {
        if (keep) return;
        std::error_code ec;
        for (const std::string& p : paths) fs::remove(p, ec);
    }
};

// ---- scenes --------------------------------------------------------------------------------

// The four lists and their "closed" flags, from the engine's contours.
struct PolylineLists {
    Json visibleHorizons = Json::array(), visibleTerminators = Json::array(), horizons = Json::array(),
         terminators = Json::array();
    Json closed = Json::object();
};

PolylineLists listsOf(const Contours2& c, int decimals) {
    PolylineLists l;
    Json cvh = Json::array(), cvt = Json::array(), ch = Json::array(), ct = Json::array();
    auto add = [&](const std::vector<ContourPoint2>& pts, Json& all, Json& visible, Json& closedAll,
                   Json& closedVisible) {
        for (const ContourPoint2& p : pts) {
            Json line = Json::array({pointJson<2>(p.point, decimals)});
            all.push_back(line);
            closedAll.push_back(false);
            if (p.visible) {
                visible.push_back(std::move(line));
                closedVisible.push_back(false);
            }
        }
    };
    add(c.horizons, l.horizons, l.visibleHorizons, ch, cvh);
    add(c.terminators, l.terminators, l.visibleTerminators, ct, cvt);
    l.closed = Json{{"visible_horizons", cvh}, {"visible_terminators", cvt}, {"horizons", ch}, {"terminators", ct}};
    return l;
}

PolylineLists listsOf(const Contours3& c, int decimals) {
    PolylineLists l;
    Json cvh = Json::array(), cvt = Json::array(), ch = Json::array(), ct = Json::array();
    auto add = [&](const std::vector<ContourCurve3>& curves, Json& all, Json& visible, Json& closedAll,
                   Json& closedVisible) {
        for (const ContourCurve3& curve : curves) {
            Json line = Json::array();
            for (const glm::dvec3& p : curve.points) line.push_back(pointJson<3>(p, decimals));
            all.push_back(line);
            closedAll.push_back(curve.closed);
            if (curve.visible) {
                visible.push_back(std::move(line));
                closedVisible.push_back(curve.closed);
            }
        }
    };
    add(c.horizons, l.horizons, l.visibleHorizons, ch, cvh);
    add(c.terminators, l.terminators, l.visibleTerminators, ct, cvt);
    l.closed = Json{{"visible_horizons", cvh}, {"visible_terminators", cvt}, {"horizons", ch}, {"terminators", ct}};
    return l;
}

template <int D>
int sceneContoursD(const ContoursCommandOptions& opts, const LoadedScene& ls, const ContourOptions& co,
                   SteadyClock::time_point start, std::ostream& out) {
    const Scene& scene = ls.scene;
    const Grid<D> grid = scene.grid<D>();
    const typename Grid<D>::Vec observer = scene.observerVec<D>();
    auto t0 = SteadyClock::now();
    const Field<D> phi = sampleLevelSet<D>(grid, scene.occluders<D>());
    const double phiMs = msSince(t0);
    checkObserverFrom<D>(phi, observer, ls.observerOrigin);

    ContourSolver<D> solver(co);
    const ContoursOf<D>& contours = solver.solve(phi, observer);
    const ContourTimings& tm = solver.timings();

    // Meshes (3D, --mesh-out): built before anything is written.
    MeshBuffers tildeMesh, psiMesh;
    double meshMs = 0.0;
    if constexpr (D == 3) {
        if (!opts.meshOut.empty()) {
            auto t1 = SteadyClock::now();
            tildeMesh = shadowSurfaceTilde(solver.psiTilde(), solver.phiTilde(), phi);
            psiMesh = shadowBoundaryMesh(solver.psi(), phi);
            meshMs = msSince(t1);
        }
    }

    const int decimals = decimalsForSpacing(grid.minSpacing());
    PolylineLists lists = listsOf(contours, decimals);
    Json j;
    j["command"] = "contours";
    j["scene"] = scene.source;
    j["dimension"] = D;
    j["method"] = std::string(methodName(co.sweep.method));
    j["observer"] = pointJson<D>(observer, -1);
    j["resolution"] = Json::array();
    for (int a = 0; a < D; ++a) j["resolution"].push_back(grid.n[a]);
    j["h"] = pointJson<D>(grid.spacing, -1);
    j["decimals"] = decimals;
    j["orthogonalize_cells"] = co.orthogonalizeCells;
    j["visible_tolerance_cells"] = co.visibleToleranceCells;
    j["counts"] = {{"visible_horizons", lists.visibleHorizons.size()},
                   {"visible_terminators", lists.visibleTerminators.size()},
                   {"horizons", lists.horizons.size()},
                   {"terminators", lists.terminators.size()}};
    j["visible_horizons"] = std::move(lists.visibleHorizons);
    j["visible_terminators"] = std::move(lists.visibleTerminators);
    j["horizons"] = std::move(lists.horizons);
    j["terminators"] = std::move(lists.terminators);
    j["closed"] = std::move(lists.closed);
    j["timings_ms"] = {{"phi", phiMs},
                       {"hbar", tm.hbarMs},
                       {"solve", tm.solveMs},
                       {"solve_tilde", tm.solveTildeMs},
                       {"orthogonalize", tm.orthogonalizeMs},
                       {"extract", tm.extractMs},
                       {"contours_total", tm.totalMs()},
                       {"mesh", meshMs},
                       {"total", msSince(start)}};
    if (opts.meshOut.empty()) {
        j["mesh_out"] = nullptr;
    } else {
        j["mesh_out"] = {{"psi_tilde", {{"path", opts.meshOut},
                                        {"vertices", tildeMesh.vertexCount()},
                                        {"triangles", tildeMesh.triangleCount()}}},
                         {"psi", {{"path", psiMeshPath(opts.meshOut)},
                                  {"vertices", psiMesh.vertexCount()},
                                  {"triangles", psiMesh.triangleCount()}}}};
    }

    WrittenFiles written;
    if (!opts.meshOut.empty()) {
        // OpenMesh's OBJ writer logs "[OBJWriter] : write file" to its omlog stream (stderr); the
        // command's stderr is for errors and warnings only.
        omlog().disable();
        writeMesh(tildeMesh, opts.meshOut);
        written.paths.push_back(opts.meshOut);
        writeMesh(psiMesh, psiMeshPath(opts.meshOut));
        written.paths.push_back(psiMeshPath(opts.meshOut));
    }
    writeFileAtomic(opts.out, j.dump() + "\n");
    written.keep = true;

    std::string text;
    text += format("scene        %s (%dD), %s, grid h = %.6g\n", scene.source.c_str(), D,
                   std::string(methodName(co.sweep.method)).c_str(), grid.minSpacing());
    glm::dvec3 obs(0.0);
    for (int a = 0; a < D; ++a) obs[a] = observer[a];
    text += format("observer     %s\n", formatPoint(obs, D, decimals).c_str());
    text += format("horizons     %zu (%zu visible)\n", j["counts"]["horizons"].get<std::size_t>(),
                   j["counts"]["visible_horizons"].get<std::size_t>());
    text += format("terminators  %zu (%zu visible)\n", j["counts"]["terminators"].get<std::size_t>(),
                   j["counts"]["visible_terminators"].get<std::size_t>());
    text += format("time         contours %.3f ms (phi %.3f ms); total %.3f ms with writing\n", tm.totalMs(), phiMs, msSince(start));
    text += "wrote        " + opts.out + "\n";
    if (!opts.meshOut.empty())
        text += format("mesh         %s ({psi~ = 0}: %zu triangles), %s ({psi = 0}: %zu triangles)\n",
                       opts.meshOut.c_str(), tildeMesh.triangleCount(), psiMeshPath(opts.meshOut).c_str(),
                       psiMesh.triangleCount());
    out << text;
    out.flush();
    return kExitOk;
}

int runSceneContours(const ContoursCommandOptions& opts, SteadyClock::time_point start, std::ostream& out,
                     std::ostream& err) {
    // Options of the raster mode.
    const std::pair<const char*, bool> demOnly[] = {
        {"--observer-cell", !opts.observerCell.empty()},
        {"--observer-height", !opts.observerHeight.empty()},
        {"--target-height", !opts.targetHeight.empty()},
        {"--max-distance", !opts.maxDistance.empty()},
        {"--curvature-coefficient", !opts.curvatureCoefficient.empty()},
        {"--sweep-lines", !opts.sweepLines.empty()},
        {"--png-cell-size", !opts.pngCellSize.empty()},
        {"--png-vertical-scale", !opts.pngVerticalScale.empty()},
        {"--hidden-horizons", opts.hiddenHorizons},
        {"--min-length", !opts.minLength.empty()}};
    for (const auto& [option, given] : demOnly)
        if (given) throw InputError(std::string(option) + ": only for rasters (the input is a scene file)", option);

    ContourOptions co;
    co.sweep.method = parseMethod(opts.scene.method);
    if (co.sweep.method == VisibilityMethod::Exact)
        throw InputError("--method: exact does not apply to contours (they are found on the sampled phi); use sweep "
                         "(Algorithm 2.1) or pde (Algorithm 2.4)",
                         "--method");
    co.sweep.threads = opts.threads;
    if (!opts.orthogonalize.empty()) co.orthogonalizeCells = parseNumberOption("--orthogonalize", opts.orthogonalize);
    if (!opts.visibleTolerance.empty())
        co.visibleToleranceCells = parseNumberOption("--visible-tolerance", opts.visibleTolerance);
    try {
        checkOptions(co);
    } catch (const InputError& e) {
        rethrowWithOptionName(e, {{"orthogonalizeCells", "--orthogonalize"},
                                  {"visibleToleranceCells", "--visible-tolerance"},
                                  {"threads", "--threads"}});
    }

    // Output paths, before the scene is read.
    if (lowerExtension(opts.out) != ".json")
        throw InputError("--out: " + opts.out + ": expected a .json file for a scene's contours", "--out");
    checkOutput("--out", opts.out);
    if (!opts.meshOut.empty()) {
        const std::string ext = lowerExtension(opts.meshOut);
        if (ext != ".obj" && ext != ".ply")
            throw InputError("--mesh-out: " + opts.meshOut + ": expected a .obj or .ply file", "--mesh-out");
        checkOutput("--mesh-out", opts.meshOut);
        for (const std::string& m : {opts.meshOut, psiMeshPath(opts.meshOut)})
            if (samePath(m, opts.out))
                throw InputError("--mesh-out: " + m + " would overwrite the output of --out " + opts.out, "--mesh-out");
    }

    LoadedScene ls = loadSceneWithOverrides(opts.scene);
    if (ls.scene.dimension == 2 && !opts.meshOut.empty())
        throw InputError("--mesh-out: the shadow surfaces are meshes of 3D scenes; " + ls.scene.source + " is 2D",
                         "--mesh-out");
    warnIfHuge(ls.scene.nodeCount(), err);
    return ls.scene.dimension == 2 ? sceneContoursD<2>(opts, ls, co, start, out)
                                   : sceneContoursD<3>(opts, ls, co, start, out);
}

// ---- rasters -------------------------------------------------------------------------------

// The legacy GeoJSON "crs" member for the raster's CRS. Without one, a local engineering CRS in
// metres (what raster_io takes such coordinates to be): GDAL reads a GeoJSON without "crs" (or
// with "crs": null) as WGS 84 longitude/latitude (RFC 7946), which would put local coordinates on
// the globe.
Json crsMember(const RasterInfo& info, std::string& description) {
    std::string wkt = info.crsWkt;
    int code = epsgCode(info.geoTiffKeys.get(), wkt);
    if (code == 0 && info.geoTiffKeys && wkt.empty()) {
        wkt = resolveCrsWkt(info);  // user-defined GeoKeys: GDAL's reading of them
        code = epsgCode(nullptr, wkt);
    }
    std::string name;
    if (code > 0) {
        name = "urn:ogc:def:crs:EPSG::" + std::to_string(code);
        description = "EPSG:" + std::to_string(code);
    } else if (!wkt.empty()) {
        name = wkt;
        description = "WKT (no EPSG code)";
    } else {
        name = R"wkt(LOCAL_CS["local coordinates (the raster has no CRS)",UNIT["metre",1]])wkt";
        description = "none: a local CRS in metres";
    }
    return {{"type", "name"}, {"properties", {{"name", name}}}};
}

int runDemContours(const ContoursCommandOptions& opts, SteadyClock::time_point start, std::ostream& out) {
    // Options of the scene mode.
    const std::pair<const char*, bool> sceneOnly[] = {{"--resolution", !opts.scene.resolution.empty()},
                                                      {"--orthogonalize", !opts.orthogonalize.empty()},
                                                      {"--visible-tolerance", !opts.visibleTolerance.empty()},
                                                      {"--mesh-out", !opts.meshOut.empty()}};
    for (const auto& [option, given] : sceneOnly)
        if (given)
            throw InputError(std::string(option) + ": only for scenes (the input " + opts.scene.scenePath +
                                 " is a raster)",
                             option);
    if (opts.scene.observer.empty() == opts.observerCell.empty())
        throw InputError(opts.scene.observer.empty()
                             ? "an observer is required for a raster: --observer X,Y or --observer-cell COL,ROW"
                             : "give only one of --observer and --observer-cell",
                         "--observer");

    TerrainContourOptions to;
    ViewshedOptions& vo = to.viewshed;
    try {
        vo.method = parseViewshedMethod(opts.scene.method);
    } catch (const InputError& e) {
        throw InputError(std::string("--method: ") + e.reason + " (rasters: sweep or exact)", "--method");
    }
    auto number = [](const char* option, const std::string& text, double fallback) {
        return text.empty() ? fallback : parseNumberOption(option, text);
    };
    vo.observerHeight = number("--observer-height", opts.observerHeight, vo.observerHeight);
    vo.targetHeight = number("--target-height", opts.targetHeight, vo.targetHeight);
    vo.maxDistance = number("--max-distance", opts.maxDistance, vo.maxDistance);
    vo.curvatureCoefficient = number("--curvature-coefficient", opts.curvatureCoefficient, vo.curvatureCoefficient);
    if (!opts.sweepLines.empty()) {
        const double n = parseNumberOption("--sweep-lines", opts.sweepLines);
        if (n != std::floor(n) || n < 1.0 || n > 64.0)
            throw InputError("--sweep-lines: expected a whole number 1 .. 64, got \"" + opts.sweepLines + "\"",
                             "--sweep-lines");
        vo.sweepLines = int(n);
    }
    vo.threads = opts.threads;
    to.hiddenHorizons = opts.hiddenHorizons;
    to.minLengthCells = number("--min-length", opts.minLength, 0.0);
    checkViewshedOptions(vo);  // the engine's checks, named by the options here
    try {
        checkOptions(to);
    } catch (const InputError& e) {
        rethrowWithOptionName(e, {{"minLengthCells", "--min-length"}});
    }
    const double pngCell = number("--png-cell-size", opts.pngCellSize, 1.0);
    const double pngScale = number("--png-vertical-scale", opts.pngVerticalScale, 1.0);
    if (!(pngCell > 0.0))
        throw InputError("--png-cell-size: expected a positive size in metres, got \"" + opts.pngCellSize + "\"",
                         "--png-cell-size");
    glm::dvec2 observerXY(0.0);
    glm::ivec2 observerCell(0);
    if (!opts.scene.observer.empty()) observerXY = parsePairOption("--observer", opts.scene.observer, "X,Y");
    else observerCell = parseCellOption("--observer-cell", opts.observerCell);

    if (lowerExtension(opts.out) != ".geojson")
        throw InputError("--out: " + opts.out + ": expected a .geojson file for a raster's contours", "--out");
    checkOutput("--out", opts.out);

    // ---- read ----
    auto t0 = SteadyClock::now();
    Dem dem = readDemOrHeightmap(opts.scene.scenePath, pngCell, pngScale, opts.threads);
    const double readMs = msSince(t0);
    if (!opts.scene.observer.empty()) {
        observerCell = observerFromXY(dem, observerXY.x, observerXY.y, "--observer " + opts.scene.observer);
    } else {
        checkObserverCellFor(dem, observerCell, "--observer-cell " + opts.observerCell);
    }

    // ---- compute ----
    auto t1 = SteadyClock::now();
    TerrainContours tc = computeTerrainContours(dem.field, observerCell, to);
    const double computeMs = msSince(t1);

    // ---- GeoJSON ----
    // Raster coordinates (cell (c, r)'s centre at (c, r)) to GDAL's pixel/line (centre at
    // c + 0.5, r + 0.5), then through the geotransform.
    const double* gt = dem.info.geoTransform;
    const double cell = std::min(std::hypot(gt[1], gt[4]), std::hypot(gt[2], gt[5]));
    const int xyDecimals = decimalsForSpacing(cell);  // a hundredth of a cell
    constexpr int kZDecimals = 3;                     // millimetres: below any DEM's precision
    std::string crsText;
    const Json crs = crsMember(dem.info, crsText);
    Json features = Json::array();
    std::size_t horizons = 0, visibleHorizons = 0, terminators = 0, dropped = 0, points = 0;
    for (const TerrainLine& line : tc.lines) {
        if (line.points.size() < 2) {
            ++dropped;
            continue;
        }
        Json coords = Json::array();
        for (const glm::dvec3& p : line.points) {
            const double px = p.x + 0.5, py = p.y + 0.5;
            coords.push_back(Json::array({rounded(gt[0] + px * gt[1] + py * gt[2], xyDecimals),
                                          rounded(gt[3] + px * gt[4] + py * gt[5], xyDecimals),
                                          rounded(p.z, kZDecimals)}));
        }
        points += line.points.size();
        const bool horizon = line.kind == TerrainLineKind::Horizon;
        horizons += horizon;
        visibleHorizons += horizon && line.visible;
        terminators += !horizon;
        Json f;
        f["type"] = "Feature";
        f["properties"] = {{"kind", horizon ? "horizon" : "terminator"}, {"visible", line.visible},
                           {"closed", line.closed}};
        f["geometry"] = {{"type", "LineString"}, {"coordinates", std::move(coords)}};
        features.push_back(std::move(f));
    }
    Json g;
    g["type"] = "FeatureCollection";
    g["name"] = fs::path(opts.out).stem().string();
    g["crs"] = crs;
    g["features"] = std::move(features);
    auto t2 = SteadyClock::now();
    writeFileAtomic(opts.out, g.dump() + "\n");
    const double writeMs = msSince(t2);

    const Heightfield& f = dem.field;
    const glm::dvec2 centre = cellCentre(dem.info, observerCell.x, observerCell.y);
    std::string text;
    text += format("dem          %s: %d x %d cells, %.6g x %.6g m%s\n", opts.scene.scenePath.c_str(), f.nx, f.ny,
                   f.cellX, f.cellY, dem.info.geographic ? " (geographic: from the latitude)" : "");
    text += format("observer     cell (%d, %d), centre (%.10g, %.10g); eye at %.6g m\n", observerCell.x, observerCell.y,
                   centre.x, centre.y, tc.viewshed.observerAltitude);
    text += format("lines        %zu horizons (%zu visible), %zu terminators, %zu points", horizons, visibleHorizons,
                   terminators, points);
    if (dropped) text += format("; %zu one-point lines left out", dropped);
    text += "\n";
    text += "crs          " + crsText + "\n";
    text += format("time         read %.1f ms, viewshed %.1f ms, extract %.1f ms, compute %.1f ms, write %.1f ms, "
                   "total %.1f ms\n",
                   readMs, tc.viewshedMs, tc.extractMs, computeMs, writeMs, msSince(start));
    text += "wrote        " + opts.out + "\n";
    out << text;
    out.flush();
    return kExitOk;
}

}  // namespace

std::string psiMeshPath(const std::string& meshOut) {
    fs::path p(meshOut);
    fs::path name = p.stem();
    name += "_psi";
    name += p.extension();
    return (p.parent_path() / name).string();
}

int epsgCode(const GeoTiffKeys* keys, const std::string& wkt) {
    if (keys && keys->directory.size() >= 4) {
        // GeoKeyDirectory: header (version, revision, minor, count), then (key, location, count,
        // value) per key; location 0: the value is inline.
        int model = 0, projected = -1, geographic = -1;
        const std::size_t n = std::min<std::size_t>(keys->directory[3], (keys->directory.size() - 4) / 4);
        for (std::size_t k = 0; k < n; ++k) {
            const std::uint16_t* e = &keys->directory[4 + 4 * k];
            if (e[1] != 0) continue;
            if (e[0] == 1024) model = e[3];       // GTModelTypeGeoKey: 1 projected, 2 geographic
            if (e[0] == 3072) projected = e[3];   // ProjectedCSTypeGeoKey
            if (e[0] == 2048) geographic = e[3];  // GeographicTypeGeoKey
        }
        auto known = [](int c) { return c > 0 && c < 32767 ? c : 0; };  // 32767: user-defined
        if (model == 1 || (model == 0 && projected >= 0)) {
            if (known(projected)) return projected;
        } else if (known(geographic)) {
            return geographic;
        }
    }
    // The root's AUTHORITY[...] / ID[...]: the last one at bracket depth 1 (WKT's nested CRSs,
    // datums and units carry their own, deeper).
    std::size_t found = std::string::npos;
    int depth = 0;
    bool quoted = false;
    for (std::size_t i = 0; i < wkt.size(); ++i) {
        const char c = wkt[i];
        if (c == '"') quoted = !quoted;  // "" inside a string toggles twice
        if (quoted) continue;
        if (c == '[' || c == '(') {
            std::size_t b = i;
            while (b > 0 && std::isalpha(static_cast<unsigned char>(wkt[b - 1]))) --b;
            std::string word = wkt.substr(b, i - b);
            std::transform(word.begin(), word.end(), word.begin(), [](unsigned char ch) { return char(std::toupper(ch)); });
            if (depth == 1 && (word == "AUTHORITY" || word == "ID")) found = i + 1;
            ++depth;
        } else if (c == ']' || c == ')') {
            --depth;
        }
    }
    if (found == std::string::npos) return 0;
    const std::size_t q0 = wkt.find('"', found), q1 = q0 == std::string::npos ? q0 : wkt.find('"', q0 + 1);
    if (q1 == std::string::npos) return 0;
    std::string authority = wkt.substr(q0 + 1, q1 - q0 - 1);
    std::transform(authority.begin(), authority.end(), authority.begin(),
                   [](unsigned char ch) { return char(std::toupper(ch)); });
    if (authority != "EPSG") return 0;
    std::size_t p = wkt.find(',', q1);
    if (p == std::string::npos) return 0;
    ++p;
    while (p < wkt.size() && (wkt[p] == ' ' || wkt[p] == '"')) ++p;
    int code = 0;
    std::size_t digits = 0;
    while (p < wkt.size() && std::isdigit(static_cast<unsigned char>(wkt[p])) && digits < 9) {
        code = code * 10 + (wkt[p] - '0');
        ++p;
        ++digits;
    }
    return code;
}

CLI::App* addContoursCommand(CLI::App& parent, ContoursCommandOptions& opts) {
    CLI::App* cmd = parent.add_subcommand(
        "contours", "Horizons and terminators (paper §3.1): of a scene as JSON, of a DEM as GeoJSON lines");
    addSceneOptions(*cmd, opts.scene, /*sceneRequired=*/true);
    cmd->get_option("scene")->type_name("SCENE|DEM")->description(
        "Scene file (.json; see assets/scenes/) or elevation raster (anything else: GeoTIFF, .hgt, .asc, .png ...)");
    cmd->get_option("--observer")
        ->description("Scene: vantage point X,Y[,Z] (default: the scene's). Raster: X,Y in its georeferenced "
                      "coordinates. Write --observer=-1,2 when X is negative");
    cmd->get_option("--method")
        ->description("Visibility solver: scenes sweep (Algorithm 2.1) or pde (Algorithm 2.4); rasters sweep or exact");
    cmd->add_option("--threads", opts.threads, "Worker threads (0: all hardware threads)")
        ->check(CLI::Range(0, 1024))
        ->type_name("T")
        ->capture_default_str();
    cmd->add_option("--out", opts.out, "Output: FILE.json (scene) or FILE.geojson (raster)")
        ->required()
        ->type_name("FILE");

    const std::string sceneGroup = "Scene (SCENE is a .json scene file)";
    cmd->add_option("--orthogonalize", opts.orthogonalize,
                    "Pseudo-time tau_1 of §3.1.2 in cells: {psi~ = 0} made to meet {phi = 0} orthogonally "
                    "(default 0: off; e.g. 3)")
        ->type_name("CELLS")
        ->group(sceneGroup);
    cmd->add_option("--visible-tolerance", opts.visibleTolerance,
                    "A contour point is visible where psi >= -CELLS h (default 0.5)")
        ->type_name("CELLS")
        ->group(sceneGroup);
    cmd->add_option("--mesh-out", opts.meshOut,
                    "3D: write the shadow surface {psi~ = 0} to FILE.obj|FILE.ply and {psi = 0} (free space) to "
                    "FILE_psi.obj|.ply")
        ->type_name("FILE.obj|.ply")
        ->group(sceneGroup);

    const std::string demGroup = "Raster (DEM; the options of `vantage viewshed`)";
    cmd->add_option("--observer-cell", opts.observerCell, "Observer cell (column, row; row 0 is the first row)")
        ->type_name("COL,ROW")
        ->group(demGroup);
    cmd->add_option("--observer-height", opts.observerHeight, "Eye height above the ground (default 2)")
        ->type_name("H")
        ->group(demGroup);
    cmd->add_option("--target-height", opts.targetHeight, "Target height above the ground (default 0)")
        ->type_name("H")
        ->group(demGroup);
    cmd->add_option("--max-distance", opts.maxDistance, "Maximum distance in metres (default 0 = unlimited)")
        ->type_name("D")
        ->group(demGroup);
    cmd->add_option("--curvature-coefficient", opts.curvatureCoefficient,
                    "Earth curvature and refraction (default 0.85714; 0 = off)")
        ->type_name("CC")
        ->group(demGroup);
    cmd->add_option("--sweep-lines", opts.sweepLines, "sweep: grid lines crossed exactly (default 4, as viewshed's altitude modes)")
        ->type_name("N")
        ->group(demGroup);
    cmd->add_flag("--hidden-horizons", opts.hiddenHorizons,
                  "Also write the horizons that lie in the hidden region (visible = false)")
        ->group(demGroup);
    cmd->add_option("--min-length", opts.minLength, "Leave out lines shorter than CELLS cells (default 0: keep all)")
        ->type_name("CELLS")
        ->group(demGroup);
    cmd->add_option("--png-cell-size", opts.pngCellSize, "PNG heightmap: cell size in metres (default 1)")
        ->type_name("S")
        ->group(demGroup);
    cmd->add_option("--png-vertical-scale", opts.pngVerticalScale, "PNG heightmap: metres per pixel value (default 1)")
        ->type_name("V")
        ->group(demGroup);
    return cmd;
}

int runContours(const ContoursCommandOptions& opts, std::ostream& out, std::ostream& err) {
    const auto start = SteadyClock::now();
    if (opts.out.empty()) throw InputError("--out: the output file is required", "--out");
    if (opts.scene.scenePath.empty()) throw InputError("SCENE: a scene file or a raster is required", "SCENE");
    return isScenePath(opts.scene.scenePath) ? runSceneContours(opts, start, out, err)
                                             : runDemContours(opts, start, out);
}

}  // namespace vantage::cli
