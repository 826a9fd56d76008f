// `tilecast view --script FILE`: the commands that drive the window without a person, one a
// line. Parsing is here (no GUI); the window runs them (viewer/ui/script_runner.cpp).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace tilecast::viewer {

class ScriptError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ScriptOp {
  Camera,        ///< camera AZ EL ZOOM: absolute, as render --azimuth --elevation --zoom (pan reset)
  Orbit,         ///< orbit DAZ DEL: degrees added
  Zoom,          ///< zoom F: zoom multiplied by F
  Pan,           ///< pan DX DY: as a middle-button drag of that many window pixels
  Drag,          ///< drag DX DY MS: a left-button drag spread over MS ms of mouse events at 60/s
  Tf,            ///< tf PRESET
  Mode,          ///< mode NAME: the blend mode
  Overlay,       ///< overlay on|off: the statistics overlay
  Panel,         ///< panel on|off: the control panel
  Wait,          ///< wait MS
  WaitComplete,  ///< wait-complete: until every request is answered and its frame shown complete
  SaveFrame,     ///< save-frame FILE.png: the assembled frame, exactly the pixels received
  Screenshot,    ///< screenshot FILE.png: the whole window
  Stats,         ///< stats FILE.json
  SessionSave,   ///< session-save FILE.json
  SessionLoad,   ///< session-load FILE.json
  Quit,
};

struct ScriptCommand {
  ScriptOp op = ScriptOp::Quit;
  std::vector<double> numbers;
  std::string text;  ///< file name, preset, mode, on/off
  int line = 0;
};

/// Mouse events per second of a scripted drag.
inline constexpr double kDragEventsPerSecond = 60;

/// Blank lines and lines starting with # are skipped. Throws ScriptError "LINE: message" for an
/// unknown command or wrong arguments.
std::vector<ScriptCommand> parseScript(const std::string& text);
/// Reads and parses a file; throws ScriptError naming it.
std::vector<ScriptCommand> loadScript(const std::string& file);

}  // namespace tilecast::viewer
