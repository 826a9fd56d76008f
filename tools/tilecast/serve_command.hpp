// The network sub-commands: `tilecast serve` and `tilecast view`.
#pragma once

#include <CLI/CLI.hpp>

namespace tilecast::cli {

void addServeCommand(CLI::App& app);
void addViewCommand(CLI::App& app);

}  // namespace tilecast::cli
