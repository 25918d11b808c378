#include "app/gui/viewer.h"

#include "app/render/offscreen_target.h"
#include "engine/default_scene.h"
#include "engine/error.h"
#include "engine/io/mesh_source.h"
#include "engine/io/scene.h"
#include "engine/timing.h"

#include <glad/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <imgui.h>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace vantage::gui {

Viewer::Viewer(GlWindow& window, Scene scene, const FrameRequest& request, const ViewerOptions& options)
    : window_(window), options_(options), request_(request), renderer_(std::make_unique<render::Renderer>()),
      panelVisible_(options.panelVisible) {
    init();
    SceneModeOptions so{request_, options_.fullShadowDetail};
    open(std::make_unique<SceneMode>(std::move(scene), so, host(), wake()));
}

Viewer::Viewer(GlWindow& window, TerrainSource terrain, const FrameRequest& request, const ViewerOptions& options)
    : window_(window), options_(options), request_(request), renderer_(std::make_unique<render::Renderer>()),
      panelVisible_(options.panelVisible) {
    init();
    open(std::make_unique<TerrainMode>(std::move(terrain), host(), wake()));
}

void Viewer::init() {
    glfwSetWindowUserPointer(window_.handle(), this);
    glfwSetDropCallback(window_.handle(), &Viewer::dropCallback);
    glfwSetKeyCallback(window_.handle(), &Viewer::keyCallback);
    glRenderer_ = window_.glRenderer() + ", OpenGL " + window_.glVersion();
}

Viewer::~Viewer() {
    glfwSetDropCallback(window_.handle(), nullptr);
    glfwSetKeyCallback(window_.handle(), ImGui_ImplGlfw_KeyCallback);
    glfwSetWindowUserPointer(window_.handle(), nullptr);
}

std::function<void()> Viewer::wake() const {
    return [] { glfwPostEmptyEvent(); };  // a worker's result wakes the event loop
}

void Viewer::dropCallback(GLFWwindow* w, int count, const char** paths) {
    auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
    if (!self) return;
    std::vector<std::string> p;
    for (int i = 0; i < count; ++i)
        if (paths[i]) p.emplace_back(paths[i]);
    self->drop(p);
}

// Keys reach ImGui as before, and are also queued here: ImGui 1.86 keeps only the key state per
// frame, so a key pressed and released between two frames (a quick tap on a slow software
// renderer, or `xdotool key`) would be lost.
void Viewer::keyCallback(GLFWwindow* w, int key, int scancode, int action, int mods) {
    ImGui_ImplGlfw_KeyCallback(w, key, scancode, action, mods);
    auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
    if (self && (action == GLFW_PRESS || action == GLFW_REPEAT))
        self->keys_.push_back(KeyEvent{key, (mods & GLFW_MOD_SHIFT) != 0, action == GLFW_REPEAT});
}

void Viewer::drop(const std::vector<std::string>& paths) {
    dropped_.insert(dropped_.end(), paths.begin(), paths.end());
}

const std::string& Viewer::observerStatus() const {
    static const std::string none;
    return active_ ? active_->observerStatus() : none;
}

// ---- opening -----------------------------------------------------------------------------------

void Viewer::open(std::unique_ptr<ViewMode> mode, bool keepCamera) {
    pending_ = std::move(mode);
    pendingKeepCamera_ = keepCamera;
    promote();  // (a mode that failed at once reports now)
}

void Viewer::openFile(const std::string& path) {
    panel_.setFilePath(path);
    if (isMeshFile(path)) {
        // A mesh (.obj .ply .stl .off): a scene with it as the only occluder (meshScene).
        try {
            Scene s = meshScene(path);
            SceneModeOptions so{request_, options_.fullShadowDetail};
            if (SceneMode* m = sceneMode()) so.request = m->request();
            open(std::make_unique<SceneMode>(std::move(s), so, host(), wake()));
        } catch (const std::exception& e) {
            openError_ = e.what();  // the current mode stays
        }
        return;
    }
    if (!isScenePath(path)) {
        ViewshedOptions o;
        o.threads = request_.threads;  // (gui --threads)
        if (TerrainMode* t = terrainMode()) o = t->viewshedOptions();
        open(std::make_unique<TerrainMode>(terrainFileSource(path, o), host(), wake()));
        return;
    }
    try {
        Scene s = loadScene(path);
        SceneModeOptions so{request_, options_.fullShadowDetail};
        if (SceneMode* m = sceneMode()) so.request = m->request();
        open(std::make_unique<SceneMode>(std::move(s), so, host(), wake()));
    } catch (const std::exception& e) {
        openError_ = e.what();  // the current mode stays
    }
}

