// Trajectory files and cumulative visibility (engine/trajectory.h; paper §3, Fig. 13).
#include "engine/trajectory.h"

#include "engine/error.h"
#include "engine/io/atomic_file.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

namespace vantage {

namespace {

// One line of a trajectory file, split into its number fields.
struct Line {
    std::string_view text;  // without the end of line (and a trailing '\r')
    int number = 0;         // 1-based
};

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trimmed(std::string_view s) {
    while (!s.empty() && isBlank(s.front())) s.remove_prefix(1);
    while (!s.empty() && isBlank(s.back())) s.remove_suffix(1);
    return s;
}

// Fields separated by blanks and/or commas (empty fields skipped, so "1, 2" is two fields).
std::vector<std::string_view> fieldsOf(std::string_view s) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (isBlank(s[i]) || s[i] == ',')) ++i;
        const std::size_t b = i;
        while (i < s.size() && !isBlank(s[i]) && s[i] != ',') ++i;
        if (i > b) out.push_back(s.substr(b, i - b));
    }
    return out;
}

enum class NumberStatus { Ok, NotANumber, NotFinite };

NumberStatus parseField(std::string_view f, double& out) {
    std::string_view s = f;
    if (!s.empty() && s.front() == '+') {  // from_chars takes no '+'; "+-1" is no number
        s.remove_prefix(1);
        if (s.empty() || s.front() == '-' || s.front() == '+') return NumberStatus::NotANumber;
    }
    if (s.empty()) return NumberStatus::NotANumber;
    const char* end = s.data() + s.size();
    auto [p, ec] = std::from_chars(s.data(), end, out);
    if (p != end) return NumberStatus::NotANumber;
    if (ec == std::errc::result_out_of_range) {
        // Overflow ("1e999") is not finite; underflow ("1e-999") is a tiny number: strtod says which.
        out = std::strtod(std::string(s).c_str(), nullptr);
        return std::isfinite(out) ? NumberStatus::Ok : NumberStatus::NotFinite;
    }
    if (ec != std::errc()) return NumberStatus::NotANumber;
    if (!std::isfinite(out)) return NumberStatus::NotFinite;  // "nan", "inf"
    return NumberStatus::Ok;
}

std::string formatTime(double t) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", t);
    return buf;
}

// Calls fn(line, numbers) for every line that is not blank or a '#' comment, after checking the
// count of numbers (minCount .. maxCount, `expected` names them), that each is a finite number,
// and that the times (the first number) increase.
template <class Fn>
void forEachSample(std::string_view text, const std::string& name, std::size_t minCount, std::size_t maxCount,
                   const std::string& expected, Fn&& fn) {
    int number = 0;
    double lastT = 0.0;
    int lastLine = 0;
    std::size_t pos = 0;
    while (pos < text.size()) {
        std::size_t eol = text.find('\n', pos);
        if (eol == std::string_view::npos) eol = text.size();
        std::string_view raw = text.substr(pos, eol - pos);
        pos = eol + 1;
        ++number;
        if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
        const std::string_view body = trimmed(raw);
        if (body.empty() || body.front() == '#') continue;
        const std::string where = name + ":" + std::to_string(number) + ": ";
        const std::vector<std::string_view> fields = fieldsOf(body);
        if (fields.size() < minCount || fields.size() > maxCount)
            throw InputError(where + "expected \"" + expected + "\" (" +
                             (minCount == maxCount ? std::to_string(minCount)
                                                   : std::to_string(minCount) + " or " + std::to_string(maxCount)) +
                             " numbers), got " + std::to_string(fields.size()) + " value" +
                             (fields.size() == 1 ? "" : "s") + ": \"" + std::string(body) + "\"");
        double v[8] = {};
        for (std::size_t k = 0; k < fields.size(); ++k) {
            const NumberStatus st = parseField(fields[k], v[k]);
            if (st == NumberStatus::NotANumber)
                throw InputError(where + "expected a number, got \"" + std::string(fields[k]) + "\" in \"" +
                                 std::string(body) + "\"");
            if (st == NumberStatus::NotFinite)
                throw InputError(where + "expected a finite number, got \"" + std::string(fields[k]) + "\" in \"" +
                                 std::string(body) + "\"");
        }
        if (lastLine > 0 && !(v[0] > lastT))
            throw InputError(where + "expected a time greater than " + formatTime(lastT) + " (line " +
                             std::to_string(lastLine) + "), got \"" + std::string(fields[0]) + "\" in \"" +
                             std::string(body) + "\"");
        lastT = v[0];
        lastLine = number;
        fn(number, fields.size(), v);
    }
}

std::string readWholeFile(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw InputError(path + ": cannot open trajectory file: is a directory");
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        const int e = errno;
        throw InputError(path + ": cannot open trajectory file: " + std::strerror(e ? e : ENOENT));
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw InputError(path + ": cannot open trajectory file: read error");
    return ss.str();
}

template <int D>
std::string sampleNames() {
    return D == 2 ? "t x y" : "t x y z";
}

void appendNumber(std::string& s, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    s += buf;
}

