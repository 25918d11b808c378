// writeMesh (engine/contours.h): OBJ / PLY through OpenMesh's IO, written atomically.
// MeshIO.hh comes before the mesh kernel headers (OpenMesh registers its readers and writers
// through it).
#include <OpenMesh/Core/IO/MeshIO.hh>

#include "engine/contours.h"
#include "engine/error.h"
#include "engine/io/atomic_file.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <sstream>

namespace vantage {

void writeMesh(const MeshBuffers& mesh, const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != ".obj" && ext != ".ply")
        throw InputError("mesh output " + path + ": expected a .obj or .ply file name, got extension '" + ext + "'",
                         "mesh");
    checkOutputDirectory(path);
    const TriMesh m = toOpenMesh(mesh);
    OpenMesh::IO::Options options = OpenMesh::IO::Options::Default;
    if (mesh.normals.size() == mesh.positions.size() && !mesh.positions.empty())
        options += OpenMesh::IO::Options::VertexNormal;
    std::ostringstream os;
    if (!OpenMesh::IO::write_mesh(m, os, ext, options, 9) || !os)
        throw InputError("mesh output " + path + ": OpenMesh could not write the " + ext.substr(1) + " data", "mesh");
    writeFileAtomic(path, os.str());
}

}  // namespace vantage
