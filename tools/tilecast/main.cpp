// The `tilecast` command: one program, several sub-commands.
#include <cstdio>
#include <exception>

#include "cli_common.hpp"
#include "diff_command.hpp"
#include "serve_command.hpp"
#include "simulate_command.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Tilecast: progressive remote volume rendering"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "tilecast 0.1.0");
  tilecast::cli::addRenderCommand(app);
  tilecast::cli::addInfoCommand(app);
  tilecast::cli::addDvhCommand(app);
  tilecast::cli::addVolumeCommands(app);
  tilecast::cli::addSimulateCommand(app);
  tilecast::cli::addServeCommand(app);
  tilecast::cli::addViewCommand(app);
  tilecast::cli::addDemoCommand(app);
  tilecast::cli::addDiffCommand(app);
  tilecast::cli::addParamsCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every parse error is a usage error, 2, whatever CLI11's code.
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const tilecast::cli::UsageError& e) {
    std::fprintf(stderr, "tilecast: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tilecast: %s\n", e.what());
    return 1;
  }
  return 0;
}
