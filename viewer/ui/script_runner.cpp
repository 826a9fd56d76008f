#include "ui/script_runner.hpp"

#include <cmath>
#include <cstdio>

#include "ui/viewer_app.hpp"

namespace tilecast::viewer {

namespace {

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

}  // namespace

ScriptRunner::ScriptRunner(std::vector<ScriptCommand> commands, double waitTimeoutS)
    : m_commands(std::move(commands)), m_waitTimeoutS(waitTimeoutS) {}

void ScriptRunner::step(ViewerApp& app) {
  // Not before the first connection is applied: a pan, a session or a preset needs the volume's
  // grid and range from it (a session loaded earlier lost its pan).
  if (!app.welcome().is_object()) {
    if (active() && std::chrono::duration<double>(Clock::now() - m_createdAt).count() > m_waitTimeoutS) {
      app.showError("script: no server answered within " + std::to_string(int(m_waitTimeoutS)) + " s (" +
                    app.linkStatus() + ")");
      app.quit(1);
    }
    return;
  }
  while (active()) {
    const ScriptCommand& c = m_commands[m_next];
    if (!m_started) {
      m_started = true;
      m_startedAt = Clock::now();
      m_dragEventsSent = 0;
      m_requested = false;
    }
    bool done;
    try {
      done = run(c, app);
    } catch (const std::exception& e) {
      app.showError("script line " + std::to_string(c.line) + ": " + e.what());
      app.quit(1);
      return;
    }
    if (!done) return;
    ++m_next;
    m_started = false;
  }
}

double ScriptRunner::wakeInS(const ViewerApp&) const {
  if (!active()) return 0.25;
  const ScriptCommand& c = m_commands[m_next];
  if (c.op == ScriptOp::Drag && m_started) {
    const double dueMs = (m_dragEventsSent + 1) * 1000.0 / kDragEventsPerSecond;
    return std::max(0.0, (dueMs - msSince(m_startedAt)) / 1000);
  }
  if (c.op == ScriptOp::Wait && m_started) return std::max(0.0, (c.numbers[0] - msSince(m_startedAt)) / 1000);
  return 0.005;  // conditions to poll: a few milliseconds keeps waits short without spinning
}

bool ScriptRunner::run(const ScriptCommand& c, ViewerApp& app) {
  const auto now = Clock::now();
  OrbitView v = app.settings().view;
  switch (c.op) {
    case ScriptOp::Camera:
      app.setView(OrbitView{c.numbers[0], c.numbers[1], c.numbers[2], 0, 0, v.ortho}, now);
      return true;
    case ScriptOp::Orbit:
      v.azimuthDeg += c.numbers[0];
      v.elevationDeg += c.numbers[1];
      app.setView(v, now);
      return true;
    case ScriptOp::Zoom:
      v.zoom *= c.numbers[0];
      app.setView(v, now);
      return true;
    case ScriptOp::Pan: {
      const auto& l = app.layout();
      const double x = l.frameX + app.frame().width() / 2.0, y = l.frameY + app.frame().height() / 2.0;
      app.pointerPress(PointerButton::Middle, x, y, false, now);
      app.pointerMove(x + c.numbers[0], y + c.numbers[1], now);
      app.pointerRelease(PointerButton::Middle, now);
      return true;
    }
    case ScriptOp::Drag: return drag(c, app);
    case ScriptOp::Tf: app.sendPreset(c.text, now); return true;
    case ScriptOp::Mode:
      app.settings().render.mode = parseBlendMode(c.text);
      app.sendParams({{"mode", c.text}}, now);
      return true;
    case ScriptOp::Overlay: app.settings().showStats = c.text == "on"; return true;
    case ScriptOp::Panel: app.settings().showPanel = c.text == "on"; return true;
    case ScriptOp::Wait: return msSince(m_startedAt) >= c.numbers[0];
    case ScriptOp::WaitComplete:
      if (app.settled()) return true;
      if (msSince(m_startedAt) > m_waitTimeoutS * 1000)
        throw std::runtime_error("wait-complete: no complete frame within " + std::to_string(int(m_waitTimeoutS)) +
                                 " s (" + app.linkStatus() + ")");
      return false;
    case ScriptOp::SaveFrame: app.saveFrame(c.text); return true;
    case ScriptOp::Screenshot:
      // Asked for in one step, taken when the next UI frame is drawn, done the step after.
      if (!m_requested) {
        m_requested = true;
        app.screenshot(c.text);
        return false;
      }
      return !app.screenshotPending();
    case ScriptOp::Stats: app.writeStats(c.text); return true;
    case ScriptOp::SessionSave: app.saveSession(c.text); return true;
    case ScriptOp::SessionLoad: app.loadSession(c.text, now); return true;
    case ScriptOp::Quit: app.quit(0); return true;
  }
  return true;
}

// Events at kDragEventsPerSecond, each moving the pointer to where the straight drag should be
// by then; the first presses the left button at the frame's centre, the last releases it.
bool ScriptRunner::drag(const ScriptCommand& c, ViewerApp& app) {
  const double durationMs = c.numbers[2];
  const int events = std::max(1, int(std::lround(durationMs / 1000 * kDragEventsPerSecond)));
  if (m_dragEventsSent == 0) {
    const auto& l = app.layout();
    m_dragX0 = l.frameX + app.frame().width() / 2.0;
    m_dragY0 = l.frameY + app.frame().height() / 2.0;
    app.pointerPress(PointerButton::Left, m_dragX0, m_dragY0, false, Clock::now());
  }
  const double elapsedMs = msSince(m_startedAt);
  while (m_dragEventsSent < events && (m_dragEventsSent + 1) * 1000.0 / kDragEventsPerSecond <= elapsedMs) {
    ++m_dragEventsSent;
    const double t = double(m_dragEventsSent) / events;
    app.pointerMove(m_dragX0 + t * c.numbers[0], m_dragY0 + t * c.numbers[1], Clock::now());
  }
  if (m_dragEventsSent < events) return false;
  app.pointerRelease(PointerButton::Left, Clock::now());
  return true;
}

}  // namespace tilecast::viewer
