// Mouse and keyboard: camera (orbit / pan / zoom, home, fit) and dragging the observer.
//
// 3D: a left press on the observer's sphere (pickRay + intersectSphere) starts a drag; the
// observer then moves either on the plane through it facing the camera (intersectPlane), or
// along the surface it sits on (keeping its distance to the occluders, phi = const, found by
// sphere tracing phi along the pick ray). A left drag elsewhere orbits, right/middle (or
// shift + left) pans, the wheel zooms. Keys: arrows / WASD move the observer by one grid cell
// in the view's horizontal directions (shift: ten), PageUp / PageDown (or E / Q) change its
// height, H home view, F fit to the scene.
// 2D: a left press on the disc drags the observer in the plane; elsewhere it pans; the wheel
// zooms about the cursor; arrows / WASD move the observer.
// Several observers (InputContext::otherObservers): a press on another observer's marker selects
// it (InputContext::selectObserver) and drags it.
//
// Pixels are window coordinates with (0, 0) at the top-left. The controller is GL-free: the
// viewer feeds it events (from ImGui's IO when ImGui does not want the mouse/keyboard, or from
// the benchmark's scripted drag), and it asks the viewer to move the observer through
// InputContext::moveObserver, which validates the position (domain, occluders).
#pragma once

#include "app/render/render_settings.h"
#include "engine/pipeline.h"

#include <glm/glm.hpp>

#include <functional>
#include <optional>
#include <vector>

namespace vantage::gui {

enum class DragMode { CameraPlane, Surface };

struct InputContext {
    int dimension = 3;
    render::CameraState* camera = nullptr;
    glm::dvec3 observer{0.0};
    double observerRadius = 0.01;   // 3D: world units
    double discRadiusPixels = 7.0;  // 2D
    glm::ivec2 viewport{1};         // window size
    const SceneModel* model = nullptr;
    DragMode dragMode = DragMode::CameraPlane;  // 3D scenes: how a dragged observer moves
    std::function<bool(const glm::dvec3&)> moveObserver;  // true if accepted
    // Several observers (scene mode): the other observers' markers. A press on one that misses
    // the current observer's calls selectObserver(k) (the mode makes observer k of this list the
    // current one, moveObserver then moves it) and drags it like the current one.
    std::vector<glm::dvec3> otherObservers;
    std::function<void(int)> selectObserver;
    std::function<void()> homeView, fitView;
    // Terrain mode: the observer is dragged over this surface (the ray's first hit), and arrow
    // keys move it by `step` world units (0: the scene grid's spacing).
    std::function<std::optional<glm::dvec3>(const Ray&)> pickSurface;
    double step = 0.0;
};

enum class MouseButton { Left = 0, Right = 1, Middle = 2 };

class InputController {
public:
    void mouseDown(MouseButton b, glm::dvec2 px, bool shift, InputContext& ctx);
    void mouseMove(glm::dvec2 px, InputContext& ctx);
    void mouseUp(MouseButton b, InputContext& ctx);
    void scroll(double dy, glm::dvec2 px, InputContext& ctx);
    // GLFW key codes; shift for coarse steps.
    void key(int glfwKey, bool shift, InputContext& ctx);

    bool draggingObserver() const { return mode_ == Mode::DragObserver; }
    bool active() const { return mode_ != Mode::Idle; }
private:
    enum class Mode { Idle, DragObserver, Orbit, Pan };
    Mode mode_ = Mode::Idle;
    glm::dvec2 last_{0.0};
    glm::dvec3 grabOffset_{0.0};
    glm::dvec3 planePoint_{0.0}, planeNormal_{0.0, 0.0, 1.0};
    double standoff_ = 0.0;  // surface drag: phi kept at the observer
};

// The first point along `ray` inside the domain where phi (3D, trilinear) drops to `level`, by
// sphere tracing; nullopt if the ray leaves the domain first. GL-free helper of the surface drag.
std::optional<glm::dvec3> traceLevel(const Field3& phi, const Ray& ray, double level);

}  // namespace vantage::gui
