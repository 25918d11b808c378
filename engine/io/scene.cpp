#include "engine/io/scene.h"

#include "engine/error.h"
#include "engine/io/heightfield_source.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <variant>
#include <vector>

namespace vantage {

using nlohmann::json;

namespace {

// ---- messages ---------------------------------------------------------------------------------

std::string joinPath(const std::string& parent, std::string_view key) {
    return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}
std::string indexPath(const std::string& parent, std::size_t i) {
    return parent + "[" + std::to_string(i) + "]";
}

std::string numberText(double x) { return json(x).dump(); }

// Short description of a JSON value for "got ..." in messages.
std::string describe(const json& j) {
    switch (j.type()) {
        case json::value_t::null: return "null";
        case json::value_t::object: return "an object";
        case json::value_t::array: return "an array of " + std::to_string(j.size());
        case json::value_t::boolean: return j.get<bool>() ? "true" : "false";
        default: {
            std::string s = j.dump();
            if (s.size() > 40) s = s.substr(0, 37) + "...";
            return s;
        }
    }
}

// Parsing context: the source name and a way to fail with a located message.
struct Context {
    const std::string& source;
    int dimension = 3;

    [[noreturn]] void fail(const std::string& path, const std::string& what) const {
        if (path.empty()) throw InputError(source + ": " + what);
        throw InputError(path, source + ": " + path, what);
    }

    double number(const json& j, const std::string& path, const char* expected = "a number") const {
        if (!j.is_number()) fail(path, std::string("expected ") + expected + ", got " + describe(j));
        double v = j.get<double>();
        if (!std::isfinite(v)) fail(path, std::string("expected ") + expected + ", got a non-finite number");
        return v;
    }

    // An integer (a float with an integral value is accepted), as int64 saturated to +-2^62.
    std::int64_t integer(const json& j, const std::string& path, const char* expected) const {
        constexpr std::int64_t kBig = std::int64_t(1) << 62;
        if (j.is_number_unsigned()) {
            std::uint64_t u = j.get<std::uint64_t>();
            return u > std::uint64_t(kBig) ? kBig : std::int64_t(u);
        }
        if (j.is_number_integer()) return std::clamp<std::int64_t>(j.get<std::int64_t>(), -kBig, kBig);
        if (j.is_number_float()) {
            double v = j.get<double>();
            if (std::isfinite(v) && v == std::floor(v))
                return std::int64_t(std::clamp(v, -double(kBig), double(kBig)));
        }
        fail(path, std::string("expected ") + expected + ", got " + describe(j));
    }

    // An array of exactly `dimension` numbers.
    glm::dvec3 vector(const json& j, const std::string& path, const char* what) const {
        const int D = dimension;
        if (!j.is_array() || int(j.size()) != D)
            fail(path, "expected " + std::string(what) + ", an array of " + std::to_string(D) +
                           " numbers (the scene is " + std::to_string(D) + "D), got " + describe(j));
        glm::dvec3 v(0.0);
        for (int a = 0; a < D; ++a) v[a] = number(j[std::size_t(a)], indexPath(path, std::size_t(a)));
        return v;
    }
};

// An object whose keys are checked against an allowed list.
class ObjectReader {
public:
    ObjectReader(const Context& ctx, const json& j, std::string path,
                 std::initializer_list<std::string_view> allowed, const char* what)
        : ctx_(ctx), j_(j), path_(std::move(path)) {
        if (!j.is_object()) ctx.fail(path_, std::string("expected ") + what + ", got " + describe(j));
        for (auto it = j.begin(); it != j.end(); ++it) {
            if (std::find(allowed.begin(), allowed.end(), std::string_view(it.key())) != allowed.end())
                continue;
            std::string list;
            for (std::string_view k : allowed) list += (list.empty() ? "\"" : ", \"") + std::string(k) + "\"";
            ctx.fail(joinPath(path_, it.key()), "unknown key (allowed here: " + list + ")");
        }
    }

    const json* optional(std::string_view key) const {
        auto it = j_.find(std::string(key));
        return it == j_.end() ? nullptr : &*it;
    }
    const json& required(std::string_view key, const std::string& what) const {
        if (const json* v = optional(key)) return *v;
        std::string where = path_.empty() ? "" : path_;
        ctx_.fail(where, "missing required key \"" + std::string(key) + "\" (" + what + ")");
    }
    std::string path(std::string_view key) const { return joinPath(path_, key); }
    const std::string& path() const { return path_; }

private:
    const Context& ctx_;
    const json& j_;
    std::string path_;
};

// ---- occluder types ---------------------------------------------------------------------------
// One entry per "type". A new kind of occluder adds a parse function and a row in kOccluderTypes.

template <int D>
typename Grid<D>::Vec toVec(const glm::dvec3& v) {
    typename Grid<D>::Vec r;
    for (int a = 0; a < D; ++a) r[a] = v[a];
    return r;
}

void checkMinMax(const Context& ctx, const std::string& path, const glm::dvec3& lo,
                 const glm::dvec3& hi) {
    for (int a = 0; a < ctx.dimension; ++a)
        if (!(hi[a] > lo[a]))
            ctx.fail(path, "max[" + std::to_string(a) + "] (" + numberText(hi[a]) +
                               ") must be greater than min[" + std::to_string(a) + "] (" +
                               numberText(lo[a]) + ")");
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
};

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
            ctx.fail(joinPath(path, "type"), msg);
        }
        ObjectReader obj(ctx, j, path, t.keys, "an occluder object");
        if (ctx.dimension == 2) t.parse2(ctx, obj, scene.occluders2);
        else t.parse3(ctx, obj, scene.occluders3);
        return;
    }
    ctx.fail(joinPath(path, "type"), "unknown occluder type \"" + type + "\" (expected one of " + accepted + ")");
}

