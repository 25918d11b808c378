#include "engine/io/scene_occluders.h"

#include "engine/io/heightfield_source.h"
#include "engine/io/mesh_source.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <variant>

namespace vantage::scene_json {

void checkMinMax(const Context& ctx, const std::string& path, const glm::dvec3& lo,
                 const glm::dvec3& hi) {
    for (int a = 0; a < ctx.dimension; ++a)
        if (!(hi[a] > lo[a]))
            ctx.fail(path, "max[" + std::to_string(a) + "] (" + numberText(hi[a]) +
                               ") must be greater than min[" + std::to_string(a) + "] (" +
                               numberText(lo[a]) + ")");
}

namespace {

template <int D>
typename Grid<D>::Vec toVec(const glm::dvec3& v) {
    typename Grid<D>::Vec r;
    for (int a = 0; a < D; ++a) r[a] = v[a];
    return r;
}


template <int D>
void parseBall(const Context& ctx, const ObjectReader& obj, Occluders<D>& out) {
    Ball<D> b;
    b.center = toVec<D>(ctx.vector(obj.required("center", "the centre"), obj.path("center"), "the centre"));
    const json& r = obj.required("radius", "a positive number");
    b.radius = ctx.number(r, obj.path("radius"), "a positive number");
    if (!(b.radius > 0.0)) ctx.fail(obj.path("radius"), "expected a positive number, got " + describe(r));
    out.primitives.push_back(b);
}

template <int D>
void parseBox(const Context& ctx, const ObjectReader& obj, Occluders<D>& out) {
    glm::dvec3 lo = ctx.vector(obj.required("min", "the low corner"), obj.path("min"), "the low corner");
    glm::dvec3 hi = ctx.vector(obj.required("max", "the high corner"), obj.path("max"), "the high corner");
    checkMinMax(ctx, obj.path(), lo, hi);
    Box<D> b;
    b.min = toVec<D>(lo);
    b.max = toVec<D>(hi);
    out.primitives.push_back(b);
}

// {"type": "heightfield", "file": ..., "vertical_scale", "cell_size", "origin", "crop", "stride"}
// (see scene.h). The file is resolved against the scene file's directory.
void parseHeightfield(const Context& ctx, const ObjectReader& obj, Occluders<3>& out) {
    namespace fs = std::filesystem;
    HeightfieldOccluder hf;
    const json& file = obj.required("file", "the raster file, a path relative to the scene file");
    if (!file.is_string() || file.get<std::string>().empty())
        ctx.fail(obj.path("file"), "expected the raster file name (a non-empty string), got " + describe(file));
    fs::path rel(file.get<std::string>());
    fs::path full = rel.is_absolute() ? rel : fs::path(ctx.source).parent_path() / rel;
    std::error_code ec;
    fs::path abs = fs::absolute(full, ec);
    hf.source.file = (ec ? full : abs).lexically_normal().string();

    auto positive = [&](const char* key, double def) {
        const json* v = obj.optional(key);
        if (!v) return def;
        double x = ctx.number(*v, obj.path(key), "a positive number");
        if (!(x > 0.0)) ctx.fail(obj.path(key), "expected a positive number, got " + describe(*v));
        return x;
    };
    hf.source.verticalScale = positive("vertical_scale", 1.0);
    hf.source.cellSize = positive("cell_size", 0.0);
    if (const json* o = obj.optional("origin")) hf.origin = ctx.vector(*o, obj.path("origin"), "the origin");
    if (const json* st = obj.optional("stride")) {
        std::int64_t k = ctx.integer(*st, obj.path("stride"), "a whole number >= 1");
        if (k < 1 || k > 1 << 20) ctx.fail(obj.path("stride"), "expected a whole number >= 1, got " + describe(*st));
        hf.source.stride = int(k);
    }
    const json* crop = obj.optional("crop");
    if (crop) {
        const char* what = "[col0, row0, ncols, nrows] (4 whole numbers, in cells of the file)";
        if (!crop->is_array() || crop->size() != 4)
            ctx.fail(obj.path("crop"), std::string("expected ") + what + ", got " + describe(*crop));
        for (std::size_t k = 0; k < 4; ++k) {
            std::int64_t v = ctx.integer((*crop)[k], indexPath(obj.path("crop"), k), "a whole number");
            if (v < (k < 2 ? 0 : 1) || v > (std::int64_t(1) << 31))
                ctx.fail(indexPath(obj.path("crop"), k), std::string("expected ") +
                                                             (k < 2 ? "a whole number >= 0" : "a whole number >= 1") +
                                                             ", got " + describe((*crop)[k]));
            hf.source.crop[k] = int(v);
        }
    }

    // The spec is recorded above; the raster is read and resampled by its own step. Its errors
    // name the key they are about (InputError::field: "file" or "crop").
    try {
        hf.field = loadHeightfield(hf.source);
    } catch (const InputError& e) {
        ctx.fail(obj.path(e.field), e.reason);
    }
    out.heightfields.push_back(std::move(hf));
}

// {"type": "mesh", "file": ..., "scale", "translate", "rotate"} (see scene.h). The file is
// resolved against the scene file's directory and read here (OBJ, PLY, STL, OFF).
void parseMesh(const Context& ctx, const ObjectReader& obj, Occluders<3>& out) {
    namespace fs = std::filesystem;
    MeshOccluder::Source src;
    const json& file = obj.required("file", "the mesh file (OBJ, PLY, STL or OFF), a path relative to the scene file");
    if (!file.is_string() || file.get<std::string>().empty())
        ctx.fail(obj.path("file"), "expected the mesh file name (a non-empty string), got " + describe(file));
    fs::path rel(file.get<std::string>());
    fs::path full = rel.is_absolute() ? rel : fs::path(ctx.source).parent_path() / rel;
    std::error_code ec;
    fs::path abs = fs::absolute(full, ec);
    src.file = (ec ? full : abs).lexically_normal().string();
    if (const json* v = obj.optional("scale")) {
        src.scale = ctx.number(*v, obj.path("scale"), "a positive number");
        if (!(src.scale > 0.0)) ctx.fail(obj.path("scale"), "expected a positive number, got " + describe(*v));
    }
    if (const json* v = obj.optional("translate"))
        src.translate = ctx.vector(*v, obj.path("translate"), "the translation");
    if (const json* v = obj.optional("rotate"))
        src.rotate = ctx.vector(*v, obj.path("rotate"), "the rotation about x, y and z in degrees");
    try {
        out.meshes.push_back(loadMeshOccluder(src));
    } catch (const InputError& e) {
        ctx.fail(obj.path(e.field.empty() ? std::string("file") : e.field), e.what());
    }
}

struct OccluderType {
    std::string_view name;
    std::initializer_list<std::string_view> keys;  // allowed keys, "type" included
    void (*parse2)(const Context&, const ObjectReader&, Occluders<2>&);  // null: not in 2D
    void (*parse3)(const Context&, const ObjectReader&, Occluders<3>&);  // null: not in 3D
    std::string_view otherDimension;  // the equivalent type in the other dimension, if any
};

const OccluderType kOccluderTypes[] = {
    {"sphere", {"type", "center", "radius"}, nullptr, &parseBall<3>, "circle"},
    {"circle", {"type", "center", "radius"}, &parseBall<2>, nullptr, "sphere"},
    {"box", {"type", "min", "max"}, &parseBox<2>, &parseBox<3>, ""},
    {"heightfield",
     {"type", "file", "vertical_scale", "cell_size", "origin", "crop", "stride"},
     nullptr,
     &parseHeightfield,
     ""},
    {"mesh", {"type", "file", "scale", "translate", "rotate"}, nullptr, &parseMesh, ""},
};

}  // namespace

// Default domain and resolution of a scene with heightfields (see scene.h): the box of the
// occluders (the rectangle of cell centres and the primitives), from the lowest point minus 1/16
// of the height range up to the highest plus half of it; nodes on the cell centres in x and y,
// dz = min(cell, range / 48) (cubic cells, but at least 49 nodes in z for flat terrain).
void defaultHeightfieldGrid(const Context& ctx, Scene& scene, bool domainGiven, bool resolutionGiven) {
    const Occluders<3>& occ = scene.occluders3;
    double hx = std::numeric_limits<double>::infinity(), hy = hx;
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const auto& hf : occ.heightfields) {
        hx = std::min(hx, hf.field->cellX);
        hy = std::min(hy, hf.field->cellY);
        lo = glm::min(lo, hf.boundsMin());
        hi = glm::max(hi, hf.boundsMax());
    }
    for (const auto& mesh : occ.meshes) {
        lo = glm::min(lo, mesh.boundsMin());
        hi = glm::max(hi, mesh.boundsMax());
    }
    for (const auto& prim : occ.primitives)
        std::visit(
            [&](const auto& p) {
                if constexpr (requires { p.radius; }) {
                    lo = glm::min(lo, p.center - p.radius);
                    hi = glm::max(hi, p.center + p.radius);
                } else {
                    lo = glm::min(lo, p.min);
                    hi = glm::max(hi, p.max);
                }
            },
            prim);
    const double h = std::min(hx, hy);
    double range = hi.z - lo.z;
    if (!(range > 0.0)) range = h;
    glm::dvec3 dmin = scene.domainMin, dmax = scene.domainMax;
    if (!domainGiven) {
        dmin = {lo.x, lo.y, lo.z - range / 16.0};
        dmax = {hi.x, hi.y, hi.z + range / 2.0};
        for (int a = 0; a < 2; ++a)
            if (!(dmax[a] > dmin[a])) dmax[a] = dmin[a] + (a == 0 ? hx : hy);
    }
    glm::ivec3 n = scene.resolution;
    if (!resolutionGiven) {
        const double dz = std::min(h, (dmax.z - dmin.z) / 48.0);
        double cells[3] = {std::round((dmax.x - dmin.x) / hx), std::round((dmax.y - dmin.y) / hy),
                           std::ceil((dmax.z - dmin.z) / dz - 1e-9)};
        double total = 1.0;
        for (int a = 0; a < 3; ++a) total *= std::max(cells[a], 1.0) + 1.0;
        if (total > double(Grid<3>::kMaxNodes))
            ctx.fail("resolution", "the default grid of the heightfield (" + std::to_string(cells[0] + 1) + " x " +
                                       std::to_string(cells[1] + 1) + " x " + std::to_string(cells[2] + 1) +
                                       " nodes) is more than the limit of " + std::to_string(Grid<3>::kMaxNodes) +
                                       " nodes: give \"resolution\" (or a \"stride\")");
        for (int a = 0; a < 3; ++a) n[a] = int(std::max(cells[a], 1.0)) + 1;
        if (!domainGiven) dmax.z = dmin.z + (n.z - 1) * dz;  // exact dz
    }
    scene.domainMin = dmin;
    scene.domainMax = dmax;
    scene.resolution = n;
}

