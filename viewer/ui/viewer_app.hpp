// The viewer's UI thread: it owns the window, the picture (FrameView), the statistics and every
// setting, applies what the link hands over, and turns input, panels and script commands into
// requests. GL and ImGui are used from this thread only.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "model/frame_view.hpp"
#include "model/gestures.hpp"
#include "model/session.hpp"
#include "model/tf_model.hpp"
#include "model/view_stats.hpp"
#include "model/volume_info.hpp"
#include "net/server_link.hpp"
#include "ui/gl_frame.hpp"
#include "ui/viewer_window.hpp"

struct GLFWwindow;

namespace tilecast::viewer {

class ScriptRunner;

/// Where things were drawn in the last UI frame, in window pixels (for scripts and tests).
struct Layout {
  int viewX = 0, viewY = 0, viewWidth = 0, viewHeight = 0;  ///< the area right of the panel
  int frameX = 0, frameY = 0;                                ///< the frame's top-left, drawn 1:1
  /// The statistics overlay where it was last drawn, and whether it is drawn now.
  int overlayX = 0, overlayY = 0, overlayWidth = 0, overlayHeight = 0;
  bool overlayShown = false;
};

/// UI frame times over the last drag.
struct UiFrameTimes {
  int frames = 0;
  double sumMs = 0, maxMs = 0, uploadSumMs = 0, buildSumMs = 0, drawSumMs = 0, swapSumMs = 0;
  /// A frame's phases: building the UI (ImGui), uploading the texture, drawing (GL), swapping.
  void add(double frameMs, double uploadMs, double buildMs, double drawMs, double swapMs) {
    ++frames;
    sumMs += frameMs;
    uploadSumMs += uploadMs;
    buildSumMs += buildMs;
    drawSumMs += drawMs;
    swapSumMs += swapMs;
    maxMs = frameMs > maxMs ? frameMs : maxMs;
  }
  double mean(double sum) const { return frames ? sum / frames : 0.0; }
};

/// Everything the panels show and change.
struct ViewerSettings {
  OrbitView view;
  EditableTf tf;
  bool tfKnown = false;
  RenderSettings render;
  int levels = 5, tileSize = 16, width = 512, height = 512;
  std::string codec = "?", format = "?";
  float windowLevelHu = 40, windowWidthHu = 400;
  int sizeEdit[2] = {0, 0};  ///< the size field of the panel, 0 until first shown
  float qualityDb = 45;      ///< the target the panel's switch turns back on
  DoseDisplay dose;
  CropBox crop;
  bool follow = false, showStats = true, showHelp = false, showPanel = true;
  std::string sessionPath = "tilecast-session.json";
};

class ViewerApp {
 public:
  ViewerApp(GLFWwindow* window, const WindowOptions& options);
  ~ViewerApp();
  /// The loop; returns the exit code.
  int run();

  // What panels, keys and scripts do.
  void setView(const OrbitView& view, Clock::time_point eventTime);
  void resetView(Clock::time_point eventTime);
  void sendParams(const nlohmann::json& fields, Clock::time_point eventTime);
  void sendTf(Clock::time_point eventTime);
  void sendPreset(const std::string& preset, Clock::time_point eventTime);
  void setFill(transport::Fill fill) { m_frame.setFill(fill); }
  /// Write files now; throw std::runtime_error naming the file.
  void saveFrame(const std::string& file) const;
  void saveSession(const std::string& file) const;
  void loadSession(const std::string& file, Clock::time_point eventTime);
  void writeStats(const std::string& file) const;
  /// Taken after the second UI frame from now is drawn: ImGui fits an auto-sized window (the
  /// statistics) to new content one frame late, so the next frame may show it cut off.
  void screenshot(const std::string& file) {
    m_pendingScreenshot = file;
    m_screenshotFramesLeft = 2;
  }
  bool screenshotPending() const { return !m_pendingScreenshot.empty(); }
  void quit(int exitCode);
  void showError(const std::string& message);

  // Pointer events in window pixels (GLFW callbacks and scripted drags).
  void pointerPress(PointerButton button, double x, double y, bool shift, Clock::time_point at);
  void pointerRelease(PointerButton button, Clock::time_point at);
  void pointerMove(double x, double y, Clock::time_point at);
  void wheel(double steps, Clock::time_point at);

  /// Every request answered, and the newest frame asked for complete and on screen.
  bool settled() const;
  double nowMs() const;

  ViewerSettings& settings() { return m_settings; }
  const FrameView& frame() const { return m_frame; }
  const ViewStats& stats() const { return m_stats; }
  const std::optional<VolumeInfo>& volume() const { return m_volume; }
  const Layout& layout() const { return m_layout; }
  std::string linkStatus() const { return m_link.status(); }
  bool linkConnected() const { return m_link.connected(); }
  const std::string& lastError() const { return m_lastError; }
  double frameUploadMs() const { return m_uploadMs; }
  double uiFrameMs() const { return m_uiFrameMs; }
  const nlohmann::json& welcome() const { return m_welcome; }
  /// The server's statistics of the frame on screen (`frame_stats`), null when it has none.
  const nlohmann::json& serverStats() const { return m_serverStats; }
  /// The step the last drag's frames were rendered with (0: the server's own choice per frame).
  double motionStepMm() const { return m_lastMotionStepMm; }

 private:
  void drainLink();
  void onConnected(const LinkEvent& e);
  void drawUi();
  void drawFrame();
  void afterFrameDrawn();
  void turnTable();
  void askServerStats();
  void beginMotion(Clock::time_point at);
  void endMotion(Clock::time_point at);
  void onServerStats(const LinkEvent& e);
  bool wantsRedraw() const;

  GLFWwindow* m_window;
  WindowOptions m_options;
  ServerLink m_link;
  FrameView m_frame;
  FrameTexture m_texture;
  ViewStats m_stats;
  Gestures m_gestures;
  ViewerSettings m_settings;
  std::optional<VolumeInfo> m_volume;
  std::optional<Session> m_sessionToApply;
  nlohmann::json m_welcome;
  /// The server's frame_stats of the complete frame on screen (null until they came), the epoch
  /// asked about while a question is out (0: none), and whether the server cannot answer.
  nlohmann::json m_serverStats;
  std::uint64_t m_serverStatsAsked = 0;
  bool m_serverStatsUnsupported = false;
  /// The step the quality target chose for the last still frame (0: unknown), which a drag's
  /// frames are rendered with, and whether the server was asked to do so.
  double m_chosenStepMm = 0, m_lastMotionStepMm = 0;
  bool m_motionStep = false;
  std::unique_ptr<ScriptRunner> m_script;
  Layout m_layout;
  UiFrameTimes m_dragUi;
  OrbitView m_sentView;
  bool m_viewSent = false;
  std::uint64_t m_generation = 0, m_newestAsked = 0, m_shownCompleteEpoch = 0, m_completeFramesShown = 0;
  std::uint64_t m_ticketSent = 0, m_ticketAnswered = 0;
  std::string m_pendingScreenshot, m_lastError;
  double m_lastErrorMs = -1e9, m_uploadMs = 0, m_uiFrameMs = 0;
  int m_uiVertices = 0, m_screenshotFramesLeft = 0;  // of the last UI frame: what the GL draws besides the frame's quad
  Clock::time_point m_start = Clock::now();
  bool m_quit = false, m_changed = true;
  int m_exitCode = 0;
};

}  // namespace tilecast::viewer
