// The soak (issue 13) in short, through the built binary under a display (label "gl"): `vantage gui
// --bench-frames N --bench-switch A,B,C --bench-switch-every K` drags the observer in segments of K
// frames, each on a file opened anew (a 2D scene, a raster, a 3D scene), once with 1, 2 and 7
// engine threads. Checked: every run finishes; each frame applied a result; the digests of those
// results (psi, the viewshed) are the same for every thread count, segment by segment, the same for
// every visit of a file and different between files; the workers' queues stay within their
// bounds; the heap in use (and, without AddressSanitizer, the resident set after malloc_trim) at
// the end of the last visit of a file is within a few per cent of its second visit's (the first
// visit is the warm-up: caches, arenas). scripts/soak is the long version (10000 frames).
#ifdef VANTAGE_BINARY

#include "tests/app/binary_sandbox.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

using namespace vantage::testing;

namespace {

constexpr int kEvery = 40, kSegments = 7;
const std::vector<std::string> kFiles = {"s2.json", "hill.asc", "s3.json"};

// Small inputs, so the soak stays short under AddressSanitizer too.
void writeInputs(const Sandbox& box) {
    writeText(box / "s2.json", R"({"dimension": 2, "domain": {"min": [0, 0], "max": [1, 1]}, "resolution": 65,
        "occluders": [{"type": "circle", "center": [0.4, 0.46], "radius": 0.1},
                      {"type": "circle", "center": [0.72, 0.72], "radius": 0.16}],
        "observer": [0.1, 0.4]})");
    writeText(box / "s3.json", R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [1, 1, 1]}, "resolution": 21,
        "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.2},
                      {"type": "box", "min": [0.1, 0.1, 0.0], "max": [0.3, 0.2, 0.4]}],
        "observer": [0.1, 0.5, 0.5]})");
    // Two Gaussian hills on a 48 x 48 raster of 10 m cells (ESRI ASCII grid).
    std::string asc = "ncols 48\nnrows 48\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n";
    for (int r = 0; r < 48; ++r) {
        for (int c = 0; c < 48; ++c) {
            const double z = 50.0 * std::exp(-((c - 30) * (c - 30) + (r - 18) * (r - 18)) / 60.0) +
                             20.0 * std::exp(-((c - 15) * (c - 15) + (r - 30) * (r - 30)) / 40.0);
            char cell[32];
            std::snprintf(cell, sizeof cell, "%s%.3f", c ? " " : "", z);
            asc += cell;
        }
        asc += "\n";
    }
    writeText(box / "hill.asc", asc);
}

nlohmann::json runSoak(const Sandbox& box, int threads) {
    const std::string out = "soak_t" + std::to_string(threads) + ".json";
    Result r = box.run("gui s2.json --size 320x240 --threads " + std::to_string(threads) + " --bench-frames " +
                       std::to_string(kEvery * kSegments) + " --bench-switch s2.json,hill.asc,s3.json --bench-switch-every " +
                       std::to_string(kEvery) + " --bench-out " + out);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(r.out.find("soak: ") != std::string::npos);
    return nlohmann::json::parse(readText(box / out));
}

}  // namespace

