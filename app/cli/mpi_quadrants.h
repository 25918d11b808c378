// A single observer across MPI ranks: the four quadrants around the observer on different ranks
// (docs/scale.md, "A DEM larger than one rank's memory").
//
//   mpirun -np 4 vantage viewshed BIG.tif --observer X,Y --out v.tif
//
// Each rank streams the sweep of its quadrant(s) (engine/terrain_stream.h, StreamOptions::
// quadrants) from the GeoTIFF (engine/io/raster_stream.h GeoTiffRowSource: only the quadrant's
// rows and columns are decoded, a band at a time), keeping the cells' states (one byte each) of
// its rectangle; rank 0 gathers the rectangles into the whole raster's states (point to point,
// straight into place), counts, maps them to the Byte values and writes the output with
// writeRaster, as the single process does: the same bytes. Memory: the other ranks hold a
// quarter of the raster's cells as bytes, rank 0 all of them (a quarter of the float DEM), plus
// the bands; nobody holds the DEM.
//
// Quadrants per rank: 2 ranks east / west halves, 3 ranks south half / north-east / north-west,
// 4 or more one each (ranks 4.. idle). The cells on the observer's row and column belong to
// every quadrant they border and come out the same from each.
//
// Only --mode visibility with --method sweep and a DEM the GeoTIFF fast path reads; anything else
// is an InputError (on every rank alike: main exits 1, nothing written).
#pragma once

#include "app/cli/viewshed_stream.h"

#include <ostream>

namespace vantage::cli {

// The quadrants (bits of ViewshedQuadrant, engine/terrain_stream.h) of `rank` of `size`.
unsigned quadrantsOfRank(int rank, int size);

// runViewshed's hook for a single observer when mpiSize() > 1 (app/cli/viewshed.cpp): runs on
// every rank, returns the exit status (rank 0 writes the output, the stats and `out`).
int runViewshedQuadrants(const StreamedViewshedRequest& req, std::ostream& out);

}  // namespace vantage::cli
