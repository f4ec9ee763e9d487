// Subcommand registry of the `plantnerf` CLI. A command file defines a setup function that adds
// its options to a CLI11 sub-app and returns the function that runs it, then registers it:
//
//   namespace { CommandRunner SetupInfo(CLI::App* app, const GlobalFlags& flags) { ... } }
//   PLANTNERF_REGISTER_COMMAND(info, "info", "Describe a dataset", SetupInfo);
//
// Runners return an ExitCode; they throw UserError for bad input (main prints it, exit 1).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::cli {

// Flags shared by every subcommand, filled in before a runner is called.
struct GlobalFlags {
  bool json = false;     // print the command's summary as JSON on stdout (and no progress bars)
  bool quiet = false;    // only warnings and errors on stderr
  bool verbose = false;  // debug log lines
  int threads = 0;       // worker threads; 0 = all cores (or $PLANTNERF_THREADS)
};

// Runs a configured command; returns a process exit code.
using CommandRunner = std::function<int()>;
// Adds options to `app` (bound to variables the runner captures) and returns the runner.
using CommandSetup = std::function<CommandRunner(CLI::App* app, const GlobalFlags& flags)>;

// One registered subcommand.
struct CommandSpec {
  std::string name;         // e.g. "info"
  std::string description;  // one line for --help
  CommandSetup setup;
};

// All registered commands, sorted by name.
std::vector<CommandSpec> RegisteredCommands();

// Registers a command; used by PLANTNERF_REGISTER_COMMAND at static-initialisation time.
bool RegisterCommand(CommandSpec spec);

// Prints a summary: as JSON on stdout when flags.json, else `text` on stdout.
void PrintSummary(const GlobalFlags& flags, const Json& summary, const std::string& text);

}  // namespace plantnerf::cli

#define PLANTNERF_REGISTER_COMMAND(ident, name, description, setup_fn) \
  static const bool plantnerf_command_registered_##ident =             \
      ::plantnerf::cli::RegisterCommand({name, description, setup_fn})
