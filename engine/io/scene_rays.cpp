#include "engine/io/scene_rays.h"

namespace vantage::scene_json {

void parseRays(const Context& ctx, const json& j, const std::string& path, Scene& scene) {
    const char* what = "a ray field object {\"type\": \"straight\" | \"arc\" | \"index\", ...}";
    if (!j.is_object()) ctx.fail(path, std::string("expected ") + what + ", got " + describe(j));
    const auto t = j.find("type");
    if (t == j.end()) ctx.fail(path, "missing required key \"type\" (\"straight\", \"arc\" or \"index\")");
    if (!t->is_string()) ctx.fail(joinPath(path, "type"), "expected \"straight\", \"arc\" or \"index\", got " + describe(*t));
    const std::string type = t->get<std::string>();
    RayField f;
    if (type == "straight") {
        ObjectReader obj(ctx, j, path, {"type"}, what);
    } else if (type == "arc") {
        ObjectReader obj(ctx, j, path, {"type", "curvature", "toward"}, what);
        f.type = RayField::Type::Arc;
        const json& k = obj.required("curvature", "the rays' curvature, a number >= 0");
        f.curvature = ctx.number(k, obj.path("curvature"), "a number >= 0 (1 / radius)");
        if (f.curvature < 0.0) ctx.fail(obj.path("curvature"), "expected a number >= 0 (1 / radius), got " + describe(k));
        f.toward = glm::dvec3(0.0);
        f.toward[ctx.dimension - 1] = -1.0;
        if (const json* u = obj.optional("toward")) {
            f.toward = ctx.vector(*u, obj.path("toward"), "the direction the rays bend toward");
            double l2 = 0.0;
            for (int a = 0; a < ctx.dimension; ++a) l2 += f.toward[a] * f.toward[a];
            if (!(l2 > 0.0)) ctx.fail(obj.path("toward"), "expected a direction of non-zero length, got " + describe(*u));
        }
    } else if (type == "index") {
        ObjectReader obj(ctx, j, path, {"type", "gradient", "n0"}, what);
        f.type = RayField::Type::Index;
        f.gradient = ctx.vector(obj.required("gradient", "grad n, the refractive index's gradient"), obj.path("gradient"),
                                "the refractive index's gradient");
        if (const json* n = obj.optional("n0")) {
            f.n0 = ctx.number(*n, obj.path("n0"), "a positive number");
            if (!(f.n0 > 0.0)) ctx.fail(obj.path("n0"), "expected a positive number, got " + describe(*n));
        }
    } else {
        ctx.fail(joinPath(path, "type"), "expected \"straight\", \"arc\" or \"index\", got " + describe(*t));
    }
    scene.rays = f;
}

std::string raysJsonLine(const RayField& f, int D) {
    auto vec = [D](const glm::dvec3& v) {
        std::string t = "[";
        for (int a = 0; a < D; ++a) t += (a ? ", " : "") + numberText(v[a]);
        return t + "]";
    };
    switch (f.type) {
        case RayField::Type::Straight: return "";
        case RayField::Type::Arc:
            return "  \"rays\": {\"type\": \"arc\", \"curvature\": " + numberText(f.curvature) +
                   ", \"toward\": " + vec(f.toward) + "},\n";
        case RayField::Type::Index:
            return "  \"rays\": {\"type\": \"index\", \"gradient\": " + vec(f.gradient) + ", \"n0\": " +
                   numberText(f.n0) + "},\n";
    }
    return "";
}

}  // namespace vantage::scene_json
