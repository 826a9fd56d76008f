// The network sub-commands: `tilecast serve`, `tilecast view` and `tilecast demo`.
#pragma once

#include <CLI/CLI.hpp>

namespace tilecast::cli {

void addServeCommand(CLI::App& app);
void addViewCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);

}  // namespace tilecast::cli