// The checks of the writers: samples, finite numbers, increasing times.
void checkSampleForWrite(std::size_t k, double t, const double* xs, int nx, double previousT) {
    bool finite = std::isfinite(t);
    for (int a = 0; a < nx; ++a) finite = finite && std::isfinite(xs[a]);
    if (!finite)
        throw InputError("trajectory", "trajectory", "sample " + std::to_string(k) + " has a number that is not finite");
    if (k > 0 && !(t > previousT))
        throw InputError("trajectory", "trajectory",
                         "sample " + std::to_string(k) + ": time " + formatTime(t) +
                             " is not greater than the previous sample's " + formatTime(previousT));
}

}  // namespace

template <int D>
Trajectory<D> parseTrajectory(std::string_view text, const std::string& name) {
    Trajectory<D> out;
    forEachSample(text, name, D + 1, D + 1, sampleNames<D>(), [&](int line, std::size_t, const double* v) {
        TrajectorySample<D> s;
        s.t = v[0];
        for (int a = 0; a < D; ++a) s.position[a] = v[1 + a];
        s.line = line;
        out.push_back(s);
    });
    if (out.empty()) throw InputError(name + ": no samples (expected lines \"" + sampleNames<D>() + "\")");
    return out;
}

template <int D>
Trajectory<D> readTrajectory(const std::string& path) {
    return parseTrajectory<D>(readWholeFile(path), path);
}

std::vector<TerrainTrajectorySample> parseTerrainTrajectory(std::string_view text, const std::string& name) {
    std::vector<TerrainTrajectorySample> out;
    forEachSample(text, name, 3, 4, "t x y [height]", [&](int line, std::size_t count, const double* v) {
        TerrainTrajectorySample s;
        s.t = v[0];
        s.x = v[1];
        s.y = v[2];
        if (count == 4) s.height = v[3];
        s.line = line;
        out.push_back(s);
    });
    if (out.empty()) throw InputError(name + ": no samples (expected lines \"t x y [height]\")");
    return out;
}

std::vector<TerrainTrajectorySample> readTerrainTrajectory(const std::string& path) {
    return parseTerrainTrajectory(readWholeFile(path), path);
}

template <int D>
std::string formatTrajectory(const Trajectory<D>& trajectory) {
    if (trajectory.empty()) throw InputError("trajectory", "trajectory", "no samples to write");
    std::string s = "# " + sampleNames<D>() + "\n";
    for (std::size_t k = 0; k < trajectory.size(); ++k) {
        const auto& p = trajectory[k];
        double xs[D];
        for (int a = 0; a < D; ++a) xs[a] = p.position[a];
        checkSampleForWrite(k, p.t, xs, D, k > 0 ? trajectory[k - 1].t : 0.0);
        appendNumber(s, p.t);
        for (int a = 0; a < D; ++a) {
            s += ' ';
            appendNumber(s, xs[a]);
        }
        s += '\n';
    }
    return s;
}

template <int D>
void writeTrajectory(const Trajectory<D>& trajectory, const std::string& path) {
    writeFileAtomic(path, formatTrajectory<D>(trajectory));  // checked before the file is touched
}

std::string formatTerrainTrajectory(const std::vector<TerrainTrajectorySample>& trajectory) {
    if (trajectory.empty()) throw InputError("trajectory", "trajectory", "no samples to write");
    std::string s = "# t x y [height]\n";
    for (std::size_t k = 0; k < trajectory.size(); ++k) {
        const auto& p = trajectory[k];
        const double xs[3] = {p.x, p.y, p.height.value_or(0.0)};
        checkSampleForWrite(k, p.t, xs, 3, k > 0 ? trajectory[k - 1].t : 0.0);
        appendNumber(s, p.t);
        for (int a = 0; a < (p.height ? 3 : 2); ++a) {
            s += ' ';
            appendNumber(s, xs[a]);
        }
        s += '\n';
    }
    return s;
}

void writeTerrainTrajectory(const std::vector<TerrainTrajectorySample>& trajectory, const std::string& path) {
    writeFileAtomic(path, formatTerrainTrajectory(trajectory));
}

namespace {

template <int D>
void requireSamples(const Trajectory<D>& trajectory, double t) {
    if (trajectory.empty()) throw InputError("trajectory", "trajectory", "no samples");
    if (!std::isfinite(t))
        throw InputError("trajectory", "trajectory", "time: expected a finite number, got " + formatTime(t));
}

// The index i of the segment [i, i+1] for time t: the one containing t, the segment that starts
// at a sample time, the first / last one outside. Needs at least 2 samples.
template <int D>
std::size_t segmentAt(const Trajectory<D>& trajectory, double t) {
    auto it = std::upper_bound(trajectory.begin(), trajectory.end(), t,
                               [](double v, const TrajectorySample<D>& s) { return v < s.t; });
    std::ptrdiff_t i = std::distance(trajectory.begin(), it) - 1;
    return std::size_t(std::clamp<std::ptrdiff_t>(i, 0, std::ptrdiff_t(trajectory.size()) - 2));
}

}  // namespace

