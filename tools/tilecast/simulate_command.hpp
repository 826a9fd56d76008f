// `tilecast simulate`: replays a frame trace on P virtual processors under each scheduler.
#pragma once

#include <CLI/CLI.hpp>

namespace tilecast::cli {

void addSimulateCommand(CLI::App& app);

}  // namespace tilecast::cli
