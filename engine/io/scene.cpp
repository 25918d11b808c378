#include "engine/io/scene.h"

#include "engine/error.h"
#include "engine/io/mesh_source.h"  // fitDomainToMeshes, isMeshFile, meshScene
#include "engine/io/scene_json.h"
#include "engine/io/scene_occluders.h"
#include "engine/io/scene_rays.h"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace vantage {

using namespace scene_json;

Scene parseScene(std::string_view jsonText, const std::string& sourceName) {
    const std::string& src = sourceName;
    if (jsonText.find_first_not_of(" \t\r\n") == std::string_view::npos)
        throw InputError(src + ": file is empty (expected a JSON scene object)");

    const json root = parseStrictJson(jsonText, src);

    Context ctx{src};
    if (!root.is_object()) ctx.fail("", "expected a JSON object at the top level, got " + describe(root));
    ObjectReader top(ctx, root, "",
                     {"dimension", "description", "domain", "resolution", "occluders", "observer", "rays", "group_scale"},
                     "a scene object");

    Scene scene;
    scene.source = src;

    // dimension first: it fixes the length of every vector.
    const json& dim = top.required("dimension", "2 or 3");
    std::int64_t d = ctx.integer(dim, "dimension", "2 or 3");
    if (d != 2 && d != 3) ctx.fail("dimension", "expected 2 or 3, got " + describe(dim));
    scene.dimension = ctx.dimension = int(d);
    const int D = scene.dimension;

    if (const json* desc = top.optional("description")) {
        if (!desc->is_string()) ctx.fail("description", "expected a string, got " + describe(*desc));
        scene.description = desc->get<std::string>();
    }

    scene.domainMin = glm::dvec3(0.0);
    scene.domainMax = glm::dvec3(1.0);
    if (const json* dom = top.optional("domain")) {
        ObjectReader domain(ctx, *dom, "domain", {"min", "max"}, "an object {\"min\": [...], \"max\": [...]}");
        scene.domainMin = ctx.vector(domain.required("min", "the low corner"), "domain.min", "the low corner");
        scene.domainMax = ctx.vector(domain.required("max", "the high corner"), "domain.max", "the high corner");
        checkMinMax(ctx, "domain", scene.domainMin, scene.domainMax);
    }
    if (D == 2) {
        scene.domainMin.z = 0.0;
        scene.domainMax.z = 1.0;
    }

    scene.resolution = glm::ivec3(129);
    if (const json* res = top.optional("resolution")) {
        const char* expected = "a whole number of nodes per axis (at least 2)";
        std::int64_t n[3] = {129, 129, 129};
        if (res->is_array()) {
            if (int(res->size()) != D)
                ctx.fail("resolution", "expected a number of nodes or an array of " + std::to_string(D) +
                                           " of them (the scene is " + std::to_string(D) + "D), got " +
                                           describe(*res));
            for (int a = 0; a < D; ++a)
                n[a] = ctx.integer((*res)[std::size_t(a)], indexPath("resolution", std::size_t(a)), expected);
        } else {
            std::int64_t v = ctx.integer(*res, "resolution", expected);
            for (int a = 0; a < D; ++a) n[a] = v;
        }
        std::uint64_t total = 1;
        for (int a = 0; a < D; ++a) {
            std::string path = res->is_array() ? indexPath("resolution", std::size_t(a)) : "resolution";
            if (n[a] < 2) ctx.fail(path, "expected at least 2 nodes per axis, got " + std::to_string(n[a]));
            if (n[a] > std::int64_t(Grid<3>::kMaxNodes / 2))
                ctx.fail(path, std::to_string(n[a]) + " nodes on one axis is more than a grid can hold (at most " +
                                   std::to_string(Grid<3>::kMaxNodes) + " nodes in all)");
            if (total * std::uint64_t(n[a]) > Grid<3>::kMaxNodes) {
                std::string dims;
                for (int b = 0; b < D; ++b) dims += (b ? " x " : "") + std::to_string(n[b]);
                ctx.fail("resolution", dims + " nodes is more than the limit of " +
                                           std::to_string(Grid<3>::kMaxNodes) + " nodes");
            }
            total *= std::uint64_t(n[a]);
        }
        for (int a = 0; a < D; ++a) scene.resolution[a] = int(n[a]);
    }
    if (D == 2) scene.resolution.z = 1;

    if (const json* occ = top.optional("occluders")) {
        if (!occ->is_array()) ctx.fail("occluders", "expected an array of occluder objects, got " + describe(*occ));
        for (std::size_t i = 0; i < occ->size(); ++i)
            parseOccluder(ctx, (*occ)[i], indexPath("occluders", i), scene);
    }
    if (D == 3 && !scene.occluders3.heightfields.empty()) {
        defaultHeightfieldGrid(ctx, scene, top.optional("domain") != nullptr, top.optional("resolution") != nullptr);
    } else if (D == 3 && !scene.occluders3.meshes.empty() && !top.optional("domain")) {
        // Meshes and no domain: fit them as a dropped mesh is (meshScene): their box grown by 15 %,
        // cubic cells, "resolution" N (default 129) nodes along the longest axis; a resolution
        // array is kept as given.
        const json* res = top.optional("resolution");
        fitDomainToMeshes(scene, res && res->is_array() ? 0 : scene.resolution.x);
    }

    const std::string observerWhat = std::string("the vantage point, an array of ") + std::to_string(D) + " numbers";
    scene.observer = ctx.vector(top.required("observer", observerWhat), "observer", "the vantage point");
    if (const json* rays = top.optional("rays")) parseRays(ctx, *rays, "rays", scene);  // engine/io/scene_rays.h

    // Grouping by scale (§2.5, engine/grouping.h): "group_scale": S, or {"scale": S, "vanish": V,
    // "per_distance": A}; the scale grows with the distance from this observer.
    if (const json* gs = top.optional("group_scale")) {
        GroupingOptions g;
        auto length = [&](const json& j, const std::string& path) {
            const double v = ctx.number(j, path, "a length >= 0");
            if (v < 0.0) ctx.fail(path, "expected a length >= 0, got " + describe(j));
            return v;
        };
        if (gs->is_object()) {
            ObjectReader group(ctx, *gs, "group_scale", {"scale", "vanish", "per_distance"},
                               "a length or an object {\"scale\": S, \"vanish\": V, \"per_distance\": A}");
            g.scale = length(group.required("scale", "the dilation S, a length"), "group_scale.scale");
            if (const json* v = group.optional("vanish")) g.vanish = length(*v, "group_scale.vanish");
            if (const json* a = group.optional("per_distance")) g.perDistance = length(*a, "group_scale.per_distance");
        } else {
            g.scale = length(*gs, "group_scale");
        }
        g.origin = scene.observer;
        scene.occluders2.grouping = g;
        scene.occluders3.grouping = g;
    }
    return scene;
}

Scene loadScene(const std::string& path) {
    // A bare mesh file (.obj .ply .stl .off): the scene around it, as the viewer opens a dropped
    // mesh (meshScene: the mesh the only occluder, the domain fitted, the observer beside it).
    if (isMeshFile(path)) return meshScene(path);
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::exists(fs::path(path), ec)) throw InputError(path + ": scene file not found");
    if (fs::is_directory(fs::path(path), ec)) throw InputError(path + ": is a directory, expected a scene file");
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        int err = errno;
        throw InputError(path + ": cannot open scene file: " + std::strerror(err));
    }
    std::ostringstream buf;
    buf << in.rdbuf();
    if (in.bad()) throw InputError(path + ": cannot read scene file");
    return parseScene(buf.str(), path);
}

}  // namespace vantage