TEST_CASE("gui --bench-switch: a short soak over scenes and a raster, the same results with 1, 2 and 7 threads") {
    Sandbox box;
    writeInputs(box);
    std::map<int, nlohmann::json> runs;
    for (int t : {1, 2, 7}) runs[t] = runSoak(box, t);

    for (const auto& run : runs) {
        const int t = run.first;   // not a structured binding: clang 14 cannot CAPTURE one
        const nlohmann::json& j = run.second;
        CAPTURE(t);
        CHECK(j["mode"] == "soak");
        CHECK(j["threads"] == t);
        CHECK(j["frames"] == kEvery * kSegments);
        REQUIRE(j["segments"].size() == std::size_t(kSegments));
        for (int s = 0; s < kSegments; ++s) {
            const nlohmann::json& seg = j["segments"][std::size_t(s)];
            CAPTURE(s);
            CHECK(seg["file"] == kFiles[std::size_t(s) % kFiles.size()]);
            CHECK(seg["mode"] == (s % 3 == 1 ? "terrain" : "scene"));
            CHECK(seg["frames"] == kEvery);
            // Every frame applied its own result, and the load's frame; the release at the end may
            // apply one more (a terrain drag solved at a coarser level is solved again in full).
            CHECK(int(seg["results"]) >= kEvery + 1);
            CHECK(int(seg["results"]) <= kEvery + 2);
            CHECK(seg["first_frame"] == s * kEvery);
            // The queues: a job waiting and an outcome not taken, at most one per lane (two lanes);
            // at most 4 recycled results per lane; no screenshot write or load left in flight.
            const nlohmann::json& q = seg["max_queue"];
            CHECK(int(q["pending"]) <= 2);
            CHECK(int(q["outcomes"]) <= 2);
            CHECK(int(q["pooled"]) <= 8);
            CHECK(q["screenshots"] == 0);
            CHECK(q["opening"] == 0);
            CHECK(double(seg["rss_mb_end"]) > 0.0);
            CHECK(double(seg["heap_mb_end"]) > 0.0);
        }
    }

    // The digests: segment by segment the same for every thread count.
    const nlohmann::json& ref = runs[1];
    for (const int t : {2, 7}) {
        CAPTURE(t);
        CHECK(runs[t]["digest"] == ref["digest"]);
        for (int s = 0; s < kSegments; ++s)
            CHECK(runs[t]["segments"][std::size_t(s)]["digest"] == ref["segments"][std::size_t(s)]["digest"]);
    }
    // Every visit of a file makes the same drag, so the same results; different files differ.
    const nlohmann::json& segs = ref["segments"];
    for (int s = 3; s < kSegments; ++s) CHECK(segs[std::size_t(s)]["digest"] == segs[std::size_t(s - 3)]["digest"]);
    CHECK(segs[0]["digest"] != segs[1]["digest"]);
    CHECK(segs[1]["digest"] != segs[2]["digest"]);
    CHECK(segs[0]["digest"] != segs[2]["digest"]);

    // Memory: the last visit of s2.json (segment 6) against its second (segment 3). The heap in
    // use counts live allocations only (glibc's mallinfo2, or AddressSanitizer's live bytes: its
    // quarantine is excluded), so a mode, a model or a frame kept alive per switch or per frame
    // shows here.
    for (const auto& run : runs) {
        const int t = run.first;   // not a structured binding: clang 14 cannot CAPTURE one
        const nlohmann::json& j = run.second;
        CAPTURE(t);
        const nlohmann::json& second = j["segments"][3];
        const nlohmann::json& last = j["segments"][6];
        // Under AddressSanitizer 10 %: its slower threads leave the frame pool's size to timing
        // (seen once in a fresh-clone CI run, session 12: 32.9 MB against 29.5 at 2 threads, 1.3 %
        // over the 5 % bound; the next local runs passed); a model or a raster kept per visit
        // still shows (a few MB each, twice between the two visits compared).
        const double slack = j["asan"].get<bool>() ? 1.10 : 1.05;
        CHECK(double(last["heap_mb_end"]) <= slack * double(second["heap_mb_end"]) + 1.5);
        if (!j["asan"].get<bool>())  // (AddressSanitizer's quarantine holds freed memory resident)
            CHECK(double(last["rss_trimmed_mb_end"]) <= 1.10 * double(second["rss_trimmed_mb_end"]) + 8.0);
    }
}

TEST_CASE("gui --bench-switch, --bench-switch-every, --bench-warmup and --threads: bad values are refused before any window") {
    Sandbox box;
    writeInputs(box);
    struct Case {
        std::string args, option;
    };
    const Case cases[] = {
        {"--bench-switch s2.json", "--bench-switch needs --bench-frames"},
        {"--bench-frames 5 --bench-switch s2.json,missing.json", "--bench-switch: no file \"missing.json\""},
        {"--bench-frames 5 --bench-switch builtin:nothing", "--bench-switch: no file \"builtin:nothing\""},
        {"--bench-frames 5 --bench-switch-every 3", "--bench-switch-every needs --bench-switch"},
        {"--bench-frames 5 --bench-warmup 3", "--bench-warmup needs --bench-switch"},
        {"--bench-frames 5 --threads -1", "--threads"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.args);
        Result r = box.run("gui s2.json " + c.args);
        CHECK(r.code != 0);
        CHECK_MESSAGE(r.err.find(c.option) != std::string::npos, r.err);
    }
    CHECK(box.files() == std::vector<std::string>{"hill.asc", "s2.json", "s3.json"});  // nothing written
}

#endif
