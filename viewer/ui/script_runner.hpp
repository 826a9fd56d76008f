// Runs a --script's commands inside the UI loop, one step per UI frame, so waiting never blocks
// the window: drags are fed to the pointer handler at kDragEventsPerSecond in real time, and
// files are written from what the window holds at that moment.
#pragma once

#include <vector>

#include "model/script.hpp"
#include "net/server_link.hpp"

namespace tilecast::viewer {

class ViewerApp;

class ScriptRunner {
 public:
  ScriptRunner(std::vector<ScriptCommand> commands, double waitTimeoutS);

  /// Runs commands until one has to wait; on a failure shows it and quits with exit code 1.
  void step(ViewerApp& app);
  bool active() const { return m_next < m_commands.size(); }
  /// How long the UI loop may sleep before the next step is due.
  double wakeInS(const ViewerApp& app) const;

 private:
  /// Starts or continues the current command; true when it is done.
  bool run(const ScriptCommand& c, ViewerApp& app);
  bool drag(const ScriptCommand& c, ViewerApp& app);

  std::vector<ScriptCommand> m_commands;
  std::size_t m_next = 0;
  bool m_started = false;  // the current command has begun (waits, drags, screenshots)
  Clock::time_point m_startedAt;
  int m_dragEventsSent = 0;
  bool m_requested = false;  // a screenshot was asked for
  double m_dragX0 = 0, m_dragY0 = 0;
  double m_waitTimeoutS;
  Clock::time_point m_createdAt = Clock::now();  // the script waits this long for a server at most
};

}  // namespace tilecast::viewer