void Viewer::openBuiltIn(BuiltIn which) {
    const SceneModeOptions so{request_, options_.fullShadowDetail};
    auto terrain = [&](TerrainSource src) {
        src.options.threads = request_.threads;
        open(std::make_unique<TerrainMode>(std::move(src), host(), wake()));
    };
    switch (which) {
        case BuiltIn::Scene3D: open(std::make_unique<SceneMode>(viewerDefaultScene(), so, host(), wake())); break;
        case BuiltIn::Scene2D: open(std::make_unique<SceneMode>(defaultScene2D(), so, host(), wake())); break;
        case BuiltIn::Terrain: terrain(defaultTerrainSource()); break;
        case BuiltIn::City: terrain(defaultCitySource()); break;
    }
}

// The pending mode replaces the active one once ready; a failed one is dropped with its error.
void Viewer::promote() {
    if (!pending_) return;
    if (!pending_->loadError().empty()) {
        openError_ = pending_->loadError();
        pending_.reset();
        return;
    }
    if (!pending_->ready()) return;
    active_ = std::move(pending_);
    trajectory_.attach(*active_);  // its layers join the new mode's stack
    openError_.clear();
    ++resultsApplied_;
    if (!pendingKeepCamera_) homeView();
    updateTitle();
}

void Viewer::pollModes(FrameSample& sample) {
    if (pending_) {
        FrameSample ignored;
        pending_->poll(ignored);
        promote();
    }
    if (active_) {
        active_->poll(sample);
        if (sample.newResult) ++resultsApplied_;
    }
}

void Viewer::waitUntilReady(std::chrono::milliseconds timeout) {
    if (pending_) {
        if (!pending_->waitLoaded(timeout)) throw std::runtime_error("timed out loading " + pending_->source());
        promote();
    }
    if (!active_) throw InputError(openError_.empty() ? "nothing could be loaded" : openError_);
    if (!openError_.empty()) throw InputError(openError_);
}

bool Viewer::waitIdle(std::chrono::milliseconds timeout) {
    const auto deadline = SteadyClock::now() + timeout;
    auto left = [&] {
        return std::max(std::chrono::milliseconds(0),
                        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - SteadyClock::now()));
    };
    while (SteadyClock::now() < deadline) {
        if (pending_) {
            pending_->waitLoaded(left());
            promote();
            continue;
        }
        if (active_ && active_->stale()) {
            FrameSample sample;
            active_->waitFrame(left(), sample);
            if (sample.newResult) ++resultsApplied_;
            continue;
        }
        return true;
    }
    return false;
}

void Viewer::finishScreenshots() {
    screenshotWriter_.waitAll();
    for (std::string& msg : screenshotWriter_.poll()) screenshotStatus_ = std::move(msg);
}

// ---- cameras -----------------------------------------------------------------------------------

Viewer::Rect Viewer::sceneRectFor(glm::ivec2 windowSize) const {
    windowSize = glm::max(windowSize, glm::ivec2(1));
    int x0 = panelVisible_ ? int(std::lround(Panel::width(float(windowSize.x)))) : 0;
    Rect r;
    r.origin = glm::ivec2(x0, 0);
    r.size = glm::max(glm::ivec2(windowSize.x - x0, windowSize.y), glm::ivec2(1));
    return r;
}

void Viewer::homeView() { homeViewFor(sceneRect().size); }

void Viewer::homeViewFor(glm::ivec2 viewport) {
    if (active_) active_->homeView(camera_, viewport);
}

void Viewer::fitView() {
    if (active_) active_->fitView(camera_, sceneRect().size);
}

InputContext Viewer::inputContext() {
    InputContext c;
    c.camera = &camera_;
    c.viewport = sceneRect().size;
    c.moveObserver = [this](const glm::dvec3& p) { return tryMoveObserver(p); };
    c.homeView = [this] { homeView(); };
    c.fitView = [this] { fitView(); };
    if (active_) active_->fillInput(c);
    return c;
}

bool Viewer::tryMoveObserver(const glm::dvec3& p) { return active_ && active_->moveObserver(p); }

// ---- the frame ---------------------------------------------------------------------------------

