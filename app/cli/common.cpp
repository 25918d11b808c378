#include "app/cli/common.h"

#include "engine/default_scene.h"
#include "engine/error.h"

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <istream>
#include <ostream>
#include <sstream>
#include <vector>

#include <sys/resource.h>

namespace vantage::cli {

namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

std::vector<std::string_view> splitCommas(std::string_view text) {
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    for (;;) {
        std::size_t comma = text.find(',', start);
        parts.push_back(trim(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return parts;
}

}  // namespace

bool parseNumber(std::string_view text, double& out) {
    if (text.empty()) return false;
    if (text.front() == '+') text.remove_prefix(1);  // from_chars does not take a leading '+'
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, out);
    return ec == std::errc() && ptr == end && std::isfinite(out);
}

std::string format(const char* fmt, ...) {
    va_list args;
    va_start(args, fmt);
    va_list copy;
    va_copy(copy, args);
    int n = std::vsnprintf(nullptr, 0, fmt, copy);
    va_end(copy);
    std::string s(n > 0 ? std::size_t(n) : 0, '\0');
    if (n > 0) std::vsnprintf(s.data(), s.size() + 1, fmt, args);
    va_end(args);
    return s;
}

std::string formatPoint(const glm::dvec3& p, int dim) {
    std::string s = "(";
    for (int a = 0; a < dim; ++a) s += (a ? ", " : "") + format("%.9g", p[a]);
    return s + ")";
}

glm::dvec3 parseVectorOption(std::string_view option, std::string_view text, int dim) {
    const std::string expected = "expected " + std::to_string(dim) + " comma-separated numbers (the scene is " +
                                 std::to_string(dim) + "D), got \"" + std::string(text) + "\"";
    auto parts = splitCommas(text);
    if (int(parts.size()) != dim) throw InputError(std::string(option) + ": " + expected);
    glm::dvec3 v(0.0);
    for (int a = 0; a < dim; ++a)
        if (!parseNumber(parts[std::size_t(a)], v[a]))
            throw InputError(std::string(option) + ": \"" + std::string(parts[std::size_t(a)]) +
                             "\" is not a finite number; " + expected);
    return v;
}

glm::ivec3 parseResolutionOption(std::string_view option, std::string_view text, int dim) {
    const std::string expected = "expected N or " + std::string(dim == 2 ? "NX,NY" : "NX,NY,NZ") +
                                 " (whole numbers of nodes per axis, at least 2), got \"" + std::string(text) + "\"";
    auto parts = splitCommas(text);
    if (parts.size() != 1 && int(parts.size()) != dim) throw InputError(std::string(option) + ": " + expected);
    glm::ivec3 n(1);
    for (int a = 0; a < dim; ++a) {
        std::string_view p = parts.size() == 1 ? parts[0] : parts[std::size_t(a)];
        long long v = 0;
        auto [ptr, ec] = std::from_chars(p.data(), p.data() + p.size(), v);
        if (p.empty() || ec != std::errc() || ptr != p.data() + p.size() || v < 2 || v > (1ll << 30))
            throw InputError(std::string(option) + ": " + expected);
        n[a] = int(v);
    }
    std::size_t total = 1;
    for (int a = 0; a < dim; ++a) {
        total *= std::size_t(n[a]);
        if (total > Grid<3>::kMaxNodes)
            throw InputError(std::string(option) + ": \"" + std::string(text) + "\" gives more than " +
                             std::to_string(Grid<3>::kMaxNodes) + " nodes, the largest grid supported");
    }
    return n;
}

void addSceneOptions(CLI::App& cmd, SceneOptions& opts, bool sceneRequired) {
    auto* scene = cmd.add_option("scene", opts.scenePath,
                                 sceneRequired ? "Scene file (JSON; see assets/scenes/)"
                                               : "Scene file (JSON; see assets/scenes/); default: the built-in city scene");
    scene->type_name("SCENE");
    if (sceneRequired) scene->required();
    cmd.add_option("--observer", opts.observer,
                   "Vantage point X,Y[,Z], overriding the scene's")
        ->type_name("X,Y[,Z]");
    cmd.add_option("--resolution", opts.resolution,
                   "Nodes per axis: N (every axis) or NX,NY[,NZ], overriding the scene's")
        ->type_name("N");
    cmd.add_option("--method", opts.method, "Visibility method: sweep (Algorithm 2.1), pde (Algorithm 2.4) or exact")
        ->check(CLI::IsMember({"sweep", "pde", "exact"}))
        ->type_name("METHOD")
        ->capture_default_str();
}

LoadedScene loadSceneWithOverrides(const SceneOptions& opts) {
    LoadedScene out;
    out.scene = opts.scenePath.empty() ? defaultScene() : loadScene(opts.scenePath);
    Scene& s = out.scene;
    out.observerOrigin = s.source;
    if (!opts.observer.empty()) {
        s.observer = parseVectorOption("--observer", opts.observer, s.dimension);
        out.observerOrigin = "--observer";
    }
    if (!opts.resolution.empty()) {
        s.resolution = parseResolutionOption("--resolution", opts.resolution, s.dimension);
        if (s.dimension == 2) s.resolution.z = 1;
    }
    return out;
}

template <int D>
void checkObserverFrom(const Field<D>& phi, const typename Grid<D>::Vec& observer, const std::string& origin) {
    try {
        checkObserver<D>(phi, observer);
    } catch (const InputError& e) {
        throw InputError(origin + ": " + e.what());
    }
}

template <int D>
void checkObserverExact(const Grid<D>& grid, const Occluders<D>& occ, const typename Grid<D>::Vec& observer,
                        const std::string& origin) {
    glm::dvec3 p(0.0);
    for (int a = 0; a < D; ++a) p[a] = observer[a];
    if (!grid.contains(observer)) {
        glm::dvec3 lo(0.0), hi(0.0);
        auto m = grid.maxCorner();
        for (int a = 0; a < D; ++a) lo[a] = grid.origin[a], hi[a] = m[a];
        throw InputError(origin + ": observer " + formatPoint(p, D) + " is outside the domain " + formatPoint(lo, D) +
                         " .. " + formatPoint(hi, D));
    }
    double v = occ.phi(observer);
    if (v < 0.0)
        throw InputError(origin + ": observer " + formatPoint(p, D) + " is inside an occluder (phi = " +
                         format("%.6g", v) + " < 0); move it into free space");
}

template void checkObserverFrom<2>(const Field<2>&, const Grid<2>::Vec&, const std::string&);
template void checkObserverFrom<3>(const Field<3>&, const Grid<3>::Vec&, const std::string&);
template void checkObserverExact<2>(const Grid<2>&, const Occluders<2>&, const Grid<2>::Vec&, const std::string&);
template void checkObserverExact<3>(const Grid<3>&, const Occluders<3>&, const Grid<3>::Vec&, const std::string&);

void warnIfHuge(std::size_t nodes, std::ostream& err) {
    // Two float fields (phi and psi) per node at least.
    constexpr std::size_t kWarnNodes = std::size_t(1) << 27;  // ~512^3
    if (nodes < kWarnNodes) return;
    double gib = double(nodes) * 2.0 * sizeof(float) / double(1ull << 30);
    err << kWarningPrefix << nodes << " grid nodes: this needs at least " << format("%.1f", gib)
        << " GiB of memory and may take a while\n";
}

double peakRssMb() {
    struct rusage ru {};
    if (getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
    return double(ru.ru_maxrss) / 1024.0;  // Linux: KiB
}

void forEachDataLine(std::istream& in, const std::string& name, const std::function<void(const DataLine&)>& fn) {
    std::string line;
    std::size_t lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        std::string_view body(line);
        if (auto hash = body.find('#'); hash != std::string_view::npos) body = body.substr(0, hash);
        std::vector<std::string_view> tokens = splitFields(body);
        if (tokens.empty()) continue;
        fn(DataLine{std::move(tokens), line, lineNo, name + ":" + std::to_string(lineNo) + ": "});
    }
    if (in.bad()) throw InputError(name + ": read error");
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

}  // namespace vantage::cli
