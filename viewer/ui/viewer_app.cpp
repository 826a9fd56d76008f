#include "ui/viewer_app.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <thread>

#include <GL/gl.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include "ui/overlays.hpp"
#include "ui/panels.hpp"
#include "ui/script_runner.hpp"

namespace tilecast::viewer {

namespace {

using nlohmann::json;

// The UI redraws at most this often (llvmpipe draws a frame in a few ms; without a cap a stream
// of small messages would keep a core busy redrawing).
constexpr double kMinFrameIntervalMs = 4;
constexpr int kPanelWidthPx = 370;

ViewerApp* appOf(GLFWwindow* w) { return static_cast<ViewerApp*>(glfwGetWindowUserPointer(w)); }

PointerButton buttonOf(int glfwButton) {
  return glfwButton == GLFW_MOUSE_BUTTON_MIDDLE ? PointerButton::Middle
         : glfwButton == GLFW_MOUSE_BUTTON_RIGHT ? PointerButton::Right
                                                 : PointerButton::Left;
}

void onMouseButton(GLFWwindow* w, int button, int action, int mods) {
  double x, y;
  glfwGetCursorPos(w, &x, &y);
  if (action == GLFW_PRESS && !ImGui::GetIO().WantCaptureMouse)
    appOf(w)->pointerPress(buttonOf(button), x, y, mods & GLFW_MOD_SHIFT, Clock::now());
  if (action == GLFW_RELEASE) appOf(w)->pointerRelease(buttonOf(button), Clock::now());
}

void onCursor(GLFWwindow* w, double x, double y) { appOf(w)->pointerMove(x, y, Clock::now()); }

void onScroll(GLFWwindow* w, double, double dy) {
  if (!ImGui::GetIO().WantCaptureMouse) appOf(w)->wheel(dy, Clock::now());
}

void onKey(GLFWwindow* w, int key, int, int action, int) {
  if (action != GLFW_PRESS || ImGui::GetIO().WantCaptureKeyboard) return;
  ViewerApp& app = *appOf(w);
  switch (key) {
    case GLFW_KEY_R: app.resetView(Clock::now()); break;
    case GLFW_KEY_S: {
      char name[64];
      std::snprintf(name, sizeof name, "tilecast-screenshot-%lld.png", (long long)std::time(nullptr));
      app.screenshot(name);
      break;
    }
    case GLFW_KEY_T:
    case GLFW_KEY_F1: app.settings().showStats = !app.settings().showStats; break;
    case GLFW_KEY_H: app.settings().showHelp = !app.settings().showHelp; break;
    case GLFW_KEY_TAB: app.settings().showPanel = !app.settings().showPanel; break;
    case GLFW_KEY_Q:
    case GLFW_KEY_ESCAPE: app.quit(0); break;
    default: break;
  }
}

double msOf(Clock::time_point t, Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(t - start).count();
}

}  // namespace

ViewerApp::ViewerApp(GLFWwindow* window, const WindowOptions& options)
    : m_window(window),
      m_options(options),
      m_link([&] {
        LinkOptions l;
        l.endpoint = options.endpoint;
        l.receiveHighWaterMark = options.receiveHighWaterMark;
        l.delivery = options.delivery;
        l.curve = options.curve;
        l.wake = [] { glfwPostEmptyEvent(); };  // thread-safe: ends glfwWaitEvents on the UI thread
        return l;
      }()),
      m_frame(options.fill == "bilinear" ? transport::Fill::Bilinear : transport::Fill::Replicate) {
  m_settings.follow = options.follow;
  m_settings.showStats = options.statistics;
  if (!options.script.empty()) m_script = std::make_unique<ScriptRunner>(loadScript(options.script), options.scriptTimeoutS);
  glfwSetWindowUserPointer(window, this);
  // Installed before ImGui's backend, which calls these after updating its own state.
  glfwSetMouseButtonCallback(window, onMouseButton);
  glfwSetCursorPosCallback(window, onCursor);
  glfwSetScrollCallback(window, onScroll);
  glfwSetKeyCallback(window, onKey);
}

ViewerApp::~ViewerApp() = default;

double ViewerApp::nowMs() const { return msOf(Clock::now(), m_start); }

int ViewerApp::run() {
  auto lastFrame = Clock::now() - std::chrono::seconds(1);
  while (!m_quit && !glfwWindowShouldClose(m_window)) {
    double waitS = 0.25;
    if (m_script && m_script->active()) waitS = std::min(waitS, m_script->wakeInS(*this));
    glfwWaitEventsTimeout(std::max(waitS, 0.0));
    const double sinceMs = msOf(Clock::now(), lastFrame);
    if (sinceMs < kMinFrameIntervalMs)
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(kMinFrameIntervalMs - sinceMs));
    glfwPollEvents();
    drainLink();
    if (m_script) m_script->step(*this);
    if (m_quit) break;
    const auto begin = Clock::now();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    const auto uploadBegin = Clock::now();
    m_texture.update(m_frame);
    const auto uploadEnd = Clock::now();
    drawUi();
    ImGui::Render();
    const auto drawBegin = Clock::now();
    int w, h;
    glfwGetFramebufferSize(m_window, &w, &h);
    glViewport(0, 0, w, h);
    glClearColor(0.11f, 0.12f, 0.14f, 1.f);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    m_uiVertices = ImGui::GetDrawData()->TotalVtxCount;
    glFinish();  // so the phases below are told apart (the swap waits for the drawing anyway)
    afterFrameDrawn();
    const auto swapBegin = Clock::now();
    glfwSwapBuffers(m_window);
    lastFrame = Clock::now();
    m_uploadMs = msOf(uploadEnd, uploadBegin);
    m_uiFrameMs = msOf(lastFrame, begin);
    if (m_stats.dragging())
      m_dragUi.add(m_uiFrameMs, m_uploadMs, msOf(drawBegin, begin) - m_uploadMs, msOf(swapBegin, drawBegin),
                   msOf(lastFrame, swapBegin));
    m_stats.displayed(m_frame, nowMs());
    if (m_frame.complete() && m_frame.epoch() != m_shownCompleteEpoch) {
      m_shownCompleteEpoch = m_frame.epoch();
      ++m_completeFramesShown;
      m_serverStats = nullptr;
      m_chosenStepMm = 0;
      // Not during a drag: the question would queue in front of the next camera.
      if (!m_stats.dragging()) askServerStats();
      if (m_options.quitAfterFrames > 0 && int(m_completeFramesShown) >= m_options.quitAfterFrames) quit(0);
      else if (m_options.turntable) turnTable();
    }
  }
  return m_exitCode;
}