void Viewer::handleInput() {
    ImGuiIO& io = ImGui::GetIO();
    InputContext ctx = inputContext();
    const Rect rect = sceneRect();
    if (ImGui::IsMousePosValid()) {
        glm::dvec2 mouse = glm::dvec2(io.MousePos.x, io.MousePos.y) - glm::dvec2(rect.origin);
        for (int b = 0; b < 3; ++b)
            if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse) input_.mouseDown(MouseButton(b), mouse, io.KeyShift, ctx);
        if (input_.active() && (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f)) input_.mouseMove(mouse, ctx);
        if (!io.WantCaptureMouse && io.MouseWheel != 0.0f) input_.scroll(io.MouseWheel, mouse, ctx);
    }
    for (int b = 0; b < 3; ++b)
        if (ImGui::IsMouseReleased(b)) input_.mouseUp(MouseButton(b), ctx);
    std::vector<KeyEvent> keys;
    keys.swap(keys_);
    for (const KeyEvent& e : keys) {
        if (e.key == GLFW_KEY_F12 && !e.repeat) screenshotRequested_ = true;
        if (io.WantCaptureKeyboard) continue;  // typing into the panel
        if (e.key == GLFW_KEY_TAB && !e.repeat) panelVisible_ = !panelVisible_;
        static constexpr int kViewKeys[] = {GLFW_KEY_LEFT, GLFW_KEY_RIGHT, GLFW_KEY_UP, GLFW_KEY_DOWN,
                                            GLFW_KEY_PAGE_UP, GLFW_KEY_PAGE_DOWN, GLFW_KEY_W, GLFW_KEY_A,
                                            GLFW_KEY_S, GLFW_KEY_D, GLFW_KEY_Q, GLFW_KEY_E, GLFW_KEY_H, GLFW_KEY_F,
                                            GLFW_KEY_INSERT, GLFW_KEY_DELETE};  // (scene: add / remove an observer)
        if (std::find(std::begin(kViewKeys), std::end(kViewKeys), e.key) == std::end(kViewKeys)) continue;
        if (!(active_ && active_->key(e.key, e.shift))) {
            ctx = inputContext();  // the previous key may have moved the observer
            input_.key(e.key, e.shift, ctx);
        }
    }
}

void Viewer::drawPanel() {
    PanelInfo info;
    info.mode = active_.get();
    info.loading = pending_ != nullptr;
    if (pending_) {
        info.loadingWhat = pending_->source();
        info.loadingMs = pending_->loadingMs();
        info.loadingProgress = pending_->loadProgress();
    }
    info.openError = openError_;
    info.screenshotStatus = screenshotStatus_;
    info.history = &history_;
    info.glRenderer = glRenderer_;
    info.extraSections = [this] { trajectory_.drawPanel(); };
    PanelEdit edit{&settings_, &screenshot_};

    PanelActions act = panel_.draw(info, edit);
    if (act.openFile) openFile(*act.openFile);
    if (act.loadDefault3D) openBuiltIn(BuiltIn::Scene3D);
    if (act.loadDefault2D) openBuiltIn(BuiltIn::Scene2D);
    if (act.loadDefaultTerrain) openBuiltIn(BuiltIn::Terrain);
    if (act.loadDefaultCity) openBuiltIn(BuiltIn::City);
    if (act.mode.replaceWith) open(std::move(act.mode.replaceWith), act.mode.keepCamera);
    if (act.screenshot) screenshotRequested_ = true;
    if (act.homeView) homeView();
    if (act.fitView) fitView();
}

