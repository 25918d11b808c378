// `vantage gui --bench-frames N [--bench-out FILE.json]`: N frames of a scripted observer drag
// through the same code path as a real drag (a press on the observer, then mouse moves fed to
// the InputController, which picks, intersects the drag plane and asks the viewer to move the
// observer, which posts the solve to the EngineWorker). Each frame waits for its own result, so
// engine_ms is the real per-frame cost, then uploads, draws the UI and the scene and swaps.
//
// The path: the observer swings back and forth along the x or y axis (whichever has the longer
// free segment through its start), with the camera turned so that this axis is the view's
// horizontal, so the path lies in the drag plane facing the camera.
//
// The JSON (written atomically) has frames, frame_ms_p50, frame_ms_p95, engine_ms_p50 (solve +
// meshing + contours), render_ms_p50 and more (see bench.cpp).
//
// With --bench-switch (BenchOptions::switchTo), the soak instead: the drag in segments, each on
// a file opened anew (see BenchOptions and runSoak in bench.cpp for the JSON).
#pragma once

#include "engine/pipeline.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace vantage::gui {

class GlWindow;
class Viewer;

struct DragPath {
    glm::dvec3 start{0.0};
    int axis = 0;            // 0 x, 1 y
    double amplitude = 0.0;  // world units
};

// The longest symmetric free segment along x or y through `start` (phi >= one cell on it, inside
// the domain), at most 30% of the domain's extent.
DragPath chooseDragPath(const SceneModel& model, const glm::dvec3& start);
// Frame k of n (k = 0 is the start).
glm::dvec3 dragPathPoint(const DragPath& path, int k, int n);

struct BenchOptions {
    int frames = 0;
    std::string out;  // JSON; empty: stdout summary only
    // The soak (issue #13, `--bench-switch A,B,... --bench-switch-every K`): segment s of the
    // frames opens switchTo[s % size] (a file, or a cli::kBenchBuiltins name), waits for it, then
    // drags its observer for K frames (the same script in every visit: the segment's frame k
    // moves to the path's point k + 1 of K; scenes on the fixed frame clock k / 60 s). The JSON
    // gets, per segment, the resident and heap memory at its start and end, the longest worker
    // queues seen and an FNV-1a digest of every result applied (psi, or the viewshed's states);
    // and rss_mb_at_1000, rss_mb_end, the growth, the digest over the segments.
    std::vector<std::string> switchTo;
    int switchEvery = 0;
    int warmup = 0;   // frames on each file of switchTo, once, before the measured frames (not counted)
    int threads = 0;  // the engine threads asked for (--threads; reported in the JSON)
};

// FNV-1a (64 bit) of `n` bytes, continuing from `h` (start: kFnvOffset).
inline constexpr std::uint64_t kFnvOffset = 14695981039346656037ull;
std::uint64_t fnv1a(std::uint64_t h, const void* data, std::size_t n);

// The process's resident set (/proc/self/statm) and the bytes malloc holds in use (glibc's
// mallinfo2; under AddressSanitizer its allocator's live bytes, quarantine excluded), in MiB.
double residentMb();
double heapInUseMb();
// The resident set after malloc_trim(0) has handed the free pages of every malloc arena back to
// the system (glibc keeps what a freed model used; the difference is not a leak). Without
// glibc's malloc (AddressSanitizer): residentMb(). The soak trims at frame 1000 and at the end of
// every segment, so its raw resident figures after frame 1000 are those of a trimmed process.
// (Mesa's llvmpipe keeps 64 KB blocks of its binned frames, about 35 MB after a 512 x 512
// terrain, after the terrain is gone; they count as heap in use, at the same level on every
// visit of a file once each file has been drawn: hence --bench-warmup.)
double trimmedResidentMb();

int runBench(Viewer& viewer, GlWindow& window, const BenchOptions& options, std::ostream& out);

}  // namespace vantage::gui
