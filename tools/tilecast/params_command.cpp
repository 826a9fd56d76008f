// `tilecast params`: the one parameter description, as a table, as JSON (for clients such as
// tools/tilecast_client.py to check theirs against) or as the Markdown of docs/PROTOCOL.md.
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.hpp"

namespace tilecast::cli {

namespace {

const char* typeName(ParameterType t) {
  switch (t) {
    case ParameterType::Flag: return "bool";
    case ParameterType::Number: return "number";
    case ParameterType::Integer: return "integer";
    case ParameterType::Choice: return "string";
    case ParameterType::Numbers: return "numbers";
    case ParameterType::NumberOrAuto: return "number or auto";
    case ParameterType::OptionalNumbers: return "numbers or []";
    case ParameterType::NumberList: return "list of numbers";
    case ParameterType::NumberLists: return "lists of numbers";
    case ParameterType::TransferFunction: return "string or object";
    case ParameterType::Text: return "text";
  }
  return "?";
}

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string choiceList(const ParameterDescription& p) {
  std::string out;
  for (char ch : p.choices) out += ch == '|' ? std::string(", ") : std::string(1, ch);
  return out;
}

std::vector<std::string> choiceItems(const ParameterDescription& p) {
  std::vector<std::string> out;
  std::stringstream ss{std::string(p.choices)};
  for (std::string item; std::getline(ss, item, '|');) out.push_back(item);
  return out;
}

std::string range(const ParameterDescription& p) {
  switch (p.type) {
    case ParameterType::Flag: return "true, false";
    case ParameterType::Text: return "";
    case ParameterType::Choice: return choiceList(p);
    case ParameterType::TransferFunction: {
      if (!p.choices.empty()) return choiceList(p) + ", {...}";
      std::string out = "auto";
      for (const auto& n : presetNames()) out += ", " + n;
      return out + ", {...}";
    }
    case ParameterType::Numbers: return std::to_string(p.count) + " × " + number(p.min) + " … " + number(p.max);
    case ParameterType::OptionalNumbers:
      return std::to_string(p.count) + " × " + number(p.min) + " … " + number(p.max) + ", or []";
    case ParameterType::NumberList: return "1 to " + std::to_string(p.count) + " × " + number(p.min) + " … " + number(p.max);
    case ParameterType::NumberLists:
      return "up to " + std::to_string(p.maxLists) + " × (" + std::to_string(p.count) + " × " + number(p.min) +
             " … " + number(p.max) + ")";
    default: return number(p.min) + " … " + number(p.max);
  }
}

// Every parameter: the frame's, then the command line's inputs ("request": "command line").
std::vector<const ParameterDescription*> everyParameter() {
  std::vector<const ParameterDescription*> all;
  for (const ParameterDescription& p : parameterDescriptions()) all.push_back(&p);
  for (const ParameterDescription& p : inputParameterDescriptions()) all.push_back(&p);
  return all;
}

nlohmann::ordered_json asJson() {
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (const ParameterDescription* q : everyParameter()) {
    const ParameterDescription& p = *q;
    nlohmann::ordered_json j = {{"name", p.name},
                                {"option", "--" + std::string(p.option)},
                                {"request", toString(p.request)},
                                {"type", typeName(p.type)},
                                {"unit", p.unit},
                                {"default", p.defaultValue},
                                {"modes", nlohmann::ordered_json::array()},
                                {"help", p.help}};
    for (BlendMode m : {BlendMode::Composite, BlendMode::Mip, BlendMode::MinIp, BlendMode::Average, BlendMode::Xray,
                        BlendMode::Iso})
      if (p.modes & modeBit(m)) j["modes"].push_back(toString(m));
    const bool lists = p.type == ParameterType::Numbers || p.type == ParameterType::OptionalNumbers ||
                       p.type == ParameterType::NumberList || p.type == ParameterType::NumberLists;
    if (lists || p.type == ParameterType::Number || p.type == ParameterType::Integer ||
        p.type == ParameterType::NumberOrAuto) {
      j["min"] = p.min;
      j["max"] = p.max;
    }
    if (lists) {
      j["count"] = p.count;
      j["integer"] = p.integer;
    }
    if (p.type == ParameterType::NumberLists) j["maxLists"] = p.maxLists;
    if (p.type == ParameterType::Integer) j["integer"] = true;
    // A transfer function's presets are its choices where it has them (the dose's colour maps).
    if (!p.choices.empty()) j["choices"] = choiceItems(p);
    if (p.type == ParameterType::TransferFunction) j["presets"] = p.choices.empty() ? presetNames() : choiceItems(p);
    all.push_back(j);
  }
  return all;
}

// The table of docs/PROTOCOL.md, between its markers (a test compares the two).
void printMarkdown() {
  std::printf("| field | request | type | unit | range | default | modes | meaning (command line) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const ParameterDescription& p : parameterDescriptions())
    std::printf("| `%s` | %s | %s | %s | %s | %s | %s | %s (`--%s`) |\n", std::string(p.name).c_str(), toString(p.request),
                typeName(p.type), std::string(p.unit).c_str(), range(p).c_str(), std::string(p.defaultValue).c_str(),
                modeNames(p.modes).c_str(), std::string(p.help).c_str(), std::string(p.option).c_str());
}

void printText() {
  for (const ParameterDescription* q : everyParameter()) {
    const ParameterDescription& p = *q;
    if (&p == inputParameterDescriptions().data())
      std::printf("\nInputs (command line only: a viewer renders the scene the server loaded)\n");
    std::printf("--%-13s %-22s %-24s %s%s%s\n    %s\n", std::string(p.option).c_str(), toString(p.request),
                (range(p) + (p.unit.empty() ? "" : " " + std::string(p.unit))).c_str(),
                p.defaultValue.empty() ? "" : "default ", std::string(p.defaultValue).c_str(),
                p.modes == kAllModes ? "" : ("; " + modeNames(p.modes)).c_str(), std::string(p.help).c_str());
  }
}

}  // namespace

void addParamsCommand(CLI::App& app) {
  auto format = std::make_shared<std::string>("text");
  CLI::App* cmd = app.add_subcommand("params", "Describe every parameter: the frame's (render and serve options, protocol fields) and the inputs'");
  auto* group = cmd->add_option_group("Format");
  group->add_flag_callback("--json", [format] { *format = "json"; }, "One JSON array, one object per parameter (inputs with request \"command line\")");
  group->add_flag_callback("--markdown", [format] { *format = "markdown"; }, "The table of docs/PROTOCOL.md");
  group->require_option(0, 1);
  cmd->callback([format] {
    if (*format == "json") std::printf("%s\n", asJson().dump(1).c_str());
    else if (*format == "markdown") printMarkdown();
    else printText();
  });
}

}  // namespace tilecast::cli