// ---- syntax -----------------------------------------------------------------------------------

// 1-based line and column of the byte at `offset` (0-based) in `text`.
std::pair<std::size_t, std::size_t> lineColumn(std::string_view text, std::size_t offset) {
    offset = std::min(offset, text.size());
    std::size_t line = 1, lineStart = 0;
    for (std::size_t i = 0; i < offset; ++i)
        if (text[i] == '\n') {
            ++line;
            lineStart = i + 1;
        }
    return {line, offset - lineStart + 1};
}

// nlohmann's parse_error message without its "[json.exception...] parse error at ...: " prefix.
std::string syntaxReason(const std::string& what) {
    for (const char* marker : {"syntax error", "invalid"}) {
        auto pos = what.find(marker);
        if (pos != std::string::npos) return what.substr(pos);
    }
    auto pos = what.rfind(": ");
    return pos == std::string::npos ? what : what.substr(pos + 2);
}

// Rejects duplicate keys (nlohmann keeps the last one silently) with the key's JSON path.
class DuplicateKeyCheck {
public:
    explicit DuplicateKeyCheck(const std::string& source) : source_(source) {}

    bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
        using E = json::parse_event_t;
        switch (event) {
            case E::object_start:
            case E::array_start: {
                Frame f;
                f.isArray = event == E::array_start;
                f.path = childPath();
                frames_.push_back(std::move(f));
                break;
            }
            case E::object_end:
            case E::array_end:
                if (!frames_.empty()) frames_.pop_back();
                break;
            case E::key: {
                Frame& top = frames_.back();
                std::string key = parsed.get<std::string>();
                if (!top.keys.insert(key).second) {
                    const std::string path = joinPath(top.path, key);
                    throw InputError(path, source_ + ": " + path, "duplicate key");
                }
                top.pendingKey = std::move(key);
                break;
            }
            case E::value:
                if (!frames_.empty() && frames_.back().isArray) ++frames_.back().nextIndex;
                break;
        }
        return true;
    }

private:
    struct Frame {
        bool isArray = false;
        std::string path;
        std::size_t nextIndex = 0;
        std::set<std::string> keys;
        std::string pendingKey;
    };
    std::string childPath() {
        if (frames_.empty()) return "";
        Frame& top = frames_.back();
        if (top.isArray) return indexPath(top.path, top.nextIndex++);
        return joinPath(top.path, top.pendingKey);
    }

    const std::string& source_;
    std::vector<Frame> frames_;
};

}  // namespace

// ---- parsing ----------------------------------------------------------------------------------

Scene parseScene(std::string_view jsonText, const std::string& sourceName) {
    const std::string& src = sourceName;
    if (jsonText.find_first_not_of(" \t\r\n") == std::string_view::npos)
        throw InputError(src + ": file is empty (expected a JSON scene object)");

    json root;
    try {
        DuplicateKeyCheck dup(src);
        root = json::parse(jsonText.begin(), jsonText.end(),
                           [&dup](int depth, json::parse_event_t ev, json& parsed) {
                               return dup(depth, ev, parsed);
                           });
    } catch (const json::parse_error& e) {
        // e.byte counts the bytes read up to and including the offending one.
        std::size_t offset = e.byte > 0 ? e.byte - 1 : 0;
        auto [line, col] = lineColumn(jsonText, offset);
        std::string reason = syntaxReason(e.what());
        if (offset >= jsonText.size()) reason = "unexpected end of file (truncated?): " + reason;
        throw InputError(src + ":" + std::to_string(line) + ":" + std::to_string(col) +
                         ": JSON syntax error: " + reason);
    } catch (const json::out_of_range& e) {
        // A number literal too large for a double (e.g. 1e400): "number overflow parsing '1e400'".
        std::string what = e.what();
        std::string where = src;
        auto q1 = what.find('\''), q2 = what.rfind('\'');
        if (q1 != std::string::npos && q2 > q1) {
            auto pos = jsonText.find(what.substr(q1 + 1, q2 - q1 - 1));
            if (pos != std::string_view::npos) {
                auto [line, col] = lineColumn(jsonText, pos);
                where += ":" + std::to_string(line) + ":" + std::to_string(col);
            }
            what = "number out of range: " + what.substr(q1);
        }
        throw InputError(where + ": " + what);
    }

    Context ctx{src};
    if (!root.is_object()) ctx.fail("", "expected a JSON object at the top level, got " + describe(root));
    ObjectReader top(ctx, root, "",
                     {"dimension", "description", "domain", "resolution", "occluders", "observer"},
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
    if (D == 3 && !scene.occluders3.heightfields.empty())
        defaultHeightfieldGrid(ctx, scene, top.optional("domain") != nullptr, top.optional("resolution") != nullptr);

    const std::string observerWhat = std::string("the vantage point, an array of ") + std::to_string(D) + " numbers";
    scene.observer = ctx.vector(top.required("observer", observerWhat), "observer", "the vantage point");
    return scene;
}

Scene loadScene(const std::string& path) {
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

// ---- writing ----------------------------------------------------------------------------------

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
        if (!prims.empty() && !(D == 3 && !s.occluders3.heightfields.empty())) o << "\n  ";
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
        o << "\n  ";
    }
    o << "]\n}\n";
    return o.str();
}

}  // namespace vantage
