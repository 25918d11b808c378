// The viewer driven as a person drives it: the real `vantage gui` binary in a real window, with
// xdotool (Debian package xdotool) moving, pressing, dragging and releasing the mouse and pressing
// keys on it. Each test runs its own X server (Xvfb on a free display, -displayfd), so no other
// test's window covers this one and no other test moves this pointer, also under ctest -j.
//
// What the app shows is read from outside, twice:
//   * the screen, with XGetImage on the root window (without a window manager the window sits
//     at 0,0, so window pixels are screen pixels);
//   * the viewer's state, written by `vantage gui --state-out FILE` when the window is closed the
//     way a window manager's close button closes it (a WM_DELETE_WINDOW client message).
// Where the observer's marker is drawn comes from a first run of the same command that is closed
// untouched (its state's observer_pixel): the window size, scene and home view are the same in
// the second run, which then drags from there.
//
// File drop cannot be simulated with xdotool; it is tested by calling the viewer's handler
// (Viewer::openFile, which the drop callback calls: tests/app/test_viewer_gl.cpp).
#ifdef VANTAGE_BINARY

#include "tests/app/binary_sandbox.h"
#include "tests/app/png_image.h"

#include <doctest/doctest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace vantage::testing;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

constexpr int kWidth = 900, kHeight = 600;  // the window (--size)
const std::string kSize = std::to_string(kWidth) + "x" + std::to_string(kHeight);
const std::string kTerrain = std::string(VANTAGE_SOURCE_DIR) + "/assets/terrain/default_terrain.tif";

// A small 3D scene (fast solves, also under ASan): a sphere in the unit cube, the observer left of it.
const std::string kSphereScene = R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [1, 1, 1]},
  "resolution": 49, "occluders": [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.15}],
  "observer": [0.2, 0.5, 0.5]})";
constexpr double kSphereSceneH = 1.0 / 48.0;  // grid spacing

double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// ---- a private X server ---------------------------------------------------------------------

class PrivateDisplay {
public:
    PrivateDisplay() {
        int fds[2];
        REQUIRE(::pipe(fds) == 0);
        pid_ = ::fork();
        REQUIRE(pid_ >= 0);
        if (pid_ == 0) {
            ::close(fds[0]);
            int null = ::open("/dev/null", O_RDWR);
            ::dup2(null, 0), ::dup2(null, 1), ::dup2(null, 2);
            std::string fd = std::to_string(fds[1]);
            ::execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "1280x800x24", "-nolisten", "tcp",
                     "-noreset", static_cast<char*>(nullptr));
            ::_exit(127);
        }
        ::close(fds[1]);
        // Xvfb writes its display number on the pipe once it accepts connections.
        std::string number;
        const auto t0 = Clock::now();
        while (secondsSince(t0) < 30.0) {
            pollfd p{fds[0], POLLIN, 0};
            if (::poll(&p, 1, 200) <= 0) continue;
            char c = 0;
            if (::read(fds[0], &c, 1) != 1 || c == '\n') break;
            number += c;
        }
        ::close(fds[0]);
        REQUIRE_MESSAGE(!number.empty(), "Xvfb did not start (is the package xvfb installed?)");
        name_ = ":" + number;
        display_ = XOpenDisplay(name_.c_str());
        REQUIRE_MESSAGE(display_ != nullptr, "cannot open the private display " << name_);
    }
    ~PrivateDisplay() {
        if (display_) XCloseDisplay(display_);
        ::kill(pid_, SIGTERM);
        int status = 0;
        ::waitpid(pid_, &status, 0);
    }
    PrivateDisplay(const PrivateDisplay&) = delete;
    PrivateDisplay& operator=(const PrivateDisplay&) = delete;

    const std::string& name() const { return name_; }
    Display* x() const { return display_; }

    // Runs a shell command with DISPLAY set to this server; its stdout.
    std::string sh(const std::string& cmd, int* rc = nullptr) const {
        std::string full = "DISPLAY=" + name_ + " " + cmd + " 2>&1";
        FILE* p = ::popen(full.c_str(), "r");
        REQUIRE(p != nullptr);
        std::string out;
        char buf[512];
        while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
        int status = ::pclose(p);
        int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        if (rc) *rc = code;
        else REQUIRE_MESSAGE(code == 0, "'" << cmd << "' failed (" << code << "): " << out);
        return out;
    }
    void xdotool(const std::string& args) const { sh("xdotool " + args); }