void ViewerApp::drainLink() {
  for (LinkEvent& e : m_link.poll()) {
    if (e.generation != m_generation) {
      // A new connection (or a restarted server): its epochs start afresh.
      m_generation = e.generation;
      m_frame.reset();
      m_stats.connected(nowMs());
      m_newestAsked = m_shownCompleteEpoch = m_serverStatsAsked = 0;
      m_serverStats = nullptr;
      m_serverStatsUnsupported = false;
      if (m_viewSent && !m_settings.follow) m_viewSent = false, setView(m_settings.view, Clock::now());
    }
    switch (e.kind) {
      case LinkEvent::Kind::Connected: onConnected(e); break;
      case LinkEvent::Kind::Disconnected: showError(e.text + ": reconnecting"); break;
      case LinkEvent::Kind::Message: {
        std::size_t raw = 0;
        for (const auto& r : e.message.records) raw += r.rawSize();
        if (m_frame.apply(e.message, e.fromSnapshot)) {
          const auto& h = e.message.header;
          m_settings.width = h.width;
          m_settings.height = h.height;
          m_settings.levels = h.refinement.levels;
          m_settings.tileSize = h.refinement.tileSize;
        }
        m_stats.messageApplied(m_frame, e.wireBytes, raw, nowMs());
        break;
      }
      case LinkEvent::Kind::Reply:
        m_stats.requestAcknowledged(e.epoch, msOf(e.eventTime, m_start), nowMs());
        m_newestAsked = std::max(m_newestAsked, e.epoch);
        m_ticketAnswered = std::max(m_ticketAnswered, e.ticket);
        break;
      case LinkEvent::Kind::FrameStats: onServerStats(e); break;
      case LinkEvent::Kind::Error:
        m_ticketAnswered = std::max(m_ticketAnswered, e.ticket);
        showError(e.text);
        break;
    }
  }
}