FrameSample Viewer::frame(const std::function<void(InputController&, InputContext&)>& script, bool waitForEngine) {
    FrameSample sample;
    const auto t0 = SteadyClock::now();

    if (!dropped_.empty()) {
        std::string path = dropped_.back();  // several files dropped at once: the last one wins
        dropped_.clear();
        openFile(path);
    }
    for (std::string& msg : screenshotWriter_.poll()) screenshotStatus_ = std::move(msg);

    if (script) {
        InputContext ctx = inputContext();
        script(input_, ctx);
    }
    if (waitForEngine && active_ && active_->stale()) {
        const auto tw = SteadyClock::now();
        active_->waitFrame(std::chrono::seconds(120), sample);
        if (sample.newResult) ++resultsApplied_;
        sample.waitMs = msSince(tw);
    }
    pollModes(sample);
    trajectory_.frame(active_.get(), sample.newResult, ImGui::GetTime());  // record / play / accumulate

    window_.beginImGuiFrame();
    if (!script) handleInput();
    else keys_.clear();
    if (panelVisible_) drawPanel();
    window_.endImGuiFrame();

    const auto tr = SteadyClock::now();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glm::ivec2 fb = window_.framebufferSize(), win = glm::max(window_.windowSize(), glm::ivec2(1));
    float ratio = float(fb.x) / float(win.x);
    const Rect rect = sceneRect();
    glm::ivec2 origin(int(std::lround(rect.origin.x * ratio)), 0);
    if (active_)
        renderer_->render(active_->layers(), active_->viewSetup(settings_), settings_, camera_, origin,
                          glm::max(fb - origin, glm::ivec2(1)), ratio, true);
    else {
        glClearColor(0.97f, 0.975f, 0.98f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    }
    window_.drawImGui();
    glFinish();
    sample.renderMs = msSince(tr);
    history_.push(Stage::Render, sample.renderMs);

    if (screenshotRequested_) {
        screenshotRequested_ = false;
        takeScreenshot();
    }
    window_.swapBuffers();
    ++framesDrawn_;
    sample.frameMs = msSince(t0);
    history_.push(Stage::Frame, sample.frameMs);  // the frame's work (idle waits between frames excluded)
    return sample;
}

int Viewer::runInteractive(const std::function<void()>& onReady) {
    bool readyReported = !onReady;
    while (!window_.shouldClose()) {
        // Interacting (dragging, playing, writing a screenshot): poll; otherwise sleep until an
        // event (a worker posts an empty event when a result is ready) or 50 ms (ImGui's hover
        // states). Waiting on a worker (a load, a solve) with no input: at most 30 frames a second
        // for the panel's progress bars (the result still wakes the loop at once); spinning frames
        // there took one of two cores from a big raster's load.
        const bool interacting = input_.active() || screenshotWriter_.pending() || trajectory_.busy();
        const bool working = (active_ && active_->busy()) || (pending_ && pending_->busy());
        if (interacting) glfwPollEvents();
        else glfwWaitEventsTimeout(working ? 1.0 / 30.0 : 0.05);
        if (window_.minimized()) {
            glfwWaitEventsTimeout(0.1);
            continue;
        }
        frame();
        if (!readyReported && active_ && resultsApplied_ > 0 && !active_->busy() && !(pending_ && pending_->busy()) &&
            !input_.active()) {
            readyReported = true;
            onReady();
        }
    }
    return 0;
}

// ---- pictures ----------------------------------------------------------------------------------

render::Image Viewer::capture(glm::ivec2 size, float pixelScale, bool transparent, bool withUi) {
    render::OffscreenTarget target(size, 4);
    target.bind();
    render::RenderSettings s = settings_;
    s.transparentBackground = transparent;
    // With the UI: the window's layout (the view right of the panel); without: the whole picture.
    glm::ivec2 origin(0);
    if (withUi && panelVisible_) origin.x = int(std::lround(sceneRect().origin.x * pixelScale));
    if (active_)
        renderer_->render(active_->layers(), active_->viewSetup(s), s, camera_, origin,
                          glm::max(size - origin, glm::ivec2(1)), pixelScale, false);
    if (withUi) {
        ImDrawData* dd = ImGui::GetDrawData();
        if (dd && dd->Valid) {
            ImVec2 keep = dd->FramebufferScale;
            dd->FramebufferScale = ImVec2(pixelScale, pixelScale);
            window_.drawImGui();
            dd->FramebufferScale = keep;
        }
    }
    render::Image img = target.read();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glm::ivec2 fb = window_.framebufferSize();
    glViewport(0, 0, fb.x, fb.y);
    if (transparent) render::unpremultiply(img);
    return img;
}

void Viewer::takeScreenshot() {
    glm::ivec2 fb = glm::max(window_.framebufferSize(), glm::ivec2(1)), win = glm::max(window_.windowSize(), glm::ivec2(1));
    int scale = std::clamp(screenshot_.scale, 1, 8);
    float ratio = float(fb.x) / float(win.x);
    try {
        render::Image img = capture(fb * scale, ratio * float(scale), screenshot_.transparent, screenshot_.includeUi);
        std::string path = nextScreenshotPath(screenshot_.directory, screenshotCounter_);
        screenshotStatus_ = "writing " + path + " (" + std::to_string(img.width) + " x " + std::to_string(img.height) + ")";
        screenshotWriter_.write(path, std::move(img));
    } catch (const std::exception& e) {
        screenshotStatus_ = std::string("screenshot failed: ") + e.what();
    }
}

void Viewer::updateTitle() {
    std::string title = "Vantage";
    if (active_) title += " - " + active_->source();
    glfwSetWindowTitle(window_.handle(), title.c_str());
}

}  // namespace vantage::gui