private:
    pid_t pid_ = -1;
    std::string name_;
    Display* display_ = nullptr;
};

// ---- the screen -----------------------------------------------------------------------------

struct Shot {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
    const std::uint8_t* at(int x, int y) const { return &rgb[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3]; }
};

Shot grab(const PrivateDisplay& d) {
    Display* x = d.x();
    Window root = DefaultRootWindow(x);
    XImage* img = XGetImage(x, root, 0, 0, kWidth, kHeight, AllPlanes, ZPixmap);
    REQUIRE(img != nullptr);
    Shot s;
    s.width = kWidth;
    s.height = kHeight;
    s.rgb.resize(std::size_t(kWidth) * kHeight * 3);
    auto channel = [](unsigned long pixel, unsigned long mask) {
        int shift = 0;
        while (mask && !(mask & 1)) mask >>= 1, ++shift;
        return std::uint8_t(((pixel >> shift) & mask) * 255 / (mask ? mask : 1));
    };
    for (int y = 0; y < kHeight; ++y)
        for (int xx = 0; xx < kWidth; ++xx) {
            unsigned long p = XGetPixel(img, xx, y);
            std::uint8_t* o = &s.rgb[(std::size_t(y) * kWidth + xx) * 3];
            o[0] = channel(p, img->red_mask), o[1] = channel(p, img->green_mask), o[2] = channel(p, img->blue_mask);
        }
    XDestroyImage(img);
    return s;
}

bool pixelDiffers(const Shot& a, const Shot& b, int x, int y) {
    const std::uint8_t *p = a.at(x, y), *q = b.at(x, y);
    return std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 24;
}

// Pixels that differ in the rectangle [x0, x1) x [y0, y1) (clamped to the picture).
int differing(const Shot& a, const Shot& b, int x0, int y0, int x1, int y1) {
    int n = 0;
    for (int y = std::max(y0, 0); y < std::min(y1, a.height); ++y)
        for (int x = std::max(x0, 0); x < std::min(x1, a.width); ++x) n += pixelDiffers(a, b, x, y);
    return n;
}
int differingNear(const Shot& a, const Shot& b, glm::dvec2 c, int radius) {
    return differing(a, b, int(c.x) - radius, int(c.y) - radius, int(c.x) + radius + 1, int(c.y) + radius + 1);
}

// ---- the app --------------------------------------------------------------------------------

// Default: the right half of the window, which is scene whether the panel (on the left, with
// timings that change every frame) is shown or not.
struct SceneRect {
    int x = kWidth / 2, y = 0, w = kWidth / 2, h = kHeight;
};

