#include "ui/viewer_window.hpp"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include "ui/viewer_app.hpp"

namespace tilecast::viewer {

namespace {

std::string g_glfwError;

void onGlfwError(int, const char* text) { g_glfwError = text ? text : "unknown GLFW error"; }

// GLFW for the lifetime of one window; errors become exceptions with GLFW's own words.
class GlfwSession {
 public:
  GlfwSession() {
    glfwSetErrorCallback(onGlfwError);
    if (!glfwInit()) throw std::runtime_error("cannot open a window: " + g_glfwError);
  }
  ~GlfwSession() { glfwTerminate(); }
  GlfwSession(const GlfwSession&) = delete;
  GlfwSession& operator=(const GlfwSession&) = delete;
};

GLFWwindow* openWindow(const WindowOptions& o) {
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  // Window pixels are frame pixels: the frame is drawn 1:1 (screenshots compare them exactly).
  glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_FALSE);
  GLFWwindow* w = glfwCreateWindow(o.windowWidth, o.windowHeight, ("Tilecast - " + o.endpoint).c_str(), nullptr, nullptr);
  if (!w) throw std::runtime_error("cannot open an OpenGL 3.3 core window: " + g_glfwError);
  glfwMakeContextCurrent(w);
  glfwSwapInterval(1);
  return w;
}

// ImGui for one window, its backends set up after the app's own GLFW callbacks so they chain.
class ImGuiSession {
 public:
  explicit ImGuiSession(GLFWwindow* w) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // the layout is fixed; write no imgui.ini into the working folder
    ImGui::StyleColorsDark();
    m_window = w;
  }
  void initBackends() {
    ImGui_ImplGlfw_InitForOpenGL(m_window, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    m_backends = true;
  }
  ~ImGuiSession() {
    if (m_backends) {
      ImGui_ImplOpenGL3_Shutdown();
      ImGui_ImplGlfw_Shutdown();
    }
    ImGui::DestroyContext();
  }
  ImGuiSession(const ImGuiSession&) = delete;
  ImGuiSession& operator=(const ImGuiSession&) = delete;

 private:
  GLFWwindow* m_window = nullptr;
  bool m_backends = false;
};

}  // namespace

bool displayAvailable() {
  const char* x = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!x || !*x) && (!wayland || !*wayland)) return false;
  glfwSetErrorCallback(onGlfwError);
  // GLFW stays initialised for the window that follows (its glfwInit() is then a no-op, and its
  // end terminates GLFW). Closing this connection first would leave an X server with no client,
  // which resets itself, and a window opened during the reset fails ("Failed to open display":
  // one start in three under xvfb-run on a loaded machine).
  return glfwInit() == GLFW_TRUE;
}

int runViewerWindow(const WindowOptions& options) {
  GlfwSession glfw;
  GLFWwindow* window = openWindow(options);
  int code;
  {
    ImGuiSession imgui(window);
    ViewerApp app(window, options);
    imgui.initBackends();
    code = app.run();
    // The app (and its texture) goes before the context it lives in.
  }
  glfwDestroyWindow(window);
  return code;
}

}  // namespace tilecast::viewer
