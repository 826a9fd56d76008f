// The frame parameters as command-line options, made from the one description
// (tilecast/parameters.hpp): `render` and `serve` take the same options with the same names,
// ranges and help, and report a bad one the same way (--OPTION: what is wrong, exit code 2).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "tilecast/frame_parameters.hpp"

namespace tilecast::cli {

class ParameterOptions {
 public:
  // Adds one option per parameter, grouped by the request that carries it. `defaults` replaces
  // the description's default in the help where this command has its own (serve's levels).
  void addTo(CLI::App& app, const std::map<std::string_view, std::string>& defaults = {});
  // The parameters given on the command line, parsed and range-checked. Throws UsageError.
  ParameterSet given() const;
  // True if the option of this parameter was given.
  bool has(std::string_view name) const;

 private:
  struct Entry {
    const ParameterDescription* description = nullptr;
    CLI::Option* option = nullptr;
    std::string text;
    std::vector<std::string> texts;  // NumberLists: one per time the option is given
    bool flag = false;
  };
  // Stable addresses: CLI11 writes into the entries while it parses.
  std::map<std::string, std::unique_ptr<Entry>, std::less<>> m_entries;
};

// An input parameter's (inputParameterDescriptions()) option and help, for the commands that
// parse it themselves: {"--series", "SeriesInstanceUID to load ... (default: ...)"}.
struct InputOption {
  std::string flag, help;
};
InputOption inputOption(std::string_view name);

// The UsageError for a parameter's failure, naming its command-line option: "--step: ...".
// Messages that start with a parameter's JSON key ("step: ...", from the engine) are reworded
// the same way.
[[noreturn]] void throwAsUsageError(const std::exception& e);

// applyParameters(), then makeFrameRequest() and validateRequest(), with every failure as a
// UsageError naming the option.
FrameRequest frameRequestFrom(const ParameterOptions& options, FrameParameters& parameters, const Scene& scene);

}  // namespace tilecast::cli