class RunningGui {
public:
    // Starts `vantage gui ARGS --size WxH --state-out state.json` in `dir` on the display and waits
    // for its window.
    RunningGui(const PrivateDisplay& d, const fs::path& dir, std::vector<std::string> args) : d_(d), dir_(dir) {
        args.insert(args.begin(), {VANTAGE_BINARY, "gui"});
        for (const char* a : {"--size", kSize.c_str(), "--state-out", "state.json", "--ready-out", "ready.json"})
            args.emplace_back(a);
        fs::remove(dir_ / "state.json");
        fs::remove(dir_ / "ready.json");
        pid_ = ::fork();
        REQUIRE(pid_ >= 0);
        if (pid_ == 0) {
            if (::chdir(dir_.c_str()) != 0) ::_exit(126);
            ::setenv("DISPLAY", d.name().c_str(), 1);
            int out = ::open("gui.log", O_WRONLY | O_CREAT | O_TRUNC, 0644);
            ::dup2(out, 1), ::dup2(out, 2);
            std::vector<char*> argv;
            for (std::string& a : args) argv.push_back(a.data());
            argv.push_back(nullptr);
            ::execv(argv[0], argv.data());
            ::_exit(127);
        }
        // --sync waits until the window exists (it is the only one on this server).
        std::string id = d_.sh("timeout 30 xdotool search --sync --onlyvisible --name '^Vantage'");
        window_ = std::stoul(id);
        std::string geometry = d_.sh("xdotool getwindowgeometry " + std::to_string(window_));
        REQUIRE_MESSAGE(geometry.find("Position: 0,0") != std::string::npos, geometry);
        REQUIRE_MESSAGE(geometry.find("Geometry: " + kSize) != std::string::npos, geometry);
    }
    ~RunningGui() {
        if (pid_ > 0) {
            ::kill(pid_, SIGKILL);
            int status = 0;
            ::waitpid(pid_, &status, 0);
        }
    }
    RunningGui(const RunningGui&) = delete;
    RunningGui& operator=(const RunningGui&) = delete;

    std::string window() const { return std::to_string(window_); }

    // The scene's part of the screen, once nothing in it has changed for `quiet` (the first
    // result, or the one for the last input, has been drawn: a pending solve changes the picture).
    Shot waitQuiet(const SceneRect& r, std::chrono::milliseconds quiet = 1500ms) {
        waitReady();
        const auto t0 = Clock::now();
        Shot last = grab(d_);
        auto since = Clock::now();
        while (secondsSince(t0) < 40.0) {
            std::this_thread::sleep_for(100ms);
            Shot s = grab(d_);
            if (differing(s, last, r.x, r.y, r.x + r.w, r.y + r.h) == 0) {
                if (Clock::now() - since >= quiet) return s;
            } else {
                last = std::move(s);
                since = Clock::now();
            }
        }
        FAIL("the picture did not settle within 40 s");
        return last;
    }

    // Waits for --ready-out: the first result has been drawn (before it, the window may show
    // nothing yet, a picture that is just as quiet; a slow first solve under ASan made a test
    // compare the drag's result with an empty window).
    void waitReady() {
        if (ready_) return;
        const auto t0 = Clock::now();
        while (!fs::exists(dir_ / "ready.json")) {
            int status = 0;
            if (::waitpid(pid_, &status, WNOHANG) != 0) {
                pid_ = -1;  // reaped: nothing for the destructor to kill
                FAIL("vantage gui ended before its first result: " << readText(dir_ / "gui.log"));
            }
            REQUIRE_MESSAGE(secondsSince(t0) < 60.0, "no first result within 60 s; log: " << readText(dir_ / "gui.log"));
            std::this_thread::sleep_for(50ms);
        }
        ready_ = true;
    }

    // Closes the window as a window manager would (WM_DELETE_WINDOW) and reads --state-out.
    nlohmann::json close() {
        Display* x = d_.x();
        XEvent e{};
        e.xclient.type = ClientMessage;
        e.xclient.window = Window(window_);
        e.xclient.message_type = XInternAtom(x, "WM_PROTOCOLS", False);
        e.xclient.format = 32;
        e.xclient.data.l[0] = long(XInternAtom(x, "WM_DELETE_WINDOW", False));
        e.xclient.data.l[1] = CurrentTime;
        XSendEvent(x, Window(window_), False, NoEventMask, &e);
        XFlush(x);
        int status = 0;
        const auto t0 = Clock::now();
        while (::waitpid(pid_, &status, WNOHANG) == 0) {
            REQUIRE_MESSAGE(secondsSince(t0) < 30.0, "the window did not close within 30 s");
            std::this_thread::sleep_for(50ms);
        }
        pid_ = -1;
        const std::string log = readText(dir_ / "gui.log");
        REQUIRE_MESSAGE(WIFEXITED(status), "vantage gui died: " << log);
        REQUIRE_MESSAGE(WEXITSTATUS(status) == 0, "vantage gui exited with " << WEXITSTATUS(status) << ": " << log);
        REQUIRE_MESSAGE(fs::exists(dir_ / "state.json"), "no --state-out file; log: " << log);
        return nlohmann::json::parse(readText(dir_ / "state.json"));
    }

private:
    const PrivateDisplay& d_;
    fs::path dir_;
    pid_t pid_ = -1;
    unsigned long window_ = 0;
    bool ready_ = false;
};

