#include "app/common/lists.h"

#include "engine/error.h"
#include "engine/grid.h"

#include <charconv>
#include <cmath>

namespace vantage::common {

namespace {

// "<option>: <what>" with the option as the error's field.
[[noreturn]] void fail(std::string_view option, const std::string& what) {
    throw InputError(std::string(option), std::string(option), what);
}

// "text" with its double quotes (built by appending: GCC 12's -Wrestrict misfires on
// "\"" + std::string(...)).
std::string quote(std::string_view text) {
    std::string q;
    q.reserve(text.size() + 2);
    q += '"';
    q += text;
    q += '"';
    return q;
}

}  // namespace

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

std::vector<std::string_view> splitCommas(std::string_view s) {
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    while (true) {
        std::size_t comma = s.find(',', start);
        parts.push_back(trim(s.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return parts;
}

std::vector<std::string_view> splitFields(std::string_view line) {
    auto isSep = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == ','; };
    std::vector<std::string_view> fields;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && isSep(line[i])) ++i;
        std::size_t start = i;
        while (i < line.size() && !isSep(line[i])) ++i;
        if (i > start) fields.push_back(line.substr(start, i - start));
    }
    return fields;
}

bool parseNumber(std::string_view text, double& out) {
    if (text.empty()) return false;
    if (text.front() == '+') text.remove_prefix(1);  // from_chars does not take a leading '+'
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, out);
    return ec == std::errc() && ptr == end && std::isfinite(out);
}

double parseNumberOption(std::string_view option, std::string_view text) {
    double v = 0.0;
    if (!parseNumber(trim(text), v)) fail(option, "expected a finite number, got \"" + std::string(text) + "\"");
    return v;
}

std::vector<double> parseNumberList(std::string_view option, std::string_view text, std::size_t minCount,
                                    std::size_t maxCount, const std::string& expected) {
    std::vector<double> v;
    for (std::string_view part : splitCommas(text)) {
        double x = 0.0;
        if (!parseNumber(part, x))
            fail(option, quote(part) + " is not a finite number; expected " + expected + ", got " + quote(text));
        v.push_back(x);
    }
    if (v.size() < minCount || v.size() > maxCount)
        fail(option, "expected " + expected + ", got \"" + std::string(text) + "\"");
    return v;
}

glm::dvec3 parseVectorOption(std::string_view option, std::string_view text, int dim) {
    const std::string expected = "expected " + std::to_string(dim) + " comma-separated numbers (the scene is " +
                                 std::to_string(dim) + "D), got \"" + std::string(text) + "\"";
    auto parts = splitCommas(text);
    if (int(parts.size()) != dim) fail(option, expected);
    glm::dvec3 v(0.0);
    for (int a = 0; a < dim; ++a)
        if (!parseNumber(parts[std::size_t(a)], v[a]))
            fail(option, quote(parts[std::size_t(a)]) + " is not a finite number; " + expected);
    return v;
}

glm::dvec2 parsePairOption(std::string_view option, std::string_view text, const char* what) {
    auto parts = splitCommas(text);
    const std::string expected =
        std::string("expected ") + what + " (two comma-separated numbers), got \"" + std::string(text) + "\"";
    if (parts.size() != 2) fail(option, expected);
    glm::dvec2 v(0.0);
    for (int a = 0; a < 2; ++a)
        if (!parseNumber(parts[std::size_t(a)], v[a]))
            fail(option, quote(parts[std::size_t(a)]) + " is not a finite number; " + expected);
    return v;
}

glm::ivec2 parseCellOption(std::string_view option, std::string_view text) {
    auto parts = splitCommas(text);
    const std::string expected = "expected COL,ROW (two whole numbers of cells), got \"" + std::string(text) + "\"";
    if (parts.size() != 2) fail(option, expected);
    glm::ivec2 v(0);
    for (int a = 0; a < 2; ++a) {
        std::string_view p = parts[std::size_t(a)];
        if (!p.empty() && p.front() == '+') p.remove_prefix(1);
        auto [ptr, ec] = std::from_chars(p.data(), p.data() + p.size(), v[a]);
        if (p.empty() || ec != std::errc() || ptr != p.data() + p.size())
            fail(option, quote(parts[std::size_t(a)]) + " is not a whole number; " + expected);
    }
    return v;
}

glm::ivec3 parseResolutionOption(std::string_view option, std::string_view text, int dim) {
    const std::string expected = "expected N or " + std::string(dim == 2 ? "NX,NY" : "NX,NY,NZ") +
                                 " (whole numbers of nodes per axis, at least 2), got \"" + std::string(text) + "\"";
    auto parts = splitCommas(text);
    if (parts.size() != 1 && int(parts.size()) != dim) fail(option, expected);
    glm::ivec3 n(1);
    for (int a = 0; a < dim; ++a) {
        std::string_view p = parts.size() == 1 ? parts[0] : parts[std::size_t(a)];
        long long v = 0;
        auto [ptr, ec] = std::from_chars(p.data(), p.data() + p.size(), v);
        if (p.empty() || ec != std::errc() || ptr != p.data() + p.size() || v < 2 || v > (1ll << 30))
            fail(option, expected);
        n[a] = int(v);
    }
    std::size_t total = 1;
    for (int a = 0; a < dim; ++a) {
        total *= std::size_t(n[a]);
        if (total > Grid<3>::kMaxNodes)
            fail(option, quote(text) + " gives more than " + std::to_string(Grid<3>::kMaxNodes) +
                             " nodes, the largest grid supported");
    }
    return n;
}

}  // namespace vantage::common
