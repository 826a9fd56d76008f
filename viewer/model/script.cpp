#include "script.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace tilecast::viewer {

namespace {

struct Syntax {
  ScriptOp op;
  int numbers;     // how many numbers follow the name
  bool text;       // then one word
  const char* usage;
};

const std::map<std::string, Syntax>& syntax() {
  static const std::map<std::string, Syntax> kSyntax = {
      {"camera", {ScriptOp::Camera, 3, false, "camera AZ EL ZOOM"}},
      {"orbit", {ScriptOp::Orbit, 2, false, "orbit DAZ DEL"}},
      {"zoom", {ScriptOp::Zoom, 1, false, "zoom F"}},
      {"pan", {ScriptOp::Pan, 2, false, "pan DX DY"}},
      {"drag", {ScriptOp::Drag, 3, false, "drag DX DY MS"}},
      {"tf", {ScriptOp::Tf, 0, true, "tf PRESET"}},
      {"mode", {ScriptOp::Mode, 0, true, "mode NAME"}},
      {"overlay", {ScriptOp::Overlay, 0, true, "overlay on|off"}},
      {"panel", {ScriptOp::Panel, 0, true, "panel on|off"}},
      {"wait", {ScriptOp::Wait, 1, false, "wait MS"}},
      {"wait-complete", {ScriptOp::WaitComplete, 0, false, "wait-complete"}},
      {"save-frame", {ScriptOp::SaveFrame, 0, true, "save-frame FILE.png"}},
      {"screenshot", {ScriptOp::Screenshot, 0, true, "screenshot FILE.png"}},
      {"stats", {ScriptOp::Stats, 0, true, "stats FILE.json"}},
      {"session-save", {ScriptOp::SessionSave, 0, true, "session-save FILE.json"}},
      {"session-load", {ScriptOp::SessionLoad, 0, true, "session-load FILE.json"}},
      {"quit", {ScriptOp::Quit, 0, false, "quit"}},
  };
  return kSyntax;
}

ScriptCommand parseLine(const std::string& line, int number) {
  std::istringstream in(line);
  std::string name;
  in >> name;
  auto fail = [&](const std::string& why) { return ScriptError(std::to_string(number) + ": " + why); };
  auto it = syntax().find(name);
  if (it == syntax().end()) {
    std::string known;
    for (const auto& [n, s] : syntax()) known += (known.empty() ? "" : ", ") + n;
    throw fail("unknown command '" + name + "' (known: " + known + ")");
  }
  const Syntax& s = it->second;
  ScriptCommand c{s.op, {}, {}, number};
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  if (int(words.size()) != s.numbers + (s.text ? 1 : 0)) throw fail("expected '" + std::string(s.usage) + "'");
  for (int i = 0; i < s.numbers; ++i) {
    char* end = nullptr;
    const double v = std::strtod(words[std::size_t(i)].c_str(), &end);
    if (*end != '\0' || !std::isfinite(v)) throw fail("'" + words[std::size_t(i)] + "' is not a number: " + s.usage);
    c.numbers.push_back(v);
  }
  if (s.text) c.text = words.back();
  if ((c.op == ScriptOp::Overlay || c.op == ScriptOp::Panel) && c.text != "on" && c.text != "off")
    throw fail("expected '" + std::string(s.usage) + "'");
  if ((c.op == ScriptOp::Wait && c.numbers[0] < 0) || (c.op == ScriptOp::Drag && !(c.numbers[2] > 0)))
    throw fail("times must be positive: " + std::string(s.usage));
  if ((c.op == ScriptOp::Camera && !(c.numbers[2] > 0)) || (c.op == ScriptOp::Zoom && !(c.numbers[0] > 0)))
    throw fail("zoom must be positive: " + std::string(s.usage));
  return c;
}

}  // namespace

std::vector<ScriptCommand> parseScript(const std::string& text) {
  std::vector<ScriptCommand> out;
  std::istringstream in(text);
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    out.push_back(parseLine(line, number));
  }
  return out;
}

std::vector<ScriptCommand> loadScript(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ScriptError("cannot read script " + file);
  std::stringstream text;
  text << in.rdbuf();
  try {
    return parseScript(text.str());
  } catch (const ScriptError& e) {
    throw ScriptError(file + ":" + e.what());
  }
}

}  // namespace tilecast::viewer