SceneRect sceneRectOf(const nlohmann::json& state) {
    const auto& r = state.at("scene_rect");
    return {int(r[0]), int(r[1]), int(r[2]), int(r[3])};
}
glm::dvec2 pixelOf(const nlohmann::json& state) {
    const auto& p = state.at("observer_pixel");
    return {double(p[0]), double(p[1])};
}
glm::dvec3 vec3Of(const nlohmann::json& v) { return {double(v[0]), double(v[1]), double(v[2])}; }

std::string xy(glm::dvec2 p) { return std::to_string(int(std::lround(p.x))) + " " + std::to_string(int(std::lround(p.y))); }

// A left drag through xdotool: move to `from`, press, move in `steps` steps to `to`, release.
// The pauses let a frame see the press before the pointer moves (the viewer reads the pointer's
// position once per frame) and the last position before the release.
void drag(const PrivateDisplay& d, const RunningGui& app, glm::dvec2 from, glm::dvec2 to, int steps = 6) {
    const std::string w = "--window " + app.window() + " ";
    std::string chain = "mousemove " + w + xy(from) + " sleep 0.4 mousedown 1 sleep 1.0";
    for (int i = 1; i <= steps; ++i) chain += " mousemove " + w + xy(from + (to - from) * (double(i) / steps)) + " sleep 0.15";
    chain += " sleep 1.0 mouseup 1";
    d.xdotool(chain);
}

// Keys go to the window under the pointer (no window manager: the focus follows the pointer).
// `xdotool key` taps: the press and the release arrive back to back, usually between two frames;
// the viewer queues key events from GLFW's callback (ImGui 1.86 alone would see no key down at
// the next frame and drop the tap).
void keys(const PrivateDisplay& d, const RunningGui& app, const SceneRect& r, const std::vector<std::string>& names) {
    std::string chain = "mousemove --window " + app.window() + " " + std::to_string(r.x + r.w - 10) + " " +
                        std::to_string(r.y + r.h - 10) + " sleep 0.2";
    for (const std::string& k : names) chain += " key " + k + " sleep 0.3";
    d.xdotool(chain);
}

// The state of a run that is only waited for and closed: where the first frame puts the
// marker, the scene's rectangle and the camera, for the run that then uses the mouse.
nlohmann::json untouchedState(const PrivateDisplay& d, const fs::path& dir, std::vector<std::string> args) {
    RunningGui app(d, dir, std::move(args));
    app.waitQuiet({});
    return app.close();
}

}  // namespace