void ViewerApp::onConnected(const LinkEvent& e) {
  m_welcome = json::parse(e.text, nullptr, false);
  if (m_welcome.is_object()) {
    m_settings.codec = m_welcome.value("codec", "?");
    m_settings.format = m_welcome.value("format", "?");
  }
  m_volume = e.volume;
  if (m_volume) {
    m_settings.tf = EditableTf::from(m_volume->tf);
    m_settings.tfKnown = true;
    m_settings.render = m_volume->settings;
    m_settings.dose = doseDisplayOf(m_volume->settings.dose);
  }
  if (!std::isnan(m_options.azimuthDeg) || !std::isnan(m_options.elevationDeg) || !std::isnan(m_options.zoom)) {
    OrbitView v = m_settings.view;
    if (!std::isnan(m_options.azimuthDeg)) v.azimuthDeg = m_options.azimuthDeg;
    if (!std::isnan(m_options.elevationDeg)) v.elevationDeg = m_options.elevationDeg;
    if (!std::isnan(m_options.zoom)) v.zoom = m_options.zoom;
    m_options.azimuthDeg = m_options.elevationDeg = m_options.zoom = NAN;  // once, not on every reconnection
    setView(v, Clock::now());
  }
  if (!m_options.session.empty()) {
    try {
      loadSession(m_options.session, Clock::now());
    } catch (const std::exception& ex) {
      showError(ex.what());
    }
    m_options.session.clear();
  }
}

void ViewerApp::askServerStats() {
  if (m_serverStatsUnsupported || m_serverStatsAsked != 0) return;
  m_serverStatsAsked = m_frame.epoch();
  m_link.send({{"type", "frame_stats"}}, Clock::now());
}

void ViewerApp::onServerStats(const LinkEvent& e) {
  const std::uint64_t asked = std::exchange(m_serverStatsAsked, 0);
  if (e.reply.value("type", "") != "frame_stats") {
    m_serverStatsUnsupported = true;  // a server from before the request; the overlay says so
    return;
  }
  // The engine marks a frame done just after its last tile-level left, which may be after the
  // viewer showed it: ask again. A reply about another frame (a newer one has started) ends it.
  if (e.epoch != asked || e.epoch != m_frame.epoch() || e.reply.value("cancelled", false)) return;
  if (!e.reply.value("done", false)) return askServerStats();
  m_serverStats = e.reply;
  // predictedPsnrDb 0: the settings fixed the step; otherwise (a number, or null for "as the
  // reference") the quality target chose it.
  const json& predicted = e.reply.value("predictedPsnrDb", json(0));
  const bool chosen = predicted.is_null() || (predicted.is_number() && predicted.get<double>() != 0);
  m_chosenStepMm = chosen ? e.reply.value("stepMm", 0.0) : 0.0;
}

// While a drag turns the view, its frames are rendered at the step the quality target chose for
// the last still frame, given in set_params: the server then skips the per-view check of the
// choice (on the CT head at 512x512, 8 of level 0's 11 ms), so level 0 of each camera is on screen
// sooner; the still frame after the drag chooses afresh. Nothing changes without a target or
// with a step the user set.
void ViewerApp::beginMotion(Clock::time_point at) {
  m_lastMotionStepMm = 0;
  if (m_settings.follow || m_settings.render.stepMm != 0 || m_settings.render.qualityDb <= 0 || !(m_chosenStepMm > 0))
    return;
  m_motionStep = true;
  m_lastMotionStepMm = m_chosenStepMm;
  m_ticketSent = m_link.send({{"type", "set_params"}, {"step", m_chosenStepMm}}, at);
}

void ViewerApp::endMotion(Clock::time_point at) {
  if (!std::exchange(m_motionStep, false)) return;
  m_ticketSent = m_link.send({{"type", "set_params"}, {"step", 0}}, at);
}

void ViewerApp::setView(const OrbitView& view, Clock::time_point at) {
  m_settings.view = view;
  if (m_settings.follow) return;
  const Grid* grid = m_volume ? &m_volume->grid : nullptr;
  m_ticketSent = m_link.sendCamera(cameraRequests(grid, view, m_viewSent ? &m_sentView : nullptr), at);
  m_sentView = view;
  m_viewSent = true;
}

void ViewerApp::resetView(Clock::time_point at) { setView(OrbitView{}, at); }

void ViewerApp::sendParams(const json& fields, Clock::time_point at) {
  m_chosenStepMm = 0;  // the look may change: the next still frame says what it chose
  json r = fields;
  r["type"] = "set_params";
  m_ticketSent = m_link.send(r, at);
}

void ViewerApp::sendTf(Clock::time_point at) {
  m_chosenStepMm = 0;
  try {
    m_ticketSent = m_link.send({{"type", "set_transfer_function"}, {"tf", m_settings.tf.toJson()}}, at);
  } catch (const TransferFunctionError& e) {
    showError(e.what());
  }
}