void parseOccluder(const Context& ctx, const json& j, const std::string& path, Scene& scene) {
    if (!j.is_object()) ctx.fail(path, "expected an occluder object with a \"type\", got " + describe(j));
    auto typeIt = j.find("type");
    std::string accepted;
    for (const auto& t : kOccluderTypes)
        if ((ctx.dimension == 2 ? t.parse2 != nullptr : t.parse3 != nullptr))
            accepted += (accepted.empty() ? "\"" : ", \"") + std::string(t.name) + "\"";
    if (typeIt == j.end())
        ctx.fail(path, "missing required key \"type\" (one of " + accepted + ")");
    if (!typeIt->is_string())
        ctx.fail(joinPath(path, "type"), "expected a string (one of " + accepted + "), got " + describe(*typeIt));
    const std::string type = typeIt->get<std::string>();
    for (const auto& t : kOccluderTypes) {
        if (t.name != type) continue;
        bool available = ctx.dimension == 2 ? t.parse2 != nullptr : t.parse3 != nullptr;
        if (!available) {
            std::string msg = "\"" + type + "\" is not available in a " + std::to_string(ctx.dimension) +
                              "D scene";
            if (!t.otherDimension.empty()) msg += " (use \"" + std::string(t.otherDimension) + "\")";
            if (type == "mesh") msg += " (mesh occluders are 3D)";
            ctx.fail(joinPath(path, "type"), msg);
        }
        ObjectReader obj(ctx, j, path, t.keys, "an occluder object");
        if (ctx.dimension == 2) t.parse2(ctx, obj, scene.occluders2);
        else t.parse3(ctx, obj, scene.occluders3);
        return;
    }
    ctx.fail(joinPath(path, "type"), "unknown occluder type \"" + type + "\" (expected one of " + accepted + ")");
}

}  // namespace vantage::scene_json