TEST_CASE("mouse: dragging the observer in the scene mode moves it and draws the new visibility") {
    Sandbox box;
    writeText(box / "sphere.json", kSphereScene);
    PrivateDisplay display;
    const nlohmann::json before = untouchedState(display, box.dir, {"sphere.json"});
    const SceneRect r = sceneRectOf(before);
    const glm::dvec2 p0 = pixelOf(before);
    const glm::dvec3 o0 = vec3Of(before["observer"]);
    REQUIRE(before["mode"] == "scene");
    REQUIRE(vec3Of(before["result_observer"]) == o0);  // the first result was drawn before closing
    REQUIRE(p0.x > r.x + 40);
    REQUIRE(p0.y > r.y + 80);

    const auto t0 = Clock::now();
    RunningGui app(display, box.dir, {"sphere.json"});
    Shot s0 = app.waitQuiet(r);
    // Upward on the screen: on the plane through the observer facing the camera, away from the sphere.
    const glm::dvec2 p1 = p0 + glm::dvec2(0.0, -60.0);
    drag(display, app, p0, p1);
    Shot s1 = app.waitQuiet(r, 2000ms);
    nlohmann::json after = app.close();
    MESSAGE("drag test: second run (drag, settle, close) took " << secondsSince(t0) << " s");

    const glm::dvec3 o1 = vec3Of(after["observer"]);
    CHECK(o1.z > o0.z + 0.05);  // it went up ...
    CHECK(std::abs(o1.x - o0.x) < 0.1);
    // ... and is drawn where the pointer let it go (the drag grabs the marker's centre).
    CHECK(glm::length(pixelOf(after) - p1) < 2.0);
    CHECK(after["observer_status"] == "");
    // A new result was computed for the new observer and drawn.
    CHECK(vec3Of(after["result_observer"]) == o1);
    CHECK(double(after["hidden_fraction"]) != double(before["hidden_fraction"]));
    CHECK(int(after["frames"]) > int(before["frames"]));
    // The screen changed where it should: the marker left p0 and arrived at p1, the shadow behind
    // the sphere moved (changes away from both markers), and the view itself did not move (a
    // corner of the background is the same).
    CHECK(differingNear(s0, s1, p0, 4) > 0);
    CHECK(differingNear(s0, s1, p1, 4) > 0);
    const int total = differing(s0, s1, r.x, r.y, r.x + r.w, r.y + r.h);
    CHECK(total - differingNear(s0, s1, p0, 30) - differingNear(s0, s1, p1, 30) > 500);
    CHECK(differing(s0, s1, r.x + r.w - 40, r.y, r.x + r.w, r.y + 40) == 0);
}

TEST_CASE("mouse: dragging the observer in the terrain mode moves it to another cell and draws its viewshed") {
    Sandbox box;
    PrivateDisplay display;
    const nlohmann::json before = untouchedState(display, box.dir, {kTerrain});
    REQUIRE(before["mode"] == "terrain");
    REQUIRE(before["result_cell"] == before["observer_cell"]);
    const SceneRect r = sceneRectOf(before);
    const glm::dvec2 p0 = pixelOf(before);
    REQUIRE(p0.x > r.x + 100);
    REQUIRE(p0.x < r.x + r.w - 100);

    const auto t0 = Clock::now();
    RunningGui app(display, box.dir, {kTerrain});
    Shot s0 = app.waitQuiet(r);
    const glm::dvec2 p1 = p0 + glm::dvec2(80.0, 0.0);  // to the right, over the ground
    drag(display, app, p0, p1);
    Shot s1 = app.waitQuiet(r, 2000ms);
    nlohmann::json after = app.close();
    MESSAGE("terrain drag test: second run took " << secondsSince(t0) << " s");

    CHECK(after["observer_cell"] != before["observer_cell"]);
    CHECK(after["result_cell"] == after["observer_cell"]);  // the viewshed drawn is the new observer's
    CHECK(after["visible_cells"] != before["visible_cells"]);
    CHECK(after["observer_status"] == "");
    // The observer went right as seen on the screen: its move has a positive component along the
    // camera's right vector (yaw: the eye's azimuth; right = (-sin yaw, cos yaw) horizontally).
    const glm::dvec3 d = vec3Of(after["observer"]) - vec3Of(before["observer"]);
    const double yaw = after["camera"]["yaw"];
    CHECK(-std::sin(yaw) * d.x + std::cos(yaw) * d.y > 0.0);
    CHECK(pixelOf(after).x > p0.x + 40.0);
    // The marker left p0 and is drawn where it went; the viewshed's tint changed; the view did
    // not move (the background's top-right corner is the same).
    CHECK(differingNear(s0, s1, p0, 4) > 0);
    CHECK(differingNear(s0, s1, pixelOf(after), 4) > 0);
    CHECK(differing(s0, s1, r.x, r.y, r.x + r.w, r.y + r.h) > 2000);
    CHECK(differing(s0, s1, r.x + r.w - 40, r.y, r.x + r.w, r.y + 40) == 0);
}

