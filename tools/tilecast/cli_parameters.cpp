#include "cli_parameters.hpp"

#include <sstream>
#include <stdexcept>

#include "cli_common.hpp"

namespace tilecast::cli {

namespace {

const char* groupOf(ParameterRequest request) {
  switch (request) {
    case ParameterRequest::Camera: return "Camera";
    case ParameterRequest::TransferFunction: return "Transfer function";
    case ParameterRequest::Params: return "Rendering";
    case ParameterRequest::Input: return "Input";
  }
  return "Rendering";
}

std::string rangeText(const ParameterDescription& p) {
  std::ostringstream s;
  switch (p.type) {
    case ParameterType::Number:
    case ParameterType::Integer:
    case ParameterType::NumberOrAuto:
    case ParameterType::Numbers:
    case ParameterType::OptionalNumbers:
    case ParameterType::NumberList:
    case ParameterType::NumberLists: s << p.min << ".." << p.max; break;
    case ParameterType::Choice: {
      std::string c(p.choices);
      for (char& ch : c)
        if (ch == '|') ch = ',';
      s << c;
      break;
    }
    default: break;
  }
  if (!p.unit.empty()) s << (s.tellp() > 0 ? " " : "") << p.unit;
  return s.str();
}

std::string helpOf(const ParameterDescription& p, const std::string& defaultText) {
  std::string help(p.help);
  const std::string range = rangeText(p);
  if (!range.empty()) help += " [" + range + "]";
  if (!defaultText.empty()) help += " (default: " + defaultText + ")";
  if (p.modes != kAllModes) help += "; " + modeNames(p.modes) + " only";
  return help;
}

const ParameterDescription* byName(std::string_view name) {
  const ParameterDescription* p = findParameter(name);
  return p ? p : findInputParameter(name);
}

}  // namespace

InputOption inputOption(std::string_view name) {
  const ParameterDescription* p = findInputParameter(name);
  if (!p) throw std::logic_error("no input parameter named " + std::string(name));
  const bool bare = p->type == ParameterType::Flag && p->bare;
  return {"--" + std::string(p->option), helpOf(*p, bare ? "" : std::string(p->defaultValue))};
}

void ParameterOptions::addTo(CLI::App& app, const std::map<std::string_view, std::string>& defaults) {
  std::map<std::string, CLI::Option_group*> groups;
  for (const ParameterDescription& p : parameterDescriptions()) {
    if (p.option.empty()) continue;
    auto entry = std::make_unique<Entry>();
    entry->description = &p;
    const std::string group = groupOf(p.request);
    if (!groups.count(group)) groups[group] = app.add_option_group(group);
    auto it = defaults.find(p.name);
    const std::string defaultText = it != defaults.end() ? it->second : std::string(p.defaultValue);
    const std::string flag = "--" + std::string(p.option);
    if (p.type == ParameterType::Flag && p.bare)
      entry->option = groups[group]->add_flag(flag, entry->flag, helpOf(p, ""));
    else if (p.type == ParameterType::NumberLists)
      entry->option = groups[group]->add_option(flag, entry->texts, helpOf(p, defaultText))
                          ->type_size(1)
                          ->allow_extra_args(false)
                          ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    else
      entry->option = groups[group]->add_option(flag, entry->text, helpOf(p, defaultText));
    m_entries.emplace(std::string(p.name), std::move(entry));
  }
}

bool ParameterOptions::has(std::string_view name) const {
  auto it = m_entries.find(name);
  return it != m_entries.end() && it->second->option->count() > 0;
}

ParameterSet ParameterOptions::given() const {
  ParameterSet set;
  try {
    for (const auto& [name, entry] : m_entries) {
      if (entry->option->count() == 0) continue;
      if (entry->description->type == ParameterType::NumberLists) {
        std::string joined;
        for (const std::string& t : entry->texts) joined += (joined.empty() ? "" : ";") + t;
        set.setText(name, joined);
        continue;
      }
      set.setText(name, entry->description->bare ? (entry->flag ? "on" : "off") : entry->text);
    }
  } catch (const std::exception& e) {
    throwAsUsageError(e);
  }
  return set;
}

void throwAsUsageError(const std::exception& e) {
  std::string message = e.what();
  std::string name;
  if (auto* pe = dynamic_cast<const ParameterError*>(&e)) {
    name = pe->parameter();
    message = pe->detail();
  } else if (auto colon = message.find(": "); colon != std::string::npos && byName(message.substr(0, colon))) {
    name = message.substr(0, colon);
    message = message.substr(colon + 2);
  }
  const ParameterDescription* p = name.empty() ? nullptr : byName(name);
  if (p && !p->option.empty()) throw UsageError("--" + std::string(p->option) + ": " + message);
  throw UsageError(name.empty() ? message : name + ": " + message);
}

FrameRequest frameRequestFrom(const ParameterOptions& options, FrameParameters& parameters, const Scene& scene) {
  try {
    applyParameters(options.given(), parameters);
    FrameRequest request = makeFrameRequest(parameters, scene);
    validateRequest(request);
    return request;
  } catch (const UsageError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throwAsUsageError(e);
  }
}

}  // namespace tilecast::cli
