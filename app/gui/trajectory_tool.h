// The viewer's trajectory tools (issue 10, paper §3 and Fig. 13): record the observer's path while
// the user drags it, play it back, save and load it (the `--trajectory` format of
// engine/trajectory.h), and show the cumulative visibility of the frames recorded or played back:
// hidden for all time / visible at some time / visible for all time.
//
// The GL-free part is TrajectoryRecorder (trajectory_recorder.h); this ties it to the active view
// mode: it converts the mode's observer to the file's coordinates and back (terrain: the observer
// cell's georeferenced centre and the eye height), moves the observer during playback, feeds each
// frame's result into the accumulation (terrain: the viewshed's visible cells, a running
// cumulativeViewshed; scene: psi into CumulativeVisibility, min and max per node), and adds two
// layers to the mode's stack: "cumulative {...}" (render/cumulative_layers.h; --show/--hide
// cumulative) and "trajectory" (the recorded path). Only frames whose result arrives while
// recording or playing are accumulated: the worker keeps the latest request, so a frame it
// skipped is not in the picture (`render --trajectory` waits for every sample's frame).
#pragma once

#include "app/gui/trajectory_recorder.h"
#include "app/gui/view_mode.h"
#include "app/render/cumulative_layers.h"
#include "app/render/scene_layers.h"
#include "engine/trajectory.h"

#include <glm/glm.hpp>

#include <array>
#include <functional>
#include <string>

namespace vantage::gui {

class SceneMode;
class TerrainMode;

class TrajectoryTool {
public:
    // A mode became active: adds the layers to its stack and starts over (samples of another
    // kind are dropped).
    void attach(ViewMode& mode);
    // Every frame, after the results were applied (newResult: one was this frame): records,
    // advances playback (moving the observer), accumulates the new result. now: seconds.
    void frame(ViewMode* mode, bool newResult, double now);
    // The panel's "Trajectory" section.
    void drawPanel();
    // Recording or playing (the loop keeps polling).
    bool busy() const { return recorder_.recording() || recorder_.playing(); }

    TrajectoryRecorder& recorder() { return recorder_; }
    // The panel's buttons (now: the frame clock, seconds, as frame() gets it): a new recording,
    // or a playback from the start, each starting a new accumulation; stop ends either.
    void record(double now);
    bool play(double now);
    void stop();
    // Loads a file for the active mode (throws InputError naming FILE:LINE).
    void load(const std::string& path);
    // Plays every sample in order, synchronously: moves the observer there, waitFrame() (the
    // caller waits for and applies that frame), accumulates it. The observer refusing a sample
    // (inside an occluder, outside the domain or raster) is an InputError naming the file's line.
    void playThrough(const std::function<void()>& waitFrame, const std::string& file = {});

    // The accumulation (tests, the command line).
    int accumulatedFrames() const;
    std::array<std::size_t, 3> classCounts() const;
    void clearAccumulation();

private:
    void accumulate();
    void uploadClasses();
    void uploadPath();
    bool moveTo(const glm::dvec3& p);  // sample coordinates; false (status_) when refused
    glm::dvec3 current() const;        // the observer in sample coordinates
    TrajectoryKind kindOf(ViewMode& m) const;

    ViewMode* mode_ = nullptr;
    SceneMode* scene_ = nullptr;
    TerrainMode* terrain_ = nullptr;
    TrajectoryRecorder recorder_;
    TerrainCumulative terrainAcc_;
    CumulativeVisibility<2> acc2_;
    CumulativeVisibility<3> acc3_;
    bool accumulating_ = false;  // a recording or playback started the current accumulation
    render::CumulativeTerrainLayer* terrainLayer_ = nullptr;
    render::CumulativeFieldLayer* fieldLayer_ = nullptr;
    render::SegmentsLayer* pathLayer_ = nullptr;
    int sliceAxis_ = -1;
    float sliceFraction_ = -1.0f;
    std::size_t pathSamples_ = ~std::size_t(0);
    std::string file_ = "trajectory.txt";
    std::string status_, error_;
};

}  // namespace vantage::gui