TEST_CASE("mouse: a drag on empty space orbits the camera by the dragged distance") {
    Sandbox box;
    writeText(box / "sphere.json", kSphereScene);
    PrivateDisplay display;
    const nlohmann::json before = untouchedState(display, box.dir, {"sphere.json"});
    const SceneRect r = sceneRectOf(before);
    RunningGui app(display, box.dir, {"sphere.json"});
    Shot s0 = app.waitQuiet(r);
    // From near the top-right corner (background, far from the observer), 100 px to the left.
    const glm::dvec2 from(r.x + r.w - 30, r.y + 30), to = from + glm::dvec2(-100.0, 0.0);
    drag(display, app, from, to, 5);
    Shot s1 = app.waitQuiet(r, 2000ms);
    nlohmann::json after = app.close();

    // InputController: yaw += -dx * 0.008 rad per pixel; no vertical motion: pitch kept.
    const double dYaw = double(after["camera"]["yaw"]) - double(before["camera"]["yaw"]);
    CHECK(std::remainder(dYaw - 0.8, 2.0 * std::numbers::pi) == doctest::Approx(0.0).epsilon(1e-9));
    CHECK(double(after["camera"]["pitch"]) == doctest::Approx(double(before["camera"]["pitch"])).epsilon(1e-12));
    CHECK(vec3Of(after["observer"]) == vec3Of(before["observer"]));  // not moved
    CHECK(differing(s0, s1, r.x, r.y, r.x + r.w, r.y + r.h) > 5000);  // the view turned
}

TEST_CASE("keys: a tap of an arrow moves the observer by one grid cell, F12 writes a screenshot, Tab hides the panel") {
    Sandbox box;
    writeText(box / "sphere.json", kSphereScene);
    PrivateDisplay display;
    RunningGui app(display, box.dir, {"sphere.json"});
    Shot s0 = app.waitQuiet({});
    keys(display, app, {}, {"Right", "Up"});
    app.waitQuiet({});
    keys(display, app, {}, {"F12"});
    const auto t0 = Clock::now();
    while (!fs::exists(box / "screenshot_000001.png") && secondsSince(t0) < 20.0) std::this_thread::sleep_for(100ms);
    REQUIRE(fs::exists(box / "screenshot_000001.png"));
    keys(display, app, {}, {"Tab"});
    Shot s1 = app.waitQuiet({});
    nlohmann::json after = app.close();

    // Right then Up, two taps: one grid cell (h = 1/48) along the view's horizontal right, then
    // one along its horizontal forward, no vertical part.
    const glm::dvec3 d = vec3Of(after["observer"]) - glm::dvec3(0.2, 0.5, 0.5);
    const double yaw = after["camera"]["yaw"];
    const glm::dvec3 right(-std::sin(yaw), std::cos(yaw), 0.0), forward(-std::cos(yaw), -std::sin(yaw), 0.0);
    const double cellsRight = glm::dot(d, right) / kSphereSceneH, cellsForward = glm::dot(d, forward) / kSphereSceneH;
    MESSAGE("keys moved the observer " << cellsRight << " cells right and " << cellsForward << " forward");
    CHECK(d.z == doctest::Approx(0.0));
    CHECK(cellsRight == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(cellsForward == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(vec3Of(after["result_observer"]) == vec3Of(after["observer"]));
    // F12: the picture of the window (the scene only, the panel is not in it by default).
    Image shot = readPng(box / "screenshot_000001.png");
    CHECK(shot.width == kWidth);
    CHECK(shot.height == kHeight);
    CHECK(std::string(after["screenshot_status"]).find("screenshot_000001.png") != std::string::npos);
    // Tab: the panel is gone, the scene has the whole window, the left part of the screen changed.
    CHECK(sceneRectOf(after).x == 0);
    CHECK(sceneRectOf(after).w == kWidth);
    CHECK(differing(s0, s1, 0, 0, 200, kHeight) > 5000);
}

#endif
