// A GLFW window with an OpenGL 3.3 core context (loaded by glad) and a Dear ImGui context with
// the GLFW + OpenGL3 backends. Visible for `vantage gui`, hidden for `vantage render` (which
// draws into an offscreen framebuffer). RAII: the destructor shuts ImGui, the window and GLFW down.
#pragma once

#include <glm/glm.hpp>

#include <string>

struct GLFWwindow;

namespace vantage::gui {

struct WindowOptions {
    glm::ivec2 size{1280, 800};  // window size in screen coordinates
    bool visible = true;
    bool vsync = true;
    std::string title = "Vantage";
    // An invisible window without vsync (offscreen pictures, tests).
    static WindowOptions hidden(glm::ivec2 size) {
        WindowOptions o;
        o.size = size;
        o.visible = false;
        o.vsync = false;
        return o;
    }
};

class GlWindow {
public:
    // Throws std::runtime_error when there is no display or no OpenGL 3.3 (the message says so
    // and suggests xvfb-run).
    explicit GlWindow(const WindowOptions& options);
    ~GlWindow();
    GlWindow(const GlWindow&) = delete;
    GlWindow& operator=(const GlWindow&) = delete;

    GLFWwindow* handle() const { return window_; }
    glm::ivec2 framebufferSize() const;
    glm::ivec2 windowSize() const;
    bool shouldClose() const;
    bool minimized() const;  // iconified, or a 0 x 0 framebuffer
    void setVsync(bool on);
    std::string glRenderer() const;  // GL_RENDERER / GL_VERSION
    std::string glVersion() const;

    // Dear ImGui frame around the application's UI code.
    void beginImGuiFrame();
    void endImGuiFrame();          // ImGui::Render()
    void drawImGui();              // the last ImGui draw data into the bound framebuffer
    void swapBuffers();

private:
    GLFWwindow* window_ = nullptr;
    bool imgui_ = false;
};

}  // namespace vantage::gui
