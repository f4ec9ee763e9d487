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
  int64_t max_image_pixels = 0;  // pixels per frame above which an image is refused; 0: default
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

// Option checks whose bounds --help states ("INT:in [1, 256]") and whose message names the value
// and the range ("--K: 1000 is out of range (expected an integer from 2 to 256)"); unlike CLI11's
// Range over a double, which prints 300 digits of DBL_MAX.
// An integer from `lo` to `hi`.
CLI::Validator IntegerIn(int64_t lo, int64_t hi);
// A finite number from `lo` to `hi`; with `above_lo`, lo itself is excluded (NaN never passes).
CLI::Validator NumberIn(double lo, double hi, bool above_lo = false);
// One of `choices` (exact match).
CLI::Validator OneOf(std::vector<std::string> choices);

}  // namespace plantnerf::cli

#define PLANTNERF_REGISTER_COMMAND(ident, name, description, setup_fn) \
  static const bool plantnerf_command_registered_##ident =             \
      ::plantnerf::cli::RegisterCommand({name, description, setup_fn})
