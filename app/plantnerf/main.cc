// `plantnerf`: the headless CLI. Subcommands register themselves (see command.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <map>

#include "app/plantnerf/command.h"
#include "core/field/field_backend.h"
#include "core/util/check.h"
#include "core/util/logging.h"
#include "core/util/progress.h"

int main(int argc, char** argv) {
  using namespace plantnerf;
  CLI::App app{
      "UA-PlantNeRF: uncertainty-aware 3D plant reconstruction from hand-held video.\n"
      "Run `plantnerf <command> --help` for the options of a command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "plantnerf 0.1.0");

  cli::GlobalFlags flags;
  app.add_flag("--json", flags.json, "Print the command's summary as JSON on stdout");
  app.add_flag("-q,--quiet", flags.quiet, "Only print warnings and errors");
  app.add_flag("-v,--verbose", flags.verbose, "Print debug log lines");
  app.add_option("--threads", flags.threads, "Worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  std::string device_name;  // empty: DefaultFieldDevice()
  app.add_option("--device", device_name,
                 "Where the field runs: cpu or cuda (default: cuda when built with CUDA and a GPU "
                 "is present, else cpu)");

  std::map<CLI::App*, cli::CommandRunner> runners;
  for (const auto& spec : cli::RegisteredCommands()) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.description);
    sub->fallthrough();  // global flags may come after the command name
    runners[sub] = spec.setup(sub, flags);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  if (flags.quiet) SetMinLogLevel(LogLevel::kWarning);
  if (flags.verbose) SetMinLogLevel(LogLevel::kDebug);
  if (flags.json || flags.quiet) SetDefaultProgressOutput(ProgressOutput::kSilent);

  for (auto& [sub, runner] : runners) {
    if (!sub->parsed()) continue;
    try {
      const FieldDevice device =
          device_name.empty() ? DefaultFieldDevice() : ParseFieldDevice(device_name, "--device");
      RequireFieldDevice(device, "--device " + device_name);
      SetFieldDevice(device);
      return runner();
    } catch (const UserError& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return kExitUserError;
    } catch (const InvariantError& e) {
      std::fprintf(stderr, "internal error (please report): %s\n", e.what());
      return kExitInternalError;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return kExitInternalError;
    }
  }
  return kExitUsage;
}
