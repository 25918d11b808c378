// loadMeshOccluder (engine/io/mesh_source.h). MeshIO.hh comes before the mesh kernel headers
// (OpenMesh registers its readers through it).
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include "engine/io/mesh_source.h"

#include "engine/error.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>

namespace vantage {

namespace {

struct DoubleTraits : OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
using PolyMeshD = OpenMesh::PolyMesh_ArrayKernelT<DoubleTraits>;

std::string lowerExtension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

// R = Rz * Ry * Rx for angles in degrees.
glm::dmat3 rotation(const glm::dvec3& deg) {
    const glm::dvec3 r = deg * (std::numbers::pi / 180.0);
    const double cx = std::cos(r.x), sx = std::sin(r.x), cy = std::cos(r.y), sy = std::sin(r.y);
    const double cz = std::cos(r.z), sz = std::sin(r.z);
    // glm matrices are column-major: m[col][row].
    const glm::dmat3 Rx(1, 0, 0, 0, cx, sx, 0, -sx, cx);
    const glm::dmat3 Ry(cy, 0, -sy, 0, 1, 0, sy, 0, cy);
    const glm::dmat3 Rz(cz, sz, 0, -sz, cz, 0, 0, 0, 1);
    return Rz * Ry * Rx;
}

}  // namespace

bool isMeshFile(const std::string& path) {
    const std::string ext = lowerExtension(path);
    return ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".off";
}

MeshOccluder loadMeshOccluder(const MeshOccluder::Source& source) {
    const std::string& file = source.file;
    if (!(source.scale > 0.0) || !std::isfinite(source.scale))
        throw InputError("scale", file, "expected a positive scale, got " + std::to_string(source.scale));
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(source.translate[a]) || !std::isfinite(source.rotate[a]))
            throw InputError("file", file, "translate and rotate must be finite");
    if (!isMeshFile(file))
        throw InputError("file", file,
                         "expected a mesh file (.obj, .ply, .stl or .off), got extension '" +
                             std::filesystem::path(file).extension().string() + "'");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw InputError("file", file, "no such mesh file");
    {
        std::ifstream probe(file, std::ios::binary);
        if (!probe) throw InputError("file", file, "cannot open the mesh file for reading");
        if (probe.peek() == std::ifstream::traits_type::eof()) throw InputError("file", file, "the mesh file is empty");
    }
    PolyMeshD mesh;
    OpenMesh::IO::Options opt;
    if (!OpenMesh::IO::read_mesh(mesh, file, opt))
        throw InputError("file", file, "OpenMesh could not read the " + lowerExtension(file).substr(1) + " data");
    if (mesh.n_faces() == 0)
        throw InputError("file", file, "the mesh has no faces");

    const glm::dmat3 R = rotation(source.rotate);
    std::vector<glm::dvec3> vertices(mesh.n_vertices());
    for (auto vh : mesh.vertices()) {
        const auto& p = mesh.point(vh);
        vertices[std::size_t(vh.idx())] = source.translate + R * (source.scale * glm::dvec3(p[0], p[1], p[2]));
    }
    std::vector<std::array<std::uint32_t, 3>> tris;
    tris.reserve(mesh.n_faces());
    std::vector<std::uint32_t> ring;
    for (auto fh : mesh.faces()) {
        ring.clear();
        for (auto vh : mesh.fv_range(fh)) ring.push_back(std::uint32_t(vh.idx()));
        for (std::size_t k = 1; k + 1 < ring.size(); ++k) tris.push_back({ring[0], ring[k], ring[k + 1]});
    }
    try {
        MeshOccluder m = MeshOccluder::fromTriangles(vertices, tris, file);
        m.source = source;
        return m;
    } catch (const InputError& e) {
        throw InputError(e.what(), "file");
    }
}

void fitDomainToMeshes(Scene& s, int longestAxisNodes, int minNodes) {
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const MeshOccluder& m : s.occluders3.meshes) {
        lo = glm::min(lo, m.boundsMin());
        hi = glm::max(hi, m.boundsMax());
    }
    if (s.occluders3.meshes.empty()) return;
    const glm::dvec3 ext = hi - lo;
    double big = std::max({ext.x, ext.y, ext.z});
    if (!(big > 0.0)) big = 1.0;
    const double margin = 0.15 * big;
    s.domainMin = lo - margin;
    s.domainMax = hi + margin;
    if (longestAxisNodes <= 0) return;  // the resolution kept
    const glm::dvec3 dom = s.domainMax - s.domainMin;
    const int nLong = std::max({longestAxisNodes, minNodes, 2});
    const double h = std::max({dom.x, dom.y, dom.z}) / double(nLong - 1);
    for (int a = 0; a < 3; ++a) {
        const int n = std::max(minNodes, int(std::ceil(dom[a] / h - 1e-9)) + 1);
        s.resolution[a] = n;
        s.domainMax[a] = s.domainMin[a] + (n - 1) * h;  // cubic cells
    }
}

Scene meshScene(const std::string& path, int resolution) {
    MeshOccluder::Source src;
    std::error_code ec;
    const std::filesystem::path abs = std::filesystem::absolute(path, ec);
    src.file = (ec ? std::filesystem::path(path) : abs).lexically_normal().string();
    MeshOccluder mesh = loadMeshOccluder(src);
    const glm::dvec3 lo = mesh.boundsMin(), hi = mesh.boundsMax(), ext = hi - lo;
    double big = std::max({ext.x, ext.y, ext.z});
    if (!(big > 0.0)) big = 1.0;
    const double margin = 0.15 * big;
    Scene s;
    s.dimension = 3;
    s.source = src.file;
    s.description = "mesh " + std::filesystem::path(src.file).filename().string();
    s.observer = glm::dvec3(lo.x - 0.5 * margin, 0.5 * (lo.y + hi.y), lo.z + ext.z / 3.0);
    s.occluders3.meshes.push_back(std::move(mesh));
    fitDomainToMeshes(s, std::max(resolution, 9), 9);
    return s;
}

}  // namespace vantage
