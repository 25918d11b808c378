// The strict JSON reading under the scene parser (engine/io/scene.h): located messages
// ("scene.json: occluders[1].radius: expected ..."), objects whose keys are checked, numbers,
// integers and vectors of the scene's dimension, duplicate keys and syntax errors with
// line:column. Internal to engine/io.
#pragma once

#include "engine/error.h"

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>

namespace vantage::scene_json {

using nlohmann::json;

std::string joinPath(const std::string& parent, std::string_view key);  // "a.b" ("b" at the top)
std::string indexPath(const std::string& parent, std::size_t i);         // "a[3]"
std::string numberText(double x);                                        // round-trip JSON number
// Short description of a JSON value for "got ..." in messages.
std::string describe(const json& j);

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

// Parses JSON text strictly (duplicate keys are errors), every error an InputError prefixed with
// `source` (and line:column for syntax errors).
json parseStrictJson(std::string_view jsonText, const std::string& source);

}  // namespace vantage::scene_json
