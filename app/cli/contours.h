// `vantage contours SCENE [--observer X,Y[,Z]] [--resolution N] [--method sweep|pde]
//                  [--orthogonalize CELLS] [--visible-tolerance CELLS] [--threads T]
//                  --out FILE.json [--mesh-out FILE.obj|FILE.ply]`
// `vantage contours DEM (--observer X,Y | --observer-cell COL,ROW) [--observer-height 2]
//                  [--target-height 0] [--max-distance D] [--curvature-coefficient 0.85714]
//                  [--method sweep|exact] [--sweep-lines N] [--threads T] [--hidden-horizons]
//                  [--min-length CELLS] [--png-cell-size S] [--png-vertical-scale V]
//                  --out FILE.geojson`
//
// Horizons and terminators (paper §3.1, issue #9; engine/contours.h, engine/terrain_contours.h).
// The input decides the mode as everywhere else (isScenePath: .json is a scene, anything else a
// raster); the options of the other mode are refused, naming the option.
//
// Scene: phi sampled on the scene's grid as `solve` does, then computeContours (ContourSolver)
// from the observer. --out FILE.json:
//   {"command": "contours", "scene", "dimension", "method", "observer", "resolution", "h",
//    "decimals", "counts": {key: number of polylines},
//    "visible_horizons", "visible_terminators", "horizons", "terminators":
//        each a list of polylines, a polyline a list of points, a point [x, y] or [x, y, z]
//        (2D: every polyline holds one point; 3D: the curves on {phi = 0}, split into visible and
//        hidden runs; "horizons" / "terminators" hold every run, the visible_* keys the visible ones),
//    "closed": {same four keys: one bool per polyline, true where the last point repeats the first},
//    "timings_ms": {hbar, solve, solve_tilde, orthogonalize, extract, total}, "mesh_out"}
// Coordinates are rounded to decimalsForSpacing(h) decimals (a hundredth of the smallest grid
// spacing: the horizons are accurate to about 0.25 h, so more digits would only be noise).
// --mesh-out FILE.obj|FILE.ply (3D only): the shadow surface {psi~ = 0} (engine shadowSurfaceTilde:
// the shadow boundary extended through the bodies to the terminators) goes to FILE.ext, today's
// shadow boundary {psi = 0} in free space (phi >= kShadowPhiMinCells h, as the viewer draws it) to
// FILE_psi.ext beside it; both through OpenMesh's IO (writeMesh).
//
// DEM: the terrain's horizon and terminator lines (computeTerrainContours) from the observer cell
// (--observer in the raster's georeferenced coordinates, or --observer-cell; the viewshed options
// mean what they mean for `vantage viewshed`). --out FILE.geojson: a GeoJSON FeatureCollection of
// LineString features, coordinates (x, y, z) in the raster's CRS (raster coordinates through the
// geotransform; z the terrain height), properties {"kind": "horizon" | "terminator", "visible",
// "closed"}; the CRS as the legacy "crs" member (GeoJSON 2008), an EPSG URN
// "urn:ogc:def:crs:EPSG::CODE" when the CRS has an EPSG code, else its WKT (GDAL's GeoJSON reader
// accepts both); a raster without a CRS gets a local one in metres (LOCAL_CS), since GDAL takes a
// GeoJSON without "crs" for WGS 84 longitude/latitude. Lines of one point are left out (a LineString needs two).
// x, y to a hundredth of a cell, z to the millimetre.
//
// A summary goes to stdout. Errors (bad observer, option, extension, unwritable path): InputError
// naming the option or file; output paths are checked before any work and every file is written
// atomically, so a failure leaves no file behind.
#pragma once

#include "app/cli/common.h"
#include "engine/io/raster_io.h"

#include <iosfwd>
#include <string>

namespace vantage::cli {

struct ContoursCommandOptions {
    SceneOptions scene;  // scenePath: SCENE or DEM; observer; resolution; method
    // Scene only.
    std::string orthogonalize;     // pseudo-time tau_1 in cells; empty: 0 (off)
    std::string visibleTolerance;  // cells; empty: the engine's default (0.5)
    std::string meshOut;
    // DEM only (empty: the viewshed command's defaults).
    std::string observerCell;
    std::string observerHeight, targetHeight, maxDistance, curvatureCoefficient, sweepLines;
    std::string pngCellSize, pngVerticalScale;
    bool hiddenHorizons = false;
    std::string minLength;
    // Both.
    int threads = 0;
    std::string out;
};

CLI::App* addContoursCommand(CLI::App& parent, ContoursCommandOptions& opts);

// Runs the command; throws InputError on bad input (no output files then).
int runContours(const ContoursCommandOptions& opts, std::ostream& out, std::ostream& err);

// The path of the {psi = 0} mesh written beside `--mesh-out FILE.ext`: FILE_psi.ext.
std::string psiMeshPath(const std::string& meshOut);

// The EPSG code of a raster's CRS, 0 when it has none or none is known: from the GeoTIFF keys
// (ProjectedCSTypeGeoKey, else GeographicTypeGeoKey, when not user-defined), else from the root
// AUTHORITY["EPSG", "N"] (WKT1) or ID["EPSG", N] (WKT2) of `wkt`.
int epsgCode(const GeoTiffKeys* keys, const std::string& wkt);

}  // namespace vantage::cli