void ViewerApp::sendPreset(const std::string& preset, Clock::time_point at) {
  m_chosenStepMm = 0;
  if (m_volume) {
    try {
      m_settings.tf = EditableTf::from(presetTransferFunction(preset, m_volume->range, m_volume->huOffset));
      m_settings.tfKnown = true;
    } catch (const TransferFunctionError& e) {
      showError(e.what());
      return;
    }
  }
  m_ticketSent = m_link.send({{"type", "set_transfer_function"}, {"tf", preset}}, at);
}

void ViewerApp::pointerPress(PointerButton b, double x, double y, bool shift, Clock::time_point at) {
  const bool was = m_gestures.dragging();
  m_gestures.press(b, x, y, shift);
  if (!was && m_gestures.dragging()) {
    m_stats.dragStarted(msOf(at, m_start));
    m_dragUi = {};
    beginMotion(at);
  }
}

void ViewerApp::pointerRelease(PointerButton b, Clock::time_point at) {
  const bool was = m_gestures.dragging();
  m_gestures.release(b);
  if (was && !m_gestures.dragging()) {
    m_stats.dragEnded(msOf(at, m_start));
    endMotion(at);
  }
}

void ViewerApp::pointerMove(double x, double y, Clock::time_point at) {
  OrbitView v = m_settings.view;
  const double mmPerPx = m_volume ? mmPerPixel(m_volume->grid, v, std::max(1, m_frame.height())) : 1.0;
  if (m_gestures.move(x, y, v, mmPerPx)) setView(v, at);
}

void ViewerApp::wheel(double steps, Clock::time_point at) {
  OrbitView v = m_settings.view;
  if (m_gestures.wheel(steps, v)) setView(v, at);
}

bool ViewerApp::settled() const {
  return m_link.connected() && m_ticketAnswered >= m_ticketSent && m_frame.complete() &&
         m_frame.epoch() >= m_newestAsked && m_shownCompleteEpoch == m_frame.epoch() && m_serverStatsAsked == 0;
}

void ViewerApp::turnTable() {
  OrbitView v = m_settings.view;
  v.azimuthDeg += m_options.turntableStepDeg;
  if (v.azimuthDeg >= 180) v.azimuthDeg -= 360;
  setView(v, Clock::now());
}

void ViewerApp::quit(int code) {
  m_quit = true;
  m_exitCode = code;
}

void ViewerApp::showError(const std::string& message) {
  m_lastError = message;
  m_lastErrorMs = nowMs();
  std::fprintf(stderr, "tilecast view: %s\n", message.c_str());
}

void ViewerApp::drawUi() {
  const ImGuiIO& io = ImGui::GetIO();
  const int panel = m_settings.showPanel ? kPanelWidthPx : 0;
  m_layout.viewX = panel;
  m_layout.viewY = 0;
  m_layout.viewWidth = std::max(0, int(io.DisplaySize.x) - panel);
  m_layout.viewHeight = int(io.DisplaySize.y);
  drawFrame();
  if (m_settings.showPanel) drawControlPanel(*this, kPanelWidthPx);
  drawOverlays(*this, m_layout);
  if (nowMs() - m_lastErrorMs < 6000 || !m_link.connected()) drawStatusBanner(*this, m_layout);
}

void ViewerApp::drawFrame() {
  if (m_texture.id() == 0) return;
  // Centred at whole pixels, one texel per pixel.
  m_layout.frameX = m_layout.viewX + std::max(0, (m_layout.viewWidth - m_texture.width()) / 2);
  m_layout.frameY = m_layout.viewY + std::max(0, (m_layout.viewHeight - m_texture.height()) / 2);
  drawFrameExactly(m_texture.id(), m_layout.frameX, m_layout.frameY, m_texture.width(), m_texture.height());
}

void ViewerApp::afterFrameDrawn() {
  if (m_pendingScreenshot.empty() || --m_screenshotFramesLeft > 0) return;
  int w, h;
  glfwGetFramebufferSize(m_window, &w, &h);
  const std::string file = std::exchange(m_pendingScreenshot, {});
  try {
    writePng(file, readWindowRgb(w, h), w, h, 3);
  } catch (const std::exception& e) {
    showError(e.what());
    if (m_script) quit(1);
  }
}

void ViewerApp::saveFrame(const std::string& file) const {
  if (m_frame.width() == 0) throw std::runtime_error("save-frame: no frame has arrived yet");
  writePng(file, m_frame.image().rgba8(m_frame.fill()), m_frame.width(), m_frame.height(), 4);
}

}  // namespace tilecast::viewer
