// Reading mesh occluders (engine/mesh_occluder.h) from files: OBJ, PLY, STL and OFF through
// OpenMesh's IO. Polygons are split into triangle fans; faces OpenMesh finds non-manifold are
// kept (its importer gives them their own vertices), so triangle soups load whole.
#pragma once

#include "engine/mesh_occluder.h"
#include "engine/scene.h"

#include <string>

namespace vantage {

// Whether `path` has one of the extensions loadMeshOccluder reads (.obj, .ply, .stl, .off; any case).
bool isMeshFile(const std::string& path);

// Reads source.file, places it (scene point = translate + Rz Ry Rx (scale * file point), rotate in
// degrees) and builds the occluder. Throws InputError naming the file when it is missing,
// unreadable, of another format, or has no triangle (InputError::field "file"), or when scale is
// not a positive finite number ("scale").
MeshOccluder loadMeshOccluder(const MeshOccluder::Source& source);

// A scene around one mesh file, as the viewer opens a dropped or typed mesh: the mesh (unscaled)
// its only occluder; the domain its bounding box grown by 15 % of its largest extent on every side;
// `resolution` nodes along the longest axis of the domain and cubic cells (at least 9 nodes per
// axis); the observer in free space in the margin on the -x side, at the centre in y and at a
// third of the mesh's height. Throws as loadMeshOccluder.
Scene meshScene(const std::string& path, int resolution = 129);

// The domain and resolution around the scene's mesh occluders (nothing when it has none), the rule
// of meshScene: their joint bounding box grown by 15 % of its largest extent on every side,
// `longestAxisNodes` nodes along the longest axis of the domain and cubic cells (the domain's high
// corner moved out to a whole number of cells), at least `minNodes` nodes per axis;
// longestAxisNodes <= 0: the grown box only, scene.resolution kept. A 3D scene file with mesh
// occluders and no "domain" gets it (engine/io/scene.cpp; a "resolution" array is kept).
void fitDomainToMeshes(Scene& scene, int longestAxisNodes = 129, int minNodes = 2);

}  // namespace vantage
