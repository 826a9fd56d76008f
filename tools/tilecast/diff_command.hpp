// `tilecast diff`.
#pragma once

#include <CLI/CLI.hpp>

namespace tilecast::cli {

void addDiffCommand(CLI::App& app);

}  // namespace tilecast::cli