template <int D>
typename Grid<D>::Vec trajectoryPosition(const Trajectory<D>& trajectory, double t) {
    requireSamples(trajectory, t);
    if (t <= trajectory.front().t) return trajectory.front().position;
    if (t >= trajectory.back().t) return trajectory.back().position;
    const std::size_t i = segmentAt(trajectory, t);
    const auto& a = trajectory[i];
    const auto& b = trajectory[i + 1];
    const double u = (t - a.t) / (b.t - a.t);
    return a.position + u * (b.position - a.position);
}

template <int D>
typename Grid<D>::Vec trajectoryVelocity(const Trajectory<D>& trajectory, double t) {
    requireSamples(trajectory, t);
    if (trajectory.size() < 2) return typename Grid<D>::Vec(0.0);
    const std::size_t i = segmentAt(trajectory, t);
    const auto& a = trajectory[i];
    const auto& b = trajectory[i + 1];
    return (b.position - a.position) / (b.t - a.t);
}

std::string_view trajectoryClassName(TrajectoryClass c) {
    switch (c) {
    case TrajectoryClass::HiddenAlways: return "hidden_always";
    case TrajectoryClass::VisibleSometimes: return "visible_sometimes";
    case TrajectoryClass::VisibleAlways: return "visible_always";
    }
    return "unknown";
}

template <int D>
void CumulativeVisibility<D>::reset(const Grid<D>& grid, std::vector<Vec> points) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    min_ = Field<D>(grid, inf);
    max_ = Field<D>(grid, -inf);
    count_.assign(grid.count(), 0u);
    points_ = std::move(points);
    pointMin_.assign(points_.size(), std::numeric_limits<double>::infinity());
    pointMax_.assign(points_.size(), -std::numeric_limits<double>::infinity());
    samples_ = 0;
}

template <int D>
void CumulativeVisibility<D>::add(const Field<D>& psi) {
    const Grid<D>& g = min_.grid;
    const bool same = psi.grid.n == g.n && psi.grid.origin == g.origin && psi.grid.spacing == g.spacing &&
                      psi.values.size() == g.count() && !min_.values.empty();
    if (!same)
        throw InputError("psi", "psi",
                         min_.values.empty() ? "the accumulation has no grid (reset() first)"
                                             : "not on the grid of the accumulation (reset() with psi's grid)");
    const std::size_t n = psi.values.size();
    const float* p = psi.values.data();
    float* lo = min_.values.data();
    float* hi = max_.values.data();
    std::uint32_t* c = count_.data();
    for (std::size_t i = 0; i < n; ++i) {
        const float v = p[i];
        lo[i] = std::min(lo[i], v);
        hi[i] = std::max(hi[i], v);
        c[i] += v >= 0.0f ? 1u : 0u;
    }
    for (std::size_t k = 0; k < points_.size(); ++k) {
        const double v = psi.sample(points_[k]);
        pointMin_[k] = std::min(pointMin_[k], v);
        pointMax_[k] = std::max(pointMax_[k], v);
    }
    ++samples_;
}

template <int D>
Field<D> CumulativeVisibility<D>::classes() const {
    Field<D> out(min_.grid, 0.0f);  // before the first add: every node hidden (no sample saw it)
    if (samples_ == 0) return out;
    for (std::size_t i = 0; i < out.values.size(); ++i)
        out.values[i] = float(int(classifyTrajectory(min_.values[i], max_.values[i])));
    return out;
}

template <int D>
std::array<std::size_t, 3> CumulativeVisibility<D>::classCounts() const {
    std::array<std::size_t, 3> counts{0, 0, 0};
    if (samples_ == 0) return counts;
    for (std::size_t i = 0; i < min_.values.size(); ++i)
        ++counts[std::size_t(classifyTrajectory(min_.values[i], max_.values[i]))];
    return counts;
}

std::vector<TrajectoryClass> classifyCounts(const std::vector<std::uint32_t>& counts, std::uint32_t samples) {
    std::vector<TrajectoryClass> out(counts.size());
    for (std::size_t i = 0; i < counts.size(); ++i)
        out[i] = counts[i] == 0         ? TrajectoryClass::HiddenAlways
                 : counts[i] >= samples ? TrajectoryClass::VisibleAlways
                                        : TrajectoryClass::VisibleSometimes;
    return out;
}

#define VANTAGE_TRAJECTORY_INSTANTIATE(D)                                                               \
    template Trajectory<D> parseTrajectory<D>(std::string_view, const std::string&);                    \
    template Trajectory<D> readTrajectory<D>(const std::string&);                                       \
    template std::string formatTrajectory<D>(const Trajectory<D>&);                                     \
    template void writeTrajectory<D>(const Trajectory<D>&, const std::string&);                         \
    template Grid<D>::Vec trajectoryPosition<D>(const Trajectory<D>&, double);                          \
    template Grid<D>::Vec trajectoryVelocity<D>(const Trajectory<D>&, double);                          \
    template class CumulativeVisibility<D>;
VANTAGE_TRAJECTORY_INSTANTIATE(2)
VANTAGE_TRAJECTORY_INSTANTIATE(3)
#undef VANTAGE_TRAJECTORY_INSTANTIATE

}  // namespace vantage
