#include "engine/io/scene_json.h"

#include <algorithm>
#include <set>
#include <utility>
#include <vector>

namespace vantage::scene_json {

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

namespace {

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

// Parses JSON text strictly (duplicate keys are errors), every error an InputError prefixed with
// `source` (and line:column for syntax errors).
json parseStrictJson(std::string_view jsonText, const std::string& src) {
    try {
        DuplicateKeyCheck dup(src);
        return json::parse(jsonText.begin(), jsonText.end(),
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
}

}  // namespace vantage::scene_json
