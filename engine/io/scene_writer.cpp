#include "engine/io/scene.h"

#include "engine/io/scene_json.h"
#include "engine/io/scene_rays.h"

#include <sstream>
#include <stdexcept>
#include <variant>

namespace vantage {

using scene_json::json;
using scene_json::numberText;

std::string sceneToJson(const Scene& s) {
    const int D = s.dimension;
    auto vec = [D](const glm::dvec3& v) {
        std::string t = "[";
        for (int a = 0; a < D; ++a) t += (a ? ", " : "") + numberText(v[a]);
        return t + "]";
    };
    std::ostringstream o;
    o << "{\n";
    o << "  \"dimension\": " << D << ",\n";
    if (!s.description.empty()) o << "  \"description\": " << json(s.description).dump() << ",\n";
    o << "  \"domain\": {\"min\": " << vec(s.domainMin) << ", \"max\": " << vec(s.domainMax) << "},\n";
    bool uniform = true;
    for (int a = 1; a < D; ++a) uniform = uniform && s.resolution[a] == s.resolution[0];
    o << "  \"resolution\": ";
    if (uniform) o << s.resolution[0];
    else {
        o << "[";
        for (int a = 0; a < D; ++a) o << (a ? ", " : "") << s.resolution[a];
        o << "]";
    }
    o << ",\n";
    o << "  \"observer\": " << vec(s.observer) << ",\n";
    o << scene_json::raysJsonLine(s.rays, D);
    if (const GroupingOptions& g = D == 2 ? s.occluders2.grouping : s.occluders3.grouping; g.enabled()) {
        o << "  \"group_scale\": {\"scale\": " << numberText(g.scale);
        if (g.vanish >= 0.0) o << ", \"vanish\": " << numberText(g.vanish);
        if (g.perDistance > 0.0) o << ", \"per_distance\": " << numberText(g.perDistance);
        o << "},\n";
    }
    o << "  \"occluders\": [";
    auto writePrims = [&](const auto& prims) {
        for (std::size_t i = 0; i < prims.size(); ++i) {
            o << (i ? ",\n    " : "\n    ");
            std::visit(
                [&](const auto& p) {
                    glm::dvec3 a(0.0), b(0.0);
                    if constexpr (requires { p.radius; }) {
                        for (int k = 0; k < D; ++k) a[k] = p.center[k];
                        o << "{\"type\": \"" << (D == 2 ? "circle" : "sphere") << "\", \"center\": " << vec(a)
                          << ", \"radius\": " << numberText(p.radius) << "}";
                    } else {
                        for (int k = 0; k < D; ++k) a[k] = p.min[k], b[k] = p.max[k];
                        o << "{\"type\": \"box\", \"min\": " << vec(a) << ", \"max\": " << vec(b) << "}";
                    }
                },
                prims[i]);
        }
        if (!prims.empty() && !(D == 3 && (!s.occluders3.heightfields.empty() || !s.occluders3.meshes.empty())))
            o << "\n  ";
    };
    if (D == 2) writePrims(s.occluders2.primitives);
    else writePrims(s.occluders3.primitives);
    if (D == 3 && !s.occluders3.heightfields.empty()) {
        for (std::size_t i = 0; i < s.occluders3.heightfields.size(); ++i) {
            const HeightfieldOccluder& hf = s.occluders3.heightfields[i];
            const auto& src = hf.source;
            if (src.file.empty())
                throw std::invalid_argument("sceneToJson: a heightfield built in code has no file to write");
            o << (i || !s.occluders3.primitives.empty() ? ",\n    " : "\n    ") << "{\"type\": \"heightfield\", \"file\": " << json(src.file).dump()
              << ", \"origin\": " << vec(hf.origin);
            if (src.verticalScale != 1.0) o << ", \"vertical_scale\": " << numberText(src.verticalScale);
            if (src.cellSize > 0.0) o << ", \"cell_size\": " << numberText(src.cellSize);
            if (src.crop[2] > 0)
                o << ", \"crop\": [" << src.crop[0] << ", " << src.crop[1] << ", " << src.crop[2] << ", "
                  << src.crop[3] << "]";
            if (src.stride != 1) o << ", \"stride\": " << src.stride;
            o << "}";
        }
        if (s.occluders3.meshes.empty()) o << "\n  ";
    }
    if (D == 3 && !s.occluders3.meshes.empty()) {
        bool first = s.occluders3.primitives.empty() && s.occluders3.heightfields.empty();
        auto vec3 = [](const glm::dvec3& v) {
            std::string t("[");
            t += numberText(v.x);
            t += ", ";
            t += numberText(v.y);
            t += ", ";
            t += numberText(v.z);
            t += "]";
            return t;
        };
        for (const MeshOccluder& m : s.occluders3.meshes) {
            const auto& src = m.source;
            if (src.file.empty()) throw std::invalid_argument("sceneToJson: a mesh built in code has no file to write");
            o << (first ? "\n    " : ",\n    ") << "{\"type\": \"mesh\", \"file\": " << json(src.file).dump();
            first = false;
            if (src.scale != 1.0) o << ", \"scale\": " << numberText(src.scale);
            if (src.translate != glm::dvec3(0.0)) o << ", \"translate\": " << vec3(src.translate);
            if (src.rotate != glm::dvec3(0.0)) o << ", \"rotate\": " << vec3(src.rotate);
            o << "}";
        }
        o << "\n  ";
    }
    o << "]\n}\n";
    return o.str();
}

}  // namespace vantage
