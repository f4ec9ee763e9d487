// `plantnerf`: the headless CLI. Subcommands register themselves (see command.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/field/field_backend.h"
#include "core/io/image_limits.h"
#include "core/pipeline/interrupt.h"
#include "core/util/check.h"
#include "core/util/logging.h"
#include "core/util/progress.h"
#include "core/util/thread_limits.h"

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
  app.add_option("--threads", flags.threads,
                 fmt::format("Worker threads (0 = all cores; at most {} = 4 × the cores)",
                             MaxThreadCount()))
      ->check(cli::IntegerIn(0, MaxThreadCount()));
  app.add_option("--max-image-pixels", flags.max_image_pixels,
                 fmt::format("Refuse images with more pixels per frame (header read before "
                             "decoding; default {})", kDefaultMaxImagePixels))
      ->check(cli::IntegerIn(1, 1'000'000'000));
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

  // `plantnerf bogus`: name the unknown command (CLI11 would only say one is required).
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--threads" || word == "--max-image-pixels" || word == "--device") {
      ++i;
      continue;
    }
    if (word.empty() || word[0] == '-') continue;
    bool known = false;
    std::string names;
    for (const auto& spec : cli::RegisteredCommands()) {
      known = known || spec.name == word;
      names += (names.empty() ? "" : ", ") + spec.name;
    }
    if (!known) {
      std::fprintf(stderr, "error: unknown command \"%s\" (expected one of %s; see plantnerf --help)\n",
                   word.c_str(), names.c_str());
      return kExitUsage;
    }
    break;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    if (code == 0) return kExitOk;
    // A value out of its range or of the wrong type is bad input (exit 1, the flag and the
    // value named); wrong syntax (an unknown flag, a missing argument) is a usage error (exit 2).
    const bool bad_value = dynamic_cast<const CLI::ValidationError*>(&e) != nullptr ||
                           dynamic_cast<const CLI::ConversionError*>(&e) != nullptr;
    return bad_value ? kExitUserError : kExitUsage;
  }

  // Ctrl-C, SIGTERM and SIGHUP end every command cleanly (training with a checkpoint).
  pipeline::InstallStopSignalHandlers();
  SetMaxImagePixels(flags.max_image_pixels);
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
      const int code = runner();
      // A summary that could not be written (stdout on a full disk, /dev/full) is an error.
      std::cout.flush();
      if (!std::cout.good() || std::fflush(stdout) != 0 || std::ferror(stdout)) {
        std::fprintf(stderr, "error: stdout: write failed (disk full or closed pipe?)\n");
        return code == kExitOk ? kExitUserError : code;
      }
      return code;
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
